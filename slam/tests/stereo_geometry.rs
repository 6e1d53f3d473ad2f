//! Stereo geometry on exact data: triangulation (Eq 4.71), rectification of a misaligned,
//! distorted rig (Eq 4.108–4.116), remap tables, rectification from an essential matrix.

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::stereo::{
    decompose_essential, rectify_from_essential, rectify_rig, remap_bilinear, triangulate_depth,
    triangulate_point, Pinhole, RectifiedRig, StereoSide,
};
use slam::{Calibration, GrayImage, SlamError};

#[test]
fn triangulation_is_exact_with_different_focal_lengths() {
    let cam1 = Pinhole {
        fx: 500.0,
        fy: 505.0,
        cx: 320.0,
        cy: 240.0,
    };
    let cam2 = Pinhole {
        fx: 650.0,
        fy: 640.0,
        cx: 300.5,
        cy: 250.0,
    };
    let b = 0.12;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        let p = Vector3::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(-1.5..1.5),
            rng.random_range(0.3..10.0),
        );
        // Camera 2 displaced by +b along camera-1 x: X2 = X1 - b.
        let uv1 = Vector2::new(cam1.fx * p.x / p.z + cam1.cx, cam1.fy * p.y / p.z + cam1.cy);
        let uv2 = Vector2::new(
            cam2.fx * (p.x - b) / p.z + cam2.cx,
            cam2.fy * p.y / p.z + cam2.cy,
        );
        let z = triangulate_depth(uv1.x, cam1.cx, cam1.fx, uv2.x, cam2.cx, cam2.fx, b).unwrap();
        worst = worst.max((z - p.z).abs());
        let q = triangulate_point(&cam1, &cam2, uv1, uv2, b).unwrap();
        worst = worst.max((q - p).norm());
    }
    assert!(worst < 1e-9, "worst triangulation error {worst:e} m");
}

#[test]
fn triangulation_rejects_bad_input() {
    let r = triangulate_depth(300.0, 320.0, 500.0, 310.0, 320.0, 500.0, 0.1);
    assert!(
        matches!(r, Err(SlamError::Degenerate(_))),
        "negative disparity"
    );
    let r = triangulate_depth(330.0, 320.0, 500.0, 310.0, 320.0, 500.0, -0.1);
    assert!(matches!(r, Err(SlamError::InvalidParameter { .. })));
    let r = triangulate_depth(330.0, 320.0, 0.0, 310.0, 320.0, 500.0, 0.1);
    assert!(matches!(r, Err(SlamError::InvalidParameter { .. })));
}

/// A misaligned rig: 1° yaw, 0.5° roll, 0.3° pitch, camera 2 at 12 cm right, 4 mm down,
/// 2 mm forward; both cameras distorted, with different intrinsics.
fn misaligned_rig() -> (Calibration, Calibration, Rotation3<f64>, Vector3<f64>) {
    let left = Calibration::thesis();
    let right = Calibration {
        fx: 820.0,
        fy: 812.5,
        cx: 315.0,
        cy: 238.0,
        dist: [0.02, 0.45, 1e-3, -5e-4, 0.0],
        ..Calibration::thesis()
    };
    let deg = std::f64::consts::PI / 180.0;
    // R rotates camera-1 coordinates into camera-2 coordinates.
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), 1.0 * deg)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5 * deg)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3 * deg);
    let c2 = Vector3::new(0.12, 0.004, 0.002);
    let t = -(r * c2);
    (left, right, r, t)
}

/// Random points seen by both cameras: (point in camera 1, pixel 1, pixel 2).
fn visible_points(
    left: &Calibration,
    right: &Calibration,
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
    n: usize,
) -> Vec<(Vector3<f64>, Vector2<f64>, Vector2<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut out = Vec::new();
    while out.len() < n {
        let z = rng.random_range(0.8..8.0);
        let p = Vector3::new(
            rng.random_range(-0.45..0.45) * z,
            rng.random_range(-0.35..0.35) * z,
            z,
        );
        let (Some(a), Some(b)) = (left.project(p), right.project(r * p + t)) else {
            continue;
        };
        let inside = |c: &Calibration, q: Vector2<f64>| {
            q.x >= 0.0 && q.y >= 0.0 && q.x <= c.width as f64 - 1.0 && q.y <= c.height as f64 - 1.0
        };
        if inside(left, a) && inside(right, b) {
            out.push((p, a, b));
        }
    }
    out
}

