//! `twin calibrate [SCENARIO | --images DIR] --pattern 9x6 --square 0.025 --out calib.yaml [--json]`:
//! camera calibration from checkerboard views (thesis §4.2, §5.3). With a calibration scenario the
//! views are rendered through the scenario's true camera, so the errors against the truth are
//! reported too.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use nalgebra::Vector2;
use slam::calib::{calibrate, DistortionModel, Pattern};
use slam::{Calibration, GrayImage};

use crate::calibration_io::write_calibration;
use crate::calibration_scene::{render_views, CalibrationScene};
use crate::imageio::read_gray;

/// Arguments of `twin calibrate`.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Calibration scenario (default: scenarios/calibration.ron, embedded).
    pub scenario: Option<PathBuf>,
    /// Calibrate from the PNG images in this directory instead of a scenario.
    #[arg(long, conflicts_with = "scenario")]
    pub images: Option<PathBuf>,
    /// Inner corners, COLSxROWS (default: the scenario's, else 9x6).
    #[arg(long)]
    pub pattern: Option<String>,
    /// Square size, metres (default: the scenario's, else 0.025).
    #[arg(long)]
    pub square: Option<f64>,
    /// Also estimate the tangential p1, p2 and k3.
    #[arg(long)]
    pub full_distortion: bool,
    /// Write the OpenCV FileStorage YAML here.
    #[arg(long, default_value = "calib.yaml")]
    pub out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Also write the (rendered or loaded) views as PNGs into this directory; for a scenario
    /// also `views.json`, the truth of each view (camera, board corners, board pose).
    #[arg(long)]
    pub views_out: Option<PathBuf>,
}

/// Parses `9x6`.
pub fn parse_pattern(s: &str) -> Result<(usize, usize)> {
    let (a, b) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("pattern '{s}' is not COLSxROWS"))?;
    let cols: usize = a
        .trim()
        .parse()
        .with_context(|| format!("bad column count in '{s}'"))?;
    let rows: usize = b
        .trim()
        .parse()
        .with_context(|| format!("bad row count in '{s}'"))?;
    if cols < 2 || rows < 2 {
        bail!("pattern {s}: at least 2×2 inner corners");
    }
    Ok((cols, rows))
}

/// A rejected view: its name and the reason.
pub type Rejected = (String, String);

/// Detects the board in each image; returns the corner sets and the reasons for rejected views.
pub fn detect_all(
    images: &[(String, GrayImage)],
    pattern: &Pattern,
) -> (Vec<Vec<Vector2<f64>>>, Vec<Rejected>) {
    let mut views = Vec::new();
    let mut rejected = Vec::new();
    for (name, img) in images {
        match slam::calib::detect::detect_checkerboard(img, pattern) {
            Ok(c) => views.push(c),
            Err(e) => rejected.push((name.clone(), e.to_string())),
        }
    }
    (views, rejected)
}

fn read_dir_images(dir: &Path) -> Result<Vec<(String, GrayImage)>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png")))
        .collect();
    paths.sort();
    if paths.is_empty() {
        bail!("no PNG images in {}", dir.display());
    }
    paths
        .iter()
        .map(|p| Ok((p.display().to_string(), read_gray(p)?)))
        .collect()
}

/// Runs `twin calibrate`.
pub fn run(args: &CalibrateArgs) -> Result<()> {
    let (images, truth, mut pattern, truth_json) = match &args.images {
        Some(dir) => (
            read_dir_images(dir)?,
            None,
            Pattern {
                cols: 9,
                rows: 6,
                square_m: 0.025,
            },
            None,
        ),
        None => {
            let scene = CalibrationScene::load(args.scenario.as_deref())?;
            let imgs = render_views(&scene)?;
            let truth_json = scene.views_truth_json();
            (
                imgs,
                Some(scene.true_calibration()),
                scene.pattern(),
                Some(truth_json),
            )
        }
    };
    if let Some(p) = &args.pattern {
        let (c, r) = parse_pattern(p)?;
        pattern.cols = c;
        pattern.rows = r;
    }
    if let Some(s) = args.square {
        if !(s > 0.0 && s.is_finite()) {
            bail!("--square must be a positive size in metres, got {s}");
        }
        pattern.square_m = s;
    }
    if let Some(dir) = &args.views_out {
        std::fs::create_dir_all(dir)?;
        for (k, (_, img)) in images.iter().enumerate() {
            let path = dir.join(format!("view{k:02}.png"));
            sim::image_io::write_gray_png(
                &path,
                img.width() as u32,
                img.height() as u32,
                img.data(),
            )?;
        }
        if let Some(j) = &truth_json {
            let path = dir.join("views.json");
            std::fs::write(&path, serde_json::to_string_pretty(j)?)
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let (w, h) = images
        .first()
        .map(|(_, i)| (i.width(), i.height()))
        .context("no views")?;
    let (views, rejected) = detect_all(&images, &pattern);
    for (name, why) in &rejected {
        eprintln!("rejected {name}: {why}");
    }
    let model = if args.full_distortion {
        DistortionModel {
            tangential: true,
            k3: true,
        }
    } else {
        DistortionModel::default()
    };
    let res = calibrate(&pattern, &views, w, h, model)
        .with_context(|| format!("calibrating from {} views", views.len()))?;
    write_calibration(&args.out, &res.calibration, Some(res.rms_px))?;
    let c = &res.calibration;
    let errors = truth.map(|t: Calibration| {
        serde_json::json!({
            "fx": c.fx - t.fx, "fy": c.fy - t.fy, "cx": c.cx - t.cx, "cy": c.cy - t.cy,
            "k1": c.dist[0] - t.dist[0], "k2": c.dist[1] - t.dist[1], "p1": c.dist[2] - t.dist[2],
            "p2": c.dist[3] - t.dist[3], "k3": c.dist[4] - t.dist[4],
        })
    });
    if args.json {
        let mut obj = serde_json::json!({
            "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy,
            "k1": c.dist[0], "k2": c.dist[1], "p1": c.dist[2], "p2": c.dist[3], "k3": c.dist[4],
            "rms": res.rms_px, "view_rms": res.view_rms_px, "views_used": views.len(),
            "views_rejected": rejected.len(), "out": args.out.display().to_string(),
        });
        if let Some(e) = errors {
            obj["errors_vs_truth"] = e;
        }
        println!("{}", serde_json::to_string(&obj)?);
    } else {
        println!(
            "calibrated from {} views ({} rejected), RMS {:.4} px",
            views.len(),
            rejected.len(),
            res.rms_px
        );
        println!(
            "  fx {:.4}  fy {:.4}  cx {:.4}  cy {:.4}",
            c.fx, c.fy, c.cx, c.cy
        );
        println!(
            "  k1 {:.5}  k2 {:.5}  p1 {:.6}  p2 {:.6}  k3 {:.5}",
            c.dist[0], c.dist[1], c.dist[2], c.dist[3], c.dist[4]
        );
        if let Some(e) = errors {
            println!("  error vs truth: {e}");
        }
        println!("wrote {}", args.out.display());
    }
    Ok(())
}
