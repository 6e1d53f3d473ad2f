//! Issue #17 item 7 through the binary: each input class of the issue gives exit status 2 and an
//! error naming the field and the limit, within a watchdog (no abort, no panic, no endless run);
//! the run-time guard on simulated time; `null` metrics come with a reason. The scenario-level
//! classes are also checked one by one at library level in `sim/tests/limits.rs`.

use std::path::{Path, PathBuf};
#[path = "cli_common/mod.rs"]
mod cli_common;
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn corpus(p: &str) -> PathBuf {
    root().join("tests/corpus").join(p)
}

/// Runs `twin args` with a 60 s watchdog; returns (exit code, stdout, stderr).
fn twin(args: &[&str]) -> (i32, String, String) {
    cli_common::run_twin(args, Duration::from_secs(60))
}

/// Exit status 2 (an error, not an abort or a panic) with `needles` in the message.
fn refused(args: &[&str], needles: &[&str]) {
    let (code, _, err) = twin(args);
    eprintln!("twin {args:?}: {}", err.trim());
    assert_eq!(code, 2, "twin {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "twin {args:?}: {err}\nshould contain {n}");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn pngs_claiming_huge_sizes_are_refused_before_decoding() {
    let huge = corpus("png/huge_header.png");
    let limit = "PNG header claims 100000x100000 pixels, beyond the limit of 16384 per side";
    refused(&["features", s(&huge)], &[limit]);
    let small = corpus("png/gray8.png");
    refused(&["match", s(&huge), s(&small)], &[limit]);
    refused(&["match", s(&small), s(&huge)], &[limit]);
    refused(
        &["run", s(&corpus("scenario/png_wall.ron"))],
        &["world.walls[0].texture.path", "limit of 8192 per side"],
    );
    refused(
        &["run", s(&corpus("scenario/png_floor.ron"))],
        &["world.floor.path", "limit of 8192 per side"],
    );
}

#[test]
fn scenario_input_classes_are_refused_with_field_and_limit() {
    let cases: &[(&str, &[&str])] = &[
        ("cam_w.ron", &["camera.width", "limit of 8192"]),
        ("cam_big.ron", &["camera.width", "limit of 8192"]),
        ("poster.ron", &["texture.shapes", "limit of 10000"]),
        (
            "wait.ron",
            &["motion[0]", "limit of 3600 s", "--max-sim-seconds"],
        ),
        ("straight.ron", &["motion[0]", "--max-sim-seconds"]),
        ("turn.ron", &["motion[0]", "--max-sim-seconds"]),
        ("drive.ron", &["motion[0]", "--max-sim-seconds"]),
        ("arc.ron", &["motion[0].radius_m", "limit of 1000 m"]),
        ("waypoints.ron", &["motion[0].points[0].0", "1000 m"]),
        ("physics.ron", &["physics_hz", "10000 Hz"]),
        ("rate.ron", &["camera.rate_hz", "0.1 Hz"]),
        ("wheel_tiny.ron", &["robot.wheel_diameter_m", "[0.01, 2] m"]),
        ("wheel_huge.ron", &["robot.wheel_diameter_m", "[0.01, 2] m"]),
        ("track_huge.ron", &["robot.track_m", "[0.02, 5] m"]),
        ("track_tiny.ron", &["robot.track_m", "[0.02, 5] m"]),
        ("maxrpm.ron", &["robot.max_rpm", "10000 RPM"]),
        ("tau.ron", &["robot.motor_tau_s", "[0, 10] s"]),
        ("duty0.ron", &["robot.pid.max_duty_pct", "[1, 100] %"]),
        (
            "enc_sigma.ron",
            &["noise.encoder_sigma_rpm", "robot.max_rpm"],
        ),
        ("startx.ron", &["robot.start.x_m", "1000 m"]),
        ("theta.ron", &["robot.start.theta_deg", "3600"]),
        ("cx.ron", &["camera.cx", "1280"]),
        ("k1.ron", &["camera.k1", "1000"]),
        ("pitch.ron", &["camera.mount.pitch_deg", "3600"]),
        ("slam_track.ron", &["track_m", "[0.02, 5] m"]),
    ];
    for (file, needles) in cases {
        refused(&["run", s(&corpus(&format!("scenario/{file}")))], needles);
    }
    // The limit follows the flag, and the message names the one in force.
    refused(
        &[
            "sim",
            s(&corpus("scenario/wait.ron")),
            "--max-sim-seconds",
            "1e5",
        ],
        &["limit of 100000 s"],
    );
}

#[test]
fn sweep_specs_are_bounded_before_anything_is_expanded() {
    let out = std::env::temp_dir().join(format!("vslam-twin-inputs-sweep-{}", std::process::id()));
    let o = s(&out);
    refused(
        &["sweep", s(&corpus("sweep/sw_steps_huge.ron")), "--out", o],
        &["1000000000000 values exceed the limit of 10000 per axis"],
    );
    refused(
        &["sweep", s(&corpus("sweep/sw_steps_max.ron")), "--out", o],
        &["18446744073709551615 values exceed the limit of 10000 per axis"],
    );
    refused(
        &[
            "sweep",
            s(&corpus("sweep/sw_camera_cx_1e17.ron")),
            "--out",
            o,
        ],
        &["axis camera.cx", "value 1e17 exceeds the limit of ±1e9"],
    );
    refused(
        &[
            "sweep",
            s(&corpus("sweep/sw_robot_start_theta_deg_-1e300.ron")),
            "--out",
            o,
        ],
        &["axis robot.start.theta_deg", "-1e300"],
    );
    // A metric that runs.csv does not hold would chart and summarize nothing, silently.
    refused(
        &[
            "sweep",
            s(&corpus("sweep/sw_metric_unknown.ron")),
            "--out",
            o,
        ],
        &["`metrics`: \"loops_closed\" is not a per-run metric"],
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// `ok.ron` with `slam` as its SLAM section, written to a temporary file (issue #12).
fn with_slam_section(name: &str, slam: &str) -> PathBuf {
    let text = std::fs::read_to_string(corpus("scenario/ok.ron"))
        .expect("ok.ron")
        .replace(
            "    physics_hz:",
            &format!("    slam: {slam},\n    physics_hz:"),
        );
    let dir = std::env::temp_dir().join(format!("vslam-twin-inputs-slam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// Loop-closure settings out of range (issue #12) stop `twin run` before anything is simulated,
/// with exit status 2 and an error naming the field, its range and the value: through the
/// default estimator, the thesis preset under the section, and a sweep axis.
#[test]
fn bad_loop_closure_settings_are_refused_with_field_and_range() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "lc_residual.ron",
            "(loop_closure: (enabled: true, residual_chi2: Some(-1.0)))",
            &[
                "loop_closure.residual_chi2",
                "must be finite and > 0, got -1",
            ],
        ),
        (
            "lc_residual_nan.ron",
            "(loop_closure: (enabled: true, residual_chi2: Some(NaN)))",
            &[
                "loop_closure.residual_chi2",
                "must be finite and > 0, got NaN",
            ],
        ),
        (
            "lc_score.ron",
            "(loop_closure: (min_score: 1.5))",
            &["loop_closure.min_score", "must be within [0, 1], got 1.5"],
        ),
        (
            "lc_pnp.ron",
            "(loop_closure: (enabled: true, min_pnp_inliers: 0))",
            &["loop_closure.min_pnp_inliers", "must be at least 3, got 0"],
        ),
    ];
    for (file, slam, needles) in cases {
        let p = with_slam_section(file, slam);
        let t0 = Instant::now();
        refused(&["run", s(&p)], needles);
        refused(&["run", s(&p), "--estimator", "thesis"], needles);
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "{file}: not up front"
        );
    }
    // The same range holds for a sweep axis, checked before any run.
    let dir = std::env::temp_dir().join(format!("vslam-twin-inputs-lcsw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let spec = dir.join("sw_lc.ron");
    std::fs::write(
        &spec,
        format!(
            "SweepSpec(name: \"s\", base: {:?}, axes: [(path: \"slam.loop_closure.gate_chi2\", \
             values: List([16.27, -1.0]))], seeds: [1])",
            s(&corpus("scenario/ok.ron"))
        ),
    )
    .expect("write");
    refused(
        &["sweep", s(&spec), "--out", s(&dir.join("out"))],
        &[
            "run 1",
            "loop_closure.gate_chi2",
            "must be finite and > 0, got -1",
        ],
    );
    assert!(
        !dir.join("out/runs.csv").exists()
            || std::fs::read_to_string(dir.join("out/runs.csv"))
                .expect("runs.csv")
                .lines()
                .count()
                <= 1,
        "no run may complete before the bad one is refused"
    );
    // A NaN axis value is refused while the spec is read (JSON would make it `null`, i.e. no
    // bound for an optional setting such as `residual_chi2`).
    let nan = dir.join("sw_nan.ron");
    std::fs::write(
        &nan,
        format!(
            "SweepSpec(name: \"s\", base: {:?}, axes: [(path: \"slam.loop_closure.residual_chi2\", \
             values: List([Some(16.27), Some(NaN)]))], seeds: [1])",
            s(&corpus("scenario/ok.ron"))
        ),
    )
    .expect("write");
    refused(
        &["sweep", s(&nan), "--out", s(&dir.join("out_nan"))],
        &["axis value NaN is not a finite number"],
    );
    assert!(
        !dir.join("out_nan/runs.csv").exists(),
        "refused before any run"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(
        std::env::temp_dir().join(format!("vslam-twin-inputs-slam-{}", std::process::id())),
    );
}

/// Every standard scenario's SLAM section (over the defaults, and over the thesis preset as
/// `--estimator thesis` runs it) has its loop-closure settings in range.
#[test]
fn every_scenario_loop_closure_section_is_in_range() {
    let files = cli_common::scenario_files();
    let mut checked = 0;
    for p in files {
        let text = std::fs::read_to_string(&p).expect("read");
        if text.contains("CalibrationScene(") {
            continue;
        }
        let sc = sim::spec::scenario::Scenario::from_path(&p).unwrap_or_else(|e| panic!("{e}"));
        for cfg in [
            twin::bridge::slam_config(&sc).expect("slam section"),
            twin::bridge::thesis_config(&sc).expect("slam section over the thesis preset"),
        ] {
            if let Err(e) = cfg.loop_closure.validate() {
                panic!("{}: {e}", p.display());
            }
        }
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} scenarios checked");
}

/// A script the up-front estimate accepts (a 0.2 m straight at 20 RPM: 2.4 s) but that the
/// motors, limited to 1 % duty, need 48 s for: with `--max-sim-seconds 10` the run stops at 10 s
/// of robot time with an error naming the step and the flag.
#[test]
fn a_run_longer_than_the_limit_stops_with_an_error() {
    let text = std::fs::read_to_string(corpus("scenario/ok.ron"))
        .expect("ok.ron")
        .replace(
            "robot: ()",
            "robot: (pid: (min_duty_pct: 0.0, max_duty_pct: 1.0))",
        );
    let dir = std::env::temp_dir().join(format!("vslam-twin-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let p = dir.join("slow.ron");
    std::fs::write(&p, text).expect("write");
    let out = dir.join("sim");
    let t0 = Instant::now();
    refused(
        &["sim", s(&p), "--out", s(&out), "--max-sim-seconds", "10"],
        &[
            "reached the limit of 10 s of simulated time",
            "motion step 0",
            "--max-sim-seconds",
        ],
    );
    assert!(t0.elapsed() < Duration::from_secs(30));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scenario that does not move (a single `Wait(seconds: 0)`) has no SE(2)-aligned ATE: the
/// JSON says `null` and why, and the table says so too.
#[test]
fn null_metrics_come_with_a_reason() {
    let (code, out, err) = twin(&["run", s(&corpus("scenario/wait0.ron")), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    assert!(v["ate_rmse_se2_aligned_m"].is_null());
    let why = v["null_reasons"]["ate_rmse_se2_aligned_m"]
        .as_str()
        .expect("a reason for the null metric");
    assert!(why.contains("SE(2) fit is undefined"), "{why}");
    // Every null metric has a reason.
    for (k, val) in v.as_object().expect("object") {
        if val.is_null() {
            assert!(
                v["null_reasons"][k].is_string(),
                "{k} is null without a reason"
            );
        }
    }
    let (_, table, _) = twin(&["run", s(&corpus("scenario/wait0.ron"))]);
    assert!(
        table.contains("ate_rmse_se2_aligned_m is not a number:"),
        "{table}"
    );
    // A standard scenario has no null metric and so no `null_reasons` key (outputs unchanged).
    let (_, out, _) = twin(&["run", s(&corpus("scenario/ok.ron")), "--json"]);
    assert!(!out.contains("null_reasons"), "{out}");
}
