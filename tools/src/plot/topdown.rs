//! `trajectory.png` of `twin run --out`: the top-down view of a run in the start frame (ground
//! truth, odometry, VO, the online estimate when loop closure revised the trajectory, the final
//! estimate, 95 % covariance ellipses, keyframes, loop closures, walls and boxes in view), in
//! centimetres at equal aspect, and beside it the position error (cm) and heading error (°) of
//! each estimate against time (s) — the thesis's Figures 33–37 in one picture. The legend has a
//! rectangle of its own above the error curves, so it never covers data.

use std::ops::Range;
use std::path::Path;

use anyhow::Result;
use nalgebra::{Matrix2, SymmetricEigen, Vector2, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{font, number, text, HPos, Panel, Picture, Rect, Ticked, VPos};
use crate::runner::report::{ate_rmse, truth_in_start_frame};
use crate::runner::RunRecord;
use slam::se2::between;

const TRUTH: RGBColor = RGBColor(20, 20, 20);
const ODOM: RGBColor = RGBColor(31, 100, 220);
const VO: RGBColor = RGBColor(235, 125, 0);
const FUSED: RGBColor = RGBColor(40, 160, 60);
const FINAL: RGBColor = RGBColor(200, 0, 60);
const WALL: RGBColor = RGBColor(150, 150, 150);
const ELLIPSE: RGBColor = RGBColor(110, 160, 250);
const LOOP: RGBColor = RGBColor(140, 60, 190);
const GRID: RGBColor = RGBColor(228, 228, 228);
const GOAL: RGBColor = RGBColor(0, 150, 150);
const PLAN: RGBColor = RGBColor(120, 200, 200);

/// Picture size, pixels.
pub const SIZE: (u32, u32) = (1600, 900);
/// χ²(2 dof) at 95 %: the ellipse radius in standard deviations is its square root (Eq 5.7).
const CHI2_95: f64 = 5.991;

/// Where everything goes in `trajectory.png`, in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopdownLayout {
    /// Title and summary line.
    pub title: Rect,
    /// The top-down view.
    pub map: Panel,
    /// The legend (shared by the three panels: one colour per estimate).
    pub legend: Rect,
    /// Position error against time.
    pub position: Panel,
    /// Heading error against time.
    pub heading: Panel,
}

/// Height of one legend row, pixels.
const LEGEND_ROW: i32 = 26;
/// Columns of the legend.
const LEGEND_COLUMNS: usize = 2;

/// The layout for a legend of `entries` entries: the top-down view on the left, the legend at
/// the top of the right column, the two error charts below it.
pub fn topdown_layout(entries: usize) -> TopdownLayout {
    let (w, h) = (SIZE.0 as i32, SIZE.1 as i32);
    let title = Rect::new(0, 0, w, 72);
    let panel = |outer: Rect| Panel {
        outer,
        left: 76,
        bottom: 54,
        top: 10,
        right: 30,
    };
    // 16 px left of the map keep the rotated y title's descenders inside the picture.
    let map = panel(Rect::new(16, title.bottom(), 884, h - title.bottom()));
    let rows = entries.div_ceil(LEGEND_COLUMNS).max(1) as i32;
    let column = Rect::new(map.outer.right(), title.bottom(), w - map.outer.right(), 0);
    let legend = Rect::new(
        column.x + 76,
        map.plot().y,
        column.w - 76 - 30,
        rows * LEGEND_ROW + 14,
    );
    let below = legend.bottom() + 12;
    let half = (h - below) / 2;
    TopdownLayout {
        title,
        map,
        legend,
        position: panel(Rect::new(column.x, below, column.w, half)),
        heading: panel(Rect::new(
            column.x,
            below + half,
            column.w,
            h - below - half,
        )),
    }
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy)]
enum Sample {
    Line(RGBColor, u32),
    Dots(RGBColor),
    Ring(RGBColor),
}

/// One estimate: its path in the view and its errors against time.
struct Curve {
    name: &'static str,
    color: RGBColor,
    width: u32,
    /// (x, y) in cm, start frame.
    xy: Vec<(f64, f64)>,
    /// (t s, position error cm).
    position: Vec<(f64, f64)>,
    /// (t s, heading error °, wrapped to ±180).
    heading: Vec<(f64, f64)>,
}

