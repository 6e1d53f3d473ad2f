//! Issue #17 item 5: `twin run --check` both ways through the binary (a passing gate exits 0, a
//! failing one exits 1), the gate logic bound by bound (a Range needs both ends: `&&`, not `||`),
//! and every scenario's `gates:` section evaluated on its own run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
#[path = "cli_common/mod.rs"]
mod cli_common;
use std::time::Duration;

use sim::spec::scenario::{GateBound, Scenario};
use twin::runner::report::{check_gates, report};
use twin::runner::{run_vslam, RunOptions};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The thesis square driven for 0.4 m only, with `gates` as its gates section.
fn short_square(gates: &str) -> String {
    let text = std::fs::read_to_string(root().join("scenarios/thesis_square.ron")).expect("read");
    let text = twin::scenario::replace_motion(&text, "[Straight(metres: 0.4, rpm: 20.0)]")
        .expect("motion");
    let start = text.find("gates: {").expect("gates");
    let end = start + text[start..].find('}').expect("end of gates") + 1;
    format!("{}gates: {{ {gates} }}{}", &text[..start], &text[end..])
}

fn write_scenario(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vslam-twin-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    // PNG-free scenario: the base directory does not matter.
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// Runs the binary with a 120 s watchdog; returns (exit code, stdout).
fn twin(args: &[&str]) -> (i32, String) {
    let (code, out, err) = cli_common::run_twin(args, Duration::from_secs(120));
    eprintln!("{err}");
    (code, out)
}

#[test]
fn check_exits_0_when_every_gate_passes_and_1_when_one_fails() {
    let pass = write_scenario(
        "pass.ron",
        &short_square(
            r#""frames_lost": Max(5), "ate_rmse_odometry_m": Max(0.5), "frames": Range(10.0, 1000.0)"#,
        ),
    );
    let (code, out) = twin(&["run", pass.to_str().expect("utf-8"), "--check", "--json"]);
    assert_eq!(code, 0, "all gates pass: {out}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    let gates = v["gates"].as_array().expect("gates array");
    assert_eq!(gates.len(), 3, "one verdict per gate: {out}");
    assert!(gates.iter().all(|g| g["pass"] == true), "{out}");

    // Each failing gate alone must fail the run; the Range fails on its lower end only (the
    // value is under both ends), which `||` would let through.
    for failing in [
        r#""ate_rmse_odometry_m": Max(0.0)"#,
        r#""frames": Min(100000.0)"#,
        r#""frames": Range(100000.0, 200000.0)"#,
        r#""no_such_metric": Max(1.0)"#,
    ] {
        let p = write_scenario(
            "fail.ron",
            &short_square(&format!(r#""frames_lost": Max(5), {failing}"#)),
        );
        let (code, out) = twin(&["run", p.to_str().expect("utf-8"), "--check", "--json"]);
        assert_eq!(code, 1, "{failing} must fail the check: {out}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
        let gates = v["gates"].as_array().expect("gates");
        assert_eq!(gates.len(), 2, "{out}");
        assert_eq!(
            gates.iter().filter(|g| g["pass"] == false).count(),
            1,
            "{out}"
        );
    }
    // The table form says FAIL and exits 1 as well; without --check the same run exits 0.
    let p = write_scenario(
        "fail.ron",
        &short_square(r#""ate_rmse_odometry_m": Max(0.0)"#),
    );
    let (code, out) = twin(&["run", p.to_str().expect("utf-8"), "--check"]);
    assert_eq!(code, 1);
    assert!(out.contains("FAIL"), "{out}");
    let (code, _) = twin(&["run", p.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "gates are only checked with --check");
    let _ = std::fs::remove_dir_all(pass.parent().expect("dir"));
}

#[test]
fn gate_bounds_are_checked_at_both_ends() {
    let text = short_square(r#""frames_lost": Max(5)"#);
    let s = Scenario::from_str(&text, "short.ron", &root().join("scenarios")).expect("loads");
    let rep = report(&run_vslam(s, &RunOptions::default()).expect("run"), 10);
    let v = rep.frames as f64;
    let verdict = |b: GateBound| {
        let g = BTreeMap::from([("frames".to_string(), b)]);
        let r = check_gates(&rep, &g);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].value, v);
        r[0].pass
    };
    assert!(verdict(GateBound::Max(v)) && !verdict(GateBound::Max(v - 1.0)));
    assert!(verdict(GateBound::Min(v)) && !verdict(GateBound::Min(v + 1.0)));
    assert!(verdict(GateBound::Range(v - 1.0, v + 1.0)));
    assert!(
        !verdict(GateBound::Range(v + 1.0, v + 2.0)),
        "below the range"
    );
    assert!(
        !verdict(GateBound::Range(v - 2.0, v - 1.0)),
        "above the range"
    );
    // A metric that is not a number fails, with the reason.
    let g = BTreeMap::from([("nope".to_string(), GateBound::Max(1.0))]);
    let r = check_gates(&rep, &g);
    assert!(!r[0].pass);
    assert!(r[0].reason.as_deref().is_some_and(|w| w.contains("nope")));
}

/// Every scenario file's `gates:` section holds on its own run (the scenario's seed).
#[test]
fn every_scenario_gates_section_holds() {
    let mut checked = Vec::new();
    let files = cli_common::scenario_files();
    for p in files {
        let text = std::fs::read_to_string(&p).expect("read");
        if text.contains("CalibrationScene(") {
            continue;
        }
        let s = Scenario::from_path(&p).unwrap_or_else(|e| panic!("{e}"));
        if s.gates.is_empty() {
            continue;
        }
        let gates = s.gates.clone();
        let rep = report(&run_vslam(s, &RunOptions::default()).expect("run"), 10);
        let verdicts = check_gates(&rep, &gates);
        assert_eq!(verdicts.len(), gates.len());
        for g in &verdicts {
            eprintln!(
                "{}: {} = {} ({}) {}",
                p.display(),
                g.metric,
                g.value,
                g.bound,
                if g.pass { "pass" } else { "FAIL" }
            );
            assert!(g.pass, "{}: gate {} failed", p.display(), g.metric);
        }
        checked.push(p.file_name().expect("name").to_string_lossy().to_string());
    }
    for must in ["thesis_square.ron", "stereo_square.ron"] {
        assert!(checked.iter().any(|c| c == must), "{must} not checked");
    }
}
