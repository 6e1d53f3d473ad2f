//! Issue #19 item 3: a sweep run as three shards in three `twin sweep` processes — one as a Slurm
//! array task, one as a Kubernetes Indexed Job pod, one as a GitHub Actions matrix job, each
//! through `--shard auto` and only the environment — then `twin sweep merge`d, equals the
//! unsharded run byte for byte; a merge lacking a shard names the missing runs. And `--shard auto` outside any of them fails naming the
//! variables, exit code 2 (an error, not a failed gate), no panic.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use twin::sweep::shard::{
    K8S_INDEX, SLURM_COUNT, SLURM_ID, SLURM_MIN, SLURM_STEP, TWIN_SHARD_COUNT, TWIN_SHARD_INDEX,
};

const ALL_VARS: [&str; 7] = [
    TWIN_SHARD_INDEX,
    TWIN_SHARD_COUNT,
    SLURM_ID,
    SLURM_COUNT,
    SLURM_MIN,
    SLURM_STEP,
    K8S_INDEX,
];

/// `twin ARGS` with exactly the shard variables `env` (none inherited from whoever runs the test).
fn spawn<A: AsRef<std::ffi::OsStr>>(args: &[A], env: &[(&str, &str)]) -> Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_twin"));
    cmd.args(args);
    for v in ALL_VARS {
        cmd.env_remove(v);
    }
    cmd.envs(env.iter().copied())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn twin")
}

/// Waits with a 120 s watchdog.
fn finish(mut child: Child, what: &str) -> Output {
    let t0 = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("{what}: still running after 120 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn ok(child: Child, what: &str) -> String {
    let out = finish(child, what);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{what} failed: {err}");
    err
}

fn setup(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vslam-twin-cluster-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let text = std::fs::read_to_string(src).expect("scenario");
    let short = twin::scenario::replace_motion(&text, "[Straight(metres: 0.25, rpm: 20.0)]")
        .expect("motion");
    std::fs::write(dir.join("short.ron"), short).expect("write");
    // 2 noise values × 2 estimators × 2 seeds = 8 runs, so 3 shards hold 3, 3 and 2.
    std::fs::write(
        dir.join("spec.ron"),
        r#"SweepSpec(
            name: "cluster",
            base: "short.ron",
            axes: [
                (path: "noise.encoder_sigma_rpm", values: List([0.5, 3.0])),
                (path: "estimator", values: List(["odometry", "fused"])),
            ],
            seeds: [1, 2],
        )"#,
    )
    .expect("spec");
    dir
}

#[test]
fn three_shard_processes_merged_equal_the_single_run() {
    let dir = setup("merge");
    let path = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let spec = path("spec.ron");
    let sweep = |out: &str, shard: &[&str]| -> Vec<String> {
        let mut v = vec!["sweep", &spec, "--jobs", "1", "--out", out];
        v.extend(shard);
        v.into_iter().map(String::from).collect()
    };
    let (full, s0, s1, s2) = (path("full"), path("s0"), path("s1"), path("s2"));
    let auto = ["--shard", "auto"];
    // All four at once, as a cluster would run the shards.
    let jobs = [
        (spawn(&sweep(&full, &[]), &[]), "unsharded"),
        // sbatch --array=1-3: task id 1 of MIN 1 is shard 0.
        (
            spawn(
                &sweep(&s0, &auto),
                &[(SLURM_ID, "1"), (SLURM_MIN, "1"), (SLURM_COUNT, "3")],
            ),
            "slurm",
        ),
        (
            spawn(
                &sweep(&s1, &auto),
                &[(K8S_INDEX, "1"), (TWIN_SHARD_COUNT, "3")],
            ),
            "k8s",
        ),
        (
            spawn(
                &sweep(&s2, &auto),
                &[(TWIN_SHARD_INDEX, "2"), (TWIN_SHARD_COUNT, "3")],
            ),
            "github",
        ),
    ];
    let logs: Vec<String> = jobs.into_iter().map(|(c, w)| ok(c, w)).collect();
    assert!(
        logs[1].contains("shard 0/3 (the Slurm job array)"),
        "{}",
        logs[1]
    );
    assert!(
        logs[2].contains("shard 1/3 (the Kubernetes Indexed Job)"),
        "{}",
        logs[2]
    );
    assert!(
        logs[3].contains("shard 2/3 (TWIN_SHARD_INDEX/TWIN_SHARD_COUNT)"),
        "{}",
        logs[3]
    );
    // Each shard ran exactly its runs: index mod 3.
    for (i, s) in [&s0, &s1, &s2].into_iter().enumerate() {
        let runs = std::fs::read_to_string(Path::new(s).join("runs.csv")).expect("shard runs.csv");
        let idx: Vec<usize> = runs
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .next()
                    .and_then(|f| f.parse().ok())
                    .expect("index")
            })
            .collect();
        let want: Vec<usize> = (0..8).filter(|r| r % 3 == i).collect();
        assert_eq!(idx, want, "shard {i}");
    }
    let merged = path("merged");
    let m = [
        "sweep", "merge", "--spec", &spec, &s0, &s1, &s2, "--out", &merged,
    ];
    let log = ok(spawn(&m, &[]), "merge");
    assert!(!log.contains("warning"), "{log}");
    // A merge without shard 2 says which runs it lacks; a directory that is no shard fails.
    let partial = path("partial");
    let m = [
        "sweep", "merge", "--spec", &spec, &s0, &s1, "--out", &partial,
    ];
    let log = ok(spawn(&m, &[]), "partial merge");
    assert!(
        log.contains("warning: 2 of the 8 runs of cluster are in no shard directory")
            && log.contains(": 2, 5"),
        "{log}"
    );
    let nowhere = path("nowhere");
    let m = [
        "sweep", "merge", "--spec", &spec, &s0, &nowhere, "--out", &partial,
    ];
    let out = finish(spawn(&m, &[]), "merge of a missing directory");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("nowhere/runs.csv: no such file"), "{err}");
    for f in [
        "runs.csv",
        "summary.csv",
        "ate_rmse_m_vs_estimator.svg",
        "ate_rmse_m_vs_noise_encoder_sigma_rpm.svg",
    ] {
        let a = std::fs::read(Path::new(&full).join(f)).expect("full");
        assert!(!a.is_empty(), "{f} empty");
        let b = std::fs::read(Path::new(&merged).join(f)).expect("merged");
        assert_eq!(a, b, "{f} differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shard_auto_without_a_scheduler_fails_naming_the_variables() {
    let dir = setup("errors");
    let spec = dir.join("spec.ron");
    let out = dir.join("never");
    let run = |env: &[(&str, &str)]| {
        let args = [
            Path::new("sweep"),
            &spec,
            Path::new("--out"),
            &out,
            Path::new("--shard"),
            Path::new("auto"),
        ];
        let o = finish(spawn(&args, env), "sweep --shard auto");
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (code, err) = run(&[]);
    assert_eq!(code, Some(2), "{err}");
    for v in [TWIN_SHARD_INDEX, SLURM_ID, K8S_INDEX] {
        assert!(err.contains(v), "{err}");
    }
    let (code, err) = run(&[(SLURM_ID, "7"), (SLURM_COUNT, "3")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("SLURM_ARRAY_TASK_ID=7") && err.contains("out of range"),
        "{err}"
    );
    let (code, err) = run(&[(K8S_INDEX, "0")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("TWIN_SHARD_COUNT is not"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "nothing written on a shard error");
    let _ = std::fs::remove_dir_all(&dir);
}