/// Everything the picture shows, in centimetres and degrees, with its layout.
struct Topdown {
    title: String,
    subtitle: String,
    truth: Vec<(f64, f64)>,
    curves: Vec<Curve>,
    walls: Vec<[(f64, f64); 2]>,
    ellipses: Vec<Vec<(f64, f64)>>,
    keyframes: Vec<(f64, f64)>,
    loops: Vec<(f64, f64)>,
    /// Navigation goals, the true positions when the robot believed it had arrived, and the
    /// planned paths (start frame, cm).
    goals: Vec<(f64, f64)>,
    arrivals: Vec<(f64, f64)>,
    plans: Vec<Vec<(f64, f64)>>,
    legend: Vec<(String, Sample)>,
    layout: TopdownLayout,
    view: (Range<f64>, Range<f64>),
    t_range: Range<f64>,
}

fn cm(p: &Vector3<f64>) -> (f64, f64) {
    (p.x * 100.0, p.y * 100.0)
}

fn wrap_deg(a: f64) -> f64 {
    a.sin().atan2(a.cos()).to_degrees()
}

/// Ranges covering `bbox` (x0, x1, y0, y1) padded by 12 % (at least 5 units), widened so that
/// one unit is as many pixels along x as along y in `plot`.
pub fn equal_aspect(bbox: (f64, f64, f64, f64), plot: Rect) -> (Range<f64>, Range<f64>) {
    let (x0, x1, y0, y1) = bbox;
    let pad = (0.12 * (x1 - x0).max(y1 - y0)).max(5.0);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let per_px = ((x1 - x0) / plot.w as f64).max((y1 - y0) / plot.h as f64);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (hw, hh) = (per_px * plot.w as f64 / 2.0, per_px * plot.h as f64 / 2.0);
    (cx - hw..cx + hw, cy - hh..cy + hh)
}

/// Pixel of a data point in a plotting area showing `view`.
pub fn to_px(view: &(Range<f64>, Range<f64>), plot: Rect, (x, y): (f64, f64)) -> (i32, i32) {
    let fx = (x - view.0.start) / (view.0.end - view.0.start);
    let fy = (y - view.1.start) / (view.1.end - view.1.start);
    (
        plot.x + (fx * (plot.w - 1) as f64).round() as i32,
        plot.y + ((1.0 - fy) * (plot.h - 1) as f64).round() as i32,
    )
}

/// The part of segment a–b inside the box (Liang–Barsky), if any.
fn clip(a: (f64, f64), b: (f64, f64), view: &(Range<f64>, Range<f64>)) -> Option<[(f64, f64); 2]> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - view.0.start),
        (dx, view.0.end - a.0),
        (-dy, a.1 - view.1.start),
        (dy, view.1.end - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some([
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ])
}

