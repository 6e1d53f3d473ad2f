//! `twin reality [SCENARIO] [--seeds N] [--ablation-seeds M] [--jobs J] [--out DIR]`: the
//! twin-vs-thesis table of [`crate::reality`] over seeds 1…N of `thesis_real` (default), and the
//! ablation over seeds 1…M with each realism effect switched off alone.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use rayon::prelude::*;

use crate::reality::{ablation_table, ablations, run_row, table, RealityRow};

/// The realistic thesis twin, embedded so the command works from any directory.
const THESIS_REAL: &str = include_str!("../../../scenarios/thesis_real.ron");

/// Most seeds a table may ask for.
pub const MAX_SEEDS: u64 = 1000;

/// Arguments of `twin reality`.
#[derive(Args, Debug)]
pub struct RealityArgs {
    /// Scenario RON file (default: the embedded `scenarios/thesis_real.ron`).
    pub scenario: Option<PathBuf>,
    /// Seeds of the main table (1…N).
    #[arg(long, default_value_t = 20)]
    pub seeds: u64,
    /// Seeds of the ablation (1…M; 0 skips it).
    #[arg(long, default_value_t = 10)]
    pub ablation_seeds: u64,
    /// Parallel runs (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write `runs.csv`, `table.md` and `ablation.md` here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn rows(
    scenario: &sim::spec::scenario::Scenario,
    seeds: u64,
    bar: &indicatif::ProgressBar,
) -> Result<Vec<RealityRow>> {
    (1..=seeds)
        .into_par_iter()
        .map(|seed| {
            let r = run_row(scenario, seed).with_context(|| format!("seed {seed}"));
            bar.inc(1);
            r
        })
        .collect()
}

/// Runs `twin reality`.
pub fn run(args: &RealityArgs) -> Result<()> {
    for (name, v) in [
        ("--seeds", args.seeds),
        ("--ablation-seeds", args.ablation_seeds),
    ] {
        if v > MAX_SEEDS {
            bail!("{name} {v} exceeds the limit of {MAX_SEEDS}");
        }
    }
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let scenario = match &args.scenario {
        Some(p) => sim::spec::scenario::Scenario::from_path(p)?,
        None => sim::spec::scenario::Scenario::from_str(
            THESIS_REAL,
            "scenarios/thesis_real.ron (embedded)",
            &PathBuf::from("scenarios"),
        )?,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    let effects = ablations();
    let total = args.seeds + args.ablation_seeds * effects.len() as u64;
    let bar = crate::progress::bar(total, "runs");
    let main_rows = pool.install(|| rows(&scenario, args.seeds, &bar))?;
    let mut variants = Vec::new();
    if args.ablation_seeds > 0 {
        let n = args.ablation_seeds as usize;
        variants.push((
            "all effects on".to_string(),
            main_rows[..n.min(main_rows.len())].to_vec(),
        ));
        if n > main_rows.len() {
            variants[0].1 = pool.install(|| rows(&scenario, args.ablation_seeds, &bar))?;
        }
        for (name, off) in &effects {
            let mut s = scenario.clone();
            off(&mut s);
            let r = pool.install(|| rows(&s, args.ablation_seeds, &bar))?;
            variants.push((format!("without {name}"), r));
        }
    }
    bar.finish_and_clear();
    let t = table(&main_rows);
    let a = if variants.is_empty() {
        String::new()
    } else {
        ablation_table(&variants)
    };
    println!("{t}");
    if !a.is_empty() {
        println!(
            "ablation, medians over seeds 1–{}:\n\n{a}",
            args.ablation_seeds
        );
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut w = csv::Writer::from_path(dir.join("runs.csv"))?;
        let header = serde_json::to_value(RealityRow::default())?;
        w.write_record(
            std::iter::once("variant".to_string()).chain(
                header
                    .as_object()
                    .into_iter()
                    .flat_map(|o| o.keys().cloned()),
            ),
        )?;
        for (name, rs) in std::iter::once(("table".to_string(), main_rows.clone())).chain(variants)
        {
            for r in rs {
                w.write_record(
                    [name.clone()].into_iter().chain(
                        serde_json::to_value(r)?
                            .as_object()
                            .into_iter()
                            .flat_map(|o| o.values().map(|v| v.to_string()).collect::<Vec<_>>()),
                    ),
                )?;
            }
        }
        w.flush()?;
        std::fs::write(dir.join("table.md"), &t)?;
        std::fs::write(dir.join("ablation.md"), &a)?;
    }
    Ok(())
}
