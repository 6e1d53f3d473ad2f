//! The known map a navigating robot plans on: the wall segments and box footprints of the world
//! (the true map, as if it had been surveyed beforehand), the exact distance from a point to
//! them, and an occupancy grid inflated by the robot's footprint.
//!
//! Frames: world x forward, y left, metres. Grid cell (i, j) covers
//! x ∈ [x₀ + i·c, x₀ + (i+1)·c), y ∈ [y₀ + j·c, y₀ + (j+1)·c); its centre is
//! (x₀ + (i+½)c, y₀ + (j+½)c). Inflation: a cell is blocked when the distance d from its centre
//! to the nearest wall segment or box is ≤ r = footprint radius + margin, i.e. a disc robot
//! centred there would come within `margin` of an obstacle (configuration space of a disc).

use crate::spec::world::WorldSpec;
use crate::spec::P2;
use crate::world::distance::{point_box_distance, point_segment_distance};

use super::NavError;

/// Most cells an occupancy grid may have (e.g. 40 m × 40 m at 2 cm), bounded before allocating.
pub const MAX_GRID_CELLS: usize = 4_000_000;

/// A rotated box footprint: centre, size (own x, y), yaw in degrees.
type BoxFootprint = (P2, P2, f64);

/// Walls and boxes of the world in the floor plane.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObstacleMap {
    /// Wall segments (a closed wall's closing segment included).
    pub segments: Vec<(P2, P2)>,
    /// Box footprints.
    pub boxes: Vec<BoxFootprint>,
}

impl ObstacleMap {
    /// The obstacles of a world (walls and boxes; quads are not obstacles, as in the physics).
    pub fn of(world: &WorldSpec) -> Self {
        let mut segments = Vec::new();
        for wall in &world.walls {
            let n = wall.points.len();
            let segs = if wall.closed && n > 2 {
                n
            } else {
                n.saturating_sub(1)
            };
            for i in 0..segs {
                segments.push((wall.points[i], wall.points[(i + 1) % n]));
            }
        }
        let boxes = world
            .boxes
            .iter()
            .map(|b| (b.center, b.size, b.yaw_deg))
            .collect();
        ObstacleMap { segments, boxes }
    }

    /// Distance from `p` to the nearest obstacle, metres (0 inside a box; ∞ without obstacles).
    pub fn distance(&self, p: P2) -> f64 {
        let walls = self
            .segments
            .iter()
            .map(|&(a, b)| point_segment_distance(p, a, b));
        let boxes = self
            .boxes
            .iter()
            .map(|&(c, s, yaw)| point_box_distance(p, c, s, yaw));
        walls.chain(boxes).fold(f64::INFINITY, f64::min)
    }

    /// Bounding box (min, max) of every obstacle, or `None` without obstacles.
    pub fn bounds(&self) -> Option<(P2, P2)> {
        let mut pts: Vec<P2> = Vec::new();
        for &(a, b) in &self.segments {
            pts.push(a);
            pts.push(b);
        }
        for b in &self.boxes {
            pts.extend(box_corners(b));
        }
        let first = *pts.first()?;
        Some(pts.iter().fold((first, first), |(lo, hi), p| {
            (
                (lo.0.min(p.0), lo.1.min(p.1)),
                (hi.0.max(p.0), hi.1.max(p.1)),
            )
        }))
    }
}

fn box_corners(&(c, s, yaw): &BoxFootprint) -> [P2; 4] {
    let (sn, cs) = yaw.to_radians().sin_cos();
    let (hx, hy) = (0.5 * s.0, 0.5 * s.1);
    [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
        .map(|(x, y)| (c.0 + cs * x - sn * y, c.1 + sn * x + cs * y))
}

/// An occupancy grid inflated by the robot's footprint (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// World x of the grid's lower-left corner, metres.
    pub x0: f64,
    /// World y of the grid's lower-left corner, metres.
    pub y0: f64,
    /// Cell side, metres.
    pub cell_m: f64,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Inflation radius r, metres.
    pub inflate_m: f64,
    blocked: Vec<bool>,
}

