//! (4) Determinism: same scenario + seed ⇒ identical encoder and truth sequences; another seed
//! changes the encoder readings; pixel noise settings and draws never alter encoder draws.

mod common;

use rand::Rng;
use sim::scenario::Scenario;
use sim::sim::{FrameTick, Simulation};

fn run(sc: &Scenario) -> Vec<FrameTick> {
    let mut sim = Simulation::new(sc).expect("sim");
    let mut frames = Vec::new();
    while let Some(f) = sim.advance_frame() {
        frames.push(f);
    }
    frames
}

fn square() -> Scenario {
    Scenario::from_path(&common::scenarios_dir().join("thesis_square.ron"))
        .expect("thesis_square loads")
}

#[test]
fn same_seed_same_everything_other_seed_other_encoders() {
    let sc = square();
    let a = run(&sc);
    let b = run(&sc);
    assert!(a.len() > 500, "{} frames", a.len());
    assert_eq!(a, b, "bit-identical frames, truth and encoder readings");
    let mut other = sc.clone();
    other.seed += 1;
    let c = run(&other);
    let enc = |f: &[FrameTick]| {
        f.iter()
            .flat_map(|t| t.encoders.iter().map(|e| e.left_rpm))
            .take(100)
            .collect::<Vec<_>>()
    };
    let (ea, ec) = (enc(&a), enc(&c));
    assert_eq!(ea.len(), 100);
    assert!(
        ea.iter().zip(&ec).filter(|(x, y)| x != y).count() > 90,
        "different seed, different encoder noise"
    );
    // The closed square: the robot ends near its start (the thesis reports a few cm of error).
    let last = &a[a.len() - 1].truth;
    eprintln!(
        "thesis square: {} frames, end pose ({:.4}, {:.4}, {:.2} deg)",
        a.len(),
        last.x_m,
        last.y_m,
        last.theta_rad.to_degrees()
    );
    assert!(last.x_m.hypot(last.y_m) < 0.15, "end {:?}", last);
}

#[test]
fn pixel_noise_never_changes_encoder_draws() {
    let sc = square();
    let mut noisy = sc.clone();
    noisy.camera.pixel_noise_sigma = 7.5;
    noisy.camera.vignetting = 0.3;
    let a = run(&sc);
    let b = run(&noisy);
    assert_eq!(a, b);
    // Drawing from the pixel streams does not move the encoder stream.
    let mut enc1 = sim::rng::stream(sc.seed, "encoder.left");
    let first: Vec<u64> = (0..8).map(|_| enc1.next_u64()).collect();
    let mut pix = sim::rng::frame_stream(sc.seed, "pixel", 3);
    let _burn: Vec<u64> = (0..1000).map(|_| pix.next_u64()).collect();
    let mut enc2 = sim::rng::stream(sc.seed, "encoder.left");
    let again: Vec<u64> = (0..8).map(|_| enc2.next_u64()).collect();
    assert_eq!(first, again);
    assert_ne!(first[0], sim::rng::stream(sc.seed, "pixel").next_u64());
}
