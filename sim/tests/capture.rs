//! Motion blur and rolling shutter ([`sim::capture`]) against exact constructions: the mean of
//! sharp renders, the analytic smear of an edge, and per-row reprojection.

use nalgebra::Isometry3;
use sim::camera_model::camera_pose_in_world;
use sim::capture::{integrate, Exposure};
use sim::render::{RenderedFrame, Renderer};
use sim::spec::camera::CameraSpec;
use sim::spec::world::WorldSpec;
use std::path::Path;

/// A room of checkerboard walls (0.25 m squares) around the origin, textured floor.
fn room() -> WorldSpec {
    ron::from_str(
        "(walls: [(points: [(-2, -2), (3, -2), (3, 2.5), (-2, 2.5)], closed: true, height_m: 1.0,
                   texture: Checker(square_m: 0.25, dark: 30, light: 220))],
          floor: Some(Checker(square_m: 0.2, dark: 80, light: 160)), background: 7)",
    )
    .expect("world")
}

fn camera(width: u32, height: u32) -> CameraSpec {
    let mut c: CameraSpec = ron::from_str("()").expect("camera");
    let s = f64::from(width) / 640.0;
    c.width = width;
    c.height = height;
    c.fx *= s;
    c.fy *= s;
    c.cx *= s;
    c.cy *= s;
    c
}

/// The camera of a robot turning in place at 48°/s and creeping forward.
fn turning(cam: &CameraSpec) -> impl Fn(f64) -> Isometry3<f64> + Sync + '_ {
    move |t: f64| {
        let th = 0.3 + 48f64.to_radians() * t;
        camera_pose_in_world(0.02 * t, 0.01 * t, th, &cam.mount)
    }
}

#[test]
fn blurred_rolling_shutter_frame_is_the_mean_of_sharp_renders_of_each_row() {
    let cam = camera(64, 48);
    let r = Renderer::new(&room(), &cam, Path::new("."), 1).expect("renderer");
    let pose = turning(&cam);
    let exp = Exposure {
        start_s: 0.2,
        readout_s: 0.03,
        exposure_s: 0.033,
        height: 48,
    };
    let k = 12;
    let (got, truth) = integrate(&r, &pose, &exp, 0, Some(k));
    assert_eq!(truth.sub_exposures, k);
    // Reference: each row j of each sub-exposure from its own full global-shutter render.
    let mut want = vec![0f32; 64 * 48];
    let mut full = RenderedFrame::default();
    for kk in 0..k {
        for j in 0..48 {
            r.render_into(&pose(exp.sub_s(j, kk, k)), 0, &mut full);
            for i in 0..64 {
                want[j * 64 + i] += f32::from(full.gray[j * 64 + i]) / k as f32;
            }
        }
    }
    let max = got
        .radiance
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0f32, f32::max);
    assert!(max <= 1e-3, "max |blur − mean of sharp rows| = {max}");
    // The motion is real: the blurred frame differs from the sharp frame at the first row.
    r.render_into(&pose(exp.start_s), 0, &mut full);
    let moved = got
        .radiance
        .iter()
        .zip(&full.gray)
        .filter(|(a, &b)| (*a - f32::from(b)).abs() > 20.0)
        .count();
    assert!(moved > 100, "only {moved} pixels changed");
    // The adaptive count converges: within 1 grey level (mean) of 64 sub-exposures.
    let (adaptive, t_ad) = integrate(&r, &pose, &exp, 0, None);
    let (dense, _) = integrate(&r, &pose, &exp, 0, Some(64));
    let mean_diff = adaptive
        .radiance
        .iter()
        .zip(&dense.radiance)
        .map(|(a, b)| f64::from((a - b).abs()))
        .sum::<f64>()
        / (64.0 * 48.0);
    println!(
        "adaptive K = {}, mean |Δ| vs K = 64: {mean_diff:.3}",
        t_ad.sub_exposures
    );
    assert!(mean_diff <= 1.0, "adaptive vs dense: {mean_diff}");
}

#[test]
fn still_camera_renders_one_sharp_frame() {
    let cam = camera(64, 48);
    let r = Renderer::new(&room(), &cam, Path::new("."), 1).expect("renderer");
    let p = camera_pose_in_world(0.1, 0.2, 0.4, &cam.mount);
    let exp = Exposure {
        start_s: 1.0,
        readout_s: 0.03,
        exposure_s: 0.033,
        height: 48,
    };
    let (got, truth) = integrate(&r, &|_| p, &exp, 3, None);
    assert_eq!(truth.sub_exposures, 1);
    let sharp = r.render(&p, 3);
    assert!(got
        .radiance
        .iter()
        .zip(&sharp.gray)
        .all(|(a, &b)| *a == f32::from(b)));
    assert_eq!(got.depth_m, sharp.depth_m);
}

