//! `twin export [SCENARIO] --format tum|euroc|kitti|mcap [--format …] [--profile foxglove|ros2]
//! --out DIR`: a synthetic dataset with images, depth, ground truth, encoders and calibration,
//! written atomically.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::export::mcap::Profile;
use crate::export::{export_with, ExportOptions, Format};

/// Arguments of `twin export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Scenario RON file (default: the embedded thesis twin).
    pub scenario: Option<PathBuf>,
    /// Output format(s); repeat or separate by commas for several (one subdirectory each).
    #[arg(long, value_enum, value_delimiter = ',', required = true)]
    pub format: Vec<Format>,
    /// Output directory (must not exist).
    #[arg(long)]
    pub out: PathBuf,
    /// Most robot time the scenario may simulate, seconds (default one hour): a longer motion
    /// script is refused up front, and a run still going at the limit stops with an error.
    #[arg(long, default_value_t = sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS)]
    pub max_sim_seconds: f64,
    /// Fault tests only: abort the process (as a kill would) once this many frames are written.
    #[arg(long, hide = true)]
    pub abort_after_frames: Option<u64>,
    /// Override the scenario seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Message profile of `--format mcap`: Foxglove JSON schemas, or ROS 2 CDR (rosbag2).
    #[arg(long, value_enum, default_value_t = Profile::Foxglove)]
    pub profile: Profile,
}

/// Runs `twin export`.
pub fn run(args: &ExportArgs) -> Result<()> {
    // The fault-test failure point: die like a killed process (no unwinding, no clean-up) right
    // after frame N is on disk.
    let mut abort_at = |n: u64, _: &std::path::Path| -> Result<()> {
        if Some(n) == args.abort_after_frames {
            std::process::abort();
        }
        Ok(())
    };
    export_with(
        args.scenario.as_deref(),
        &args.format,
        &args.out,
        ExportOptions {
            seed: args.seed,
            progress: true,
            max_sim_seconds: args.max_sim_seconds,
            after_frame: Some(&mut abort_at),
            profile: args.profile,
        },
    )?;
    eprintln!("exported {:?} to {}", args.format, args.out.display());
    Ok(())
}
