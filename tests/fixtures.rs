//! The committed same-data fixtures of `slam/benches/data/` (read by `cargo bench -p slam --bench
//! same_data` and by `tools/scripts/opencv_same_data.py`) are what the documented commands of
//! their README write today, byte for byte: the cross-checked matches of stereo_square frames 0
//! and 10 (`twin match --save-matches`) and the rectified pair of frame 0 (`twin stereo`). A
//! change to the renderer, the front-end or the rectification that moves them fails here, so the
//! OpenCV comparison never runs on stale inputs.

#[path = "cli_common/mod.rs"]
mod cli_common;

use std::path::{Path, PathBuf};
use std::time::Duration;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(root().join("slam/benches/data").join(name)).expect("committed fixture")
}

fn twin(args: &[&str]) {
    let (code, _, err) = cli_common::run_twin(args, Duration::from_secs(300));
    assert_eq!(code, 0, "twin {args:?}: {err}");
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn the_match_fixture_is_what_twin_match_writes() {
    let dir = std::env::temp_dir().join(format!("twin-fixture-match-{}", std::process::id()));
    let scenario = root().join("scenarios/stereo_square.ron");
    twin(&[
        "render",
        s(&scenario),
        "--frames",
        "0..11",
        "--out",
        s(&dir),
    ]);
    let out = dir.join("matches.txt");
    let (a, b) = (dir.join("rgb/000000.png"), dir.join("rgb/000010.png"));
    twin(&[
        "match",
        s(&a),
        s(&b),
        "--threshold",
        "10",
        "--max",
        "6000",
        "--save-matches",
        s(&out),
    ]);
    let text = std::fs::read_to_string(&out).expect("written");
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("match ")).collect();
    assert_eq!(lines.len(), 2170, "the fixture holds 2,170 matches");
    // Each line: 8 numbers that parse back exactly (the shortest round-trip form).
    for l in &lines {
        let v: Vec<f64> = l[6..]
            .split(' ')
            .map(|x| x.parse().expect("number"))
            .collect();
        assert_eq!(v.len(), 8);
        assert!(v[..4].iter().all(|p| (0.0..640.0).contains(p)));
    }
    // The header names the temporary images, so compare from the calibration line on.
    let body = |t: &[u8]| {
        let t = String::from_utf8_lossy(t).to_string();
        t[t.find("calibration ").expect("calibration line")..].to_string()
    };
    assert!(
        body(text.as_bytes()) == body(&fixture("matches_stereo_square_f0_f10.txt")),
        "slam/benches/data/matches_stereo_square_f0_f10.txt is stale: regenerate it (its README)"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_rectified_pair_is_what_twin_stereo_writes() {
    let dir = std::env::temp_dir().join(format!("twin-fixture-stereo-{}", std::process::id()));
    let scenario = root().join("scenarios/stereo_square.ron");
    twin(&["stereo", s(&scenario), "--frame", "0", "--out", s(&dir)]);
    for (written, committed) in [
        ("left_rect.png", "stereo_square_f0_left_rect.png"),
        ("right_rect.png", "stereo_square_f0_right_rect.png"),
    ] {
        let got = std::fs::read(dir.join(written)).expect("written");
        assert!(
            got == fixture(committed),
            "slam/benches/data/{committed} is stale: regenerate it (its README)"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
