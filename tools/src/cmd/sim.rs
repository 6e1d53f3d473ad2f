//! `twin sim [SCENARIO] --out DIR`: simulate without rendering; writes `groundtruth.csv` (one row
//! per camera frame) and `encoders.csv` (one row per 0.1 s encoder window).

use std::fs;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use crate::progress;
use crate::source::Twin;

/// Arguments of `twin sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    /// Scenario RON file (default: the embedded thesis twin).
    pub scenario: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "out/sim")]
    pub out: PathBuf,
    /// Most robot time the scenario may simulate, seconds (default one hour): a longer motion
    /// script is refused up front, and a run still going at the limit stops with an error.
    #[arg(long, default_value_t = sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS)]
    pub max_sim_seconds: f64,
    /// Override the scenario seed.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Runs `twin sim`.
pub fn run(args: &SimArgs) -> Result<()> {
    let mut scenario = crate::scenario::load_with(args.scenario.as_deref(), args.max_sim_seconds)?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut gt = std::io::BufWriter::new(fs::File::create(args.out.join("groundtruth.csv"))?);
    let mut enc = std::io::BufWriter::new(fs::File::create(args.out.join("encoders.csv"))?);
    writeln!(gt, "frame,t_s,x_m,y_m,theta_rad,v_mps,omega_radps")?;
    writeln!(enc, "t_s,dt_s,left_ticks,right_ticks,left_rpm,right_rpm")?;
    let mut twin = Twin::new(scenario, false)?;
    let bar = progress::spinner("simulating");
    let mut frames = 0u64;
    while let Some(f) = twin.next_frame()? {
        let t = &f.tick.truth;
        writeln!(
            gt,
            "{},{:.6},{:.9},{:.9},{:.9},{:.9},{:.9}",
            f.tick.index, f.tick.t_s, t.x_m, t.y_m, t.theta_rad, t.v_mps, t.omega_radps
        )?;
        for e in &f.tick.encoders {
            writeln!(
                enc,
                "{:.6},{:.6},{},{},{:.6},{:.6}",
                e.t_s, e.dt_s, e.left_ticks, e.right_ticks, e.left_rpm, e.right_rpm
            )?;
        }
        frames += 1;
        bar.inc(1);
    }
    bar.finish_and_clear();
    gt.flush()?;
    enc.flush()?;
    eprintln!(
        "simulated {frames} frames ({:.1} s) into {}",
        twin.time_s(),
        args.out.display()
    );
    Ok(())
}
