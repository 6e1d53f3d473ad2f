//! Physics benchmarks: one Rapier step of the robot with its slip model (goal ≤ 20 µs), and a
//! whole thesis_square simulation without rendering, beside the same square driven by
//! `Navigate` (navigate_square on the robot's odometry: planner, controller and per-goal truth;
//! goal ≤ 1.1× the open-loop run per simulated second).

use std::path::Path;

use sim::simulation::Simulation;
use sim::spec::scenario::Scenario;

fn main() {
    divan::main();
}

fn load(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    match Scenario::from_path(&p) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn square() -> Scenario {
    load("thesis_square.ron")
}

/// navigate_square steering on the robot's own tick dead reckoning (no SLAM in sim).
fn navigate_square() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/navigate_square.ron");
    let text = match std::fs::read_to_string(&p) {
        Ok(t) => t.replace("on: Slam", "on: Ticks"),
        Err(e) => panic!("{e}"),
    };
    match Scenario::from_str(&text, "navigate_square", Path::new(".")) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn simulate(sc: &Scenario) -> f64 {
    let mut sim = match Simulation::new(sc) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    while let Some(f) = sim.advance_frame() {
        divan::black_box(f);
    }
    sim.time_s()
}

/// The same square by `Navigate` (8 goals on its corners and edge midpoints), no rendering.
#[divan::bench(sample_count = 10)]
fn navigate_square_full(bencher: divan::Bencher) {
    let sc = navigate_square();
    eprintln!("navigate_square: {:.2} s simulated", simulate(&sc));
    bencher.bench(|| simulate(&sc));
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
    eprintln!("thesis_square: {:.2} s simulated", simulate(&sc));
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
