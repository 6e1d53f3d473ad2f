//! Golden hashes of `twin run --out`: for every standard scenario (and the odometry baseline and
//! the loop-closing VSLAM on the thesis square, and the Ackermann car's `ackermann_loop`), the four TUM trajectories and the JSON report
//! (wall-clock fields zeroed) are hashed (FNV-1a 64) and compared with the stored
//! `tests/golden/runs.txt`. Any change to an estimate, a ground-truth pose or a metric fails it.
//!
//! A change that is meant to alter the outputs regenerates the file with
//! `GOLDEN_UPDATE=1 cargo test --release --test golden` and commits it alone, saying why.
//! The renderer's own golden hashes are in `sim/tests/golden/render.txt`.

use std::path::{Path, PathBuf};

use twin::bridge::{slam_config, true_calibration};
use twin::cmd::run::write_tum;
use twin::runner::estimator::OdometryEstimator;
use twin::runner::report::{report, truth_in_start_frame};
use twin::runner::{run_vslam, run_with, RunOptions, RunRecord};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario(name: &str) -> sim::spec::scenario::Scenario {
    sim::spec::scenario::Scenario::from_path(&root().join("scenarios").join(format!("{name}.ron")))
        .expect("scenario loads")
}

fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// One line per output file: `case file hash`.
fn hash_outputs(case: &str, rec: &RunRecord, dir: &Path, lines: &mut Vec<String>) {
    std::fs::create_dir_all(dir).expect("out dir");
    let truth = truth_in_start_frame(&rec.truth);
    for (file, poses) in [
        ("groundtruth.txt", &truth),
        ("odometry.txt", &rec.odometry),
        ("vo.txt", &rec.vo),
        ("estimate.txt", &rec.estimate),
    ] {
        let p = dir.join(file);
        write_tum(&p, &rec.t_s, poses).expect("tum");
        let bytes = std::fs::read(&p).expect("read back");
        lines.push(format!("{case} {file} {:016x}", fnv(&bytes)));
    }
    let mut v = serde_json::to_value(report(rec, 10)).expect("report json");
    for k in [
        "sim_ms_per_frame",
        "slam_ms_per_frame",
        "slam_ms_per_keyframe",
    ] {
        assert!(v.get(k).is_some(), "report has no field {k}");
        v[k] = serde_json::json!(0.0);
    }
    let json = serde_json::to_string_pretty(&v).expect("json");
    lines.push(format!("{case} report.json {:016x}", fnv(json.as_bytes())));
}

#[test]
fn run_outputs_match_the_stored_golden_hashes() {
    let tmp = std::env::temp_dir().join(format!("twin-golden-{}", std::process::id()));
    let mut lines = Vec::new();
    for name in [
        "thesis_square",
        "corridor_loop",
        "planar_wall",
        "textureless",
        "degeneracy_world",
        "stereo_square",
    ] {
        let rec = run_vslam(scenario(name), &RunOptions::default()).expect("run");
        hash_outputs(&format!("{name}/vslam"), &rec, &tmp.join(name), &mut lines);
    }
    // The odometry baseline and the loop-closing VSLAM on the thesis square, seed 2.
    let s = scenario("thesis_square");
    let mut est = OdometryEstimator::new(slam_config(&s).expect("cfg"), true_calibration(&s))
        .expect("odometry estimator");
    let rec = run_with(s, &mut est, false).expect("odometry run");
    hash_outputs("thesis_square/odometry", &rec, &tmp.join("odo"), &mut lines);
    let s = scenario("thesis_square");
    let mut cfg = slam_config(&s).expect("cfg");
    cfg.loop_closure.enabled = true;
    let opts = RunOptions {
        seed: Some(2),
        slam: Some(cfg),
        ..Default::default()
    };
    let rec = run_vslam(s, &opts).expect("loop run");
    hash_outputs(
        "thesis_square/loops_seed2",
        &rec,
        &tmp.join("loops"),
        &mut lines,
    );
    // The realistic webcam (rolling shutter, blur, timing, sensor, MJPEG, floor): the same
    // outputs on 1 and 2 threads.
    let runs: Vec<RunRecord> = [1, 2]
        .iter()
        .map(|&n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("pool");
            pool.install(|| run_vslam(scenario("thesis_real"), &RunOptions::default()))
                .expect("thesis_real run")
        })
        .collect();
    assert_eq!(
        runs[0].estimate, runs[1].estimate,
        "thread count changed thesis_real"
    );
    assert_eq!(runs[0].t_s, runs[1].t_s);
    hash_outputs("thesis_real/vslam", &runs[1], &tmp.join("real"), &mut lines);
    // The Ackermann car: the VSLAM's prediction from its rear wheels and steering encoder.
    let rec = run_vslam(scenario("ackermann_loop"), &RunOptions::default()).expect("car run");
    hash_outputs("ackermann_loop/vslam", &rec, &tmp.join("car"), &mut lines);
    let _ = std::fs::remove_dir_all(&tmp);

    let got = lines.join("\n") + "\n";
    let path = root().join("tests/golden/runs.txt");
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        std::fs::create_dir_all(path.parent().expect("parent")).expect("golden dir");
        std::fs::write(&path, &got).expect("writing golden hashes");
        return;
    }
    let want = std::fs::read_to_string(&path).expect("stored golden hashes (GOLDEN_UPDATE=1)");
    let diff: Vec<String> = want
        .lines()
        .zip(got.lines())
        .filter(|(w, g)| w != g)
        .map(|(w, g)| format!("stored {w}\n   got {g}"))
        .collect();
    assert!(
        diff.is_empty() && want.lines().count() == got.lines().count(),
        "run outputs changed ({} of {} files):\n{}",
        diff.len(),
        want.lines().count(),
        diff.join("\n")
    );
}
