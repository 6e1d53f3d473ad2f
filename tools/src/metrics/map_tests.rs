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
