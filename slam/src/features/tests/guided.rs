use super::super::guided::*;
use super::super::matching::{match_descriptors, MatchConfig};
use crate::{hamming, Descriptor, SlamError};
use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// F = K⁻ᵀ [t]ₓ R K⁻¹ of the thesis camera for a camera motion (R, t).
fn fundamental(r: &Rotation3<f64>, t: &Vector3<f64>) -> Matrix3<f64> {
    let k = Matrix3::new(
        816.2478, 0.0, 301.3167, 0.0, 809.7487, 242.6526, 0.0, 0.0, 1.0,
    );
    let ki = k.try_inverse().expect("K");
    ki.transpose() * t.cross_matrix() * r.matrix() * ki
}

/// Random points in a 640×480 image and descriptors drawn from a small set, so that many
/// distances tie.
fn scene(seed: u64, n: usize) -> (Vec<Vector2<f64>>, Vec<Descriptor>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pool: Vec<Descriptor> = (0..12)
        .map(|_| std::array::from_fn(|_| rng.random::<u64>()))
        .collect();
    (0..n)
        .map(|_| {
            let p = Vector2::new(rng.random_range(0.0..640.0), rng.random_range(0.0..480.0));
            let mut d = pool[rng.random_range(0..pool.len())];
            d[rng.random_range(0..4)] ^= 1 << rng.random_range(0..8u32);
            (p, d)
        })
        .unzip()
}

/// The reference: every pair, in index order, the same updates as the brute-force matcher.
fn reference(
    qp: &[Vector2<f64>],
    q: &[Descriptor],
    tp: &[Vector2<f64>],
    t: &[Descriptor],
    f: &Matrix3<f64>,
    band: f64,
) -> BandNeighbours {
    let mut rows = vec![(u32::MAX, usize::MAX, u32::MAX); q.len()];
    let mut cols = vec![(u32::MAX, usize::MAX); t.len()];
    for i in 0..q.len() {
        let l = f * Vector3::new(qp[i].x, qp[i].y, 1.0);
        let n = l.x.hypot(l.y);
        for j in 0..t.len() {
            if (l.x * tp[j].x + l.y * tp[j].y + l.z).abs() / n > band {
                continue;
            }
            let d = hamming(&q[i], &t[j]);
            let r = &mut rows[i];
            if d < r.0 {
                *r = (d, j, r.0);
            } else if d < r.2 {
                r.2 = d;
            }
            if d < cols[j].0 {
                cols[j] = (d, i);
            }
        }
    }
    BandNeighbours { rows, cols }
}

#[test]
fn band_tables_equal_the_all_pairs_reference_ties_included() {
    let motions = [
        (
            Rotation3::from_euler_angles(0.0, 0.02, 0.0),
            Vector3::new(0.3, 0.0, 1.0),
        ),
        (
            Rotation3::from_euler_angles(0.01, -0.3, 0.02),
            Vector3::new(-1.0, 0.05, 0.2),
        ),
        (Rotation3::identity(), Vector3::new(0.0, 1.0, 0.1)),
    ];
    for (k, (r, t)) in motions.iter().enumerate() {
        let f = fundamental(r, t);
        for (n, m) in [(0, 5), (5, 0), (1, 1), (300, 280), (1500, 1400)] {
            let (qp, q) = scene(10 + k as u64, n);
            let (tp, td) = scene(20 + k as u64, m);
            for band in [0.5, 2.0, 40.0] {
                let got = band_neighbours(&qp, &q, &tp, &td, &f, band).expect("valid");
                let want = reference(&qp, &q, &tp, &td, &f, band);
                assert_eq!(got, want, "motion {k}, {n} × {m}, band {band}");
            }
        }
    }
}

