//! Keyframe landmarks: 3D points triangulated from a keyframe pair whose metric body motion is
//! known (the fused estimate, translation scaled by the encoders). They let a later loop be
//! verified metrically (planar PnP, [`super::loops::pnp`]) instead of only up to scale.
//!
//! Frames: `u = (dx, dy, dθ)` is the body motion from keyframe 1 to keyframe 2 in body-1
//! coordinates (x forward, y left). The camera sits at `b_T_c` (body ← optical, optical x right,
//! y down, z forward), so camera 2 in camera 1 is `c1_T_c2 = b_T_c⁻¹ · B(u) · b_T_c`, i.e.
//! `X₁ = R X₂ + t`. With unit-less rays `f = (x, y, 1)` from the normalized coordinates, the
//! midpoint-free linear triangulation solves `d₁ f₁ = d₂ R f₂ + t` for the depths (d₁, d₂) in the
//! least-squares sense (thesis Eq 4.64–4.71 in its two-ray form). A point is kept only when both
//! depths are positive, the rays subtend at least `min_parallax_rad` (depth σ grows as
//! 1/parallax) and it reprojects into both views within `max_residual`.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};

use super::extrinsics::CameraMount;

/// A keypoint of a keyframe: the index of its point and descriptor in the keyframe's
/// features. A landmark is known by its keyframe and this id (a keyframe keeps at most one
/// landmark per feature). Typed (like rapier's handles) so that it cannot be mixed up with a
/// keyframe, a match index or a count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FeatureId(pub usize);

impl FeatureId {
    /// The index into the keyframe's points and descriptors.
    #[inline]
    pub fn index(self) -> usize {
        self.0
    }
}

/// A triangulated keyframe point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmark {
    /// The keypoint (and descriptor) of its keyframe it was triangulated from.
    pub feature: FeatureId,
    /// The point in that keyframe's optical frame, metres.
    pub p_c: Vector3<f64>,
    /// σ of its distance along the ray, metres (from the parallax, see [`depth_sigma`]).
    pub sigma_depth_m: f64,
    /// The keyframe it was triangulated with, as an offset from its own (+1, −1, +span).
    pub partner_offset: isize,
    /// Where that keyframe sees it (ideal normalized coordinates).
    pub partner_obs: Vector2<f64>,
}

/// First-order σ of a triangulated point's distance `d` along its ray: an angular error
/// `sigma_angle` of either ray moves the intersection by about d·σ/β along the ray for a
/// parallax angle β between the rays (√2 for the two rays' independent errors).
pub fn depth_sigma(distance_m: f64, parallax_rad: f64, sigma_angle_rad: f64) -> f64 {
    distance_m * sigma_angle_rad * std::f64::consts::SQRT_2 / parallax_rad.sin().max(1e-9)
}

/// Body motion `u = (dx, dy, dθ)` as a 3D isometry (body 1 ← body 2).
pub fn body_isometry(u: &Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(u.x, u.y, 0.0),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&Vector3::z_axis(), u.z)),
    )
}

/// Camera 2 in camera 1 (`X₁ = R X₂ + t`) for the body motion `u` from keyframe 1 to 2.
pub fn camera_motion(mount: &CameraMount, u: &Vector3<f64>) -> Isometry3<f64> {
    let b_t_c = mount.b_t_c();
    b_t_c.inverse() * body_isometry(u) * b_t_c
}

/// Triangulates inlier correspondences (`n1[k]` in view 1, `n2[k]` in view 2, ideal normalized
/// coordinates) given the metric body motion `u` from view 1 to view 2. Returns, for each pair,
/// the point in camera-1 coordinates and the parallax angle of its rays, or `None` when it fails
/// the checks in the module docs.
pub fn triangulate_pairs(
    mount: &CameraMount,
    u: &Vector3<f64>,
    n1: &[Vector2<f64>],
    n2: &[Vector2<f64>],
    min_parallax_rad: f64,
    max_residual: f64,
) -> Vec<Option<(Vector3<f64>, f64)>> {
    let c1_t_c2 = camera_motion(mount, u);
    let r: Matrix3<f64> = c1_t_c2.rotation.to_rotation_matrix().into_inner();
    let t = c1_t_c2.translation.vector;
    n1.iter()
        .zip(n2)
        .map(|(a, b)| {
            let f1 = Vector3::new(a.x, a.y, 1.0);
            let g2 = r * Vector3::new(b.x, b.y, 1.0);
            let cos = f1.dot(&g2) / (f1.norm() * g2.norm());
            let parallax = cos.clamp(-1.0, 1.0).acos();
            if parallax < min_parallax_rad {
                return None;
            }
            // Normal equations of [f1, −g2] (d1, d2)ᵀ = t.
            let (a11, a12, a22) = (f1.dot(&f1), -f1.dot(&g2), g2.dot(&g2));
            let (b1, b2) = (f1.dot(&t), -g2.dot(&t));
            let det = a11 * a22 - a12 * a12;
            if det.abs() < 1e-12 {
                return None;
            }
            let d1 = (b1 * a22 - a12 * b2) / det;
            let d2 = (a11 * b2 - a12 * b1) / det;
            if !(d1 > 0.0 && d2 > 0.0 && d1.is_finite() && d2.is_finite()) {
                return None;
            }
            // The point: midpoint of the two ray points, in camera 1.
            let p1 = 0.5 * (f1 * d1 + (g2 * d2 + t));
            let p2 = c1_t_c2.inverse_transform_point(&p1.into()).coords;
            let e1 = (Vector2::new(p1.x / p1.z, p1.y / p1.z) - a).norm();
            let e2 = (Vector2::new(p2.x / p2.z, p2.y / p2.z) - b).norm();
            (p1.z > 0.0 && p2.z > 0.0 && e1 <= max_residual && e2 <= max_residual)
                .then_some((p1, parallax))
        })
        .collect()
}

