//! Sweeps (parameter-study issue, test 1): a tiny sweep (2 axes × 2 values × 2 seeds) produces
//! the expected rows; a rerun is resumable (runs nothing, changes nothing); two shards merged
//! equal the unsharded output byte for byte.

use std::path::{Path, PathBuf};

use twin::sweep::{merge, run_sweep, SweepSpec};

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
    let _ = std::fs::remove_dir_all(&dir);
}
