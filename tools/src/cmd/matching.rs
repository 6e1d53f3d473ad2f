//! `twin match IMAGE1 IMAGE2 [--calibration FILE] [--json] [--out overlay.png]`: BRIEF matches,
//! the two-view model chosen by GRIC (F / E / H) with its inliers, and R, t (thesis Figure 26).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use nalgebra::Vector2;
use slam::features::detect_and_describe;
use slam::features::matching::{match_descriptors, MatchConfig};

use super::features::feature_config;
use slam::geometry::two_view::{estimate_two_view, TwoViewConfig};
use slam::Calibration;

use crate::imageio::{read_gray, Rgb};

/// Arguments of `twin match`.
#[derive(Args, Debug)]
pub struct MatchArgs {
    /// First image.
    pub image1: PathBuf,
    /// Second image.
    pub image2: PathBuf,
    /// Camera calibration (OpenCV FileStorage YAML or JSON); default: the thesis webcam.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// FAST threshold.
    #[arg(long, default_value_t = 20)]
    pub threshold: u8,
    /// Maximum keypoints per image.
    #[arg(long, default_value_t = 1500)]
    pub max: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write a side-by-side overlay: inliers green, outliers red.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the cross-checked matches and the calibration as a text fixture (see
    /// [`super::match_fixture`]; the two-view benches and `tools/scripts/opencv_same_data.py`
    /// read it).
    #[arg(long)]
    pub save_matches: Option<PathBuf>,
}

/// Runs `twin match`.
pub fn run(args: &MatchArgs) -> Result<()> {
    let cal = match &args.calibration {
        Some(p) => crate::calibration_io::read_calibration(p)?,
        None => Calibration::thesis(),
    };
    let img1 = read_gray(&args.image1)?;
    let img2 = read_gray(&args.image2)?;
    let fcfg = feature_config(args.threshold, args.max);
    let (k1, d1) = detect_and_describe(&img1, &fcfg)?;
    let (k2, d2) = detect_and_describe(&img2, &fcfg)?;
    let matches = match_descriptors(&d1, &d2, &MatchConfig::default());
    let p1: Vec<Vector2<f64>> = matches
        .iter()
        .map(|m| Vector2::new(k1[m.query].x, k1[m.query].y))
        .collect();
    let p2: Vec<Vector2<f64>> = matches
        .iter()
        .map(|m| Vector2::new(k2[m.train].x, k2[m.train].y))
        .collect();
    if let Some(path) = &args.save_matches {
        let text = super::match_fixture::format(&cal, &p1, &p2, &args.image1, &args.image2);
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    let tv = estimate_two_view(&p1, &p2, &cal, &cal, &TwoViewConfig::default())
        .with_context(|| format!("two-view geometry from {} matches", matches.len()));
    if let Some(path) = &args.out {
        let (w1, w2) = (img1.width(), img2.width());
        let h = img1.height().max(img2.height());
        let mut canvas = Rgb::filled(w1 + w2, h, [0, 0, 0]);
        for (c, img, off) in [(0, &img1, 0usize), (1, &img2, w1)] {
            let _ = c;
            for y in 0..img.height() {
                for x in 0..img.width() {
                    let g = img.get(x, y);
                    canvas.put((x + off) as i64, y as i64, [g, g, g]);
                }
            }
        }
        for (i, (a, b)) in p1.iter().zip(&p2).enumerate() {
            let inlier = tv.as_ref().map(|t| t.inliers[i]).unwrap_or(false);
            let c = if inlier { [0, 220, 0] } else { [230, 0, 0] };
            canvas.line(a.x, a.y, b.x + w1 as f64, b.y, c);
        }
        canvas.save(path)?;
    }
    let tv = tv?;
    let rvec = nalgebra::Rotation3::from_matrix(&tv.r).scaled_axis();
    if args.json {
        let obj = serde_json::json!({
            "keypoints1": k1.len(), "keypoints2": k2.len(), "matches": matches.len(),
            "model": format!("{:?}", tv.model), "inliers": tv.n_inliers,
            "pure_rotation": tv.pure_rotation, "gric_f": tv.gric_f, "gric_h": tv.gric_h,
            "r": tv.r.as_slice(), "rotation_vector_rad": [rvec.x, rvec.y, rvec.z],
            "t_unit": [tv.t_unit.x, tv.t_unit.y, tv.t_unit.z],
        });
        println!("{}", serde_json::to_string(&obj)?);
    } else {
        println!(
            "keypoints {} / {}, matches {}",
            k1.len(),
            k2.len(),
            matches.len()
        );
        println!(
            "model {:?} with {} inliers (GRIC F {:.1}, H {:.1}){}",
            tv.model,
            tv.n_inliers,
            tv.gric_f.unwrap_or(f64::NAN),
            tv.gric_h.unwrap_or(f64::NAN),
            if tv.pure_rotation {
                ", pure rotation: translation unobservable"
            } else {
                ""
            }
        );
        println!(
            "rotation angle {:.3}°, axis ({:.3}, {:.3}, {:.3})",
            rvec.norm().to_degrees(),
            rvec.x / rvec.norm().max(1e-300),
            rvec.y / rvec.norm().max(1e-300),
            rvec.z / rvec.norm().max(1e-300)
        );
        println!(
            "t (unit) = ({:.4}, {:.4}, {:.4})",
            tv.t_unit.x, tv.t_unit.y, tv.t_unit.z
        );
    }
    Ok(())
}
