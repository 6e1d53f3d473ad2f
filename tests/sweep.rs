//! Sweeps (parameter-study issue, test 1): a tiny sweep (2 axes × 2 values × 2 seeds) produces
//! the expected rows; a rerun is resumable (runs nothing, changes nothing); two shards merged
//! equal the unsharded output byte for byte.

use std::path::{Path, PathBuf};

use twin::sweep::{merge, redraw_charts, run_sweep, run_sweep_with, SweepOptions, SweepSpec};

fn setup(tag: &str) -> (PathBuf, SweepSpec) {
    let dir = std::env::temp_dir().join(format!("vslam-twin-sweep-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let text = std::fs::read_to_string(&src).expect("scenario");
    std::fs::write(
        dir.join("short.ron"),
        twin::scenario::replace_motion(
            &text,
            "[Straight(metres: 0.4, rpm: 20.0), Turn(degrees: 30.0, rpm: 20.0)]",
        )
        .expect("truncate"),
    )
    .expect("write");
    std::fs::write(
        dir.join("spec.ron"),
        r#"SweepSpec(
            name: "tiny",
            base: "short.ron",
            axes: [
                (path: "noise.encoder_sigma_rpm", values: List([0.5, 2.0])),
                (path: "estimator", values: List(["odometry", "fused"])),
            ],
            seeds: [1, 2],
        )"#,
    )
    .expect("spec");
    let spec = SweepSpec::load(&dir.join("spec.ron")).expect("spec loads");
    (dir, spec)
}

#[test]
fn tiny_sweep_rows_resume_and_shards() {
    let (dir, spec) = setup("a");
    let full = dir.join("full");
    run_sweep(&spec, &full, 2, (0, 1), false).expect("sweep");
    let runs = std::fs::read_to_string(full.join("runs.csv")).expect("runs.csv");
    let lines: Vec<&str> = runs.lines().collect();
    assert_eq!(lines.len(), 1 + 8, "header + 2×2×2 rows");
    assert!(lines[0].starts_with("run,noise.encoder_sigma_rpm,estimator,seed,"));
    for (i, l) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[0], i.to_string());
        assert_eq!(f[1], if i < 4 { "0.5" } else { "2.0" });
        assert_eq!(
            f[2],
            if (i / 2) % 2 == 0 {
                "odometry"
            } else {
                "fused"
            }
        );
        assert_eq!(f[3], if i % 2 == 0 { "1" } else { "2" });
    }
    // Odometry rows report the odometry as the final estimate; larger σ hurts it on average.
    let ate = |i: usize| -> f64 {
        lines[1 + i]
            .split(',')
            .nth(7)
            .expect("ate")
            .parse()
            .expect("number")
    };
    for i in [0usize, 1, 4, 5] {
        let odo: f64 = lines[1 + i]
            .split(',')
            .nth(8)
            .expect("odo")
            .parse()
            .expect("number");
        assert_eq!(
            ate(i),
            odo,
            "odometry row {i}: final estimate is the odometry"
        );
    }
    let summary = std::fs::read_to_string(full.join("summary.csv")).expect("summary");
    assert_eq!(summary.lines().count(), 1 + 4, "one summary row per cell");
    assert!(full
        .join("ate_rmse_m_vs_noise_encoder_sigma_rpm.svg")
        .exists());
    assert!(full.join("ate_rmse_m_vs_estimator.png").exists());
    // Resume: nothing left to run, files unchanged.
    let before = std::fs::read(full.join("runs.csv")).expect("read");
    run_sweep(&spec, &full, 2, (0, 1), false).expect("rerun");
    assert_eq!(before, std::fs::read(full.join("runs.csv")).expect("read"));
    // Resume after losing rows: a truncated runs.csv is completed to the same bytes.
    let kept: String = runs.lines().take(4).map(|l| format!("{l}\n")).collect();
    std::fs::write(full.join("runs.csv"), kept).expect("truncate");
    run_sweep(&spec, &full, 1, (0, 1), false).expect("resume");
    assert_eq!(before, std::fs::read(full.join("runs.csv")).expect("read"));
    // Shards 0/2 and 1/2, merged, equal the unsharded output.
    let (s0, s1, merged) = (dir.join("s0"), dir.join("s1"), dir.join("merged"));
    run_sweep(&spec, &s0, 1, (0, 2), false).expect("shard 0");
    run_sweep(&spec, &s1, 1, (1, 2), false).expect("shard 1");
    merge(&spec, &[s0.as_path(), s1.as_path()], &merged).expect("merge");
    for f in ["runs.csv", "summary.csv", "ate_rmse_m_vs_estimator.svg"] {
        assert_eq!(
            std::fs::read(full.join(f)).expect("full"),
            std::fs::read(merged.join(f)).expect("merged"),
            "{f} differs"
        );
    }
    // `twin sweep chart`: charts redrawn from runs.csv alone equal those the sweep drew, and
    // nothing else is written.
    let redraw = dir.join("redraw");
    std::fs::create_dir_all(&redraw).expect("dir");
    std::fs::copy(full.join("runs.csv"), redraw.join("runs.csv")).expect("copy");
    assert_eq!(redraw_charts(&spec, &redraw).expect("redraw"), 8);
    for f in [
        "ate_rmse_m_vs_estimator.svg",
        "ate_rmse_m_vs_noise_encoder_sigma_rpm.svg",
    ] {
        assert_eq!(
            std::fs::read(full.join(f)).expect("full"),
            std::fs::read(redraw.join(f)).expect("redrawn"),
            "{f} differs"
        );
    }
    assert!(redraw.join("ate_rmse_m_vs_estimator.png").exists());
    assert!(!redraw.join("summary.csv").exists());
    assert_eq!(
        std::fs::read(full.join("runs.csv")).expect("full"),
        std::fs::read(redraw.join("runs.csv")).expect("redrawn")
    );
    assert!(redraw_charts(&spec, &dir.join("missing")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs differing only in the estimator, a SLAM parameter or the calibration error share one
/// simulation; their rows equal those of separate runs byte for byte, and the records equal
/// `run_vslam`'s exactly (every pose, flag and covariance).
#[test]
fn shared_simulation_equals_separate_runs() {
    let (dir, _) = setup("b");
    std::fs::write(
        dir.join("share.ron"),
        r#"SweepSpec(
            name: "share",
            base: "short.ron",
            axes: [
                (path: "calibration_error.fx_rel", values: List([0.0, 0.03])),
                (path: "estimator", values: List(["odometry", "fused", "loop_closed"])),
            ],
            seeds: [3],
        )"#,
    )
    .expect("spec");
    let spec = SweepSpec::load(&dir.join("share.ron")).expect("spec loads");
    let opts = |share| SweepOptions {
        jobs: 2,
        shard: (0, 1),
        progress: false,
        share_simulation: share,
        max_sim_seconds: sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS,
    };
    let (shared, separate) = (dir.join("shared"), dir.join("separate"));
    run_sweep_with(&spec, &shared, &opts(true)).expect("shared");
    run_sweep_with(&spec, &separate, &opts(false)).expect("separate");
    for f in ["runs.csv", "summary.csv"] {
        assert_eq!(
            std::fs::read(shared.join(f)).expect("shared"),
            std::fs::read(separate.join(f)).expect("separate"),
            "{f} differs between shared and separate simulation"
        );
    }
    // All six runs used one simulation (the last timing column is the group size).
    let timing = std::fs::read_to_string(shared.join("timing.csv")).expect("timing");
    assert_eq!(timing.lines().count(), 6);
    assert!(timing.lines().all(|l| l.ends_with(",6")), "{timing}");
    // Records: shared against one-at-a-time, exactly.
    let base = sim::spec::scenario::Scenario::from_path(&dir.join("short.ron")).expect("scenario");
    let cal = twin::bridge::true_calibration(&base);
    let cfg = twin::bridge::slam_config(&base).expect("cfg");
    let mut closed = cfg.clone();
    closed.loop_closure.enabled = true;
    let mut odo = cfg.clone();
    odo.fuse = false;
    let mut wrong = cal;
    wrong.fx *= 1.03;
    let setups = [
        (cal, cfg),
        (cal, closed),
        (cal, odo),
        (wrong, closed_cfg(&base)),
    ];
    let recs = twin::runner::run_vslam_shared(base.clone(), &setups, false).expect("shared");
    assert_eq!(recs.len(), setups.len());
    for (i, ((c, s), r)) in setups.iter().zip(&recs).enumerate() {
        let opts = twin::runner::RunOptions {
            seed: None,
            calibration: Some(*c),
            slam: Some(s.clone()),
            progress: false,
        };
        let alone = twin::runner::run_vslam(base.clone(), &opts).expect("alone");
        assert!(
            alone.estimate.len() > 20,
            "run {i}: too short to mean anything"
        );
        assert_eq!(alone.estimate, r.estimate, "run {i}: estimate");
        assert_eq!(alone.estimate_cov, r.estimate_cov, "run {i}: covariance");
        assert_eq!(alone.odometry, r.odometry, "run {i}: odometry");
        assert_eq!(alone.vo, r.vo, "run {i}: vo");
        assert_eq!(alone.fused, r.fused, "run {i}: fused");
        assert_eq!(alone.keyframe, r.keyframe, "run {i}: keyframes");
        assert_eq!(alone.tracking, r.tracking, "run {i}: tracking");
        assert_eq!(alone.truth, r.truth, "run {i}: truth");
        assert_eq!(alone.t_s, r.t_s, "run {i}: timestamps");
    }
    // The miscalibrated run really differs from the calibrated one (the test can fail).
    assert_ne!(recs[1].vo, recs[3].vo, "fx error must change the VO");
    let _ = std::fs::remove_dir_all(&dir);
}

fn closed_cfg(s: &sim::spec::scenario::Scenario) -> slam::vo::VslamConfig {
    let mut c = twin::bridge::slam_config(s).expect("cfg");
    c.loop_closure.enabled = true;
    c
}
