//! `twin run [SCENARIO] [--seed N] [--out DIR] [--json] [--check] [--estimator vslam|odometry|thesis]`:
//! drive a scenario (default: the embedded thesis twin) online, frame by frame, with the SLAM under
//! test, and measure it. The thesis estimator (also chosen by a scenario's `slam: (preset: Thesis)`)
//! reports the thesis's three numbers: `ate_rmse_vo_m` before loop closure, `ate_rmse_m` after it,
//! `corner_rmse_odometry_m` of the encoders (Eq 5.3).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use nalgebra::Vector3;

use crate::bridge::{slam_config, true_calibration};
use crate::runner::estimator::OdometryEstimator;
use crate::runner::report::{
    check_gates, gates_table, report, table, truth_in_start_frame, RunReport,
};
use crate::runner::{run_thesis, run_vslam, run_with, RunOptions, RunRecord};

/// Which estimator to put under test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorKind {
    /// The project's VSLAM (VO + encoders, fused).
    Vslam,
    /// Dead reckoning only (the baseline).
    Odometry,
    /// The thesis's own pipeline (`VslamConfig::thesis`, loop closure on): `ate_rmse_vo_m` is
    /// its VO path before loop closure, `ate_rmse_m` the path after it and
    /// `corner_rmse_odometry_m` the encoders' Eq 5.3 figure.
    Thesis,
}

/// Arguments of `twin run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario RON file (default: the embedded thesis twin).
    pub scenario: Option<PathBuf>,
    /// Override the scenario seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write trajectories (TUM), the JSON report, a top-down plot and run.mcap here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Check the scenario's gates; exit with status 1 when one fails.
    #[arg(long)]
    pub check: bool,
    /// Use this calibration (OpenCV YAML) instead of the true camera.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Estimator under test.
    #[arg(long, value_enum, default_value_t = EstimatorKind::Vslam)]
    pub estimator: EstimatorKind,
    /// RPE frame delta.
    #[arg(long, default_value_t = 10)]
    pub rpe_delta: usize,
    /// Most robot time the scenario may simulate, seconds (default one hour): a longer motion
    /// script is refused up front, and a run still going at the limit stops with an error.
    #[arg(long, default_value_t = sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS)]
    pub max_sim_seconds: f64,
    /// Print one line per keyframe: tracking status, model, inliers, heading error.
    #[arg(long)]
    pub keyframes: bool,
}

/// Runs `twin run`.
pub fn run(args: &RunArgs) -> Result<ExitCode> {
    let scenario = crate::scenario::load_with(args.scenario.as_deref(), args.max_sim_seconds)?;
    let gates = scenario.gates.clone();
    let calibration = match &args.calibration {
        Some(p) => Some(crate::calibration_io::read_calibration(p)?),
        None => None,
    };
    let opts = RunOptions {
        seed: args.seed,
        calibration,
        slam: None,
        progress: !args.json,
    };
    let rec = match args.estimator {
        EstimatorKind::Vslam => run_vslam(scenario, &opts)?,
        EstimatorKind::Thesis => run_thesis(scenario, &opts)?,
        EstimatorKind::Odometry => {
            let mut s = scenario;
            if let Some(seed) = args.seed {
                s.seed = seed;
            }
            let cfg = slam_config(&s)?;
            let cal = opts.calibration.unwrap_or_else(|| true_calibration(&s));
            let mut est = OdometryEstimator::new(cfg, cal)?;
            run_with(s, &mut est, opts.progress)?
        }
    };
    let rep = report(&rec, args.rpe_delta);
    if args.keyframes {
        print_keyframes(&rec);
    }
    if let Some(dir) = &args.out {
        write_outputs(dir, &rec, &rep)?;
    }
    let verdicts = if args.check {
        check_gates(&rep, &gates)
    } else {
        Vec::new()
    };
    if args.json {
        let mut v = serde_json::to_value(&rep)?;
        if args.check {
            v["gates"] = serde_json::to_value(&verdicts)?;
        }
        println!("{}", serde_json::to_string(&v)?);
    } else {
        print!("{}", table(&rep));
        if args.check {
            print!("{}", gates_table(&verdicts));
        }
    }
    if verdicts.iter().any(|g| !g.pass) {
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// One line per keyframe: what the VSLAM did and how far its heading is from the truth.
pub fn print_keyframes(rec: &RunRecord) {
    let truth = truth_in_start_frame(&rec.truth);
    println!(
        "{:>6} {:>8}  {:<48} {:>10} {:>10}",
        "frame", "t_s", "status", "head_err°", "pos_err_cm"
    );
    for (i, r) in rec.results.iter().enumerate().filter(|(_, r)| r.keyframe) {
        let e = r.pose - truth[i];
        let dth = slam::se2::wrap_angle(e.z).to_degrees();
        let loop_note = r
            .loop_closed
            .map(|l| format!(" LOOP {}→{}", l.match_kf, l.query_kf))
            .unwrap_or_default();
        println!(
            "{i:>6} {:>8.2}  {:<48} {dth:>10.3} {:>10.2}",
            r.t_s,
            format!("{:?}{loop_note}", r.status),
            (e.x * e.x + e.y * e.y).sqrt() * 100.0
        );
    }
}

/// Writes one TUM trajectory: `timestamp tx ty tz qx qy qz qw`, body pose in the start frame.
pub fn write_tum(path: &Path, t_s: &[f64], poses: &[Vector3<f64>]) -> Result<()> {
    let mut f = std::io::BufWriter::new(
        fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    writeln!(
        f,
        "# timestamp tx ty tz qx qy qz qw (body in the start frame; metres, seconds)"
    )?;
    for (t, p) in t_s.iter().zip(poses) {
        let (s, c) = (p.z / 2.0).sin_cos();
        writeln!(
            f,
            "{t:.9} {:.9} {:.9} 0.000000000 0.000000000 0.000000000 {s:.9} {c:.9}",
            p.x, p.y
        )?;
    }
    f.flush()?;
    Ok(())
}

/// Writes the TUM files, the JSON report, the plot, the map (`map.csv`, `map.ply`, `map.png`) when the
/// estimator keeps one, and `run.mcap`
/// ([`crate::export::mcap::run`]).
pub fn write_outputs(dir: &Path, rec: &RunRecord, rep: &RunReport) -> Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let truth = truth_in_start_frame(&rec.truth);
    write_tum(&dir.join("groundtruth.txt"), &rec.t_s, &truth)?;
    write_tum(&dir.join("odometry.txt"), &rec.t_s, &rec.odometry)?;
    write_tum(&dir.join("vo.txt"), &rec.t_s, &rec.vo)?;
    write_tum(&dir.join("estimate.txt"), &rec.t_s, &rec.estimate)?;
    fs::write(dir.join("report.json"), serde_json::to_string_pretty(rep)?)?;
    crate::plot::topdown(&dir.join("trajectory.png"), rec)?;
    if crate::export::map::write_map(dir, rec)? {
        crate::plot::map::map_png(&dir.join("map.png"), rec)?;
    }
    crate::export::mcap::run::write_run_mcap(&dir.join("run.mcap"), rec)?;
    Ok(())
}
