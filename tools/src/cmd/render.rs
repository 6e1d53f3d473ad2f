//! `twin render [SCENARIO] --frames A..B --out DIR`: camera frames (8-bit PNG), depth (16-bit PNG,
//! 5000 per metre as in TUM), and the ground truth of each frame (CSV).

use std::fs;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;

use crate::progress;
use crate::source::Twin;

/// Arguments of `twin render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Scenario RON file (default: the embedded thesis twin).
    pub scenario: Option<PathBuf>,
    /// Frame range `A..B` (B exclusive) or a single frame `A`; default: all frames.
    #[arg(long)]
    pub frames: Option<String>,
    /// Output directory.
    #[arg(long, default_value = "out/render")]
    pub out: PathBuf,
    /// Most robot time the scenario may simulate, seconds (default one hour): a longer motion
    /// script is refused up front, and a run still going at the limit stops with an error.
    #[arg(long, default_value_t = sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS)]
    pub max_sim_seconds: f64,
    /// Override the scenario seed.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Parses `A..B` or `A`.
pub fn parse_range(s: &str) -> Result<(u64, u64)> {
    let parse = |x: &str| {
        x.trim()
            .parse::<u64>()
            .with_context(|| format!("bad frame number '{x}' in --frames {s}"))
    };
    if let Some((a, b)) = s.split_once("..") {
        let a = if a.is_empty() { 0 } else { parse(a)? };
        let b = if b.is_empty() { u64::MAX } else { parse(b)? };
        if b <= a {
            bail!("empty frame range {s}");
        }
        Ok((a, b))
    } else {
        let a = parse(s)?;
        Ok((a, a + 1))
    }
}

/// Runs `twin render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let mut scenario = crate::scenario::load_with(args.scenario.as_deref(), args.max_sim_seconds)?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    let (first, last) = match &args.frames {
        Some(s) => parse_range(s)?,
        None => (0, u64::MAX),
    };
    let rgb_dir = args.out.join("rgb");
    let depth_dir = args.out.join("depth");
    fs::create_dir_all(&rgb_dir).with_context(|| format!("creating {}", rgb_dir.display()))?;
    fs::create_dir_all(&depth_dir)?;
    let mut gt = fs::File::create(args.out.join("groundtruth.csv"))?;
    writeln!(
        gt,
        "frame,t_s,x_m,y_m,theta_rad,cam_tx,cam_ty,cam_tz,cam_qx,cam_qy,cam_qz,cam_qw"
    )?;
    let mut twin = Twin::new(scenario, true)?;
    let bar = progress::spinner("rendering");
    let mut written = 0u64;
    while let Some(f) = twin.next_frame()? {
        let i = f.tick.index;
        if i >= last {
            break;
        }
        if i < first {
            continue;
        }
        let img = f.image.as_ref().context("renderer missing")?;
        let name = format!("{i:06}.png");
        sim::image_io::write_gray_png(&rgb_dir.join(&name), img.width, img.height, &img.gray)?;
        sim::image_io::write_depth_png(
            &depth_dir.join(&name),
            img.width,
            img.height,
            &img.depth_m,
            5000.0,
        )?;
        let t = &f.tick.truth;
        let q = f.w_t_c.rotation;
        let p = f.w_t_c.translation.vector;
        writeln!(
            gt,
            "{i},{:.6},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}",
            f.tick.t_s, t.x_m, t.y_m, t.theta_rad, p.x, p.y, p.z, q.i, q.j, q.k, q.w
        )?;
        written += 1;
        bar.inc(1);
    }
    bar.finish_and_clear();
    if written == 0 {
        bail!("no frame in the requested range");
    }
    eprintln!("wrote {written} frames to {}", args.out.display());
    Ok(())
}
