//! Single-thread CPU time per rendered frame, robust to a loaded machine: the on-CPU time of the
//! rendering thread (Linux `/proc/thread-self/schedstat`, nanoseconds; wall time elsewhere) over
//! many frames of the thesis-like world of `render.rs`, 1×1 and 2×2 supersampling, pixel noise
//! σ = 2 and vignetting on. Prints the median and the minimum per-frame time of 5 batches.

use nalgebra::Isometry3;
use sim::camera_model::camera_pose_in_world;
use sim::render::{RenderedFrame, Renderer};
use sim::spec::camera::MountSpec;
use std::path::Path;
use std::time::Instant;

mod common;
use common::{bench_camera, thesis_world};

/// On-CPU nanoseconds of the calling thread (wall-clock fallback).
fn thread_ns(t0: Instant) -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| t0.elapsed().as_nanos() as u64)
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    for supersample in [1u32, 2] {
        let cam = bench_camera(supersample);
        let r = Renderer::new(&thesis_world(), &cam, Path::new("."), 1).expect("renderer");
        let poses: Vec<Isometry3<f64>> = (0..8)
            .map(|k| camera_pose_in_world(-1.0, -1.5, 0.3 + 0.7 * k as f64, &MountSpec::default()))
            .collect();
        let mut out = RenderedFrame::default();
        let frames = if supersample == 1 { 40 } else { 12 };
        let t0 = Instant::now();
        let mut per_frame: Vec<f64> = (0..5)
            .map(|batch| {
                pool.install(|| {
                    let c0 = thread_ns(t0);
                    for f in 0..frames {
                        let pose = &poses[f % poses.len()];
                        r.render_into(pose, (batch * frames + f) as u64, &mut out);
                    }
                    (thread_ns(t0) - c0) as f64 / frames as f64 / 1e6
                })
            })
            .collect();
        per_frame.sort_by(f64::total_cmp);
        println!(
            "render_cpu supersample {supersample}: {:.2} ms/frame median, {:.2} ms min (single-thread CPU time, {} frames × 5)",
            per_frame[2], per_frame[0], frames
        );
    }
}
