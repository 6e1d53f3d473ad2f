//! End-to-end benchmark of the runner issue: the whole thesis_square run (physics, rendering and
//! SLAM, online), plus the SLAM alone per keyframe. Goal: whole run < 2 s; SLAM ≤ 10 ms per
//! processed 640×480 frame. Beside it, navigate_square (the same square by `Navigate` on the
//! fused estimate fed back each frame): goal ≤ 1.1× the open-loop run per frame.

use std::path::Path;

use twin::runner::{run_vslam, RunOptions};

fn main() {
    divan::main();
}

fn scenario() -> sim::spec::scenario::Scenario {
    named("thesis_square.ron")
}

fn named(name: &str) -> sim::spec::scenario::Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    sim::spec::scenario::Scenario::from_path(&path).expect("scenario")
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn thesis_square_whole_run(bencher: divan::Bencher) {
    bencher.with_inputs(scenario).bench_values(|s| {
        let rec = run_vslam(s, &RunOptions::default()).expect("run");
        let frames = rec.t_s.len().max(1) as f64;
        let keyframes = rec.keyframe.iter().filter(|&&k| k).count().max(1) as f64;
        eprintln!(
            "frames {frames}: sim {:.3} ms/frame, slam {:.3} ms/frame, {:.3} ms/keyframe",
            rec.sim_seconds * 1e3 / frames,
            rec.slam_seconds * 1e3 / frames,
            rec.slam_seconds * 1e3 / keyframes
        );
        rec
    });
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn navigate_square_whole_run(bencher: divan::Bencher) {
    bencher
        .with_inputs(|| named("navigate_square.ron"))
        .bench_values(|s| {
            let rec = run_vslam(s, &RunOptions::default()).expect("run");
            let frames = rec.t_s.len().max(1) as f64;
            eprintln!(
                "navigate frames {frames}: sim {:.3} ms/frame, slam {:.3} ms/frame",
                rec.sim_seconds * 1e3 / frames,
                rec.slam_seconds * 1e3 / frames
            );
            rec
        });
}
