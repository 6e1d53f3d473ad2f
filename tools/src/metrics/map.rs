//! The SLAM's map against the true world (thesis §1.1, Fig 36): the distance from each landmark
//! to the nearest true surface.
//!
//! Surfaces, from the scenario's [`WorldSpec`] (world frame: x forward, y left, z up, metres):
//! - vertical rectangles standing on the floor: every wall segment (closing segment included
//!   for closed polylines) and the four sides of every box, from z = 0 to the top;
//! - horizontal and free rectangles: box tops and 3-D quads (roll–pitch–yaw as the renderer
//!   builds them, `Rotation3::from_euler_angles`);
//! - the floor plane z = 0 (infinite, as rendered) and the ceiling plane, if any.
//!
//! The distance of point p to a rectangle with centre c, unit axes eₓ, e_y, normal n and half
//! sizes (a, b) is `‖(clamp((p−c)·eₓ, ±a) − (p−c)·eₓ, clamp((p−c)·e_y, ±b) − (p−c)·e_y, (p−c)·n)‖`.
//! A map point's error is its distance to the nearest surface; [`MapStats`] summarizes them as
//! an RMS and the fraction within a tolerance (2 cm in the report).

use nalgebra::{Rotation3, Vector3};
use serde::Serialize;
use sim::spec::world::WorldSpec;

/// One planar rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rect {
    center: Vector3<f64>,
    ex: Vector3<f64>,
    ey: Vector3<f64>,
    normal: Vector3<f64>,
    half: (f64, f64),
}

impl Rect {
    /// A vertical rectangle from 2-D point a to b, floor to `height_m`.
    fn vertical(a: (f64, f64), b: (f64, f64), height_m: f64) -> Option<Rect> {
        let d = Vector3::new(b.0 - a.0, b.1 - a.1, 0.0);
        let len = d.norm();
        if !(len > 0.0) || !(height_m > 0.0) {
            return None;
        }
        let ex = d / len;
        Some(Rect {
            center: Vector3::new(0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1), 0.5 * height_m),
            ex,
            ey: Vector3::z(),
            normal: ex.cross(&Vector3::z()),
            half: (0.5 * len, 0.5 * height_m),
        })
    }

    fn distance(&self, p: &Vector3<f64>) -> f64 {
        let d = p - self.center;
        let (u, v, w) = (d.dot(&self.ex), d.dot(&self.ey), d.dot(&self.normal));
        let du = u.clamp(-self.half.0, self.half.0) - u;
        let dv = v.clamp(-self.half.1, self.half.1) - v;
        (du * du + dv * dv + w * w).sqrt()
    }
}

/// The true surfaces of a world, for measuring map points.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Surfaces {
    rects: Vec<Rect>,
    ceiling_m: Option<f64>,
}

impl Surfaces {
    /// The surfaces of `world` (module docs).
    pub fn from_world(world: &WorldSpec) -> Surfaces {
        let mut rects = Vec::new();
        for w in &world.walls {
            for pair in w.points.windows(2) {
                rects.extend(Rect::vertical(pair[0], pair[1], w.height_m));
            }
            if w.closed && w.points.len() > 2 {
                if let (Some(&a), Some(&b)) = (w.points.last(), w.points.first()) {
                    rects.extend(Rect::vertical(a, b, w.height_m));
                }
            }
        }
        for b in &world.boxes {
            let (s, c) = b.yaw_deg.to_radians().sin_cos();
            let (hx, hy) = (0.5 * b.size.0, 0.5 * b.size.1);
            let corner =
                |lx: f64, ly: f64| (b.center.0 + c * lx - s * ly, b.center.1 + s * lx + c * ly);
            let k = [
                corner(-hx, -hy),
                corner(hx, -hy),
                corner(hx, hy),
                corner(-hx, hy),
            ];
            for i in 0..4 {
                rects.extend(Rect::vertical(k[i], k[(i + 1) % 4], b.height_m));
            }
            rects.push(Rect {
                center: Vector3::new(b.center.0, b.center.1, b.height_m),
                ex: Vector3::new(c, s, 0.0),
                ey: Vector3::new(-s, c, 0.0),
                normal: Vector3::z(),
                half: (hx, hy),
            });
        }
        for q in &world.quads {
            let r = Rotation3::from_euler_angles(
                q.rpy_deg.0.to_radians(),
                q.rpy_deg.1.to_radians(),
                q.rpy_deg.2.to_radians(),
            );
            let m = r.matrix();
            rects.push(Rect {
                center: Vector3::new(q.center.0, q.center.1, q.center.2),
                ex: m.column(0).into_owned(),
                ey: m.column(1).into_owned(),
                normal: m.column(2).into_owned(),
                half: (0.5 * q.size.0, 0.5 * q.size.1),
            });
        }
        Surfaces {
            rects,
            ceiling_m: world.ceiling.as_ref().map(|c| c.height_m),
        }
    }

    /// Distance from `p` (world, metres) to the nearest surface.
    pub fn distance_m(&self, p: &Vector3<f64>) -> f64 {
        let mut best = p.z.abs();
        if let Some(h) = self.ceiling_m {
            best = best.min((p.z - h).abs());
        }
        for r in &self.rects {
            best = best.min(r.distance(p));
        }
        best
    }
}

/// Summary of map point errors (flattened into the run report as `map_points`, `map_rms_m`,
/// `map_median_m`, `map_within`, `map_tolerance_m`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapStats {
    /// Number of map points.
    #[serde(rename = "map_points")]
    pub points: usize,
    /// RMS distance to the nearest true surface, metres.
    #[serde(rename = "map_rms_m")]
    pub rms_m: f64,
    /// Median distance, metres.
    #[serde(rename = "map_median_m")]
    pub median_m: f64,
    /// Fraction of points within `tolerance_m`.
    #[serde(rename = "map_within")]
    pub within: f64,
    /// The tolerance, metres.
    #[serde(rename = "map_tolerance_m")]
    pub tolerance_m: f64,
    /// Fraction of points within twice their own depth σ of a surface: ≥ 95.4 % (the Gaussian's
    /// 2σ mass) when the σ are honest, since the distance to the surface is at most the error
    /// along the ray.
    #[serde(rename = "map_within_2sigma")]
    pub within_2sigma: f64,
}

/// The statistics of the distances `d` (metres) of points with depth σ `sigma_m`; `None` for an
/// empty map or mismatched lengths.
pub fn map_stats(d: &[f64], sigma_m: &[f64], tolerance_m: f64) -> Option<MapStats> {
    if d.is_empty() || d.len() != sigma_m.len() {
        return None;
    }
    let n = d.len() as f64;
    let rms_m = (d.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    let mut s = d.to_vec();
    s.sort_by(f64::total_cmp);
    let median_m = if s.len() % 2 == 1 {
        s[s.len() / 2]
    } else {
        0.5 * (s[s.len() / 2 - 1] + s[s.len() / 2])
    };
    Some(MapStats {
        points: d.len(),
        rms_m,
        median_m,
        within: d.iter().filter(|&&v| v <= tolerance_m).count() as f64 / n,
        tolerance_m,
        within_2sigma: d
            .iter()
            .zip(sigma_m)
            .filter(|(v, s)| **v <= 2.0 * **s)
            .count() as f64
            / n,
    })
}

#[cfg(test)]
#[path = "map_tests.rs"]
mod tests;
