//! Motion blur by reprojection ([`sim::reproject`]) against the exact exposure integral of
//! [`sim::capture::integrate`] on the thesis camera.

use nalgebra::Isometry3;
use sim::camera_model::camera_pose_in_world;
use sim::capture::{integrate, sub_exposures, Exposure};
use sim::reproject::Reprojector;
use sim::spec::camera::CameraSpec;
use sim::spec::world::WorldSpec;
use std::path::Path;

/// Poster boards 0.8 m around a 1 m square, a noise floor: the thesis_square world.
fn boards() -> WorldSpec {
    ron::from_str(
        "(walls: [(points: [(-0.8, -0.8), (1.8, -0.8), (1.8, 1.8), (-0.8, 1.8)], closed: true,
                   height_m: 0.6,
                   texture: Poster(seed: 11, shapes: 350, texel_m: 0.002, tile_m: (1.3, 0.6)))],
          floor: Some(Noise(seed: 5, scale_m: 0.2, octaves: 4, texel_m: 0.005)), background: 40)",
    )
    .expect("world")
}

/// The thesis robot turning in place at 48°/s.
fn turning(cam: &CameraSpec) -> impl Fn(f64) -> Isometry3<f64> + Sync + '_ {
    move |t: f64| camera_pose_in_world(0.0, 0.0, 0.4 + 48f64.to_radians() * t, &cam.mount)
}

struct Diff {
    mean: f32,
    p99: f32,
}

fn diff(a: &[f32], b: &[f32]) -> Diff {
    let mut d: Vec<f32> = a.iter().zip(b).map(|(x, y)| (x - y).abs()).collect();
    let mean = d.iter().sum::<f32>() / d.len() as f32;
    d.sort_by(f32::total_cmp);
    Diff {
        mean,
        p99: d[d.len() * 99 / 100],
    }
}

#[test]
fn reprojected_blur_of_a_turn_matches_the_exact_integral() {
    let cam: CameraSpec = ron::from_str("()").expect("camera");
    let world = boards();
    let r = sim::render::Renderer::new(&world, &cam, Path::new("."), 1).expect("renderer");
    let rp = Reprojector::new(&world, &cam, Path::new("."), 1).expect("reprojector");
    let pose = turning(&cam);
    let exp = Exposure {
        start_s: 0.3,
        readout_s: 0.0305,
        exposure_s: 0.0333,
        height: 480,
    };
    let j = exp.row_start_s(240);
    let k = sub_exposures(&pose(j), &pose(j + exp.exposure_s), cam.fx);
    let (exact, _) = integrate(&r, &pose, &exp, 0, Some(4 * k));
    let (approx, truth) = rp.integrate(&pose, &exp, 0, k).expect("inside the margin");
    assert_eq!(truth.sub_exposures, k);
    assert!((24..=30).contains(&k), "K = {k}");
    let d = diff(&exact.radiance, &approx.radiance);
    let sharp = r.render(&pose(exp.mid_s()), 0);
    let s: Vec<f32> = sharp.gray.iter().map(|&g| f32::from(g)).collect();
    let ds = diff(&exact.radiance, &s);
    eprintln!(
        "K {k}: |exact − reprojected| mean {:.3} p99 {:.3}; |exact − sharp| mean {:.3} p99 {:.3}",
        d.mean, d.p99, ds.mean, ds.p99
    );
    // Measured: mean 0.215, p99 1.87 grey levels; the blur itself moves pixels by 14.8 on
    // average (p99 103) from the sharp mid-exposure frame.
    assert!(d.mean < 0.3 && d.p99 < 2.5, "mean {} p99 {}", d.mean, d.p99);
    assert!(ds.mean > 10.0, "the frame is blurred: {}", ds.mean);
    // Depth at mid-exposure: within 1 % of the exact middle sub-exposure's where both hit.
    let (mut n, mut bad) = (0, 0);
    for (a, b) in exact.depth_m.iter().zip(&approx.depth_m) {
        if *a > 0.0 && *b > 0.0 {
            n += 1;
            bad += usize::from((a - b).abs() > 0.01 * a);
        }
    }
    assert!(
        n > 250_000 && bad * 100 < n,
        "{bad} of {n} depths off by > 1 %"
    );
}

#[test]
fn a_path_beyond_the_margin_falls_back_to_the_exact_integral() {
    let cam: CameraSpec = ron::from_str("()").expect("camera");
    let world = boards();
    let rp = Reprojector::new(&world, &cam, Path::new("."), 1).expect("reprojector");
    // 300°/s: the image moves ≈ 150 px over the frame's rows, beyond the 40 px margin.
    let fast = |t: f64| camera_pose_in_world(0.0, 0.0, 300f64.to_radians() * t, &cam.mount);
    let exp = Exposure {
        start_s: 0.3,
        readout_s: 0.0305,
        exposure_s: 0.0333,
        height: 480,
    };
    assert!(rp.integrate(&fast, &exp, 0, 64).is_none());
    // 48°/s fits.
    assert!(rp.integrate(&turning(&cam), &exp, 0, 26).is_some());
}
