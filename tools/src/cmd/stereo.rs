//! `twin stereo [SCENARIO] --frame N --out DIR [--block 9] [--cost sad|mad|mse]
//! [--search exhaustive|diamond] [--disparities 64]`: renders the scenario's stereo pair at frame
//! N, rectifies it from the rig's calibration (Eq 4.108–4.116), block matches it
//! (Eq 4.117–4.119), converts to depth (Eq 4.71) and compares with ground truth.
//!
//! Writes `left_rect.png`, `right_rect.png`, `disparity.png` (8-bit, 255 = the largest searched
//! disparity, 0 = invalid), `depth.png` (16-bit, millimetres, 0 = invalid), `error.png` (8-bit,
//! |ΔZ|/Z with 255 = 10 % or more, 0 = no estimate or no truth) and `summary.json`; prints the
//! summary.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use sim::image_io::{write_depth_png, write_gray_png};
use slam::stereo::{BlockMatchConfig, Cost, Search};

use crate::stereo::{evaluate, rectify_scenario, render_frames};

/// Cost function of the block matcher.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum CostArg {
    /// Sum of absolute differences (Eq 4.117).
    Sad,
    /// Mean absolute difference (Eq 4.118).
    Mad,
    /// Mean squared error (Eq 4.119).
    Mse,
}

/// Search strategy.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SearchArg {
    /// Every disparity.
    Exhaustive,
    /// Diamond search along the rectified row.
    Diamond,
}

/// Disparities searched when `--disparities` is not given and the frame does not need more.
pub const DEFAULT_DISPARITIES: i32 = 64;

/// The disparity range to search, and a line for stderr when the default was raised or the
/// given range misses the nearest wall (the silent `valid 6 %, median NaN` of too short a
/// range).
pub fn choose_disparities(
    given: Option<i32>,
    needed: Option<(i32, f64)>,
    width: usize,
) -> (i32, Option<String>) {
    let Some((need, near_m)) = needed else {
        return (given.unwrap_or(DEFAULT_DISPARITIES), None);
    };
    match given {
        Some(n) if n < need => (
            n,
            Some(format!(
                "warning: --disparities {n} only reaches depths beyond f·b/{n}; the nearest wall is \
                 at {near_m:.2} m and needs {need} disparities: pass --disparities {} (or omit it)",
                (need + 15) / 16 * 16
            )),
        ),
        Some(n) => (n, None),
        None if need <= DEFAULT_DISPARITIES => (DEFAULT_DISPARITIES, None),
        None => {
            let cap = (width as i32 / 2).max(DEFAULT_DISPARITIES);
            let n = ((need + 15) / 16 * 16).min(cap);
            (
                n,
                Some(format!(
                    "note: the nearest wall is at {near_m:.2} m, nearer than the {DEFAULT_DISPARITIES} \
                     default disparities reach; searching {n} (--disparities N overrides)"
                )),
            )
        }
    }
}

/// Arguments of `twin stereo`.
#[derive(Args, Debug)]
pub struct StereoArgs {
    /// Scenario RON file with a `camera.stereo` rig (e.g. scenarios/stereo_square.ron).
    pub scenario: Option<PathBuf>,
    /// Frame index.
    #[arg(long, default_value_t = 0)]
    pub frame: u64,
    /// Output directory.
    #[arg(long, default_value = "out/stereo")]
    pub out: PathBuf,
    /// Block side S (odd).
    #[arg(long, default_value_t = 9)]
    pub block: usize,
    /// Cost function.
    #[arg(long, value_enum, default_value = "sad")]
    pub cost: CostArg,
    /// Search strategy.
    #[arg(long, value_enum, default_value = "exhaustive")]
    pub search: SearchArg,
    /// Number of disparities searched, [0, N). Default: 64, or more when the frame's nearest wall
    /// needs more (f·b/Z, rounded up to a multiple of 16).
    #[arg(long)]
    pub disparities: Option<i32>,
    /// Disable the left–right consistency check.
    #[arg(long)]
    pub no_lr_check: bool,
    /// Disable the sub-pixel parabola.
    #[arg(long)]
    pub no_subpixel: bool,
    /// Most robot time the scenario may simulate, seconds (default one hour): a longer motion
    /// script is refused up front, and a run still going at the limit stops with an error.
    #[arg(long, default_value_t = sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS)]
    pub max_sim_seconds: f64,
    /// Override the scenario seed.
    #[arg(long)]
    pub seed: Option<u64>,
}

