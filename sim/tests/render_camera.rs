//! Camera model: cv2.projectPoints-exact projection, distortion round trip, ray table, mount pose.

use nalgebra::{Point3, Vector3};
use sim::camera_model::{camera_pose_in_world, CameraModel, CameraModelError};
use sim::spec::camera::{CameraSpec, MountSpec};

fn spec() -> CameraSpec {
    ron::from_str("(p1: 0.0012, p2: -0.0007, k3: -0.05)").unwrap()
}

#[test]
fn projection_matches_hand_computed_project_points() {
    let cam = CameraModel::from_spec(&spec()).unwrap();
    // Reference values computed by hand (Python, the cv2.projectPoints formula written out).
    let cases = [
        ([0.3, -0.2, 1.5], [464.84578864308605, 134.53554735913085]),
        ([-0.41, 0.27, 0.9], [-88.2589650050549, 497.3377856275241]),
        ([0.0, 0.0, 2.0], [301.3167, 242.6526]),
    ];
    for (p, uv) in cases {
        let got = cam.project(&Vector3::new(p[0], p[1], p[2])).unwrap();
        assert!(
            (got.x - uv[0]).abs() < 1e-9 && (got.y - uv[1]).abs() < 1e-9,
            "{got} vs {uv:?}"
        );
    }
    assert!(cam.project(&Vector3::new(0.1, 0.1, 0.0)).is_none());
    assert!(cam.project(&Vector3::new(0.1, 0.1, -1.0)).is_none());
}

#[test]
fn distortion_round_trip_over_the_whole_image() {
    let cam = CameraModel::from_spec(&spec()).unwrap();
    let mut worst_px: f64 = 0.0;
    let mut worst_norm_px: f64 = 0.0;
    for v in (0..480).map(|v| v as f64 - 0.5 + 0.37) {
        for u in (0..640).map(|u| u as f64 - 0.5 + 0.71) {
            // pixel -> undistort -> distort -> pixel
            let (xd, yd) = cam.pixel_to_distorted(u, v);
            let (x, y) = cam
                .undistort_normalized(xd, yd)
                .expect("invertible inside the image");
            let (xd2, yd2) = cam.distort_normalized(x, y);
            worst_px = worst_px
                .max((cam.fx * (xd2 - xd)).abs())
                .max((cam.fy * (yd2 - yd)).abs());
            // ideal -> distort -> undistort -> ideal (the undistorted point as the ideal one)
            let (x3, y3) = cam.undistort_normalized(xd2, yd2).unwrap();
            worst_norm_px = worst_norm_px
                .max((cam.fx * (x3 - x)).abs())
                .max((cam.fy * (y3 - y)).abs());
        }
    }
    println!("distortion round trip: worst {worst_px:e} px (pixel→ideal→pixel), {worst_norm_px:e} px (ideal→pixel→ideal)");
    assert!(worst_px < 1e-9, "worst pixel round-trip error {worst_px:e}");
    assert!(
        worst_norm_px < 1e-9,
        "worst ideal round-trip error {worst_norm_px:e}"
    );
}

#[test]
fn ray_table_rays_project_back_to_their_pixels() {
    let mut s = spec();
    s.width = 64;
    s.height = 48;
    s.cx = 30.3;
    s.cy = 25.1;
    s.fx = 80.0;
    s.fy = 79.0;
    let cam = CameraModel::from_spec(&s).unwrap();
    let table = cam.ray_table(2).unwrap();
    assert_eq!(table.samples.len(), 64 * 48 * 4);
    let mut worst: f64 = 0.0;
    for j in 0..48 {
        for i in 0..64 {
            let c = table.centres[j * 64 + i];
            let p = cam
                .project(&Vector3::new(c[0] as f64, c[1] as f64, c[2] as f64))
                .unwrap();
            worst = worst
                .max((p.x - i as f64).abs())
                .max((p.y - j as f64).abs());
            let r = table.samples[((j * 64 + i) * 2 + 1) * 2]; // sx = 0, sy = 1
            let p = cam
                .project(&Vector3::new(r[0] as f64, r[1] as f64, r[2] as f64))
                .unwrap();
            worst = worst
                .max((p.x - (i as f64 - 0.25)).abs())
                .max((p.y - (j as f64 + 0.25)).abs());
            let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            assert!((n - 1.0).abs() < 1e-6);
        }
    }
    // f32 rays: error ~ f · 1e-7.
    assert!(worst < 1e-4, "worst ray reprojection {worst}");
    assert_eq!(
        cam.ray_table(0).unwrap_err(),
        CameraModelError::BadSupersample(0)
    );
}

#[test]
fn bad_intrinsics_are_typed_errors() {
    let mut s = spec();
    s.fx = 0.0;
    assert!(matches!(
        CameraModel::from_spec(&s),
        Err(CameraModelError::BadIntrinsics(_))
    ));
    let mut s = spec();
    s.width = 0;
    assert!(matches!(
        CameraModel::from_spec(&s),
        Err(CameraModelError::BadSize { .. })
    ));
    let mut s = spec();
    s.k2 = f64::NAN;
    assert!(CameraModel::from_spec(&s).is_err());
}

#[test]
fn mount_pose_axes_and_position() {
    let mount = MountSpec {
        x_m: 0.1,
        y_m: 0.02,
        z_m: 0.15,
        yaw_deg: 0.0,
        pitch_deg: 0.0,
    };
    let theta = 90f64.to_radians();
    let w_t_c = camera_pose_in_world(1.0, 2.0, theta, &mount);
    // Optical centre: body (0.1, 0.02, 0.15) rotated by 90° → (−0.02, 0.1).
    let c = w_t_c.translation.vector;
    assert!((c - Vector3::new(0.98, 2.1, 0.15)).norm() < 1e-12);
    let r = w_t_c.rotation;
    // Heading +y: forward (optical z) = +y, right (optical x) = +x, down (optical y) = −z.
    assert!((r * Vector3::z() - Vector3::y()).norm() < 1e-12);
    assert!((r * Vector3::x() - Vector3::x()).norm() < 1e-12);
    assert!((r * Vector3::y() + Vector3::z()).norm() < 1e-12);
    // A point 1 m ahead of the camera maps to the world point ahead of it.
    let p = w_t_c * Point3::new(0.0, 0.0, 1.0);
    assert!((p.coords - Vector3::new(0.98, 3.1, 0.15)).norm() < 1e-12);

    // Yaw left 30°, pitch down 10°, heading 0.
    let mount = MountSpec {
        yaw_deg: 30.0,
        pitch_deg: 10.0,
        ..mount
    };
    let r = camera_pose_in_world(0.0, 0.0, 0.0, &mount).rotation;
    let fwd = r * Vector3::z();
    let (y, p) = (30f64.to_radians(), 10f64.to_radians());
    let expect = Vector3::new(y.cos() * p.cos(), y.sin() * p.cos(), -p.sin());
    assert!((fwd - expect).norm() < 1e-12, "{fwd}");
    // Optical x stays horizontal (no roll) and points right of forward.
    let right = r * Vector3::x();
    assert!(right.z.abs() < 1e-12);
    assert!((right - Vector3::new(y.sin(), -y.cos(), 0.0)).norm() < 1e-12);
}
