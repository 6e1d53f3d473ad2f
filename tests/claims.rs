//! The README's sweep figures, tied to the code on every `cargo test`.
//!
//! Each figure the README quotes from a parameter study is a median in a committed
//! `scenarios/sweeps/results/<study>/summary.csv`, computed from the committed `runs.csv`. Two links
//! make those figures claims about the code of this commit and not about an old binary:
//! 1. **Rows reproduce.** A shard of each committed study is rerun now and its rows must equal the
//!    committed rows byte for byte (every metric to the nine digits written). Seeds vary fastest
//!    in a spec, so shard `0/len(seeds)` is every cell's first seed. The degeneracy study (45 runs)
//!    is rerun whole, and its summary with it.
//! 2. **The quotes are the summaries.** The medians the README prints are read from the
//!    committed summaries and compared to the digits printed, and each quote must still stand in
//!    the README.
//!
//! A change to the estimators that moves a row fails (1): rerun the study (the command is in
//! `scenarios/sweeps/results/README.md`), commit its rows and update the README's figures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use twin::sweep::{run_sweep, SweepSpec};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The committed rows of a study, by run index.
fn committed_rows(study: &str) -> BTreeMap<usize, String> {
    let path = root().join(format!("scenarios/sweeps/results/{study}/runs.csv"));
    let text = std::fs::read_to_string(&path).expect("committed runs.csv");
    text.lines()
        .skip(1)
        .map(|l| {
            let index = l.split(',').next().and_then(|f| f.parse().ok());
            (index.expect("run index"), l.to_string())
        })
        .collect()
}

/// Reruns shard `shard` of a committed study into a fresh directory and returns that directory.
fn rerun(study: &str, shard: (usize, usize)) -> PathBuf {
    let spec =
        SweepSpec::load(&root().join(format!("scenarios/sweeps/{study}.ron"))).expect("spec");
    let out = std::env::temp_dir().join(format!(
        "vslam-twin-claims-{study}-{}-{}",
        shard.0,
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    run_sweep(&spec, &out, 2, shard, false).expect("sweep runs");
    out
}

/// Asserts the rows of a rerun equal the committed rows of the same runs, and returns how many.
fn assert_rows_reproduce(study: &str, out: &Path) -> usize {
    let committed = committed_rows(study);
    let text = std::fs::read_to_string(out.join("runs.csv")).expect("rerun runs.csv");
    let mut n = 0;
    for line in text.lines().skip(1) {
        let index: usize = line
            .split(',')
            .next()
            .and_then(|f| f.parse().ok())
            .expect("index");
        assert_eq!(
            Some(line),
            committed.get(&index).map(String::as_str),
            "{study}: run {index} differs from the committed row"
        );
        n += 1;
    }
    n
}

/// One median of a committed summary: the row whose axis columns hold `cell`, column
/// `<metric>_median`.
fn median(study: &str, cell: &[(&str, &str)], metric: &str) -> f64 {
    let path = root().join(format!("scenarios/sweeps/results/{study}/summary.csv"));
    let text = std::fs::read_to_string(&path).expect("summary.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{study}: no column {name}"))
    };
    let m = col(&format!("{metric}_median"));
    let keys: Vec<(usize, &str)> = cell.iter().map(|(a, v)| (col(a), *v)).collect();
    let rows: Vec<Vec<&str>> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| keys.iter().all(|&(c, v)| f[c] == v))
        .collect();
    assert_eq!(rows.len(), 1, "{study}: {cell:?} names {} rows", rows.len());
    rows[0][m].parse().expect("number")
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).expect("README.md")
}

/// Asserts a median printed with `digits` decimals (scaled by `scale`) reads `printed`, and that
/// the README still holds `quote`.
fn assert_quote(v: f64, scale: f64, digits: usize, printed: &str, quote: &str, readme: &str) {
    assert_eq!(
        format!("{:.*}", digits, v * scale),
        printed,
        "the committed median {v} does not read {printed}"
    );
    assert!(
        readme.contains(quote),
        "the README no longer says {quote:?}"
    );
}

