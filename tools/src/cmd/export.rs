//! `twin export [SCENARIO] --format tum|euroc|kitti [--format …] --out DIR`: a synthetic dataset
//! with images, depth, ground truth, encoders and calibration, written atomically.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::export::{export, Format};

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
    /// Override the scenario seed.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Runs `twin export`.
pub fn run(args: &ExportArgs) -> Result<()> {
    export(
        args.scenario.as_deref(),
        &args.format,
        &args.out,
        args.seed,
        true,
    )?;
    eprintln!("exported {:?} to {}", args.format, args.out.display());
    Ok(())
}
