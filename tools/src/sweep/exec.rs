//! Running a sweep: the runs of the product in parallel (rayon), resumable from `runs.csv`,
//! shardable with `--shard I/N` (run i belongs to shard i mod N), merged by `twin sweep merge`.
//! `runs.csv` and `summary.csv` depend only on the spec and the seeds — wall-clock timings go to
//! `timing.csv` (run, sim ms/frame, slam ms/frame, runs sharing the simulation) — so a merged
//! sharded sweep equals the unsharded one byte for byte.
//!
//! Runs whose scenarios (after applying the axis values, seed included) are identical differ only
//! in what the SLAM does with the same frames: the estimator, `slam.*` parameters or the
//! calibration error. They are grouped and simulated + rendered once, each run getting its own
//! independent estimator fed the same frames, so the rows equal those of separate runs.

use std::collections::BTreeMap;
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;

use super::apply::{apply, EstimatorChoice};
use super::spec::{cell, RunKey, SweepSpec};
use crate::runner::report::{report, RunReport};
use crate::runner::run_vslam_shared;

pub use super::spec::METRICS;

/// The CSV header of `runs.csv`.
pub fn header(spec: &SweepSpec) -> String {
    let mut h = vec!["run".to_string()];
    h.extend(spec.axes.iter().map(|a| a.path.clone()));
    h.push("seed".into());
    h.extend(METRICS.iter().map(|m| m.to_string()));
    h.join(",")
}

fn fmt_metric(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:.9}")
    }
}

/// One CSV row for a finished run.
pub fn row(key: &RunKey, rep: &RunReport, vo_rot_err_deg: f64) -> String {
    let mut r = vec![key.index.to_string()];
    r.extend(key.values.iter().map(cell));
    r.push(key.seed.to_string());
    for m in METRICS {
        let v = if m == "vo_rot_err_deg" {
            vo_rot_err_deg
        } else {
            crate::runner::report::metric(rep, m).unwrap_or(f64::NAN)
        };
        r.push(fmt_metric(v));
    }
    r.join(",")
}

/// Reads the completed rows of a `runs.csv` (index → line); torn or foreign lines are ignored.
pub fn read_rows(path: &Path, header: &str) -> Result<BTreeMap<usize, String>> {
    let mut out = BTreeMap::new();
    let Ok(text) = fs::read_to_string(path) else {
        return Ok(out);
    };
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h == header => {}
        Some(_) => bail!(
            "{} was written by a different sweep spec (header differs)",
            path.display()
        ),
        None => return Ok(out),
    }
    let ncol = header.split(',').count();
    for l in lines {
        if l.split(',').count() != ncol {
            continue;
        }
        if let Some(Ok(i)) = l.split(',').next().map(str::parse::<usize>) {
            out.insert(i, l.to_string());
        }
    }
    Ok(out)
}