#[test]
fn degeneracy_study_reproduces_and_matches_the_readme() {
    let out = rerun("degeneracy", (0, 1));
    assert_eq!(assert_rows_reproduce("degeneracy", &out), 45);
    let committed = root().join("scenarios/sweeps/results/degeneracy/summary.csv");
    assert_eq!(
        std::fs::read_to_string(out.join("summary.csv")).expect("summary"),
        std::fs::read_to_string(committed).expect("committed summary"),
        "degeneracy: summary differs"
    );
    let text = readme();
    let rot = |fraction: &str, solver: &str| {
        median(
            "degeneracy",
            &[
                ("world.nonplanar_fraction", fraction),
                ("slam.frontend.two_view.solver", solver),
            ],
            "vo_rot_err_deg",
        )
    };
    let q = "median 0.43° per keyframe pair, against\n0.31° for the 5-point E and 0.24° for GRIC";
    assert_quote(rot("0.0", "EightPointF"), 1.0, 2, "0.43", q, &text);
    assert_quote(rot("0.0", "FivePointE"), 1.0, 2, "0.31", q, &text);
    assert_quote(rot("0.0", "Gric"), 1.0, 2, "0.24", q, &text);
    let q = "to 0.10° (5-point 0.08°, GRIC 0.09°)";
    assert_quote(rot("1.0", "EightPointF"), 1.0, 2, "0.10", q, &text);
    assert_quote(rot("1.0", "FivePointE"), 1.0, 2, "0.08", q, &text);
    assert_quote(rot("1.0", "Gric"), 1.0, 2, "0.09", q, &text);
}

#[test]
fn encoder_noise_study_reproduces_and_matches_the_readme() {
    // 27 runs, 9 simulations (seed 1 of every σ).
    let out = rerun("encoder_noise", (0, 5));
    assert_eq!(assert_rows_reproduce("encoder_noise", &out), 27);
    let text = readme();
    // The README's table: σ | odometry | fused | loop closed | loop / fused.
    for line in text
        .lines()
        .filter(|l| l.starts_with("| ") && l.ends_with("× |"))
    {
        let f: Vec<&str> = line.split('|').map(str::trim).collect();
        let Ok(sigma) = f[1].parse::<f64>() else {
            continue;
        };
        let sigma = format!("{sigma:.1}");
        let mut cm = Vec::new();
        for (col, est) in [(2, "odometry"), (3, "fused"), (4, "loop_closed")] {
            let v = median(
                "encoder_noise",
                &[("noise.encoder_sigma_rpm", &sigma), ("estimator", est)],
                "ate_rmse_m",
            );
            assert_quote(v, 100.0, 2, f[col].trim_end_matches(" cm"), line, &text);
            cm.push(v);
        }
        assert_eq!(format!("{:.2}×", cm[2] / cm[1]), f[5], "{line}");
    }
    assert!(text.contains("| 4.0 | 10.05 cm | 2.46 cm | 2.28 cm | 0.93× |"));
}

#[test]
fn stride_study_reproduces_and_matches_the_readme() {
    // 18 runs, 3 simulations (seed 1 of every image-noise σ).
    let out = rerun("stride", (0, 3));
    assert_eq!(assert_rows_reproduce("stride", &out), 18);
    let text = readme();
    let cell = |stride: &str, noise: &str, metric: &str| {
        median(
            "stride",
            &[("slam.stride", stride), ("camera.pixel_noise_sigma", noise)],
            metric,
        )
    };
    let q = "0.95 cm at stride 1 (556\nkeyframes), 1.00 cm at the thesis's stride 10 and 0.71 cm at stride 20";
    assert_quote(cell("1", "0.0", "ate_rmse_m"), 100.0, 2, "0.95", q, &text);
    assert_quote(cell("10", "0.0", "ate_rmse_m"), 100.0, 2, "1.00", q, &text);
    assert_quote(cell("20", "0.0", "ate_rmse_m"), 100.0, 2, "0.71", q, &text);
    let q = "(0.009° at stride 1, 0.046° at 10, 0.077° at 20)";
    assert_quote(
        cell("1", "0.0", "vo_rot_err_deg"),
        1.0,
        3,
        "0.009",
        q,
        &text,
    );
    assert_quote(
        cell("10", "0.0", "vo_rot_err_deg"),
        1.0,
        3,
        "0.046",
        q,
        &text,
    );
    assert_quote(
        cell("20", "0.0", "vo_rot_err_deg"),
        1.0,
        3,
        "0.077",
        q,
        &text,
    );
    let q = "(stride 10: 1.00 / 0.90 / 0.76 cm for σ 0 / 2 / 5)";
    assert_quote(cell("10", "2.0", "ate_rmse_m"), 100.0, 2, "0.90", q, &text);
    assert_quote(cell("10", "5.0", "ate_rmse_m"), 100.0, 2, "0.76", q, &text);
}