#[test]
fn vertical_edge_under_sideways_motion_has_the_analytic_ramp_width() {
    // Camera 1 m in front of the wall x = 3 (looking along +x), moving sideways (world +y,
    // optical −x) at v; a checker edge at world y = 0 crosses the principal point at
    // mid-exposure. Smear = fx·v·e / Z pixels.
    let mut cam = camera(640, 480);
    cam.k1 = 0.0;
    cam.k2 = 0.0;
    let world: WorldSpec = ron::from_str(
        "(walls: [(points: [(3, -1.0), (3, 1.5)], height_m: 1.0,
                   texture: Checker(square_m: 0.5, dark: 30, light: 220))], background: 7)",
    )
    .expect("world");
    let r = Renderer::new(&world, &cam, Path::new("."), 1).expect("renderer");
    let z = 1.0;
    let (v, e) = (0.5, 0.04);
    let x_body = 3.0 - z - cam.mount.x_m;
    let pose = |t: f64| camera_pose_in_world(x_body, -0.5 + v * (t - 1.0), 0.0, &cam.mount);
    let exp = Exposure {
        start_s: 1.0 - e / 2.0,
        readout_s: 0.0,
        exposure_s: e,
        height: 480,
    };
    let (img, truth) = integrate(&r, &pose, &exp, 0, None);
    let expected_px = cam.fx * v * e / z;
    // Row through the principal point; the edge near y = −0.5 m is at the image centre.
    let j = cam.cy.round() as usize;
    let row = &img.radiance[j * 640..(j + 1) * 640];
    let (dark, light) = (30.0f32, 220.0f32);
    let lo = dark + 0.05 * (light - dark);
    let hi = dark + 0.95 * (light - dark);
    // Walk from the centre to both sides to the first crossings of the 5 % / 95 % levels.
    let c = cam.cx.round() as usize;
    let inside = |x: f32| x > lo && x < hi;
    assert!(inside(row[c]), "edge not at the centre: {}", row[c]);
    let mut a = c;
    while a > 0 && inside(row[a - 1]) {
        a -= 1;
    }
    let mut b = c;
    while b + 1 < 640 && inside(row[b + 1]) {
        b += 1;
    }
    let width = (b - a + 1) as f64 / 0.9;
    println!(
        "ramp {width:.2} px, analytic {expected_px:.2} px, K = {}",
        truth.sub_exposures
    );
    assert!(
        (width - expected_px).abs() <= 1.0,
        "ramp {width} px vs {expected_px} px"
    );
}

#[test]
fn each_rolling_shutter_row_reprojects_through_its_own_pose() {
    let cam = camera(160, 120);
    let r = Renderer::new(&room(), &cam, Path::new("."), 1).expect("renderer");
    let pose = turning(&cam);
    let exp = Exposure {
        start_s: 0.5,
        readout_s: 0.03,
        exposure_s: 0.0,
        height: 120,
    };
    let (img, truth) = integrate(&r, &pose, &exp, 0, None);
    assert_eq!(truth.sub_exposures, 1);
    assert_eq!(truth.w_t_c_first_row, pose(0.5));
    let model = r.camera();
    let (mut worst_own, mut worst_first, mut n) = (0f64, 0f64, 0);
    for j in (0..120).step_by(7) {
        for i in (3..160).step_by(11) {
            let d = f64::from(img.depth_m[j * 160 + i]);
            if d <= 0.0 {
                continue;
            }
            let ray = model.unproject(i as f64, j as f64).expect("ray");
            let p_c = ray * (d / ray.z);
            let own = pose(exp.row_start_s(j));
            let p_w = own * nalgebra::Point3::from(p_c);
            let uv = model
                .project(&(own.inverse() * p_w).coords)
                .expect("in front");
            worst_own = worst_own.max((uv - nalgebra::Vector2::new(i as f64, j as f64)).norm());
            // Through the first row's pose the same point lands elsewhere (rows > 0 moved).
            if j > 60 {
                let first = truth.w_t_c_first_row;
                let uv1 = model
                    .project(&(first.inverse() * p_w).coords)
                    .expect("in front");
                worst_first =
                    worst_first.max((uv1 - nalgebra::Vector2::new(i as f64, j as f64)).norm());
            }
            n += 1;
        }
    }
    println!("{n} points: own-row pose {worst_own:.2e} px, first-row pose {worst_first:.2} px");
    assert!(n > 100);
    assert!(worst_own <= 0.05, "own-row reprojection {worst_own} px");
    assert!(worst_first > 1.0, "rolling shutter had no effect");
    // Row j is bit-identical to row j of a global-shutter render at that row's time.
    let mut full = RenderedFrame::default();
    for j in [0usize, 37, 119] {
        r.render_into(&pose(exp.row_start_s(j)), 0, &mut full);
        for i in 0..160 {
            assert_eq!(img.radiance[j * 160 + i], f32::from(full.gray[j * 160 + i]));
            assert_eq!(img.depth_m[j * 160 + i], full.depth_m[j * 160 + i]);
        }
    }
}