fn check_rows(
    rig: &RectifiedRig,
    pts: &[(Vector3<f64>, Vector2<f64>, Vector2<f64>)],
) -> (f64, f64) {
    let f = rig.focal_px();
    let (mut worst_row, mut worst_depth): (f64, f64) = (0.0, 0.0);
    for (p, a, b) in pts {
        let ra = rig.rectify_point(StereoSide::Left, *a).unwrap();
        let rb = rig.rectify_point(StereoSide::Right, *b).unwrap();
        worst_row = worst_row.max((ra.y - rb.y).abs());
        // Disparity gives the depth along the rectified optical axis (Z = f b / d).
        let z_rect = (rig.r1_rect * p).z;
        let z = f * rig.baseline_m / (ra.x - rb.x);
        worst_depth = worst_depth.max(((z - z_rect) / z_rect).abs());
    }
    (worst_row, worst_depth)
}

#[test]
fn rectification_puts_correspondences_on_one_row() {
    let (left, right, r, t) = misaligned_rig();
    let rig = rectify_rig(&left, &right, &r, &t).unwrap();
    assert!((rig.baseline_m - t.norm()).abs() < 1e-15);
    let pts = visible_points(&left, &right, &r, &t, 500);
    let (worst_row, worst_depth) = check_rows(&rig, &pts);
    println!("calibrated rig: f_new {:.2} px, worst row difference {worst_row:.2e} px, worst relative depth error {worst_depth:.2e}", rig.focal_px());
    assert!(worst_row < 0.01, "row difference {worst_row} px");
    assert!(worst_depth < 1e-6, "relative depth error {worst_depth}");
    // The rectified frame: x along the baseline, both rotations orthonormal.
    let c2 = -(r.inverse() * t);
    let x_rect = rig.r1_rect * c2;
    assert!((x_rect - Vector3::new(t.norm(), 0.0, 0.0)).norm() < 1e-12);
    assert!(((rig.r2_rect * r).matrix() - rig.r1_rect.matrix()).norm() < 1e-12);
    // Keeping the field of view: the focal length shrinks a little, never grows past the originals.
    assert!(rig.focal_px() < left.fx && rig.focal_px() > 0.8 * left.fx);
}

#[test]
fn remap_tables_invert_rectify_point() {
    let (left, right, r, t) = misaligned_rig();
    let rig = rectify_rig(&left, &right, &r, &t).unwrap();
    for (side, table) in [
        (StereoSide::Left, &rig.map_left),
        (StereoSide::Right, &rig.map_right),
    ] {
        let frac = table.valid_fraction();
        assert!(frac > 0.8, "valid fraction {frac}");
        let mut worst: f64 = 0.0;
        for v in (0..rig.height).step_by(7) {
            for u in (0..rig.width).step_by(7) {
                let i = v * rig.width + u;
                if !table.valid[i] {
                    continue;
                }
                let [sx, sy] = table.src[i];
                let back = rig
                    .rectify_point(side, Vector2::new(sx as f64, sy as f64))
                    .unwrap();
                worst = worst.max((back - Vector2::new(u as f64, v as f64)).norm());
            }
        }
        // Source coordinates are stored as f32 (≈ 3e-5 px resolution at 640 px).
        assert!(worst < 2e-3, "{side:?}: worst round trip {worst} px");
    }
    // The centre of the rectified image has a source; a far corner pixel outside both originals
    // (the field of view is kept, so corners can be empty) is flagged, not guessed.
    let c = (rig.height / 2) * rig.width + rig.width / 2;
    assert!(rig.map_left.valid[c] && rig.map_right.valid[c]);
}

#[test]
fn remap_bilinear_resamples_through_the_table() {
    let (left, right, r, t) = misaligned_rig();
    let rig = rectify_rig(&left, &right, &r, &t).unwrap();
    // A linear ramp: bilinear interpolation reproduces it up to rounding.
    let ramp = |x: f64, y: f64| 10.0 + 0.2 * x + 0.15 * y;
    let img = GrayImage::from_fn(640, 480, |x, y| ramp(x as f64, y as f64).round() as u8);
    let out = remap_bilinear(&img, &rig.map_left).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..out.data().len() {
        if rig.map_left.valid[i] {
            let [sx, sy] = rig.map_left.src[i];
            worst = worst.max((out.data()[i] as f64 - ramp(sx as f64, sy as f64)).abs());
        } else {
            assert_eq!(out.data()[i], 0);
        }
    }
    assert!(worst <= 1.01, "worst gray error {worst}");
    let small = GrayImage::filled(320, 240, 0);
    assert!(matches!(
        remap_bilinear(&small, &rig.map_left),
        Err(SlamError::InvalidParameter { .. })
    ));
}

