//! Physics benchmarks: one Rapier step of the robot with its slip model (goal ≤ 20 µs), and a
//! whole thesis_square simulation without rendering.

use std::path::Path;

use sim::scenario::Scenario;
use sim::simulation::Simulation;

fn main() {
    divan::main();
}

fn square() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/thesis_square.ron");
    match Scenario::from_path(&p) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// One physics step (motion script, PID, motors, encoders, slip impulses, Rapier step) while
/// driving the thesis square.
#[divan::bench]
fn physics_step(bencher: divan::Bencher) {
    let sc = square();
    let mut sim = match Simulation::new(&sc) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    for _ in 0..400 {
        sim.step();
    }
    bencher.bench_local(|| sim.step());
}

/// The whole thesis square (≈ 56 s of simulated time at 200 Hz) without rendering.
#[divan::bench(sample_count = 10)]
fn thesis_square_full(bencher: divan::Bencher) {
    let sc = square();
    bencher.bench(|| {
        let mut sim = match Simulation::new(&sc) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let mut frames = 0u64;
        while let Some(f) = sim.advance_frame() {
            frames += divan::black_box(f).index.min(1);
        }
        frames
    });
}
