//! `twin features IMAGE [--threshold T] [--max N] [--json] [--out overlay.png]`: FAST keypoints
//! (x, y, score, angle) and their BRIEF descriptors (hex); the overlay draws them on the image.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde::Serialize;
use slam::features::{detect_and_describe, FeatureConfig};

use crate::imageio::{read_gray, Rgb};

/// Arguments of `twin features`.
#[derive(Args, Debug)]
pub struct FeaturesArgs {
    /// Input image (PNG, gray or colour).
    pub image: PathBuf,
    /// FAST threshold t.
    #[arg(long, default_value_t = 20)]
    pub threshold: u8,
    /// Keep at most N keypoints (ranked by Harris score, spread over a grid).
    #[arg(long, default_value_t = 1000)]
    pub max: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write an overlay PNG with the keypoints drawn.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Serialize)]
struct KeypointOut {
    x: f64,
    y: f64,
    score: f64,
    angle_rad: f64,
    descriptor: String,
}

/// The front-end's feature configuration with the given FAST threshold and keypoint cap.
pub fn feature_config(threshold: u8, max: usize) -> FeatureConfig {
    let mut cfg = FeatureConfig::default();
    cfg.fast.threshold = threshold;
    cfg.fast.max_keypoints = Some(max);
    cfg
}

/// 256 bits as 64 hex digits, word 0 first, each word little-endian by bit index.
pub fn descriptor_hex(d: &slam::Descriptor) -> String {
    d.iter()
        .map(|w| format!("{:016x}", w.reverse_bits()))
        .collect()
}

/// Runs `twin features`.
pub fn run(args: &FeaturesArgs) -> Result<()> {
    let img = read_gray(&args.image)?;
    let cfg = feature_config(args.threshold, args.max);
    let (kps, descs) = detect_and_describe(&img, &cfg)?;
    let out: Vec<KeypointOut> = kps
        .iter()
        .zip(&descs)
        .map(|(k, d)| KeypointOut {
            x: k.x,
            y: k.y,
            score: k.score as f64,
            angle_rad: k.angle as f64,
            descriptor: descriptor_hex(d),
        })
        .collect();
    if let Some(path) = &args.out {
        let mut canvas = Rgb::from_gray(&img);
        for k in &out {
            canvas.circle(k.x, k.y, 4.0, [0, 255, 0]);
            canvas.line(
                k.x,
                k.y,
                k.x + 8.0 * k.angle_rad.cos(),
                k.y + 8.0 * k.angle_rad.sin(),
                [255, 0, 0],
            );
        }
        canvas.save(path)?;
    }
    if args.json {
        let obj = serde_json::json!({
            "image": args.image.display().to_string(),
            "width": img.width(),
            "height": img.height(),
            "threshold": args.threshold,
            "count": out.len(),
            "keypoints": out,
        });
        println!("{}", serde_json::to_string(&obj)?);
    } else {
        println!(
            "{} keypoints in {} ({}x{})",
            out.len(),
            args.image.display(),
            img.width(),
            img.height()
        );
        println!(
            "{:>8} {:>8} {:>6} {:>7}  descriptor",
            "x", "y", "score", "angle"
        );
        for k in out.iter().take(20) {
            println!(
                "{:8.2} {:8.2} {:6.1} {:7.3}  {}",
                k.x,
                k.y,
                k.score,
                k.angle_rad,
                &k.descriptor[..16]
            );
        }
        if out.len() > 20 {
            println!("… {} more (use --json for all)", out.len() - 20);
        }
    }
    Ok(())
}