impl Topdown {
    fn of(rec: &RunRecord) -> Topdown {
        let truth3 = truth_in_start_frame(&rec.truth);
        let n = truth3.len();
        let t = |i: usize| rec.t_s.get(i).copied().unwrap_or(i as f64 * 0.1);
        let curve = |name, color, width, traj: &[Vector3<f64>]| {
            let m = traj.len().min(n);
            Curve {
                name,
                color,
                width,
                xy: traj.iter().map(cm).collect(),
                position: (0..m)
                    .map(|i| {
                        let (e, g) = (traj[i], truth3[i]);
                        (
                            t(i),
                            100.0 * ((e.x - g.x).powi(2) + (e.y - g.y).powi(2)).sqrt(),
                        )
                    })
                    .collect(),
                heading: (0..m)
                    .map(|i| (t(i), wrap_deg(traj[i].z - truth3[i].z)))
                    .collect(),
            }
        };
        // An estimate identical to the final one is not drawn twice (the odometry estimator's
        // record repeats its estimate as odometry and VO).
        let distinct = |traj: &[Vector3<f64>]| !traj.is_empty() && traj != rec.estimate.as_slice();
        let mut curves = Vec::new();
        if distinct(&rec.odometry) {
            curves.push(curve("Odometry (encoders)", ODOM, 2, &rec.odometry));
        }
        if distinct(&rec.vo) {
            curves.push(curve("VO, encoder scale", VO, 1, &rec.vo));
        }
        // With loop closure the final trajectory is revised after the run; the online one is the
        // fused estimate as it was at each frame (corrected only from each loop on).
        if rec.loop_closure && distinct(&rec.fused) {
            curves.push(curve("Online estimate (as it ran)", FUSED, 2, &rec.fused));
        }
        let final_name = if curves.is_empty() {
            "Estimate"
        } else {
            "Final estimate"
        };
        curves.push(curve(final_name, FINAL, 2, &rec.estimate));

        // Covariance ellipses of the final estimate (95 %, Eq 5.7), about 25 along the run.
        let step = (rec.estimate.len() / 25).max(1);
        let k = CHI2_95.sqrt();
        let ellipses: Vec<Vec<(f64, f64)>> = (0..rec.estimate.len())
            .step_by(step)
            .filter_map(|i| {
                let cov = rec.estimate_cov.get(i)?;
                let eig = SymmetricEigen::new(Matrix2::new(
                    cov[(0, 0)],
                    cov[(0, 1)],
                    cov[(1, 0)],
                    cov[(1, 1)],
                ));
                let d = eig.eigenvalues.map(|l| l.max(0.0).sqrt() * k);
                let (px, py) = cm(&rec.estimate[i]);
                Some(
                    (0..=48)
                        .map(|j| {
                            let a = j as f64 / 48.0 * std::f64::consts::TAU;
                            let v = eig.eigenvectors * Vector2::new(d.x * a.cos(), d.y * a.sin());
                            (px + 100.0 * v.x, py + 100.0 * v.y)
                        })
                        .collect(),
                )
            })
            .collect();

        let truth: Vec<(f64, f64)> = truth3.iter().map(cm).collect();
        let keyframes: Vec<(f64, f64)> = rec
            .keyframe
            .iter()
            .zip(&rec.estimate)
            .filter(|(k, _)| **k)
            .map(|(_, p)| cm(p))
            .collect();
        let loops: Vec<(f64, f64)> = rec
            .loops
            .iter()
            .filter_map(|l| rec.estimate.get(l.query_frame as usize).map(cm))
            .collect();

        // The view: everything estimated, padded, at equal aspect; walls only where they fall
        // in it (a room much larger than the path would shrink the path to a few pixels).
        let pts = truth
            .iter()
            .chain(curves.iter().flat_map(|c| &c.xy))
            .chain(ellipses.iter().flatten());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in pts {
            if x.is_finite() && y.is_finite() {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (-50.0, 50.0, -50.0, 50.0);
        }

        let in_start = |(x, y): (f64, f64)| match rec.truth.first() {
            Some(t0) => cm(&between(t0, &Vector3::new(x, y, 0.0))),
            None => (100.0 * x, 100.0 * y),
        };
        let goals: Vec<(f64, f64)> = rec.navigation.iter().map(|g| in_start(g.goal)).collect();
        let arrivals: Vec<(f64, f64)> = rec
            .navigation
            .iter()
            .filter(|g| g.arrived)
            .map(|g| in_start((g.truth.x_m, g.truth.y_m)))
            .collect();
        let plans: Vec<Vec<(f64, f64)>> = rec
            .navigation
            .iter()
            .map(|g| g.planned.iter().map(|&p| in_start(p)).collect())
            .collect();
        for &(x, y) in goals.iter().chain(plans.iter().flatten()) {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }

        let walls_world = walls_in_start_frame(rec);

        let mut legend: Vec<(String, Sample)> =
            vec![("Ground truth".into(), Sample::Line(TRUTH, 2))];
        legend.extend(
            curves
                .iter()
                .map(|c| (c.name.to_string(), Sample::Line(c.color, c.width.max(2)))),
        );
        legend.push(("95 % covariance ellipses".into(), Sample::Ring(ELLIPSE)));
        let keyframe_entry = (!keyframes.is_empty()).then(|| {
            legend.push((String::new(), Sample::Dots(FINAL)));
            legend.len() - 1
        });
        if !goals.is_empty() {
            legend.push(("Planned paths".into(), Sample::Line(PLAN, 2)));
            legend.push((format!("Goals ({})", goals.len()), Sample::Ring(GOAL)));
            legend.push(("True position on arrival".into(), Sample::Dots(GOAL)));
        }
        if rec.loop_closure || !loops.is_empty() {
            legend.push((
                format!("Loop closures ({})", loops.len()),
                Sample::Ring(LOOP),
            ));
        }
        // The legend length fixes the layout, the layout the view, the view which walls show:
        // reserve the walls entry first and drop it when none falls in the view.
        let with_walls = !walls_world.is_empty();
        let entries = legend.len() + usize::from(with_walls);
        let layout = topdown_layout(entries);
        let view = equal_aspect((x0, x1, y0, y1), layout.map.plot());
        let walls: Vec<[(f64, f64); 2]> = walls_world
            .iter()
            .filter_map(|[a, b]| clip(*a, *b, &view))
            .collect();
        if !walls.is_empty() {
            legend.push(("Walls and boxes".into(), Sample::Line(WALL, 3)));
        }
        let layout = topdown_layout(legend.len());
        // Keyframe dots closer than 12 px apart (on average along the path) would merge into
        // a thick line: show every k-th.
        let all_keyframes = keyframes.len();
        let px_per_cm = layout.map.plot().w as f64 / (view.0.end - view.0.start);
        let path_px = px_per_cm
            * keyframes
                .windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum::<f64>();
        let every = if all_keyframes > 1 {
            (12.0 * (all_keyframes - 1) as f64 / path_px.max(1e-9))
                .ceil()
                .max(1.0) as usize
        } else {
            1
        };
        let keyframes: Vec<(f64, f64)> = keyframes.into_iter().step_by(every).collect();
        if let Some(i) = keyframe_entry {
            legend[i].0 = match every {
                1 => format!("Keyframes ({all_keyframes})"),
                2 => format!("Keyframes ({all_keyframes}, every other shown)"),
                3 => format!("Keyframes ({all_keyframes}, every 3rd shown)"),
                k => format!("Keyframes ({all_keyframes}, every {k}th shown)"),
            };
        }

        let t_end = rec.t_s.last().copied().unwrap_or(1.0).max(1e-3);
        let ate = |traj: &[Vector3<f64>]| format!("{:.2} cm", 100.0 * ate_rmse(traj, &truth3));
        let mut summary = vec![format!("final {}", ate(&rec.estimate))];
        if distinct(&rec.odometry) {
            summary.push(format!("odometry {}", ate(&rec.odometry)));
        }
        if distinct(&rec.vo) {
            summary.push(format!("VO {}", ate(&rec.vo)));
        }
        let subtitle = format!(
            "ATE RMSE {}  ·  {} frames, {} keyframes, {:.0} s{}  ·  start frame = true start pose",
            summary.join(", "),
            n,
            all_keyframes,
            t_end,
            if rec.loop_closure {
                format!(", {} loops closed", loops.len())
            } else {
                String::new()
            }
        );
        Topdown {
            title: format!("{}, seed {}", rec.scenario, rec.seed),
            subtitle,
            truth,
            curves,
            walls,
            ellipses,
            keyframes,
            loops,
            goals,
            arrivals,
            plans,
            legend,
            layout,
            view,
            t_range: 0.0..t_end,
        }
    }

    /// The pixel bounding box of everything drawn in the top-down view.
    #[cfg(test)]
    fn data_box(&self) -> Option<Rect> {
        let plot = self.layout.map.plot();
        Rect::bounding(
            self.truth
                .iter()
                .chain(self.curves.iter().flat_map(|c| &c.xy))
                .chain(self.ellipses.iter().flatten())
                .chain(self.walls.iter().flatten())
                .map(|&p| to_px(&self.view, plot, p)),
        )
    }

    fn draw_map<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let area = self.layout.map.outer.area(root);
        let mut chart = floor_plan(&self.layout.map, &area, &self.view, &self.walls)?;
        for e in &self.ellipses {
            chart.draw_series(std::iter::once(PathElement::new(e.clone(), ELLIPSE)))?;
        }
        for p in &self.plans {
            chart.draw_series(LineSeries::new(p.iter().copied(), PLAN.stroke_width(2)))?;
        }
        chart.draw_series(LineSeries::new(
            self.truth.iter().copied(),
            TRUTH.stroke_width(2),
        ))?;
        for c in &self.curves {
            chart.draw_series(LineSeries::new(
                c.xy.iter().copied(),
                c.color.stroke_width(c.width),
            ))?;
        }
        chart.draw_series(
            self.keyframes
                .iter()
                .map(|&p| Circle::new(p, 3, FINAL.filled())),
        )?;
        chart.draw_series(
            self.loops
                .iter()
                .map(|&p| Circle::new(p, 6, LOOP.stroke_width(2))),
        )?;
        chart.draw_series(
            self.goals
                .iter()
                .map(|&p| Circle::new(p, 8, GOAL.stroke_width(2))),
        )?;
        chart.draw_series(
            self.arrivals
                .iter()
                .map(|&p| Circle::new(p, 3, GOAL.filled())),
        )?;
        Ok(())
    }

