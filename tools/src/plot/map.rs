//! `map.png`: the SLAM's map seen from above (thesis Fig 36) — the landmarks projected on the
//! floor, coloured by their distance to the nearest true surface, over the true walls and
//! boxes, with the true and the final estimated path.
//!
//! Frame: the map frame (= the true start pose), x forward, y left, centimetres, equal aspect.

use std::path::Path;

use anyhow::Result;
use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{text, HPos, Panel, Picture, Rect, VPos};
use crate::runner::report::{map_world_distances, truth_in_start_frame, MAP_TOLERANCE_M};
use crate::runner::RunRecord;

const NEAR: RGBColor = RGBColor(40, 160, 60);
const MID: RGBColor = RGBColor(235, 160, 0);
const FAR: RGBColor = RGBColor(210, 40, 40);
/// As `topdown` draws the walls.
const WALL: RGBColor = RGBColor(150, 150, 150);
const TRUTH: RGBColor = RGBColor(20, 20, 20);
const ESTIMATE: RGBColor = RGBColor(200, 0, 60);
const SIZE: (u32, u32) = (1200, 1000);

/// Everything the picture shows, in centimetres.
struct MapPicture {
    title: String,
    subtitle: String,
    /// (x, y, distance to the surface m) per landmark.
    points: Vec<(f64, f64, f64)>,
    walls: Vec<[(f64, f64); 2]>,
    truth: Vec<(f64, f64)>,
    estimate: Vec<(f64, f64)>,
    view: (std::ops::Range<f64>, std::ops::Range<f64>),
    panel: Panel,
}

fn cm(p: &Vector3<f64>) -> (f64, f64) {
    (100.0 * p.x, 100.0 * p.y)
}

impl MapPicture {
    fn of(rec: &RunRecord) -> MapPicture {
        let d = map_world_distances(rec);
        let points: Vec<(f64, f64, f64)> = rec
            .map
            .iter()
            .zip(&d)
            .map(|(m, &d)| (100.0 * m.p_m.x, 100.0 * m.p_m.y, d))
            .collect();
        let walls = super::topdown::walls_in_start_frame(rec);
        let truth: Vec<(f64, f64)> = truth_in_start_frame(&rec.truth).iter().map(cm).collect();
        let estimate: Vec<(f64, f64)> = rec.estimate.iter().map(cm).collect();
        let panel = Panel {
            outer: Rect::new(0, 100, SIZE.0 as i32, SIZE.1 as i32 - 100),
            left: 80,
            bottom: 60,
            top: 10,
            right: 30,
        };
        // The view: the walls and the path (landmarks far outside, if any, are clipped).
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in walls.iter().flatten().chain(&truth).chain(&estimate) {
            if x.is_finite() && y.is_finite() {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (-100.0, 100.0, -100.0, 100.0);
        }
        let pad = 0.05 * (x1 - x0).max(y1 - y0).max(10.0);
        let view =
            super::topdown::equal_aspect((x0 - pad, x1 + pad, y0 - pad, y1 + pad), panel.plot());
        let stats = crate::runner::report::report(rec, 10).map;
        let subtitle = match stats {
            Some(m) => format!(
                "{} landmarks · RMS {:.2} cm, median {:.2} cm to the true surfaces · {:.1} % within {:.0} cm · map frame = true start pose",
                m.points,
                100.0 * m.rms_m,
                100.0 * m.median_m,
                100.0 * m.within,
                100.0 * m.tolerance_m
            ),
            None => "no map: the estimator keeps no landmarks (loop closure off)".into(),
        };
        MapPicture {
            title: format!("{}, seed {}: map", rec.scenario, rec.seed),
            subtitle,
            points,
            walls,
            truth,
            estimate,
            view,
            panel,
        }
    }
}

/// Colour of a landmark by its distance to the surface: within the tolerance, within 5×, beyond.
fn colour(d_m: f64) -> RGBColor {
    if d_m <= MAP_TOLERANCE_M {
        NEAR
    } else if d_m <= 5.0 * MAP_TOLERANCE_M {
        MID
    } else {
        FAR
    }
}

impl Picture for MapPicture {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        text(
            root,
            &self.title,
            (20, 14),
            26.0,
            &BLACK,
            (HPos::Left, VPos::Top),
        )?;
        text(
            root,
            &self.subtitle,
            (20, 52),
            16.0,
            &RGBColor(80, 80, 80),
            (HPos::Left, VPos::Top),
        )?;
        let area = self.panel.outer.area(root);
        let (xr, yr) = self.view.clone();
        let mut chart = super::topdown::floor_plan(&self.panel, &area, &self.view, &self.walls)?;
        let inside = |x: f64, y: f64| xr.contains(&x) && yr.contains(&y);
        // Over the walls, far points first, so that the good ones stay visible on top.
        for pass in [FAR, MID, NEAR] {
            chart.draw_series(
                self.points
                    .iter()
                    .filter(|(x, y, d)| inside(*x, *y) && colour(*d) == pass)
                    .map(|&(x, y, _)| Circle::new((x, y), 1, pass.filled())),
            )?;
        }
        chart.draw_series(LineSeries::new(
            self.truth.iter().copied(),
            TRUTH.stroke_width(2),
        ))?;
        chart.draw_series(LineSeries::new(
            self.estimate.iter().copied(),
            ESTIMATE.stroke_width(2),
        ))?;
        // The legend, one row under the subtitle, outside the data.
        let cm_tol = 100.0 * MAP_TOLERANCE_M;
        let mut x = 20;
        let y = 80;
        for (c, name, line) in [
            (TRUTH, "Ground truth".to_string(), true),
            (ESTIMATE, "Final estimate".to_string(), true),
            (WALL, "Walls and boxes".to_string(), true),
            (
                NEAR,
                format!("Landmark ≤ {cm_tol:.0} cm from a surface"),
                false,
            ),
            (MID, format!("{cm_tol:.0}–{:.0} cm", 5.0 * cm_tol), false),
            (FAR, format!("> {:.0} cm", 5.0 * cm_tol), false),
        ] {
            if line {
                root.draw(&PathElement::new(
                    vec![(x, y), (x + 24, y)],
                    c.stroke_width(3),
                ))?;
            } else {
                root.draw(&Circle::new((x + 12, y), 4, c.filled()))?;
            }
            text(
                root,
                &name,
                (x + 32, y),
                15.0,
                &BLACK,
                (HPos::Left, VPos::Center),
            )?;
            x += 32 + super::text_size(&name, 15.0).0 + 28;
        }
        Ok(())
    }
}