fn write_sorted(path: &Path, header: &str, rows: &BTreeMap<usize, String>) -> Result<()> {
    let mut s = String::with_capacity(rows.len() * 160);
    s.push_str(header);
    s.push('\n');
    for r in rows.values() {
        s.push_str(r);
        s.push('\n');
    }
    fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

/// Mean absolute error of the VO heading change per keyframe pair, degrees.
fn vo_rotation_error(rec: &crate::runner::RunRecord) -> f64 {
    let truth = crate::runner::report::truth_in_start_frame(&rec.truth);
    let kf: Vec<usize> = (0..rec.keyframe.len())
        .filter(|&i| rec.keyframe[i])
        .collect();
    let errs: Vec<f64> = kf
        .windows(2)
        .map(|w| {
            let dt = slam::se2::wrap_angle(truth[w[1]].z - truth[w[0]].z);
            let dv = slam::se2::wrap_angle(rec.vo[w[1]].z - rec.vo[w[0]].z);
            (dv - dt).abs().to_degrees()
        })
        .collect();
    if errs.is_empty() {
        0.0
    } else {
        errs.iter().sum::<f64>() / errs.len() as f64
    }
}

/// How a sweep is executed.
#[derive(Debug, Clone, Copy)]
pub struct SweepOptions {
    /// Parallel worker threads.
    pub jobs: usize,
    /// Shard `(I, N)`: runs with index mod N = I.
    pub shard: (usize, usize),
    /// Show a progress bar.
    pub progress: bool,
    /// Simulate (and render) once per distinct (scenario, seed) and feed every run of that group
    /// its own estimator; off runs every run separately. The rows are identical either way.
    pub share_simulation: bool,
    /// Most robot time one run may simulate, seconds ([`sim::spec::scenario::Limits`]).
    pub max_sim_seconds: f64,
}

/// Runs (the shard of) a sweep into `out`, sharing simulations between runs that differ only
/// in the estimator, the SLAM parameters or the calibration error.
pub fn run_sweep(
    spec: &SweepSpec,
    out: &Path,
    jobs: usize,
    shard: (usize, usize),
    progress: bool,
) -> Result<()> {
    run_sweep_with(
        spec,
        out,
        &SweepOptions {
            jobs,
            shard,
            progress,
            share_simulation: true,
            max_sim_seconds: sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS,
        },
    )
}

/// Runs that share one simulation: same scenario (after the axis values) and seed.
struct Group {
    scenario: sim::spec::scenario::Scenario,
    runs: Vec<(RunKey, super::apply::RunSetup)>,
}

fn group_runs(todo: Vec<(RunKey, super::apply::RunSetup)>, share: bool) -> Result<Vec<Group>> {
    let mut groups: Vec<Group> = Vec::new();
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    for (k, setup) in todo {
        if !share {
            groups.push(Group {
                scenario: setup.scenario.clone(),
                runs: vec![(k, setup)],
            });
            continue;
        }
        // The serialized scenario holds every simulated parameter, including the seed.
        let key = serde_json::to_string(&setup.scenario).context("serializing a scenario")?;
        match index.get(&key) {
            Some(&g) => groups[g].runs.push((k, setup)),
            None => {
                index.insert(key, groups.len());
                groups.push(Group {
                    scenario: setup.scenario.clone(),
                    runs: vec![(k, setup)],
                });
            }
        }
    }
    Ok(groups)
}

/// Runs (the shard of) a sweep into `out` with explicit options.
pub fn run_sweep_with(spec: &SweepSpec, out: &Path, opts: &SweepOptions) -> Result<()> {
    let (si, sn) = opts.shard;
    if sn == 0 || si >= sn {
        bail!("--shard {si}/{sn}: need 0 ≤ I < N");
    }
    fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let base = sim::spec::scenario::Scenario::from_path_with(
        &spec.base_path(),
        sim::spec::scenario::Limits {
            max_sim_seconds: opts.max_sim_seconds,
        },
    )?;
    let header = header(spec);
    let runs_path = out.join("runs.csv");
    let done = read_rows(&runs_path, &header)?;
    let paths: Vec<String> = spec.axes.iter().map(|a| a.path.clone()).collect();
    // Validate every run before spending time on any.
    let mut todo = Vec::new();
    for k in spec.runs()? {
        if k.index % sn != si || done.contains_key(&k.index) {
            continue;
        }
        let setup =
            apply(&base, &paths, &k.values, k.seed).with_context(|| format!("run {}", k.index))?;
        todo.push((k, setup));
    }
    let total = todo.len();
    let groups = group_runs(todo, opts.share_simulation)?;
    if done.is_empty() || !runs_path.exists() {
        fs::write(&runs_path, format!("{header}\n"))?;
    }
    let appender = Mutex::new(OpenOptions::new().append(true).open(&runs_path)?);
    let timing = Mutex::new(
        OpenOptions::new()
            .create(true)
            .append(true)
            .open(out.join("timing.csv"))?,
    );
    let bar = opts
        .progress
        .then(|| crate::progress::bar(total as u64, &spec.name));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()?;
    let results: Vec<Result<()>> = pool.install(|| {
        groups
            .par_iter()
            .map(|g| -> Result<()> {
                let setups: Vec<_> = g
                    .runs
                    .iter()
                    .map(|(_, s)| (s.calibration, s.slam.clone()))
                    .collect();
                let recs = run_vslam_shared(g.scenario.clone(), &setups, false)?;
                for ((k, setup), mut rec) in g.runs.iter().zip(recs) {
                    if setup.estimator == EstimatorChoice::Odometry {
                        rec.estimate = rec.odometry.clone();
                        rec.estimate_cov = rec.odometry_cov.clone();
                    }
                    if setup.estimator == EstimatorChoice::Thesis {
                        // The thesis's VO path is the one before loop closing.
                        rec.vo = rec.results.iter().map(|r| r.vo_open_loop).collect();
                    }
                    let rep = report(&rec, 10);
                    let line = row(k, &rep, vo_rotation_error(&rec));
                    if let Ok(mut f) = appender.lock() {
                        writeln!(f, "{line}")?;
                    }
                    if let Ok(mut f) = timing.lock() {
                        writeln!(
                            f,
                            "{},{:.3},{:.3},{}",
                            k.index,
                            rep.sim_ms_per_frame,
                            rep.slam_ms_per_frame,
                            g.runs.len()
                        )?;
                    }
                    if let Some(b) = &bar {
                        b.inc(1);
                    }
                }
                Ok(())
            })
            .collect()
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    for r in results {
        r?;
    }
    // Rewrite sorted, then summarize and chart.
    let rows = read_rows(&runs_path, &header)?;
    write_sorted(&runs_path, &header, &rows)?;
    super::summary::write_summary_and_charts(spec, out, &rows)
}

/// Joins shard directories into `out` (which may be one of them); returns the indices of the
/// spec's runs that none of them holds (a shard that failed, or is still running). A directory
/// without `runs.csv` is an error: every shard writes one, even with no runs to do.
pub fn merge(spec: &SweepSpec, dirs: &[&Path], out: &Path) -> Result<Vec<usize>> {
    let header = header(spec);
    let mut rows = BTreeMap::new();
    for d in dirs {
        let path = d.join("runs.csv");
        if !path.is_file() {
            bail!(
                "{}: no such file (not a shard directory of sweep {}?)",
                path.display(),
                spec.name
            );
        }
        rows.extend(read_rows(&path, &header)?);
    }
    fs::create_dir_all(out)?;
    write_sorted(&out.join("runs.csv"), &header, &rows)?;
    super::summary::write_summary_and_charts(spec, out, &rows)?;
    Ok(spec
        .runs()?
        .iter()
        .map(|k| k.index)
        .filter(|i| !rows.contains_key(i))
        .collect())
}

/// Redraws the charts of a sweep directory from its `runs.csv` (which, like `summary.csv`, is
/// left untouched); returns the number of rows read.
pub fn redraw_charts(spec: &SweepSpec, dir: &Path) -> Result<usize> {
    let path = dir.join("runs.csv");
    let rows = read_rows(&path, &header(spec))?;
    if rows.is_empty() {
        bail!(
            "{}: no rows under the header of sweep {}",
            path.display(),
            spec.name
        );
    }
    super::summary::write_charts(spec, dir, &rows)?;
    Ok(rows.len())
}
