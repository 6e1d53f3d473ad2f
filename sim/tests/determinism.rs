//! (4) Determinism: same scenario + seed ⇒ identical encoder and truth sequences; another seed
//! changes the encoder readings; pixel noise settings and draws never alter encoder draws. The
//! pixel-noise tests render frames between the physics steps (so the draws really interleave)
//! and check that the noise was drawn at all, so that they can fail.

mod common;

use rand::Rng;
use sim::camera_model::camera_pose_in_world;
use sim::render::Renderer;
use sim::simulation::{FrameTick, Simulation};
use sim::spec::scenario::Scenario;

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

/// Renders every 10th frame of a run (drawing from the pixel-noise streams between physics
/// steps) and returns the ticks and the images.
fn run_rendered(sc: &Scenario) -> (Vec<FrameTick>, Vec<Vec<u8>>) {
    let renderer = Renderer::new(&sc.world, &sc.camera, &sc.base_dir, sc.seed).expect("renderer");
    let mut sim = Simulation::new(sc).expect("sim");
    let (mut frames, mut images) = (Vec::new(), Vec::new());
    while let Some(f) = sim.advance_frame() {
        if f.index % 10 == 0 {
            let t = &f.truth;
            let pose = camera_pose_in_world(t.x_m, t.y_m, t.theta_rad, &sc.camera.mount);
            images.push(renderer.render(&pose, f.index).gray);
        }
        frames.push(f);
    }
    (frames, images)
}

/// The square shortened to its first straight and turn (6 s), so that rendering stays cheap.
fn short_square() -> Scenario {
    let mut sc = square();
    sc.motion = vec![
        sim::spec::motion::MotionStep::Straight {
            metres: 0.5,
            rpm: 20.0,
        },
        sim::spec::motion::MotionStep::Turn {
            degrees: 90.0,
            rpm: 20.0,
        },
    ];
    sc
}

#[test]
fn pixel_noise_never_changes_encoder_draws() {
    let sc = short_square();
    let mut noisy = sc.clone();
    noisy.camera.pixel_noise_sigma = 7.5;
    noisy.camera.vignetting = 0.3;
    // Physics alone, then physics with noisy frames rendered in between: the pixel streams are
    // drawn from between the physics steps, and the encoder readings must not move.
    let plain = run(&sc);
    let (ticks, noisy_images) = run_rendered(&noisy);
    assert!(plain.len() > 50, "{} frames", plain.len());
    assert_eq!(
        plain, ticks,
        "rendering noisy frames changed the simulation"
    );
    // The test is only worth something if the noise was really drawn: the noisy images differ
    // from the clean ones in most pixels, and are themselves reproducible.
    let (clean_ticks, clean_images) = run_rendered(&sc);
    assert_eq!(clean_ticks, plain);
    assert_eq!(noisy_images.len(), clean_images.len());
    for (a, b) in noisy_images.iter().zip(&clean_images) {
        let differ = a.iter().zip(b).filter(|(x, y)| x != y).count();
        assert!(
            differ > a.len() / 2,
            "only {differ} of {} pixels noisy",
            a.len()
        );
    }
    let (_, again) = run_rendered(&noisy);
    assert_eq!(again, noisy_images, "pixel noise is reproducible");
    // Another seed draws other pixel noise (and other encoder noise).
    let mut other = noisy.clone();
    other.seed += 1;
    let (other_ticks, other_images) = run_rendered(&other);
    assert_ne!(
        other_images[0], noisy_images[0],
        "the pixel streams follow the seed"
    );
    assert_ne!(other_ticks, ticks);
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

/// Frames rendered out of order, or twice, are the same images: a frame depends on its pose and
/// index only (what lets the runner skip frames no estimator uses).
#[test]
fn a_frame_depends_only_on_its_pose_and_index() {
    let mut sc = short_square();
    sc.camera.pixel_noise_sigma = 3.0;
    let (frames, images) = run_rendered(&sc);
    let renderer = Renderer::new(&sc.world, &sc.camera, &sc.base_dir, sc.seed).expect("renderer");
    let picked: Vec<usize> = (0..images.len()).rev().collect();
    for k in picked {
        let f = &frames[k * 10];
        let t = &f.truth;
        let pose = camera_pose_in_world(t.x_m, t.y_m, t.theta_rad, &sc.camera.mount);
        assert_eq!(
            renderer.render(&pose, f.index).gray,
            images[k],
            "frame {}",
            f.index
        );
    }
    // … and the index matters: the same pose as another frame draws other noise.
    let t = &frames[0].truth;
    let pose = camera_pose_in_world(t.x_m, t.y_m, t.theta_rad, &sc.camera.mount);
    assert_ne!(renderer.render(&pose, 1).gray, images[0]);
}