#[test]
fn miscalibration_study_reproduces_and_matches_the_readme() {
    // 15 runs, 1 simulation (seed 1).
    let out = rerun("miscalibration", (0, 3));
    assert_eq!(assert_rows_reproduce("miscalibration", &out), 15);
    let text = readme();
    let cell = |fx: &str, k2: &str, metric: &str| {
        median(
            "miscalibration",
            &[
                ("calibration_error.fx_rel", fx),
                ("calibration_error.k2", k2),
            ],
            metric,
        )
    };
    let q = "VO ATE 2.46 cm and fused ATE 1.00 cm";
    assert_quote(
        cell("0.0", "0.0", "ate_rmse_vo_m"),
        100.0,
        2,
        "2.46",
        q,
        &text,
    );
    assert_quote(cell("0.0", "0.0", "ate_rmse_m"), 100.0, 2, "1.00", q, &text);
    let q = "fx error of ±2 % already costs 3.99–4.16 cm fused (4.83–4.85 cm VO)";
    assert_quote(
        cell("-0.02", "0.0", "ate_rmse_m"),
        100.0,
        2,
        "3.99",
        q,
        &text,
    );
    assert_quote(
        cell("0.02", "0.0", "ate_rmse_m"),
        100.0,
        2,
        "4.16",
        q,
        &text,
    );
    assert_quote(
        cell("0.02", "0.0", "ate_rmse_vo_m"),
        100.0,
        2,
        "4.83",
        q,
        &text,
    );
    assert_quote(
        cell("-0.02", "0.0", "ate_rmse_vo_m"),
        100.0,
        2,
        "4.85",
        q,
        &text,
    );
    let q = "e.g. 9.94 cm at fx −5 %, k2 −0.4";
    assert_quote(
        cell("-0.05", "-0.4", "ate_rmse_m"),
        100.0,
        2,
        "9.94",
        q,
        &text,
    );
    let q = "At the true fx: VO 22.0 / 18.8 cm";
    assert_quote(
        cell("0.0", "-0.4", "ate_rmse_vo_m"),
        100.0,
        1,
        "22.0",
        q,
        &text,
    );
    assert_quote(
        cell("0.0", "0.4", "ate_rmse_vo_m"),
        100.0,
        1,
        "18.8",
        q,
        &text,
    );
}

/// The README's first command, `twin run` on the embedded default, prints what the README shows,
/// line for line except the wall-clock timing line.
#[test]
fn the_readme_main_run_prints_what_the_readme_shows() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .arg("run")
        .output()
        .expect("twin runs");
    assert!(out.status.success(), "twin run failed");
    let printed = String::from_utf8(out.stdout).expect("utf-8");
    let text = readme();
    let start = text
        .find("\nscenario thesis_square  seed 1")
        .expect("the README shows the run's output");
    let shown: Vec<&str> = text[start + 1..]
        .lines()
        .take_while(|l| !l.starts_with("```"))
        .collect();
    let untimed = |l: &str| !l.trim_start().starts_with("time per frame");
    let shown: Vec<&str> = shown.into_iter().filter(|l| untimed(l)).collect();
    let printed: Vec<&str> = printed.lines().filter(|l| untimed(l)).collect();
    assert!(shown.len() >= 10, "{shown:?}");
    assert_eq!(printed, shown, "the README's run output is stale");
}

#[test]
fn thesis_real_loops_study_reproduces_and_matches_the_readme() {
    // 3 runs, 1 simulation (seed 1 of every estimator).
    let out = rerun("thesis_real_loops", (0, 10));
    assert_eq!(assert_rows_reproduce("thesis_real_loops", &out), 3);
    let text = readme();
    let m = |est: &str, metric: &str| median("thesis_real_loops", &[("estimator", est)], metric);
    let row = |est: &str| {
        (
            format!("{:.2} cm", 100.0 * m(est, "ate_rmse_m")),
            format!("{:.2} cm", 100.0 * m(est, "corner_rmse_m")),
        )
    };
    let (fa, fc) = row("fused");
    let (la, lc) = row("loop_closed");
    let (ta, tc) = row("thesis");
    let tv = format!("{:.2} cm", 100.0 * m("thesis", "ate_rmse_vo_m"));
    let ratio = |a: f64, b: f64| format!("{:.2}×", a / b);
    for line in [
        format!("| default (fused), no loops | {fa} | {fc} | |"),
        format!(
            "| default (fused), loops on | {la} ({}) | {lc} ({}) | ≤ 0.6×: ATE **missed**, corner RMSE met |",
            ratio(m("loop_closed", "ate_rmse_m"), m("fused", "ate_rmse_m")),
            ratio(
                m("loop_closed", "corner_rmse_m"),
                m("fused", "corner_rmse_m")
            )
        ),
        format!("| thesis pipeline, VO (before its loop closing) | {tv} | {tc} | |"),
        format!(
            "| thesis pipeline, after loop closing | {ta} ({}) | {tc} | ≤ 0.5×: **missed** |",
            ratio(m("thesis", "ate_rmse_m"), m("thesis", "ate_rmse_vo_m"))
        ),
    ] {
        assert!(text.contains(&line), "the README's row is not {line:?}");
    }
}
