//! The cheirality test of a minimal sample (Nistér 2004, §3.4; thesis Eq 4.104–4.107 for the
//! full-data version): a solution E of the 5-point problem is physical only if, for one of its
//! four decompositions (R, ±t), the five points lie in front of both cameras. Solutions failing
//! it cannot be the true model of an all-inlier sample and are discarded before scoring.
//!
//! No SVD: with E scaled to singular values (1, 1, 0), t is the unit left null vector of E
//! (tᵀE = 0, the largest cross product of two columns) and the two rotations with
//! [±t]× R = ±E are R = cof(E) ∓ [t]× E, since cof([t]× R) = t tᵀ R and [t]×[t]× = t tᵀ − I
//! (Horn 1990). For X2 = R X1 + t, the depths of a match (x̃1, x̃2) follow from
//! z2 x̃2 = z1 R x̃1 + t: z1 = (t × x̃2)·(x̃2 × R x̃1) / ‖x̃2 × R x̃1‖², z2 = z1 (R x̃1)_z + t_z;
//! replacing t by −t negates both.

use nalgebra::{Matrix3, Vector3};

use crate::geometry::linalg::skew;

/// True when for some decomposition of `e` every match (x̃1, x̃2) (normalized coordinates) has
/// positive depth in both views. Only signs are needed: z1 has the sign of
/// (t × x̃2)·(x̃2 × R x̃1), and z2 that of the same times (R x̃1)_z plus t_z ‖x̃2 × R x̃1‖².
pub(super) fn sample_in_front(e: &Matrix3<f64>, x1: &[[f64; 2]], x2: &[[f64; 2]]) -> bool {
    let e = e * (std::f64::consts::SQRT_2 / e.norm());
    let cols = [e.column(0), e.column(1), e.column(2)];
    let Some(t) = [(0, 1), (0, 2), (1, 2)]
        .map(|(i, j)| cols[i].cross(&cols[j]))
        .into_iter()
        .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))
        .and_then(|t| t.try_normalize(0.0))
    else {
        return false;
    };
    let cof = Matrix3::from_fn(|i, j| {
        let (i1, i2, j1, j2) = ((i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3);
        e[(i1, j1)] * e[(i2, j2)] - e[(i1, j2)] * e[(i2, j1)]
    });
    let te = skew(&t) * e;
    [cof - te, cof + te].iter().any(|r| {
        let (mut pos, mut neg) = (true, true);
        for (p1, p2) in x1.iter().zip(x2) {
            let w = r * Vector3::new(p1[0], p1[1], 1.0);
            let x2h = Vector3::new(p2[0], p2[1], 1.0);
            let a = x2h.cross(&w);
            let s1 = t.cross(&x2h).dot(&a);
            let s2 = s1 * w.z + t.z * a.norm_squared();
            pos &= s1 > 0.0 && s2 > 0.0;
            neg &= s1 < 0.0 && s2 < 0.0;
            if !(pos || neg) {
                return false;
            }
        }
        true
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn true_pose_passes_and_points_behind_fail() {
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        for trial in 0..200 {
            let r = *Rotation3::new(Vector3::from_fn(|_, _| rng.random_range(-0.4..0.4))).matrix();
            let t = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let (mut x1, mut x2) = (vec![], vec![]);
            for k in 0..5 {
                let p = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(2.0..6.0),
                );
                // In the second half of the trials one point is behind both cameras.
                let p = if trial % 2 == 1 && k == 2 { -p } else { p };
                let q = r * p + t;
                x1.push([p.x / p.z, p.y / p.z]);
                x2.push([q.x / q.z, q.y / q.z]);
            }
            let e = skew(&t) * r * rng.random_range(-3.0..3.0);
            // A point behind camera 1 triangulates with z1 < 0 for the true pose, and the other
            // decompositions put the other points behind: no decomposition is valid.
            let ok = sample_in_front(&e, &x1, &x2);
            assert_eq!(ok, trial % 2 == 0, "trial {trial}");
        }
    }
}
