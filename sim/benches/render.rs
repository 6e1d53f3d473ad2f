//! Render speed of a thesis-like world (§5.6: boards with printed images around a square path,
//! textured floor): one 640×480 frame, single thread, without and with 2×2 supersampling.
//! Goals: ≤ 2 ms (1×1) and ≤ 8 ms (2×2) per frame.

use nalgebra::Isometry3;
use sim::camera_model::camera_pose_in_world;
use sim::render::{RenderedFrame, Renderer};
use sim::spec::camera::MountSpec;
use std::path::Path;

mod common;
use common::{bench_camera, thesis_world};

fn main() {
    divan::main();
}

fn setup(supersample: u32) -> (Renderer, Isometry3<f64>) {
    let cam = bench_camera(supersample);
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