impl StereoArgs {
    /// The block-matching configuration the arguments ask for (the default disparity range when
    /// `--disparities` is not given).
    pub fn config(&self) -> BlockMatchConfig {
        self.config_with(self.disparities.unwrap_or(DEFAULT_DISPARITIES))
    }

    /// The configuration with `max_disp` disparities.
    pub fn config_with(&self, max_disp: i32) -> BlockMatchConfig {
        BlockMatchConfig {
            block: self.block,
            max_disp,
            cost: match self.cost {
                CostArg::Sad => Cost::Sad,
                CostArg::Mad => Cost::Mad,
                CostArg::Mse => Cost::Mse,
            },
            search: match self.search {
                SearchArg::Exhaustive => Search::Exhaustive,
                SearchArg::Diamond => Search::Diamond { max_dy: 0 },
            },
            lr_check: !self.no_lr_check,
            subpixel: !self.no_subpixel,
            ..BlockMatchConfig::default()
        }
    }
}

/// Runs `twin stereo`.
pub fn run(args: &StereoArgs) -> Result<()> {
    let mut scenario = crate::scenario::load_with(args.scenario.as_deref(), args.max_sim_seconds)?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    let rect = rectify_scenario(&scenario)?;
    let frames = render_frames(&scenario, &[args.frame])?;
    let frame = frames.first().context("no frame rendered")?;
    let needed =
        crate::stereo::disparities_needed(&rect, &crate::stereo::rectified_truth(&rect, frame));
    let (max_disp, note) = choose_disparities(args.disparities, needed, rect.width);
    if let Some(n) = note {
        eprintln!("{n}");
    }
    let cfg = args.config_with(max_disp);
    let t0 = std::time::Instant::now();
    let ev = evaluate(&rect, frame, &cfg)?;
    let seconds = t0.elapsed().as_secs_f64();
    fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let (w, h) = (rect.width as u32, rect.height as u32);
    let out = |name: &str| args.out.join(name);
    write_gray_png(&out("left_rect.png"), w, h, ev.rect_left.data())?;
    write_gray_png(&out("right_rect.png"), w, h, ev.rect_right.data())?;
    let scale = 255.0 / cfg.max_disp.max(1) as f32;
    let disp: Vec<u8> = (0..ev.disparity.values.len())
        .map(|i| {
            if ev.disparity.valid[i] {
                (ev.disparity.values[i] * scale).round().clamp(1.0, 255.0) as u8
            } else {
                0
            }
        })
        .collect();
    write_gray_png(&out("disparity.png"), w, h, &disp)?;
    write_depth_png(&out("depth.png"), w, h, &ev.depth.depth_m, 1000.0)?;
    write_depth_png(&out("depth_truth.png"), w, h, &ev.truth.depth_m, 1000.0)?;
    let err: Vec<u8> = ev
        .rel_err
        .iter()
        .map(|&e| {
            if e < 0.0 {
                0
            } else {
                (e * 2550.0).round().clamp(1.0, 255.0) as u8
            }
        })
        .collect();
    write_gray_png(&out("error.png"), w, h, &err)?;
    let json = serde_json::to_string_pretty(&ev.summary)?;
    fs::write(out("summary.json"), &json)?;
    let s = &ev.summary;
    println!(
        "frame {}: f {:.1} px, b {:.3} m, block {}, {:?}/{:?}: valid {:.1} % of the image, \
         {:.1} % of {} wall pixels; median |dZ|/Z (Z <= 3 m) {:.2} %; bad>1px {:.2} %; \
         edge bad>1px {:.1} % of {}; fattening {:.2} px; matching {:.3} s",
        s.frame,
        s.focal_px,
        s.baseline_m,
        s.block,
        args.cost,
        args.search,
        100.0 * s.valid_fraction,
        100.0 * s.wall_valid_fraction,
        s.wall_pixels,
        s.median_abs_depth_err_pct,
        100.0 * s.wall_bad1_fraction,
        100.0 * s.edge_bad1_fraction,
        s.edge_pixels,
        s.fattening_px,
        seconds
    );
    println!("  depth bin (m)   pixels  valid %  median |dZ|/Z %");
    for b in &s.curve {
        println!(
            "  {:.2}-{:.2}  {:8}  {:7.1}  {:8.2}",
            b.depth_lo_m,
            b.depth_hi_m,
            b.pixels,
            100.0 * b.valid_fraction,
            b.median_abs_err_pct
        );
    }
    println!("wrote {}", args.out.display());
    Ok(())
}