    fn draw_errors<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        panel: Panel,
        y_desc: &str,
        pick: fn(&Curve) -> &Vec<(f64, f64)>,
        symmetric_zero: bool,
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let area = panel.outer.area(root);
        let plot = panel.plot();
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for c in &self.curves {
            for &(_, v) in pick(c) {
                if v.is_finite() {
                    (lo, hi) = (lo.min(v), hi.max(v));
                }
            }
        }
        if hi - lo < 1e-6 {
            hi = lo + 1.0;
        }
        let pad = 0.06 * (hi - lo);
        let yr = if symmetric_zero && lo < 0.0 {
            lo - pad..hi + pad
        } else {
            lo..hi + pad
        };
        let xr = self.t_range.clone();
        let xs = super::nice_step(xr.end - xr.start, plot.w as usize / 80);
        let ys = super::nice_step(yr.end - yr.start, plot.h as usize / 45);
        let mut chart = panel
            .builder(&area)
            .build_cartesian_2d(Ticked::new(xr, xs), Ticked::new(yr.clone(), ys))?;
        let fmt = |v: &f64| number(*v);
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .axis_style(BLACK)
            .x_desc("Time [s]")
            .y_desc(y_desc)
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .draw()?;
        if yr.start < 0.0 {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(self.t_range.start, 0.0), (self.t_range.end, 0.0)],
                RGBColor(120, 120, 120),
            )))?;
        }
        for c in &self.curves {
            chart.draw_series(LineSeries::new(
                pick(c).iter().copied().filter(|p| p.1.is_finite()),
                c.color.stroke_width(c.width.max(2)),
            ))?;
        }
        Ok(())
    }

    fn draw_legend<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let r = self.layout.legend;
        root.draw(&Rectangle::new(
            [(r.x, r.y), (r.right() - 1, r.bottom() - 1)],
            RGBColor(160, 160, 160),
        ))?;
        let col_w = r.w / LEGEND_COLUMNS as i32;
        for (i, (name, sample)) in self.legend.iter().enumerate() {
            let (row, col) = ((i / LEGEND_COLUMNS) as i32, (i % LEGEND_COLUMNS) as i32);
            let x = r.x + 14 + col * col_w;
            let y = r.y + 7 + row * LEGEND_ROW + LEGEND_ROW / 2;
            match *sample {
                Sample::Line(c, w) => {
                    root.draw(&PathElement::new(
                        vec![(x, y), (x + 36, y)],
                        c.stroke_width(w),
                    ))?;
                }
                Sample::Dots(c) => {
                    for dx in [4, 18, 32] {
                        root.draw(&Circle::new((x + dx, y), 3, c.filled()))?;
                    }
                }
                Sample::Ring(c) => {
                    root.draw(&Circle::new((x + 18, y), 7, c.stroke_width(2)))?;
                }
            }
            text(
                root,
                name,
                (x + 46, y),
                16.0,
                &BLACK,
                (HPos::Left, VPos::Center),
            )?;
        }
        Ok(())
    }
}

