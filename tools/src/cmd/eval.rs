//! `twin eval --truth DIR_OR_FILE --estimate FILE [--format tum|kitti|euroc]
//! [--align origin|se2|se3|sim3] [--json] [--check GATES] [--plot FILE]`: scores an external
//! estimator's trajectory against a twin export or run ([`crate::eval`]).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use nalgebra::Vector3;
use sim::spec::scenario::GateBound;

use crate::eval::load::{read_trajectory, read_truth, TrajFormat};
use crate::eval::{evaluate, table, Aligned, EvalOptions};
use crate::export::mcap::run::ESTIMATE_POSE;
use crate::metrics::{Alignment, TimedPose};
use crate::runner::report::{check_gates_json, gates_table};

/// Alignment of the estimate onto the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlignArg {
    /// First poses made equal (evo `--align_origin`; twin run's start-pose convention).
    Origin,
    /// Best planar rigid fit (rotation about z, x–y translation).
    Se2,
    /// Best rigid fit, Umeyama (evo `-a`).
    Se3,
    /// Best similarity fit, Umeyama with scale (evo `-as`): monocular SLAM of any scale.
    Sim3,
}

impl From<AlignArg> for Alignment {
    fn from(a: AlignArg) -> Self {
        match a {
            AlignArg::Origin => Alignment::Origin,
            AlignArg::Se2 => Alignment::Se2,
            AlignArg::Se3 => Alignment::Se3,
            AlignArg::Sim3 => Alignment::Sim3,
        }
    }
}

/// Arguments of `twin eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Ground truth: a file, a `twin run --out` directory (its run.mcap) or a `twin export`
    /// directory (the format's ground truth).
    #[arg(long)]
    pub truth: PathBuf,
    /// The estimated trajectory (a .mcap file is read from its /estimate/pose topic).
    #[arg(long)]
    pub estimate: PathBuf,
    /// Format of the text files.
    #[arg(long, value_enum, default_value_t = TrajFormat::Tum)]
    pub format: TrajFormat,
    /// Alignment.
    #[arg(long, value_enum, default_value_t = AlignArg::Origin)]
    pub align: AlignArg,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Gates: a RON map such as `{"ate_rmse_m": Max(0.02)}`, a file holding one, or a scenario
    /// file (its `gates`); exit with status 1 when one fails.
    #[arg(long)]
    pub check: Option<String>,
    /// Association tolerance, seconds.
    #[arg(long, default_value_t = 0.01)]
    pub max_dt: f64,
    /// RPE delta, associated poses.
    #[arg(long, default_value_t = 10)]
    pub rpe_delta: usize,
    /// Draw the top-down plot of truth and aligned estimate (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Parses `--check`: inline RON, a RON file of gates, or a scenario's gates.
pub fn parse_gates(spec: &str) -> Result<BTreeMap<String, GateBound>> {
    let path = std::path::Path::new(spec);
    if !path.exists() {
        return ron::from_str(spec)
            .with_context(|| format!("--check {spec:?}: neither a file nor a RON gate map"));
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    if let Ok(g) = ron::from_str::<BTreeMap<String, GateBound>>(&text) {
        return Ok(g);
    }
    let s = crate::scenario::load(Some(path))
        .with_context(|| format!("{}: neither a RON gate map nor a scenario", path.display()))?;
    Ok(s.gates)
}

/// Draws the evaluation's top-down picture with the run plot ([`crate::plot::topdown`]).
fn plot(path: &std::path::Path, name: &str, a: &Aligned) -> Result<()> {
    let planar = |p: &[TimedPose]| -> Result<Vec<Vector3<f64>>> {
        p.iter()
            .map(|q| Ok(Vector3::new(q.x, q.y, q.yaw()?)))
            .collect()
    };
    let truth = planar(&a.truth)?;
    // The plot draws the truth in its first pose's frame; the estimate goes along.
    let t0 = truth.first().copied().unwrap_or_default();
    let est = planar(&a.estimate)?
        .iter()
        .map(|e| slam::se2::between(&t0, e))
        .collect();
    let rec = crate::runner::RunRecord {
        scenario: name.to_uppercase(),
        t_s: a.truth.iter().map(|p| p.t_s).collect(),
        truth,
        estimate: est,
        ..Default::default()
    };
    crate::plot::topdown(path, &rec)
}

/// Runs `twin eval`.
pub fn run(args: &EvalArgs) -> Result<ExitCode> {
    let gates = args.check.as_deref().map(parse_gates).transpose()?;
    let truth = read_truth(&args.truth, args.format)?;
    let times: Vec<f64> = truth.traj.poses.iter().map(|p| p.t_s).collect();
    let est = read_trajectory(&args.estimate, args.format, ESTIMATE_POSE, Some(&times))?;
    let opts = EvalOptions {
        alignment: args.align.into(),
        max_dt_s: args.max_dt,
        rpe_delta: args.rpe_delta,
    };
    let (rep, aligned) = evaluate(&truth, &est, &opts)?;
    if let Some(p) = &args.plot {
        let name = args
            .estimate
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        plot(p, &name, &aligned)?;
    }
    let mut v = serde_json::to_value(&rep)?;
    let verdicts = gates.map(|g| check_gates_json(&v, &g));
    if args.json {
        if let Some(g) = &verdicts {
            v["gates"] = serde_json::to_value(g)?;
        }
        println!("{}", serde_json::to_string(&v)?);
    } else {
        print!("{}", table(&rep));
        if let Some(g) = &verdicts {
            print!("{}", gates_table(g));
        }
    }
    if verdicts.iter().flatten().any(|g| !g.pass) {
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
