//! Stereo scale tests on exact synthetic pairs (whole-pixel shifts of one texture): depth of a
//! fronto-parallel plane, the scale of a lateral motion, the body distance against the encoder
//! scale choice, and bad configurations.

use super::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const W: usize = 320;
const H: usize = 240;
const F: f64 = 400.0;

fn cal() -> Calibration {
    Calibration {
        width: W,
        height: H,
        fx: F,
        fy: F,
        cx: 159.5,
        cy: 119.5,
        dist: [0.0; 5],
    }
}

/// A random texture, smoothed so that blocks are textured but not aliased.
fn texture(seed: u64) -> Vec<Vec<u8>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let raw: Vec<Vec<f64>> = (0..H)
        .map(|_| (0..W + 200).map(|_| rng.random_range(0.0..255.0)).collect())
        .collect();
    (0..H)
        .map(|y| {
            (0..W + 200)
                .map(|x| {
                    let mut s = 0.0;
                    let mut n = 0.0;
                    for row in &raw[y.saturating_sub(1)..(y + 2).min(H)] {
                        for v in &row[x.saturating_sub(1)..(x + 2).min(W + 200)] {
                            s += v;
                            n += 1.0;
                        }
                    }
                    (s / n) as u8
                })
                .collect()
        })
        .collect()
}

/// Image whose pixel (x, y) shows texture column x + shift.
fn shifted(t: &[Vec<u8>], shift: usize) -> GrayImage {
    let data = (0..H)
        .flat_map(|y| (0..W).map(move |x| t[y][x + shift]))
        .collect();
    GrayImage::new(W, H, data).expect("image")
}

fn rig(b: f64) -> StereoScale {
    let c = cal();
    StereoScale::new(
        &c,
        &c,
        &Rotation3::identity(),
        &Vector3::new(-b, 0.0, 0.0),
        StereoScaleConfig::default(),
    )
    .expect("rig")
}

#[test]
fn fronto_parallel_plane_depth_from_integer_disparity() {
    let b = 0.1;
    let st = rig(b);
    assert!((st.rig().focal_px() - F).abs() < 1e-9);
    let t = texture(3);
    let d = 20;
    // Right pixel x − d shows what left pixel x shows: right(x) = T(x + d + 50).
    let view = st
        .view(&shifted(&t, 50), &shifted(&t, 50 + d))
        .expect("view");
    let z_true = F * b / d as f64;
    let mut n_ok = 0;
    for (u, v) in [(100.0, 60.0), (160.0, 120.0), (250.0, 200.0), (80.0, 30.0)] {
        let n = Vector2::new((u - 159.5) / F, (v - 119.5) / F);
        let p = st.point(&view, &n).expect("matched");
        assert!(
            (p.z - z_true).abs() < 0.01 * z_true,
            "z {} vs {z_true}",
            p.z
        );
        assert!((p.x / p.z - n.x).abs() < 1e-9 && (p.y / p.z - n.y).abs() < 1e-9);
        n_ok += 1;
    }
    assert_eq!(n_ok, 4);
    // A flat (textureless) view gives no point, never a guess.
    let flat = GrayImage::new(W, H, vec![90; W * H]).expect("flat");
    let fv = st.view(&flat, &flat).expect("view");
    assert!(st.point(&fv, &Vector2::new(0.0, 0.0)).is_none());
}

#[test]
fn lateral_motion_scale_from_two_stereo_views() {
    let b = 0.1;
    let mut st = rig(b);
    let t = texture(7);
    let (d, shift) = (16usize, 8usize);
    let z = F * b / d as f64;
    // Camera 2 moved by s to the right: X_2 = X_1 − s e_x, image content shifts by f s / Z.
    let s_true = shift as f64 * z / F;
    let prev = st
        .view(&shifted(&t, 40), &shifted(&t, 40 + d))
        .expect("prev");
    let cur = st
        .view(&shifted(&t, 40 + shift), &shifted(&t, 40 + shift + d))
        .expect("cur");
    let mut n1 = Vec::new();
    let mut n2 = Vec::new();
    for k in 0..60 {
        let (u, v) = (60.0 + (k % 10) as f64 * 20.0, 30.0 + (k / 10) as f64 * 30.0);
        n1.push(Vector2::new((u - 159.5) / F, (v - 119.5) / F));
        n2.push(Vector2::new(
            (u - shift as f64 - 159.5) / F,
            (v - 119.5) / F,
        ));
    }
    let r = Matrix3::identity();
    let t_unit = Vector3::new(-1.0, 0.0, 0.0);
    let s = st.scale(&prev, &cur, &r, &t_unit, &n1, &n2).expect("scale");
    assert!((s - s_true).abs() < 0.01 * s_true, "s {s} vs {s_true}");
    assert_eq!((st.scaled, st.failed), (1, 0));
    // Pointing t̂ the other way makes every vote negative: no scale.
    assert!(st.scale(&prev, &cur, &r, &-t_unit, &n1, &n2).is_none());
    assert_eq!(st.failed, 1);
}

#[test]
fn body_distance_inverts_the_encoder_scale_choice() {
    let mount = crate::vo::extrinsics::test_mount();
    for &(dx, dy, dth) in &[(0.084, 0.0, 0.0), (0.05, 0.01, 0.2), (0.1, -0.02, -0.3)] {
        let b_t_c = mount.b_t_c();
        let b1_t_b2 = Isometry3::from_parts(
            Translation3::new(dx, dy, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), dth),
        );
        let c2_t_c1 = (b_t_c.inverse() * b1_t_b2 * b_t_c).inverse();
        let r = c2_t_c1.rotation.to_rotation_matrix().into_inner();
        let t = c2_t_c1.translation.vector;
        let d = body_distance(&mount, &r, &(t / t.norm()), t.norm());
        assert!((d - f64::hypot(dx, dy)).abs() < 1e-12);
    }
}

#[test]
fn bad_configuration_is_an_error() {
    let c = cal();
    let bad = StereoScaleConfig {
        block: 4,
        ..StereoScaleConfig::default()
    };
    let r = Rotation3::identity();
    let t = Vector3::new(-0.1, 0.0, 0.0);
    assert!(StereoScale::new(&c, &c, &r, &t, bad).is_err());
    assert!(StereoScale::new(&c, &c, &r, &Vector3::zeros(), StereoScaleConfig::default()).is_err());
}
