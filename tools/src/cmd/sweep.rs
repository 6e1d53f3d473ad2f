//! `twin sweep SPEC.ron --out DIR [--jobs N] [--shard I/N|auto] [--no-share]`,
//! `twin sweep merge --spec SPEC DIR... --out DIR` and `twin sweep chart --spec SPEC DIR`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use crate::sweep::{merge, redraw_charts, run_sweep_with, Shard, SweepOptions, SweepSpec};

/// Arguments of `twin sweep`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    /// `merge` joins shard directories; `chart` redraws the charts of a finished sweep.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// Sweep specification (RON).
    pub spec: Option<PathBuf>,
    /// Output directory (runs.csv, summary.csv, charts).
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Parallel runs (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only shard I of N (runs with index mod N = I), e.g. `--shard 0/4`; `auto` reads I and
    /// N from a Slurm job array (SLURM_ARRAY_TASK_ID, _COUNT, _MIN), a Kubernetes Indexed Job
    /// (JOB_COMPLETION_INDEX with TWIN_SHARD_COUNT) or TWIN_SHARD_INDEX / TWIN_SHARD_COUNT.
    #[arg(long, value_name = "I/N|auto")]
    pub shard: Option<String>,
    /// Most robot time the scenario may simulate, seconds (default one hour): a longer motion
    /// script is refused up front, and a run still going at the limit stops with an error.
    #[arg(long, default_value_t = sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS)]
    pub max_sim_seconds: f64,
    /// Simulate every run separately instead of once per (scenario, seed) shared by the runs
    /// that differ only in estimator, SLAM parameters or calibration error (same rows, slower).
    #[arg(long)]
    pub no_share: bool,
}

/// Subcommands of `twin sweep`.
#[derive(Subcommand, Debug)]
pub enum SweepCommand {
    /// Join shard directories into one (byte-identical to an unsharded run).
    Merge {
        /// The sweep specification the shards ran.
        #[arg(long)]
        spec: PathBuf,
        /// Shard directories.
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Redraw the charts of a sweep directory from its runs.csv, running nothing; runs.csv and
    /// summary.csv are left as they are.
    Chart {
        /// The sweep specification the directory ran.
        #[arg(long)]
        spec: PathBuf,
        /// The sweep directory (holding runs.csv).
        dir: PathBuf,
    },
}

/// Runs `twin sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge { spec, dirs, out }) = &args.command {
        let spec = SweepSpec::load(spec)?;
        let dirs: Vec<&std::path::Path> = dirs.iter().map(PathBuf::as_path).collect();
        let missing = merge(&spec, &dirs, out)?;
        eprintln!(
            "merged {} shard directories into {}",
            dirs.len(),
            out.display()
        );
        if !missing.is_empty() {
            let list: Vec<String> = missing.iter().take(20).map(usize::to_string).collect();
            eprintln!(
                "warning: {} of the {} runs of {} are in no shard directory (failed or unfinished \
                 shards?): {}{}",
                missing.len(),
                spec.run_count()?,
                spec.name,
                list.join(", "),
                if missing.len() > 20 { ", …" } else { "" }
            );
        }
        return Ok(());
    }
    if let Some(SweepCommand::Chart { spec, dir }) = &args.command {
        let spec = SweepSpec::load(spec)?;
        let rows = redraw_charts(&spec, dir)?;
        eprintln!(
            "redrew the charts of {} from {rows} rows in {}",
            spec.name,
            dir.join("runs.csv").display()
        );
        return Ok(());
    }
    let path = args.spec.as_ref().context("twin sweep needs a SPEC.ron")?;
    let spec = SweepSpec::load(path)?;
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::WHOLE,
    };
    if shard.source != crate::sweep::shard::ShardSource::Whole {
        eprintln!("sweep {}: {shard}", spec.name);
    }
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let t0 = std::time::Instant::now();
    run_sweep_with(
        &spec,
        &args.out,
        &SweepOptions {
            jobs,
            shard: shard.pair(),
            progress: true,
            share_simulation: !args.no_share,
            max_sim_seconds: args.max_sim_seconds,
        },
    )?;
    eprintln!(
        "sweep {} done in {:.1} s; results in {}",
        spec.name,
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