impl Grid {
    /// Rasterises `map` over the rectangle `bounds` (min, max) at `cell_m`, blocking every cell
    /// whose centre is within `inflate_m` of an obstacle. Errors name the field at fault.
    pub fn build(
        map: &ObstacleMap,
        bounds: (P2, P2),
        cell_m: f64,
        inflate_m: f64,
    ) -> Result<Grid, NavError> {
        if !(cell_m.is_finite() && cell_m > 0.0) {
            return Err(NavError::field(
                "cell_m",
                format!("must be > 0, got {cell_m}"),
            ));
        }
        if !(inflate_m.is_finite() && inflate_m >= 0.0) {
            return Err(NavError::field(
                "margin_m",
                format!("inflation must be finite and >= 0, got {inflate_m}"),
            ));
        }
        let ((lx, ly), (hx, hy)) = bounds;
        let (w, h) = (hx - lx, hy - ly);
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
            return Err(NavError::field(
                "goals",
                format!("the map area {w} m × {h} m is empty"),
            ));
        }
        let cells = (w / cell_m).ceil() * (h / cell_m).ceil();
        if !(cells <= MAX_GRID_CELLS as f64) {
            return Err(NavError::field(
                "cell_m",
                format!(
                    "{w:.2} m × {h:.2} m at {cell_m} m makes {cells:.0} cells (> {MAX_GRID_CELLS})"
                ),
            ));
        }
        let (nx, ny) = ((w / cell_m).ceil() as usize, (h / cell_m).ceil() as usize);
        let mut g = Grid {
            x0: lx,
            y0: ly,
            cell_m,
            nx,
            ny,
            inflate_m,
            blocked: vec![false; nx * ny],
        };
        for &(a, b) in &map.segments {
            g.block_near(
                (a.0.min(b.0), a.1.min(b.1)),
                (a.0.max(b.0), a.1.max(b.1)),
                |p| point_segment_distance(p, a, b),
            );
        }
        for bx in &map.boxes {
            let c = box_corners(bx);
            let lo = c.iter().fold(c[0], |m, p| (m.0.min(p.0), m.1.min(p.1)));
            let hi = c.iter().fold(c[0], |m, p| (m.0.max(p.0), m.1.max(p.1)));
            let &(centre, size, yaw) = bx;
            g.block_near(lo, hi, |p| point_box_distance(p, centre, size, yaw));
        }
        Ok(g)
    }

    /// Blocks the cells of the box [lo, hi] grown by the inflation whose centre has `dist` ≤ r.
    fn block_near(&mut self, lo: P2, hi: P2, dist: impl Fn(P2) -> f64) {
        let r = self.inflate_m;
        let idx = |v: f64, o: f64, n: usize| ((v - o) / self.cell_m).floor().clamp(0.0, n as f64);
        let (i0, i1) = (
            idx(lo.0 - r, self.x0, self.nx) as usize,
            idx(hi.0 + r, self.x0, self.nx) as usize,
        );
        let (j0, j1) = (
            idx(lo.1 - r, self.y0, self.ny) as usize,
            idx(hi.1 + r, self.y0, self.ny) as usize,
        );
        for j in j0..=j1.min(self.ny.saturating_sub(1)) {
            for i in i0..=i1.min(self.nx.saturating_sub(1)) {
                if dist(self.centre(i, j)) <= r {
                    self.blocked[j * self.nx + i] = true;
                }
            }
        }
    }

    /// Centre of cell (i, j), world metres.
    pub fn centre(&self, i: usize, j: usize) -> P2 {
        (
            self.x0 + (i as f64 + 0.5) * self.cell_m,
            self.y0 + (j as f64 + 0.5) * self.cell_m,
        )
    }

    /// The cell containing `p`, or `None` outside the grid.
    pub fn cell_of(&self, p: P2) -> Option<(usize, usize)> {
        let fi = ((p.0 - self.x0) / self.cell_m).floor();
        let fj = ((p.1 - self.y0) / self.cell_m).floor();
        let inside = |f: f64, n: usize| f >= 0.0 && f < n as f64;
        (inside(fi, self.nx) && inside(fj, self.ny)).then_some((fi as usize, fj as usize))
    }

    /// True when cell (i, j) exists and is not blocked.
    pub fn is_free(&self, i: usize, j: usize) -> bool {
        i < self.nx && j < self.ny && !self.blocked[j * self.nx + i]
    }

    /// Marks cell (i, j) blocked or free (an obstacle known to the robot but not in the world);
    /// cells outside the grid are ignored.
    pub fn set_blocked(&mut self, i: usize, j: usize, blocked: bool) {
        if i < self.nx && j < self.ny {
            self.blocked[j * self.nx + i] = blocked;
        }
    }

    /// True when the point lies in a free cell.
    pub fn free_at(&self, p: P2) -> bool {
        self.cell_of(p).is_some_and(|(i, j)| self.is_free(i, j))
    }

    /// True when the segment a–b crosses only free cells (sampled every half cell).
    pub fn line_free(&self, a: P2, b: P2) -> bool {
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let n = (2.0 * len / self.cell_m).ceil().max(1.0) as usize;
        (0..=n).all(|k| {
            let t = k as f64 / n as f64;
            self.free_at((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_wall() -> ObstacleMap {
        ObstacleMap {
            segments: vec![((0.0, 0.5), (1.0, 0.5))],
            boxes: vec![((0.5, -0.5), (0.2, 0.2), 45.0)],
        }
    }

    #[test]
    fn inflation_blocks_exactly_the_cells_within_the_radius() {
        let map = one_wall();
        let g = Grid::build(&map, ((-0.5, -1.5), (1.5, 1.5)), 0.02, 0.17).expect("grid");
        let mut blocked = 0;
        for j in 0..g.ny {
            for i in 0..g.nx {
                let d = map.distance(g.centre(i, j));
                assert_eq!(g.is_free(i, j), d > 0.17, "cell {i},{j} at distance {d}");
                blocked += usize::from(!g.is_free(i, j));
            }
        }
        // The wall's band alone is about (1 + 2·0.17)·0.34 m² = 0.456 m² = 1139 cells.
        assert!(blocked > 1100, "{blocked}");
    }

    #[test]
    fn grid_size_is_bounded_and_fields_are_named() {
        let map = one_wall();
        let e = Grid::build(&map, ((0.0, 0.0), (100.0, 100.0)), 0.02, 0.1).unwrap_err();
        assert!(e.to_string().contains("cell_m"), "{e}");
        let e = Grid::build(&map, ((0.0, 0.0), (1.0, 1.0)), 0.0, 0.1).unwrap_err();
        assert!(e.to_string().contains("cell_m"), "{e}");
        let e = Grid::build(&map, ((0.0, 0.0), (1.0, 1.0)), 0.02, f64::NAN).unwrap_err();
        assert!(e.to_string().contains("margin_m"), "{e}");
    }

    #[test]
    fn distance_and_bounds_cover_walls_and_rotated_boxes() {
        let map = one_wall();
        assert!((map.distance((0.5, 1.0)) - 0.5).abs() < 1e-12);
        assert_eq!(map.distance((0.5, -0.5)), 0.0);
        let ((lx, ly), (hx, hy)) = map.bounds().expect("bounds");
        let half_diag = 0.1 * std::f64::consts::SQRT_2;
        assert!((ly - (-0.5 - half_diag)).abs() < 1e-12 && lx == 0.0 && hx == 1.0 && hy == 0.5);
        assert_eq!(ObstacleMap::default().bounds(), None);
    }
}