fn skew(t: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -t.z, t.y, t.z, 0.0, -t.x, -t.y, t.x, 0.0)
}

#[test]
fn rectification_from_an_essential_matrix() {
    let (left, right, r, t) = misaligned_rig();
    let pts = visible_points(&left, &right, &r, &t, 300);
    let (pl, pr): (Vec<_>, Vec<_>) = pts.iter().map(|(_, a, b)| (*a, *b)).unzip();
    // Any scale and sign of E.
    let e = -3.7 * skew(&t) * r.matrix();
    let x1: Vec<_> = pl
        .iter()
        .take(8)
        .map(|p| left.pixel_to_normalized(*p))
        .collect();
    let x2: Vec<_> = pr
        .iter()
        .take(8)
        .map(|p| right.pixel_to_normalized(*p))
        .collect();
    let (r_est, t_est) = decompose_essential(&e, &x1, &x2).unwrap();
    let r_err = (r_est.matrix() - r.matrix()).norm();
    assert!(r_err < 1e-9, "rotation error {r_err}");
    assert!(
        (t_est - t.normalize()).norm() < 1e-9,
        "translation direction error"
    );
    let rig = rectify_from_essential(&left, &right, &e, &pl[..8], &pr[..8]).unwrap();
    assert!((rig.baseline_m - 1.0).abs() < 1e-12);
    let (worst_row, _) = check_rows(&rig, &pts);
    println!("rig from E: worst row difference {worst_row:.2e} px");
    assert!(worst_row < 0.01, "row difference {worst_row} px");
    // Depth up to scale: Z_rect(from unit baseline) · |t| = true rectified depth.
    let (p, a, b) = pts[0];
    let ra = rig.rectify_point(StereoSide::Left, a).unwrap();
    let rb = rig.rectify_point(StereoSide::Right, b).unwrap();
    let z_unit = rig.focal_px() / (ra.x - rb.x);
    assert!((z_unit * t.norm() - (rig.r1_rect * p).z).abs() < 1e-6);
}

#[test]
fn degenerate_rigs_are_errors() {
    let cal = Calibration::thesis();
    let r = Rotation3::identity();
    let e = rectify_rig(&cal, &cal, &r, &Vector3::zeros());
    assert!(matches!(e, Err(SlamError::Degenerate(_))));
    let e = rectify_rig(&cal, &cal, &r, &Vector3::new(0.0, 0.0, -0.2));
    assert!(
        matches!(e, Err(SlamError::Degenerate(_))),
        "forward baseline"
    );
    let e = rectify_rig(&cal, &cal, &r, &Vector3::new(f64::NAN, 0.0, 0.0));
    assert!(matches!(e, Err(SlamError::NonFinite(_))));
    let bad = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let p = [Vector2::new(0.1, 0.0)];
    assert!(decompose_essential(&bad, &p, &p).is_err(), "rank-1 matrix");
    assert!(matches!(
        decompose_essential(&Matrix3::identity(), &p, &[]),
        Err(SlamError::InvalidParameter { .. })
    ));
}

#[test]
fn random_rigs_rectify_to_common_rows() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let deg = std::f64::consts::PI / 180.0;
    let mut worst: f64 = 0.0;
    for k in 0..12 {
        let (left, right, _, _) = misaligned_rig();
        let mut ang = || rng.random_range(-3.0..3.0) * deg;
        let r = Rotation3::from_euler_angles(ang(), ang(), ang());
        // Mostly sideways baselines, one diagonal (45° up-right) and one to the left (the rectified
        // images are then rotated by 180°: the rectified x axis always points to camera 2).
        let c2 = match k {
            0 => Vector3::new(0.1, -0.1, 0.0),
            1 => Vector3::new(-0.15, 0.0, 0.0),
            _ => Vector3::new(
                rng.random_range(0.05..0.3),
                rng.random_range(-0.01..0.01),
                rng.random_range(-0.01..0.01),
            ),
        };
        let t = -(r * c2);
        let rig = rectify_rig(&left, &right, &r, &t).unwrap();
        let pts = visible_points(&left, &right, &r, &t, 100);
        let (row, depth) = check_rows(&rig, &pts);
        assert!(row < 0.01, "rig {k}: row difference {row}");
        assert!(depth < 1e-6, "rig {k}: depth error {depth}");
        worst = worst.max(row);
    }
    println!("12 random rigs: worst row difference {worst:.2e} px");
}