impl Picture for Topdown {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let t = self.layout.title;
        text(
            root,
            &self.title,
            (t.x + 20, t.y + 28),
            24.0,
            &BLACK,
            (HPos::Left, VPos::Center),
        )?;
        text(
            root,
            &self.subtitle,
            (t.x + 20, t.y + 58),
            16.0,
            &RGBColor(70, 70, 70),
            (HPos::Left, VPos::Center),
        )?;
        self.draw_map(root)?;
        self.draw_legend(root)?;
        self.draw_errors(
            root,
            self.layout.position,
            "Position error [cm]",
            |c| &c.position,
            false,
        )?;
        self.draw_errors(
            root,
            self.layout.heading,
            "Heading error [°]",
            |c| &c.heading,
            true,
        )?;
        Ok(())
    }
}

/// The record's wall and box outlines in the start frame, centimetres.
pub(super) fn walls_in_start_frame(rec: &RunRecord) -> Vec<[(f64, f64); 2]> {
    match rec.truth.first() {
        Some(t0) => rec
            .walls
            .iter()
            .map(|&((ax, ay), (bx, by))| {
                [
                    cm(&between(t0, &Vector3::new(ax, ay, 0.0))),
                    cm(&between(t0, &Vector3::new(bx, by, 0.0))),
                ]
            })
            .collect(),
        None => Vec::new(),
    }
}

