//! Cost of the time-resolved capture ([`sim::capture::integrate`]) against a sharp frame, single
//! thread, on the benchmark world of `render.rs`: the on-CPU time of the rendering thread per
//! frame (median of 5 batches). Cases (issue #14's goals: ≤ 4× sharp at a 48°/s turn, ≤ 1.1×
//! still): still camera with rolling shutter and a 33 ms exposure; turning in place at 48°/s
//! with a 33 ms exposure, global and rolling shutter (30.5 ms readout); rolling shutter alone.

use sim::camera_model::camera_pose_in_world;
use sim::capture::{integrate, Exposure};
use sim::render::{RenderedFrame, Renderer};
use sim::reproject::Reprojector;
use sim::spec::camera::MountSpec;
use std::path::Path;
use std::time::Instant;

mod common;
use common::thesis_world;

fn thread_ns(t0: Instant) -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| t0.elapsed().as_nanos() as u64)
}

fn median_ms(frames: usize, mut f: impl FnMut(usize)) -> f64 {
    let t0 = Instant::now();
    let mut v: Vec<f64> = (0..5)
        .map(|b| {
            let c0 = thread_ns(t0);
            for k in 0..frames {
                f(b * frames + k);
            }
            (thread_ns(t0) - c0) as f64 / frames as f64 / 1e6
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[2]
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let cam: sim::spec::camera::CameraSpec = ron::from_str("()").expect("camera");
    let r = Renderer::new(&thesis_world(), &cam, Path::new("."), 1).expect("renderer");
    let rp = Reprojector::new(&thesis_world(), &cam, Path::new("."), 1).expect("reprojector");
    let m = MountSpec::default();
    let turn = |t: f64| camera_pose_in_world(-1.0, -1.5, 0.3 + 48f64.to_radians() * t, &m);
    let still = |_: f64| camera_pose_in_world(-1.0, -1.5, 0.3, &m);
    let exp = |readout_s: f64, exposure_s: f64, k: usize| Exposure {
        start_s: 0.05 * k as f64,
        readout_s,
        exposure_s,
        height: 480,
    };
    pool.install(|| {
        let mut out = RenderedFrame::default();
        let sharp = median_ms(20, |k| r.render_into(&turn(0.05 * k as f64), 0, &mut out));
        println!("capture sharp frame: {sharp:.2} ms");
        let report = |name: &str, frames: usize, f: &dyn Fn(usize) -> usize| {
            let mut k_used = 0;
            let ms = median_ms(frames, |k| k_used = f(k));
            println!(
                "capture {name}: {ms:.2} ms = {:.2}× sharp (K = {k_used})",
                ms / sharp
            );
        };
        report("still, RS 30.5 ms + exposure 33 ms", 20, &|k| {
            integrate(&r, &still, &exp(0.0305, 0.0333, k), 0, None)
                .1
                .sub_exposures
        });
        report("turn 48°/s, global shutter, exposure 33 ms", 3, &|k| {
            integrate(&r, &turn, &exp(0.0, 0.0333, k), 0, None)
                .1
                .sub_exposures
        });
        report("turn 48°/s, RS 30.5 ms, exposure 33 ms", 3, &|k| {
            integrate(&r, &turn, &exp(0.0305, 0.0333, k), 0, None)
                .1
                .sub_exposures
        });
        report(
            "turn 48°/s, RS 30.5 ms, exposure 33 ms, reprojected",
            5,
            &|k| {
                let e = exp(0.0305, 0.0333, k);
                let j = e.row_start_s(240);
                let kk = sim::capture::sub_exposures(&turn(j), &turn(j + e.exposure_s), cam.fx);
                rp.integrate(&turn, &e, 0, kk)
                    .map_or(0, |(_, t)| t.sub_exposures)
            },
        );
        report("turn 48°/s, RS 30.5 ms, no exposure", 10, &|k| {
            integrate(&r, &turn, &exp(0.0305, 0.0, k), 0, None)
                .1
                .sub_exposures
        });
    });
}
