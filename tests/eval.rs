//! `twin eval` (issue #19 item 2) on the twin's own `twin run --out` files gives `twin run`'s
//! metrics; bad input fails with an error that names the file (and line); gates exit 1.

use std::path::{Path, PathBuf};
use std::process::Command;

use twin::eval::load::{read_trajectory, read_truth, TrajFormat};
use twin::eval::{evaluate, EvalOptions, EvalReport};
use twin::metrics::Alignment;
use twin::runner::report::{report, RunReport};
use twin::runner::{run_vslam, RunOptions};

fn run_dir() -> (PathBuf, RunReport) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let s = sim::spec::scenario::Scenario::from_path(&path).expect("scenario");
    let rec = run_vslam(s, &RunOptions::default()).expect("run");
    let rep = report(&rec, 10);
    let dir = std::env::temp_dir().join(format!("vslam-twin-eval-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    twin::cmd::run::write_outputs(&dir, &rec, &rep).expect("outputs");
    (dir, rep)
}

fn eval(dir: &Path, estimate: &Path, alignment: Alignment) -> EvalReport {
    let truth = read_truth(dir, TrajFormat::Tum).expect("truth");
    assert!(truth.traj.path.ends_with("run.mcap"));
    assert!(truth.twist.is_some(), "run.mcap carries the truth twist");
    let times: Vec<f64> = truth.traj.poses.iter().map(|p| p.t_s).collect();
    let est = read_trajectory(estimate, TrajFormat::Tum, "/estimate/pose", Some(&times))
        .expect("estimate");
    let o = EvalOptions {
        alignment,
        ..Default::default()
    };
    evaluate(&truth, &est, &o).expect("eval").0
}

fn twin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_twin"))
}

#[test]
fn eval_of_twin_run_outputs_gives_twin_runs_metrics() {
    let (dir, run) = run_dir();
    // The estimate from run.mcap (f64 exact) and from estimate.txt (9 decimals).
    for (file, tol_m, tol_deg) in [("run.mcap", 1e-12, 1e-9), ("estimate.txt", 1e-9, 1e-6)] {
        let e = eval(&dir, &dir.join(file), Alignment::Origin);
        let s = eval(&dir, &dir.join(file), Alignment::Se2);
        println!(
            "{file}: ATE {:.3e} / {:.3e}, SE2 {:.3e}, RPE {:.3e} m {:.3e}°, corners {:.3e}, drift {:.3e}",
            e.ate_rmse_m - run.ate_rmse_m,
            e.distance_m - run.distance_m,
            s.ate_rmse_m - run.ate_rmse_se2_aligned_m,
            e.rpe_trans_rmse_m.unwrap() - run.rpe_trans_rmse_m,
            e.rpe_rot_rmse_deg.unwrap() - run.rpe_rot_rmse_deg,
            e.corner_rmse_m.unwrap() - run.corner_rmse_m,
            e.drift_per_m - run.drift_per_m
        );
        assert_eq!(e.poses_matched, run.frames);
        assert_eq!(e.corners, run.corners);
        assert_eq!(e.rpe_delta_frames, run.rpe_delta_frames);
        for (got, want) in [
            (e.ate_rmse_m, run.ate_rmse_m),
            (s.ate_rmse_m, run.ate_rmse_se2_aligned_m),
            (e.rpe_trans_rmse_m.unwrap(), run.rpe_trans_rmse_m),
            (e.corner_rmse_m.unwrap(), run.corner_rmse_m),
            (e.distance_m, run.distance_m),
        ] {
            assert!((got - want).abs() <= tol_m, "{file}: {got} vs {want}");
        }
        assert!((e.drift_per_m - run.drift_per_m).abs() <= tol_m);
        assert!((e.rpe_rot_rmse_deg.unwrap() - run.rpe_rot_rmse_deg).abs() <= tol_deg);
    }
    // The CLI agrees with the library, and gates exit 1 on failure, 0 on success.
    let out = twin()
        .args(["eval", "--json", "--truth"])
        .arg(&dir)
        .arg("--estimate")
        .arg(dir.join("estimate.txt"))
        .args(["--check", r#"{"ate_rmse_m": Max(0.5), "corners": Min(4)}"#])
        .output()
        .expect("twin eval");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!((v["ate_rmse_m"].as_f64().unwrap() - run.ate_rmse_m).abs() < 1e-9);
    assert_eq!(v["gates"].as_array().map(Vec::len), Some(2));
    let plot = dir.join("eval.png");
    let failed = twin()
        .args(["eval", "--truth"])
        .arg(&dir)
        .arg("--estimate")
        .arg(dir.join("odometry.txt"))
        .args(["--check", r#"{"ate_rmse_m": Max(0.001)}"#, "--plot"])
        .arg(&plot)
        .output()
        .expect("twin eval");
    assert_eq!(failed.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&failed.stdout).contains("FAIL"));
    assert!(plot.is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_names_the_file_and_line() {
    let dir = std::env::temp_dir().join(format!("vslam-twin-eval-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let truth = dir.join("truth.txt");
    std::fs::write(
        &truth,
        "0.0 0 0 0 0 0 0 1\n0.1 0.1 0 0 0 0 0 1\n0.2 0.2 0 0 0 0 0 1\n",
    )
    .expect("write");
    let err = |estimate: &str, text: &str, extra: &[&str]| -> String {
        let p = dir.join(estimate);
        std::fs::write(&p, text).expect("write");
        let out = twin()
            .args(["eval", "--truth"])
            .arg(&truth)
            .arg("--estimate")
            .arg(&p)
            .args(extra)
            .output()
            .expect("twin eval");
        assert_eq!(out.status.code(), Some(2), "{estimate} must fail");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let p = |n: &str| dir.join(n).display().to_string();
    let e = err(
        "unsorted.txt",
        "0.0 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n",
        &[],
    );
    assert!(
        e.contains(&format!("{}:3: timestamps not sorted", p("unsorted.txt"))),
        "{e}"
    );
    let e = err(
        "dup.txt",
        "# c\n0.1 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n",
        &[],
    );
    assert!(
        e.contains(&format!(
            "{}:3: duplicate timestamp 0.1 (also at line 2)",
            p("dup.txt")
        )),
        "{e}"
    );
    let e = err("late.txt", "5.0 0 0 0 0 0 0 1\n6.0 0 0 0 0 0 0 1\n", &[]);
    assert!(
        e.contains(&format!(
            "{}: no pose within 0.01 s of a truth pose",
            p("late.txt")
        )),
        "{e}"
    );
    assert!(
        e.contains("line 1") && e.contains("truth.txt spans 0 … 0.2 s"),
        "{e}"
    );
    let e = err("x.txt", "0.0 0 0 0 0 0 0 1\n", &["--format", "g2o"]);
    assert!(
        e.contains("invalid value 'g2o'") && e.contains("tum, kitti, euroc"),
        "{e}"
    );
    let e = err("k.txt", "0.0 0 0 0 0 0 0 1\n", &["--format", "euroc"]);
    assert!(
        e.contains(&format!(
            "{}:1: expected at least 8 comma-separated",
            dir.join("truth.txt").display()
        )),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