/// Landmarks of both keyframes of a fused pair: the inlier correspondences `pairs` (feature
/// indices in keyframe 1 and 2) with their normalized points `n = (n1, n2)`, triangulated with the
/// metric body motion `u` from 1 to 2 (see [`triangulate_pairs`] for `min_parallax_rad` and
/// `max_residual`). Returns keyframe 1's landmarks (partner +1) and keyframe 2's (partner −1),
/// with depth σ from the parallax and the keypoint angle σ `sigma_angle`.
pub fn pair_landmarks(
    mount: &CameraMount,
    u: &Vector3<f64>,
    pairs: &[(usize, usize)],
    n: (&[Vector2<f64>], &[Vector2<f64>]),
    min_parallax_rad: f64,
    max_residual: f64,
    sigma_angle: f64,
) -> (Vec<Landmark>, Vec<Landmark>) {
    let pts = triangulate_pairs(mount, u, n.0, n.1, min_parallax_rad, max_residual);
    let c1_t_c2 = camera_motion(mount, u);
    let (mut forward, mut backward) = (Vec::new(), Vec::new());
    for (k, (&(a, b), p)) in pairs.iter().zip(pts).enumerate() {
        if let Some((p_c, parallax)) = p {
            let q = c1_t_c2.inverse_transform_point(&p_c.into()).coords;
            forward.push(Landmark {
                feature: FeatureId(a),
                p_c,
                sigma_depth_m: depth_sigma(p_c.norm(), parallax, sigma_angle),
                partner_offset: 1,
                partner_obs: n.1[k],
            });
            backward.push(Landmark {
                feature: FeatureId(b),
                p_c: q,
                sigma_depth_m: depth_sigma(q.norm(), parallax, sigma_angle),
                partner_offset: -1,
                partner_obs: n.0[k],
            });
        }
    }
    (forward, backward)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project(p: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(p.x / p.z, p.y / p.z)
    }

    /// Exact data: points in front of the camera, seen from two body poses, come back exactly.
    #[test]
    fn exact_points_are_recovered() {
        let mount = CameraMount::default();
        let u = Vector3::new(0.08, 0.01, 0.05);
        let c1_t_c2 = camera_motion(&mount, &u);
        let mut n1 = Vec::new();
        let mut n2 = Vec::new();
        let mut truth = Vec::new();
        for i in 0..50 {
            let f = i as f64;
            let p = Vector3::new(-0.6 + 0.025 * f, 0.2 * (f * 0.7).sin(), 1.0 + 0.03 * f);
            let q = c1_t_c2.inverse_transform_point(&p.into()).coords;
            n1.push(project(&p));
            n2.push(project(&q));
            truth.push(p);
        }
        let got = triangulate_pairs(&mount, &u, &n1, &n2, 0.0, 1e-9);
        let mut worst: f64 = 0.0;
        let mut n = 0;
        for (g, t) in got.iter().zip(&truth) {
            if let Some((g, _)) = g {
                worst = worst.max((g - t).norm());
                n += 1;
            }
        }
        assert!(n >= 48, "only {n} of 50 triangulated");
        assert!(worst < 1e-9, "worst error {worst} m");
    }

    /// Noisy data: 0.3 px noise at fx 816 gives depth errors of a few percent at ≥ 2° parallax;
    /// points without parallax (on the epipole) are refused rather than guessed.
    #[test]
    fn noisy_points_meet_tolerance_and_no_parallax_is_refused() {
        use rand::{RngExt, SeedableRng};
        let mount = CameraMount::default();
        let u = Vector3::new(0.3, 0.0, 0.0);
        let c1_t_c2 = camera_motion(&mount, &u);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let sigma = 0.3 / 816.0;
        let (mut n1, mut n2, mut truth) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..200 {
            let f = i as f64 / 200.0;
            let p = Vector3::new(
                -0.8 + 1.6 * f,
                0.3 * (f * 9.0).sin(),
                1.5 + 0.5 * (f * 5.0).cos(),
            );
            let q = c1_t_c2.inverse_transform_point(&p.into()).coords;
            let noise = |rng: &mut rand_chacha::ChaCha8Rng| {
                let a: f64 = rng.random_range(-1.0..1.0);
                let b: f64 = rng.random_range(-1.0..1.0);
                Vector2::new(a, b) * sigma * 3f64.sqrt()
            };
            n1.push(project(&p) + noise(&mut rng));
            n2.push(project(&q) + noise(&mut rng));
            truth.push(p);
        }
        let got = triangulate_pairs(&mount, &u, &n1, &n2, 2f64.to_radians(), 5.0 * sigma);
        let mut rel: Vec<f64> = got
            .iter()
            .zip(&truth)
            .filter_map(|(g, t)| g.map(|(g, _)| (g - t).norm() / t.norm()))
            .collect();
        assert!(rel.len() >= 100, "{} kept", rel.len());
        rel.sort_by(|a, b| a.total_cmp(b));
        let median = rel[rel.len() / 2];
        assert!(median < 0.02, "median relative error {median}");
        // On the epipole (straight ahead of a forward motion) the depth is unobservable.
        let ahead = triangulate_pairs(
            &mount,
            &u,
            &[Vector2::new(0.0, 0.0)],
            &[Vector2::new(0.0, 0.0)],
            1f64.to_radians(),
            1.0,
        );
        assert_eq!(ahead, vec![None]);
    }
}