/// A top-down chart in centimetres on `panel` over `view`: the grid, the axes, and `walls`
/// drawn first (everything else goes over them).
pub(super) fn floor_plan<'a, DB: DrawingBackend>(
    panel: &Panel,
    area: &'a DrawingArea<DB, Shift>,
    view: &(Range<f64>, Range<f64>),
    walls: &[[(f64, f64); 2]],
) -> Result<ChartContext<'a, DB, Cartesian2d<Ticked, Ticked>>>
where
    DB::ErrorType: 'static,
{
    let plot = panel.plot();
    let (xr, yr) = view.clone();
    let step = super::nice_step(
        (xr.end - xr.start).max(yr.end - yr.start),
        plot.w.max(plot.h) as usize / 90,
    );
    let mut chart = panel
        .builder(area)
        .build_cartesian_2d(Ticked::new(xr, step), Ticked::new(yr, step))?;
    let fmt = |v: &f64| number(*v);
    chart
        .configure_mesh()
        .bold_line_style(GRID)
        .axis_style(BLACK)
        .x_desc("x [cm]")
        .y_desc("y [cm]")
        .label_style(font(15.0))
        .axis_desc_style(font(17.0))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .draw()?;
    for w in walls {
        chart.draw_series(std::iter::once(PathElement::new(
            w.to_vec(),
            WALL.stroke_width(3),
        )))?;
    }
    Ok(chart)
}

