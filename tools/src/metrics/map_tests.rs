use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

fn world(text: &str) -> WorldSpec {
    ron::from_str(text).unwrap()
}

/// An L-shaped closed wall (its closing segment too), a yawed box and a tilted quad.
fn sample_world() -> WorldSpec {
    world(
        "(walls: [(points: [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0)], closed: true, height_m: 2.0,
                   texture: Uniform(gray: 100))],
          boxes: [(center: (1.0, 3.0), size: (0.4, 0.2), yaw_deg: 30.0, height_m: 0.3,
                   texture: Uniform(gray: 100))],
          quads: [(center: (-1.0, -1.0, 0.7), rpy_deg: (20.0, -35.0, 60.0), size: (0.5, 0.3),
                   texture: Uniform(gray: 100))],
          ceiling: Some((height_m: 4.0, texture: Uniform(gray: 100))))",
    )
}

#[test]
fn distances_to_walls_edges_floor_and_ceiling_are_exact() {
    let s = Surfaces::from_world(&sample_world());
    // On the wall, 3 cm in front of it, beyond its end, above its top, on the floor and near
    // the ceiling.
    let cases = [
        (Vector3::new(1.0, 0.0, 1.0), 0.0),
        (Vector3::new(1.0, -0.03, 1.0), 0.03),
        (Vector3::new(-0.3, -0.4, 1.0), 0.5),
        (Vector3::new(1.0, -0.3, 2.4), 0.5),
        (Vector3::new(7.0, 7.0, 0.0), 0.0),
        (Vector3::new(7.0, 7.0, 3.9), 0.1),
        // The closing segment (2, 1) → (0, 0), 5 cm off along its normal (−1, 2)/√5.
        (
            Vector3::new(1.0, 0.5, 1.0) + Vector3::new(-1.0, 2.0, 0.0) / 5f64.sqrt() * 0.05,
            0.05,
        ),
        // The box top, 2 cm above its centre.
        (Vector3::new(1.0, 3.0, 0.32), 0.02),
    ];
    for (p, want) in cases {
        let got = s.distance_m(&p);
        assert!((got - want).abs() < 1e-12, "{p:?}: {got} vs {want}");
    }
}

