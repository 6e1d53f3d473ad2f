//! End to end: a misaligned rig of two *distorted* cameras (1° yaw, 0.5° roll, 0.3° pitch,
//! 4 mm vertical offset) views a textured wall; the original images are rendered by exact ray
//! casting through each camera's distortion model, rectified with the remap tables, matched,
//! and the depth is compared with the true depth along the rectified optical axis.

use nalgebra::{Rotation3, Vector2, Vector3};
use slam::stereo::{
    disparity_to_depth, match_blocks, rectify_rig, remap_bilinear, BlockMatchConfig, Search,
};
use slam::{Calibration, GrayImage};

fn lattice(i: i64, j: i64, seed: u64) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ seed.wrapping_mul(0x1656_67B1_9E37_79F9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn texture(s: f64, t: f64) -> f64 {
    let mut v = 0.0;
    for (k, (cell, amp)) in [(0.06, 0.5), (0.03, 0.3), (0.015, 0.2)].iter().enumerate() {
        let (x, y) = (s / cell, t / cell);
        let (i, j) = (x.floor(), y.floor());
        let (fx, fy) = (x - i, y - j);
        let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
        let (i, j, seed) = (i as i64, j as i64, 31 + k as u64);
        let top = lattice(i, j, seed) * (1.0 - sx) + lattice(i + 1, j, seed) * sx;
        let bot = lattice(i, j + 1, seed) * (1.0 - sx) + lattice(i + 1, j + 1, seed) * sx;
        v += amp * (top * (1.0 - sy) + bot * sy);
    }
    v
}

const WALL_Z: f64 = 2.5;

/// Renders camera `cal` whose frame maps camera-1 points as X = rot X1 + t (2×2 supersampling).
fn render(cal: &Calibration, rot: &Rotation3<f64>, t: &Vector3<f64>) -> GrayImage {
    let centre = -(rot.inverse() * t);
    GrayImage::from_fn(cal.width, cal.height, |x, y| {
        let mut acc = 0.0;
        for (du, dv) in [(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)] {
            let n = cal.pixel_to_normalized(Vector2::new(x as f64 + du, y as f64 + dv));
            let dir = rot.inverse() * Vector3::new(n.x, n.y, 1.0);
            let p = centre + dir * ((WALL_Z - centre.z) / dir.z);
            acc += texture(p.x, p.y);
        }
        (20.0 + 215.0 * acc / 4.0).round() as u8
    })
}

#[test]
fn distorted_misaligned_rig_rectify_match_depth() {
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
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), deg)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5 * deg)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3 * deg);
    let t = -(r * Vector3::new(0.12, 0.004, 0.002));
    let img_l = render(&left, &Rotation3::identity(), &Vector3::zeros());
    let img_r = render(&right, &r, &t);
    let rig = rectify_rig(&left, &right, &r, &t).unwrap();
    let rl = remap_bilinear(&img_l, &rig.map_left).unwrap();
    let rr = remap_bilinear(&img_r, &rig.map_right).unwrap();
    assert_eq!(
        rig.rectify_images(&img_l, &img_r).unwrap(),
        (rl.clone(), rr.clone())
    );
    assert!(rig
        .rectify_images(&img_r, &GrayImage::filled(10, 10, 0))
        .is_err());
    let f = rig.focal_px();
    let cfg = BlockMatchConfig {
        max_disp: 64,
        ..BlockMatchConfig::default()
    };
    for search in [Search::Exhaustive, Search::Diamond { max_dy: 0 }] {
        let disp = match_blocks(&rl, &rr, &BlockMatchConfig { search, ..cfg }).unwrap();
        let depth = disparity_to_depth(&disp, f, rig.baseline_m).unwrap();
        let k_inv = rig.k_new.try_inverse().unwrap();
        let (mut n, mut valid) = (0usize, 0usize);
        let mut rel = Vec::new();
        for v in 10..rig.height - 10 {
            for u in 80..rig.width - 10 {
                // Only pixels with a source in both original images count as textured region.
                let i = v * rig.width + u;
                if !(rig.map_left.valid[i] && rig.map_right.valid[i]) {
                    continue;
                }
                let ray_rect = k_inv * Vector3::new(u as f64, v as f64, 1.0);
                let ray1 = rig.r1_rect.inverse() * ray_rect;
                let z_true = (ray_rect * (WALL_Z / ray1.z)).z;
                // The right match must also be inside the right rectified image's valid area.
                let ur = u as f64 - f * rig.baseline_m / z_true;
                if ur < 10.0 || !rig.map_right.valid[v * rig.width + ur as usize] {
                    continue;
                }
                n += 1;
                if let Some(z) = depth.get(u, v) {
                    valid += 1;
                    rel.push(((z as f64 - z_true) / z_true).abs());
                }
            }
        }
        rel.sort_by(f64::total_cmp);
        let frac = valid as f64 / n as f64;
        let med = rel[rel.len() / 2];
        let p95 = rel[rel.len() * 95 / 100];
        println!(
            "{search:?}: f_new {f:.1} px, valid {:.1} % of {n}, median |dZ|/Z {:.3} %, p95 {:.3} %",
            100.0 * frac,
            100.0 * med,
            100.0 * p95
        );
        assert!(frac >= 0.9, "valid fraction {frac}");
        assert!(med <= 0.02, "median relative depth error {med}");
    }
}
