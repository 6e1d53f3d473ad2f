//! Render speed of a thesis-like world (§5.6: boards with printed images around a square path,
//! textured floor): one 640×480 frame, single thread, without and with 2×2 supersampling.
//! Goals: ≤ 2 ms (1×1) and ≤ 8 ms (2×2) per frame.

use nalgebra::Isometry3;
use sim::camera::{CameraSpec, MountSpec};
use sim::camera_model::camera_pose_in_world;
use sim::render::{RenderedFrame, Renderer};
use sim::world::{TextureSpec, WallSpec, WorldSpec};
use std::path::Path;

fn main() {
    divan::main();
}

/// 20 boards (1.2 m × 0.9 m, 8 cm gaps) on the sides of a 5 m square around the origin.
fn thesis_world() -> WorldSpec {
    let mut walls = Vec::new();
    let half = 2.5;
    let mut seed = 0;
    for side in 0..4 {
        for k in 0..5 {
            let s0 = -half + 0.04 + k as f64 * 1.0;
            let s1 = s0 + 0.92;
            let (a, b) = match side {
                0 => ((half, s0), (half, s1)),
                1 => ((s1, half), (s0, half)),
                2 => ((-half, s1), (-half, s0)),
                _ => ((s0, -half), (s1, -half)),
            };
            seed += 1;
            walls.push(WallSpec {
                points: vec![a, b],
                closed: false,
                height_m: 0.9,
                texture: TextureSpec::Poster {
                    seed,
                    shapes: 80,
                    texel_m: 0.0015,
                    tile_m: (0.92, 0.9),
                },
            });
        }
    }
    WorldSpec {
        walls,
        boxes: vec![],
        quads: vec![],
        floor: Some(TextureSpec::Noise {
            seed: 3,
            scale_m: 0.25,
            octaves: 5,
            texel_m: 0.004,
        }),
        ceiling: None,
        background: 20,
    }
}

fn setup(supersample: u32) -> (Renderer, Isometry3<f64>) {
    let mut cam: CameraSpec = ron::from_str("()").expect("default camera");
    cam.supersample = supersample;
    cam.pixel_noise_sigma = 2.0;
    cam.vignetting = 0.2;
    let r = Renderer::new(&thesis_world(), &cam, Path::new("."), 1).expect("renderer");
    // On the square path (1.5 m from the centre), looking along it toward a corner.
    let pose = camera_pose_in_world(-1.0, -1.5, 0.3, &MountSpec::default());
    (r, pose)
}

fn bench_frames(bencher: divan::Bencher, supersample: u32, threads: usize) {
    let (r, pose) = setup(supersample);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let mut out = RenderedFrame::default();
    let mut frame = 0u64;
    bencher.bench_local(|| {
        frame += 1;
        pool.install(|| r.render_into(&pose, frame, &mut out));
    });
}

/// Single-thread frame, supersample 1 or 2 per axis.
#[divan::bench(args = [1, 2], sample_count = 30)]
fn frame_1_thread(bencher: divan::Bencher, supersample: u32) {
    bench_frames(bencher, supersample, 1);
}

/// Two-thread frame (rows in parallel).
#[divan::bench(args = [1, 2], sample_count = 30)]
fn frame_2_threads(bencher: divan::Bencher, supersample: u32) {
    bench_frames(bencher, supersample, 2);
}

/// Building the renderer: scene, 21 texture bakes, ray table.
#[divan::bench(args = [1, 2], sample_count = 3)]
fn renderer_new(supersample: u32) -> Renderer {
    setup(supersample).0
}
