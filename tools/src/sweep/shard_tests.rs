//! `--shard I/N` and `--shard auto` for each provider, and every error naming its variable.

use super::*;

fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
    move |k| {
        vars.iter()
            .find(|(n, _)| *n == k)
            .map(|(_, v)| v.to_string())
    }
}

fn auto(vars: &[(&str, &str)]) -> Result<Shard, ShardError> {
    Shard::parse_with("auto", env(vars))
}

fn pair(vars: &[(&str, &str)]) -> (usize, usize, ShardSource) {
    let s = auto(vars).expect("shard");
    (s.index, s.count, s.source)
}

#[test]
fn explicit_i_of_n() {
    let s = Shard::parse_with(" 2 / 5 ", env(&[])).expect("2/5");
    assert_eq!((s.index, s.count, s.source), (2, 5, ShardSource::Explicit));
    assert_eq!(s.pair(), (2, 5));
    assert_eq!(s.to_string(), "shard 2/5 (--shard)");
    // `I/N` ignores the environment.
    let s = Shard::parse_with("0/1", env(&[(SLURM_ID, "3")])).expect("0/1");
    assert_eq!(s.pair(), (0, 1));
}

#[test]
fn explicit_errors() {
    let e = |a: &str| Shard::parse_with(a, env(&[])).expect_err(a).to_string();
    assert_eq!(e("3"), r#"--shard "3": expected I/N (e.g. 0/4) or auto"#);
    assert_eq!(
        e("x/4"),
        r#"--shard "x/4": I "x" is not a non-negative integer"#
    );
    assert_eq!(
        e("1/-4"),
        r#"--shard "1/-4": N "-4" is not a non-negative integer"#
    );
    assert!(
        e("4/4").contains("shard 4 of 4 is out of range"),
        "{}",
        e("4/4")
    );
    assert!(e("0/0").contains("--shard 0/0: shard 0 of 0 is out of range"));
}

#[test]
fn twin_variables_github_matrix() {
    let v = [(TWIN_SHARD_INDEX, "1"), (TWIN_SHARD_COUNT, "3")];
    assert_eq!(pair(&v), (1, 3, ShardSource::TwinEnv));
    // The explicit variables win over a scheduler's.
    let v = [
        (TWIN_SHARD_INDEX, "0"),
        (TWIN_SHARD_COUNT, "2"),
        (SLURM_ID, "5"),
        (SLURM_COUNT, "8"),
        (K8S_INDEX, "7"),
    ];
    assert_eq!(pair(&v), (0, 2, ShardSource::TwinEnv));
}

#[test]
fn slurm_array() {
    let v = [(SLURM_ID, "2"), (SLURM_COUNT, "4"), (SLURM_MIN, "0")];
    assert_eq!(pair(&v), (2, 4, ShardSource::Slurm));
    // --array=1-4: ids 1..=4 are shards 0..=3.
    let v = [(SLURM_ID, "4"), (SLURM_COUNT, "4"), (SLURM_MIN, "1")];
    assert_eq!(pair(&v), (3, 4, ShardSource::Slurm));
    // --array=10-40:10 → ids 10, 20, 30, 40.
    let v = [
        (SLURM_ID, "30"),
        (SLURM_COUNT, "4"),
        (SLURM_MIN, "10"),
        (SLURM_STEP, "10"),
    ];
    assert_eq!(pair(&v), (2, 4, ShardSource::Slurm));
    // Slurm wins over Kubernetes.
    let v = [(SLURM_ID, "0"), (SLURM_COUNT, "2"), (K8S_INDEX, "1")];
    assert_eq!(pair(&v), (0, 2, ShardSource::Slurm));
}

#[test]
fn slurm_errors() {
    let e = |v: &[(&str, &str)]| auto(v).expect_err("error").to_string();
    assert_eq!(
        e(&[(SLURM_ID, "1")]),
        "--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not \
         (submit with sbatch --array)"
    );
    assert_eq!(
        e(&[(SLURM_ID, "one"), (SLURM_COUNT, "4")]),
        r#"--shard auto: SLURM_ARRAY_TASK_ID="one" is not a non-negative integer"#
    );
    assert_eq!(
        e(&[(SLURM_ID, "1"), (SLURM_COUNT, "")]),
        r#"--shard auto: SLURM_ARRAY_TASK_COUNT="" is not a non-negative integer"#
    );
    assert_eq!(
        e(&[(SLURM_ID, "1"), (SLURM_COUNT, "4"), (SLURM_MIN, "-1")]),
        r#"--shard auto: SLURM_ARRAY_TASK_MIN="-1" is not a non-negative integer"#
    );
    // An id past the count: --array=0-7 but a count of 4.
    let out = e(&[(SLURM_ID, "5"), (SLURM_COUNT, "4")]);
    assert!(out.contains("SLURM_ARRAY_TASK_ID=5"), "{out}");
    assert!(out.contains("shard 5 of 4 is out of range"), "{out}");
    // An id below MIN.
    let out = e(&[(SLURM_ID, "0"), (SLURM_COUNT, "4"), (SLURM_MIN, "1")]);
    assert!(out.contains("shard -1 of 4 is out of range"), "{out}");
    // An id list: 4 is not 1 + k·2.
    let out = e(&[
        (SLURM_ID, "4"),
        (SLURM_COUNT, "3"),
        (SLURM_MIN, "1"),
        (SLURM_STEP, "2"),
    ]);
    assert!(
        out.starts_with("--shard auto: SLURM_ARRAY_TASK_ID=4 is not SLURM_ARRAY_TASK_MIN 1 plus"),
        "{out}"
    );
}

#[test]
fn kubernetes_indexed_job() {
    let v = [(K8S_INDEX, "3"), (TWIN_SHARD_COUNT, "4")];
    assert_eq!(pair(&v), (3, 4, ShardSource::Kubernetes));
    let e = |v: &[(&str, &str)]| auto(v).expect_err("error").to_string();
    assert_eq!(
        e(&[(K8S_INDEX, "3")]),
        "--shard auto: JOB_COMPLETION_INDEX is set but TWIN_SHARD_COUNT is not \
         (set it in the Job's env to spec.completions)"
    );
    let out = e(&[(K8S_INDEX, "4"), (TWIN_SHARD_COUNT, "4")]);
    assert!(
        out.starts_with("--shard auto (JOB_COMPLETION_INDEX=4, TWIN_SHARD_COUNT=4): shard 4 of 4"),
        "{out}"
    );
    assert!(e(&[(K8S_INDEX, "0"), (TWIN_SHARD_COUNT, "0")]).contains("shard 0 of 0"));
}

#[test]
fn twin_variable_errors() {
    let e = |v: &[(&str, &str)]| auto(v).expect_err("error").to_string();
    assert!(e(&[(TWIN_SHARD_INDEX, "0")])
        .starts_with("--shard auto: TWIN_SHARD_INDEX is set but TWIN_SHARD_COUNT is not"));
    assert_eq!(
        e(&[(TWIN_SHARD_INDEX, "1.5"), (TWIN_SHARD_COUNT, "3")]),
        r#"--shard auto: TWIN_SHARD_INDEX="1.5" is not a non-negative integer"#
    );
    assert!(e(&[(TWIN_SHARD_INDEX, "99999999999999999999999")]).contains("is not a non-negative"));
    // A count alone names no shard.
    assert_eq!(
        auto(&[(TWIN_SHARD_COUNT, "3")]),
        Err(ShardError::NoEnvironment)
    );
    let none = e(&[]);
    for v in [TWIN_SHARD_INDEX, SLURM_ID, K8S_INDEX] {
        assert!(none.contains(v), "{none}");
    }
}
