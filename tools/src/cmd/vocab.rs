//! `twin vocab train --scenario A.ron [--scenario B.ron …] --out FILE [--branching K] [--depth L]`:
//! trains the bag-of-words vocabulary (hierarchical k-medoids, thesis §3.5.2, §5.4) from the
//! rendered frames of training scenarios that differ from the test worlds.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use slam::place::vocabulary::VocabConfig;

/// Arguments of `twin vocab`.
#[derive(Args, Debug)]
pub struct VocabArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: VocabCommand,
}

/// Subcommands of `twin vocab`.
#[derive(Subcommand, Debug)]
pub enum VocabCommand {
    /// Train a vocabulary.
    Train {
        /// Training scenario(s).
        #[arg(long, required = true)]
        scenario: Vec<PathBuf>,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
        /// Branching factor k (thesis: 10).
        #[arg(long, default_value_t = 10)]
        branching: usize,
        /// Depth L (thesis: 2, i.e. 10 × 10 = 100 words).
        #[arg(long, default_value_t = 2)]
        depth: usize,
        /// Use every N-th frame.
        #[arg(long, default_value_t = 10)]
        stride: usize,
        /// Seed of the k-medoids++ initialization.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

/// Runs `twin vocab`.
pub fn run(args: &VocabArgs) -> Result<()> {
    match &args.command {
        VocabCommand::Train {
            scenario,
            out,
            branching,
            depth,
            stride,
            seed,
        } => {
            let mut cfg = VocabConfig::new(*branching, *depth);
            cfg.kmedoids.seed = *seed;
            let paths: Vec<&std::path::Path> = scenario.iter().map(PathBuf::as_path).collect();
            let t0 = std::time::Instant::now();
            let v = crate::vocab::train(&paths, *stride, &cfg)?;
            let mut f = std::io::BufWriter::new(
                std::fs::File::create(out)
                    .with_context(|| format!("creating {}", out.display()))?,
            );
            v.save(&mut f)?;
            eprintln!(
                "trained {} words (k = {branching}, L = {depth}) in {:.1} s into {}",
                v.num_words(),
                t0.elapsed().as_secs_f64(),
                out.display()
            );
            Ok(())
        }
    }
}