/// Writes `map.png` for a run with a map; false (nothing written) without one.
pub fn map_png(path: &Path, rec: &RunRecord) -> Result<bool> {
    if rec.map.is_empty() {
        return Ok(false);
    }
    super::save_png(&MapPicture::of(rec), path)?;
    Ok(true)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use slam::vo::loops::MapPoint;

    /// A 2 m room, the robot standing at its centre, three landmarks: on the wall, 5 cm off and
    /// 50 cm off.
    pub(crate) fn record() -> RunRecord {
        let world: sim::spec::world::WorldSpec = ron::from_str(
            "(walls: [(points: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)], closed: true,
                       height_m: 0.6, texture: Uniform(gray: 100))])",
        )
        .unwrap();
        let mut rec = RunRecord {
            scenario: "room".into(),
            seed: 3,
            surfaces: crate::metrics::map::Surfaces::from_world(&world),
            walls: vec![((-1.0, -1.0), (1.0, -1.0)), ((1.0, -1.0), (1.0, 1.0))],
            ..Default::default()
        };
        rec.truth = vec![Vector3::zeros(); 2];
        rec.estimate = vec![Vector3::zeros(); 2];
        rec.t_s = vec![0.0, 0.1];
        rec.map = [(1.0, 0.0), (0.95, 0.3), (0.5, -0.2)]
            .iter()
            .map(|&(x, y)| MapPoint {
                p_m: Vector3::new(x, y, 0.3),
                keyframe: slam::vo::loops::KeyframeId(0),
                sigma_depth_m: 0.01,
            })
            .collect();
        rec
    }

    #[test]
    fn landmarks_are_coloured_by_their_distance_to_the_walls() {
        let rec = record();
        let pic = MapPicture::of(&rec);
        let d: Vec<f64> = pic.points.iter().map(|p| p.2).collect();
        assert!(
            (d[0] - 0.0).abs() < 1e-12 && (d[1] - 0.05).abs() < 1e-12,
            "{d:?}"
        );
        assert!((d[2] - 0.3).abs() < 1e-12, "{d:?}");
        assert_eq!([colour(d[0]), colour(d[1]), colour(d[2])], [NEAR, MID, FAR]);
        let img = super::super::render(&pic).unwrap();
        assert_eq!((img.width, img.height), (SIZE.0 as usize, SIZE.1 as usize));
        // Each class appears in the plotting area (the legend row is above it).
        let plot = pic.panel.plot();
        for c in [NEAR, MID, FAR] {
            let n = (plot.y as usize..plot.bottom() as usize)
                .flat_map(|y| (plot.x as usize..plot.right() as usize).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    let i = 3 * (y * img.width + x);
                    img.data[i..i + 3] == [c.0, c.1, c.2]
                })
                .count();
            assert!(n > 0, "no pixel of {c:?}");
        }
        assert!(pic.subtitle.starts_with("3 landmarks"), "{}", pic.subtitle);
    }
}