#[test]
fn distance_equals_brute_force_sampling_of_the_surfaces() {
    // Every rectangle sampled on a 2 mm grid (and the floor and ceiling planes exactly): the
    // nearest sample is at most half a grid diagonal (1.5 mm) farther than the true distance.
    let spec = sample_world();
    let s = Surfaces::from_world(&spec);
    let step = 0.002;
    let mut samples: Vec<Vector3<f64>> = Vec::new();
    for r in &s.rects {
        let (nu, nv) = (
            (2.0 * r.half.0 / step) as i32,
            (2.0 * r.half.1 / step) as i32,
        );
        for i in 0..=nu {
            for j in 0..=nv {
                let u = -r.half.0 + 2.0 * r.half.0 * f64::from(i) / f64::from(nu);
                let v = -r.half.1 + 2.0 * r.half.1 * f64::from(j) / f64::from(nv);
                samples.push(r.center + r.ex * u + r.ey * v);
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..40 {
        let p = Vector3::new(
            rng.random_range(-1.5..2.5),
            rng.random_range(-1.5..3.5),
            rng.random_range(0.3..1.2),
        );
        let brute = samples
            .iter()
            .map(|q| (p - q).norm())
            .fold(p.z.abs().min((p.z - 4.0).abs()), f64::min);
        let got = s.distance_m(&p);
        assert!(got <= brute + 1e-12, "{p:?}: {got} > {brute}");
        assert!(brute - got <= 0.0015, "{p:?}: {got} vs {brute}");
    }
}

#[test]
fn stats_are_rms_median_and_fraction_within() {
    let st = map_stats(&[0.01, 0.03, 0.0, 0.02], &[0.01, 0.01, 0.0, 0.02], 0.02).unwrap();
    assert_eq!(st.points, 4);
    assert!((st.rms_m - (0.0014f64 / 4.0).sqrt()).abs() < 1e-15);
    assert!((st.median_m - 0.015).abs() < 1e-15);
    assert_eq!(st.within, 0.75);
    // 0.01 ≤ 0.02 and 0 ≤ 0 and 0.02 ≤ 0.04, but 0.03 > 0.02.
    assert_eq!(st.within_2sigma, 0.75);
    assert!(map_stats(&[], &[], 0.02).is_none());
    assert!(map_stats(&[0.01], &[], 0.02).is_none());
}

#[test]
fn box_sides_top_and_quad_edges_are_exact() {
    let s = Surfaces::from_world(&sample_world());
    // The box: centre (1, 3), half sizes 0.2 × 0.1, yawed 30°, 0.3 m tall.
    let (sn, cs) = 30f64.to_radians().sin_cos();
    let (bx, by) = (Vector3::new(cs, sn, 0.0), Vector3::new(-sn, cs, 0.0));
    let bc = Vector3::new(1.0, 3.0, 0.15);
    // The quad: its axes are the columns of the roll–pitch–yaw rotation, half sizes 0.25 × 0.15.
    let r = Rotation3::from_euler_angles(
        20f64.to_radians(),
        (-35f64).to_radians(),
        60f64.to_radians(),
    );
    let m = r.matrix();
    let (qx, qy, qn) = (
        m.column(0).into_owned(),
        m.column(1).into_owned(),
        m.column(2).into_owned(),
    );
    let qc = Vector3::new(-1.0, -1.0, 0.7);
    let cases = [
        // 5 cm outside each side of the box at mid height (floor 15 cm below), 4 cm for the
        // long sides.
        (bc + bx * 0.25, 0.05),
        (bc - bx * 0.25, 0.05),
        (bc + by * 0.14, 0.04),
        (bc - by * 0.14, 0.04),
        // 2 cm above the top, inside its footprint near a corner (the nearest side is 2.8 cm).
        (
            bc + bx * 0.15 + by * 0.08 + Vector3::new(0.0, 0.0, 0.17),
            0.02,
        ),
        (
            bc - bx * 0.15 - by * 0.08 + Vector3::new(0.0, 0.0, 0.17),
            0.02,
        ),
        // The quad: 4 cm in front inside, 3 cm beyond an edge and 4 cm off (5 cm), both axes.
        (qc + qx * 0.1 - qy * 0.05 + qn * 0.04, 0.04),
        (qc + qx * 0.28 + qn * 0.04, 0.05),
        (qc - qy * 0.18 - qn * 0.04, 0.05),
    ];
    for (p, want) in cases {
        let got = s.distance_m(&p);
        assert!((got - want).abs() < 1e-12, "{p:?}: {got} vs {want}");
    }
}

#[test]
fn degenerate_and_open_walls_add_no_surfaces() {
    // An open polyline of 3 points is 2 rectangles (no closing segment); a repeated point and a
    // zero-height wall add none; a closed "polygon" of 2 points is its one segment, once.
    let w = world(
        "(walls: [(points: [(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (1.0, 1.0)], height_m: 1.0,
                   texture: Uniform(gray: 1)),
                  (points: [(3.0, 0.0), (4.0, 0.0)], height_m: 0.0, texture: Uniform(gray: 1)),
                  (points: [(5.0, 0.0), (6.0, 0.0)], closed: true, height_m: 1.0,
                   texture: Uniform(gray: 1))])",
    );
    let s = Surfaces::from_world(&w);
    assert_eq!(s.rects.len(), 3);
    // (½, ½, ½) lies on the missing closing diagonal; both walls and the floor are 0.5 m away.
    assert!((s.distance_m(&Vector3::new(0.5, 0.5, 0.5)) - 0.5).abs() < 1e-12);
}

#[test]
fn odd_and_two_point_medians() {
    let st = map_stats(&[0.03, 0.01, 0.02], &[0.0; 3], 0.02).unwrap();
    assert_eq!(st.median_m, 0.02);
    let st = map_stats(&[0.03, 0.01], &[0.0; 2], 0.02).unwrap();
    assert!((st.median_m - 0.02).abs() < 1e-15);
}