/// With a band wider than the image, every pair is a candidate and the result is the
/// brute-force matcher's, match for match.
#[test]
fn a_band_covering_the_image_gives_the_brute_force_matches() {
    let f = fundamental(
        &Rotation3::from_euler_angles(0.0, 0.1, 0.0),
        &Vector3::new(1.0, 0.0, 0.3),
    );
    let (qp, q) = scene(3, 900);
    let (tp, t) = scene(4, 800);
    for cfg in [
        MatchConfig::default(),
        MatchConfig {
            cross_check: false,
            max_distance: 256,
            ratio: Some(0.9),
        },
    ] {
        let guided = match_guided(&qp, &q, &tp, &t, &f, 1e6, &cfg).expect("valid");
        assert_eq!(guided, match_descriptors(&q, &t, &cfg));
    }
}

/// Points on their true epipolar lines, among look-alike distractors off them: the band keeps
/// every true pair, where brute force loses the pairs a distractor beats.
#[test]
fn the_band_keeps_true_pairs_that_distractors_steal_from_brute_force() {
    let (r, t) = (
        Rotation3::from_euler_angles(0.0, 0.05, 0.0),
        Vector3::new(0.2, 0.0, 1.0),
    );
    let f = fundamental(&r, &t);
    let k = Matrix3::new(
        816.2478, 0.0, 301.3167, 0.0, 809.7487, 242.6526, 0.0, 0.0, 1.0,
    );
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut qp, mut q, mut tp, mut td) = (vec![], vec![], vec![], vec![]);
    let mut truth = vec![];
    while qp.len() < 400 {
        let xw = Vector3::new(
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.0..1.0),
            rng.random_range(3.0..6.0),
        );
        let (p1, x2) = (k * xw, k * (r * xw + t));
        let (p1, p2) = (p1.xy() / p1.z, x2.xy() / x2.z);
        if !(0.0..640.0).contains(&p2.x) || !(0.0..480.0).contains(&p2.y) {
            continue;
        }
        let d: Descriptor = std::array::from_fn(|_| rng.random::<u64>());
        let mut seen = d;
        seen[0] ^= 0b111; // 3 bits of appearance change
        truth.push((qp.len(), tp.len()));
        qp.push(p1);
        q.push(d);
        tp.push(p2);
        td.push(seen);
        // A look-alike 40 px off the epipolar line, 1 bit from the query.
        let mut fake = d;
        fake[1] ^= 1;
        let l = f * Vector3::new(p1.x, p1.y, 1.0);
        let nrm = Vector2::new(l.x, l.y).normalize();
        tp.push(p2 + 40.0 * nrm);
        td.push(fake);
    }
    let cfg = MatchConfig::default();
    let kept = |m: &[super::super::matching::Match]| {
        truth
            .iter()
            .filter(|&&(i, j)| m.iter().any(|x| x.query == i && x.train == j))
            .count()
    };
    let guided = match_guided(&qp, &q, &tp, &td, &f, 2.0, &cfg).expect("valid");
    assert_eq!(kept(&guided), truth.len());
    assert_eq!(guided.len(), truth.len());
    assert_eq!(kept(&match_descriptors(&q, &td, &cfg)), 0);
}

#[test]
fn bad_input_names_its_field() {
    let f = Matrix3::identity();
    let (p, d) = scene(1, 3);
    let name = |r: Result<BandNeighbours, SlamError>| match r {
        Err(SlamError::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    for band in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(name(band_neighbours(&p, &d, &p, &d, &f, band)), "band_px");
    }
    assert_eq!(
        name(band_neighbours(&p[..2], &d, &p, &d, &f, 1.0)),
        "guided matching points"
    );
    let mut far = p.clone();
    far[1].y = 1e12;
    assert_eq!(
        name(band_neighbours(&p, &d, &far, &d, &f, 1.0)),
        "guided matching points"
    );
    let mut bad = p.clone();
    bad[1].x = f64::NAN;
    assert_eq!(
        name(band_neighbours(&bad, &d, &p, &d, &f, 1.0)),
        "guided matching points"
    );
}