/// Draws `trajectory.png` of a run.
pub fn topdown(path: &Path, rec: &RunRecord) -> Result<()> {
    super::save_png(&Topdown::of(rec), path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// A 1 m square driven in 40 s: truth, odometry drifting outwards, VO wobbling, the final
    /// estimate close to the truth.
    fn record() -> RunRecord {
        let mut rec = RunRecord {
            scenario: "test_square".into(),
            seed: 7,
            ..Default::default()
        };
        for i in 0..400 {
            let s = i as f64 / 100.0;
            let (side, u) = ((s as usize).min(3), s.fract());
            let (x, y, th) = match side {
                0 => (u, 0.0, 0.0),
                1 => (1.0, u, FRAC_PI_2),
                2 => (1.0 - u, 1.0, PI),
                _ => (0.0, 1.0 - u, -FRAC_PI_2),
            };
            rec.t_s.push(i as f64 * 0.1);
            rec.truth.push(Vector3::new(x, y, th));
            rec.odometry
                .push(Vector3::new(x * 1.05, y * 1.05 - 0.02, th + 0.02));
            rec.vo
                .push(Vector3::new(x + 0.01 * (s * 7.0).sin(), y, th - 0.01));
            rec.estimate.push(Vector3::new(x + 0.003, y - 0.002, th));
            rec.estimate_cov
                .push(Matrix3::from_diagonal(&Vector3::new(1e-4, 4e-4, 1e-4)));
            rec.keyframe.push(i % 10 == 0);
            rec.tracking.push(true);
        }
        rec.walls = vec![((-0.8, -0.8), (1.8, -0.8)), ((0.5, 0.4), (0.6, 0.4))];
        rec
    }

    #[test]
    fn legend_never_meets_the_data() {
        let td = Topdown::of(&record());
        let l = td.layout;
        let data = td.data_box().expect("data");
        assert!(
            l.map.plot().contains(&data),
            "{data:?} outside {:?}",
            l.map.plot()
        );
        for p in [l.map, l.position, l.heading] {
            assert!(
                !l.legend.intersects(&p.plot()),
                "legend {:?} meets {:?}",
                l.legend,
                p.plot()
            );
            assert!(!l.legend.intersects(&data));
        }
        assert!(!l.position.outer.intersects(&l.heading.outer));
        assert!(!l.map.outer.intersects(&l.position.outer));
        // Whatever the number of entries, the legend keeps clear of the panels.
        for entries in 1..=12 {
            let l = topdown_layout(entries);
            for p in [l.map, l.position, l.heading] {
                assert!(!l.legend.intersects(&p.plot()), "{entries} entries");
            }
            assert!(l.heading.plot().h > 150, "{entries} entries");
        }
        // The walls entry appears: the box inside the square falls in the view, the room wall
        // 0.8 m outside does not.
        assert_eq!(td.walls.len(), 1);
        assert!(td.legend.iter().any(|(n, _)| n == "Walls and boxes"));
    }

    #[test]
    fn view_has_equal_aspect_and_covers_the_data() {
        let plot = Rect::new(0, 0, 800, 400);
        let (xr, yr) = equal_aspect((0.0, 100.0, 0.0, 100.0), plot);
        let (kx, ky) = (
            (xr.end - xr.start) / plot.w as f64,
            (yr.end - yr.start) / plot.h as f64,
        );
        assert!((kx - ky).abs() < 1e-12, "{kx} {ky}");
        assert!(xr.start < 0.0 && xr.end > 100.0 && yr.start < 0.0 && yr.end > 100.0);
    }

    #[test]
    fn picture_has_its_size_and_draws_in_the_data_area() {
        let td = Topdown::of(&record());
        let img = super::super::render(&td).expect("render");
        assert_eq!((img.width as u32, img.height as u32), SIZE);
        let count = |r: Rect, pred: &dyn Fn(&[u8]) -> bool| {
            let mut n = 0;
            for y in r.y..r.bottom() {
                for x in r.x..r.right() {
                    let i = (y as usize * img.width + x as usize) * 3;
                    if pred(&img.data[i..i + 3]) {
                        n += 1;
                    }
                }
            }
            n
        };
        let coloured = |p: &[u8]| p != [255, 255, 255];
        let red = |p: &[u8]| p[0] > 150 && p[1] < 60 && p[2] < 100;
        let l = td.layout;
        // Paths in the map, curves in both error panels, the final estimate's colour in each.
        for p in [l.map.plot(), l.position.plot(), l.heading.plot()] {
            assert!(count(p, &coloured) > 2000, "{p:?}");
            assert!(count(p, &red) > 100, "{p:?}");
        }
        // Legend text is there.
        assert!(count(l.legend, &|p: &[u8]| p[0] < 80 && p[1] < 80 && p[2] < 80) > 300);
        // The PNG round trip keeps the size.
        let dir = std::env::temp_dir().join(format!("twin_topdown_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("trajectory.png");
        topdown(&path, &record()).expect("write");
        let size = sim::image_io::png_dimensions(&path, sim::image_io::MAX_PNG_SIDE).expect("png");
        assert_eq!(size, SIZE);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn errors_are_in_centimetres_and_wrapped_degrees() {
        let mut rec = record();
        rec.estimate[5].x += 0.1;
        rec.estimate[6].z += 2.0 * std::f64::consts::PI + 0.01;
        let td = Topdown::of(&rec);
        let fin = td.curves.last().expect("final");
        assert_eq!(fin.name, "Final estimate");
        assert!(
            (fin.position[5].1 - 100.0 * (0.103f64.powi(2) + 0.002f64.powi(2)).sqrt()).abs() < 1e-9
        );
        assert!((fin.heading[6].1 - 0.01f64.to_degrees()).abs() < 1e-9);
        assert!((fin.position[7].0 - 0.7).abs() < 1e-12);
    }
}
