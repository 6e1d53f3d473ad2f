//! Translation scale of the monocular VO from a stereo rig instead of the encoders (thesis §4.3.1
//! Eq 4.71, §4.3.3 Eq 4.108–4.119 applied to the VO of §5.6).
//!
//! Two-view geometry between keyframes k−1 and k gives `X_k = R X_{k−1} + s t̂` with an unknown
//! scale s. At every keyframe the stereo pair is rectified ([`crate::stereo::rectify_rig`]) and the
//! VO's inlier features are triangulated sparsely: the undistorted normalized point `n` of the left
//! camera maps to the rectified pixel `k_new · (r1_rect (n, 1))`, its S×S SAD block (Eq 4.117) is
//! searched along the same rectified row of the right image for d ∈ [1, max_disp), with the
//! uniqueness, left–right and sub-pixel checks of [`crate::stereo::block_match`], and
//! `Z = f b / d` (Eq 4.71) gives the point `P = r1_rectᵀ (Z (u − cx)/f, Z (v − cy)/f, Z)` in the
//! raw left camera frame.
//!
//! With a correspondence triangulated in both keyframes, `P_k − R P_{k−1} = s t̂` (3D–3D), so
//! each one votes `s_i = t̂ · (P_k − R P_{k−1})`; votes whose residual perpendicular to t̂ exceeds
//! `max_residual_m + max_residual_rel · Z` are outliers (wrong stereo matches). The scale is the
//! median vote, accepted when at least `min_points` votes remain and it is positive.
//!
//! The camera scale s is turned into the planar body distance the rest of the VO expects with the
//! mount, exactly as [`super::extrinsics::body_motion_from_camera`] relates them:
//! `t_b = −R_bc Rᵀ t̂ · s + (p_bc − R_b1b2 p_bc)`, distance `‖t_b,xy‖`.

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::extrinsics::CameraMount;
use crate::camera::Calibration;
use crate::error::SlamError;
use crate::image::GrayImage;
use crate::stereo::{rectify_rig, RectifiedRig};

/// Where the VO takes the length of its translation from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ScaleSource {
    /// The encoder distance between keyframes (the thesis).
    #[default]
    Encoders,
    /// Stereo depth of the matched features (needs a rig, see [`StereoScale`]).
    Stereo,
}

/// Parameters of the sparse stereo triangulation and the scale vote.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StereoScaleConfig {
    /// Block side S (odd, 3–31).
    pub block: usize,
    /// Disparities searched: [1, max_disp).
    pub max_disp: i32,
    /// Minimum mean absolute horizontal gradient in the block, gray levels.
    pub min_texture: f64,
    /// Uniqueness margin: second-best cost (≥ 2 px away) must exceed (1 + u) × best.
    pub uniqueness: f64,
    /// Minimum consistent votes for a scale.
    pub min_points: usize,
    /// Absolute part of the outlier bound on the residual perpendicular to t̂, metres.
    pub max_residual_m: f64,
    /// Relative part (per metre of depth) of the outlier bound.
    pub max_residual_rel: f64,
}

impl Default for StereoScaleConfig {
    fn default() -> Self {
        StereoScaleConfig {
            block: 11,
            max_disp: 160,
            min_texture: 3.0,
            uniqueness: 0.1,
            min_points: 8,
            max_residual_m: 0.01,
            max_residual_rel: 0.02,
        }
    }
}

/// A rectified stereo pair of one keyframe.
#[derive(Debug, Clone)]
pub struct StereoView {
    left: GrayImage,
    right: GrayImage,
}

/// The stereo rig of the VO: rectification, sparse triangulation and the scale vote.
#[derive(Debug, Clone)]
pub struct StereoScale {
    rect: RectifiedRig,
    cfg: StereoScaleConfig,
    /// Keyframes whose scale came from stereo.
    pub scaled: usize,
    /// Keyframes where stereo gave no scale (too few consistent votes).
    pub failed: usize,
    /// The rectified pair of the current keyframe (the VO's last stored keyframe).
    prev: Option<StereoView>,
    /// The rectified pair of the keyframe being processed.
    pending: Option<StereoView>,
    /// The last planar distance obtained from stereo, the fallback when a vote fails.
    last_distance_m: Option<f64>,
}

impl StereoScale {
    /// A rig `X_r = R X_l + t` (metres) with both calibrations. Errors: invalid calibrations or
    /// configuration, or a rig that cannot be rectified.
    pub fn new(
        left: &Calibration,
        right: &Calibration,
        r: &Rotation3<f64>,
        t: &Vector3<f64>,
        cfg: StereoScaleConfig,
    ) -> Result<Self, SlamError> {
        if cfg.block.is_multiple_of(2) || !(3..=31).contains(&cfg.block) || cfg.max_disp < 4 {
            return Err(SlamError::InvalidParameter {
                name: "stereo_scale",
                reason: format!(
                    "block must be odd in [3, 31] and max_disp >= 4, got {} and {}",
                    cfg.block, cfg.max_disp
                ),
            });
        }
        let finite = [
            cfg.min_texture,
            cfg.uniqueness,
            cfg.max_residual_m,
            cfg.max_residual_rel,
        ];
        if !finite.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(SlamError::InvalidParameter {
                name: "stereo_scale",
                reason: "thresholds must be finite and non-negative".into(),
            });
        }
        Ok(StereoScale {
            rect: rectify_rig(left, right, r, t)?,
            cfg,
            scaled: 0,
            failed: 0,
            prev: None,
            pending: None,
            last_distance_m: None,
        })
    }

    /// The rectified rig.
    pub fn rig(&self) -> &RectifiedRig {
        &self.rect
    }

    /// Rectifies a raw (distorted) pair; errors when the sizes differ from the calibrations.
    pub fn view(&self, left: &GrayImage, right: &GrayImage) -> Result<StereoView, SlamError> {
        let (l, r) = self.rect.rectify_images(left, right)?;
        Ok(StereoView { left: l, right: r })
    }

    /// Rectifies the pair of the keyframe being processed (nothing when either image is missing
    /// or of the wrong size: that keyframe then gets no stereo scale).
    pub fn stage(&mut self, left: Option<&GrayImage>, right: Option<&GrayImage>) {
        self.pending = match (left, right) {
            (Some(l), Some(r)) => self.view(l, r).ok(),
            _ => None,
        };
    }

    /// The processed keyframe became the VO's reference keyframe: its pair is the next `prev`.
    pub fn commit(&mut self) {
        self.prev = self.pending.take();
    }

    /// The planar body distance between the stored keyframe and the one being processed, from
    /// the stereo scale of `motion`; when the vote fails, the last stereo distance, and before any
    /// stereo distance exists, `fallback_m`; zero when the two-view geometry found a pure rotation
    /// (a differential-drive robot turning in place).
    pub fn distance(
        &mut self,
        mount: &CameraMount,
        motion: &super::frontend::CameraMotion,
        fallback_m: f64,
    ) -> f64 {
        let s = match (self.prev.take(), self.pending.take()) {
            (Some(p), Some(c)) => {
                let (n1, n2) = &motion.inliers_normalized;
                let s = self.scale(&p, &c, &motion.r, &motion.t_unit, n1, n2);
                self.prev = Some(p);
                self.pending = Some(c);
                s
            }
            (p, c) => {
                self.prev = p;
                self.pending = c;
                self.failed += 1;
                None
            }
        };
        match s {
            Some(s) => {
                let d = body_distance(mount, &motion.r, &motion.t_unit, s);
                self.last_distance_m = Some(d);
                d
            }
            // Rotation only: the robot turned in place (differential drive), no translation.
            None if motion.pure_rotation => 0.0,
            None => self.last_distance_m.unwrap_or(fallback_m),
        }
    }

    /// SAD cost (Eq 4.117) of the left block at (x, y) against the right block at (x − d, y).
    fn sad(a: &GrayImage, b: &GrayImage, xa: usize, xb: usize, y: usize, r: usize) -> u32 {
        let mut s = 0u32;
        for yy in y - r..=y + r {
            let (ra, rb) = (a.row(yy), b.row(yy));
            for k in 0..=2 * r {
                s += ra[xa - r + k].abs_diff(rb[xb - r + k]) as u32;
            }
        }
        s
    }

    /// Best integer disparity of block (x, y) of `a` searched in `b` at `x − sign·d`, with its
    /// cost, the costs at d ± 1 and whether it is unique; `None` if the range leaves the image.
    fn search(
        &self,
        a: &GrayImage,
        b: &GrayImage,
        x: usize,
        y: usize,
        sign: i64,
    ) -> Option<(i32, [u32; 3], bool)> {
        let r = self.cfg.block / 2;
        let w = a.width() as i64;
        let mut costs = Vec::with_capacity(self.cfg.max_disp as usize);
        for d in 0..self.cfg.max_disp as i64 {
            let xb = x as i64 - sign * d;
            if xb < r as i64 || xb + r as i64 >= w {
                break;
            }
            costs.push(Self::sad(a, b, x, xb as usize, y, r));
        }
        if costs.len() < 4 {
            return None;
        }
        let (best, &c) = costs.iter().enumerate().min_by_key(|(_, &c)| c)?;
        if best == 0 || best + 1 >= costs.len() {
            return None;
        }
        let second = costs
            .iter()
            .enumerate()
            .filter(|(d, _)| d.abs_diff(best) >= 2)
            .map(|(_, &c)| c)
            .min()
            .unwrap_or(u32::MAX);
        let floor = (self.cfg.block * self.cfg.block) as f64;
        let unique = second as f64 > (1.0 + self.cfg.uniqueness) * c as f64 + floor;
        Some((best as i32, [costs[best - 1], c, costs[best + 1]], unique))
    }

    /// The stereo point (raw left camera frame, metres) of the undistorted normalized left point
    /// `n`, or `None` when it cannot be matched reliably.
    pub fn point(&self, view: &StereoView, n: &Vector2<f64>) -> Option<Vector3<f64>> {
        let k = &self.rect.k_new;
        let (f, cx, cy) = (k[(0, 0)], k[(0, 2)], k[(1, 2)]);
        let ray = self.rect.r1_rect * Vector3::new(n.x, n.y, 1.0);
        if ray.z <= 1e-9 {
            return None;
        }
        let (u, v) = (f * ray.x / ray.z + cx, k[(1, 1)] * ray.y / ray.z + cy);
        let r = self.cfg.block / 2;
        let (w, h) = (view.left.width(), view.left.height());
        let (x, y) = (u.round(), v.round());
        if !(x >= r as f64
            && y >= r as f64
            && x + (r as f64) < w as f64
            && y + (r as f64) < h as f64)
        {
            return None;
        }
        let (x, y) = (x as usize, y as usize);
        // Texture: mean |L(x+1) − L(x−1)| over the block.
        let mut grad = 0u32;
        for yy in y - r..=y + r {
            let row = view.left.row(yy);
            for xx in x - r..=x + r {
                if xx > 0 && xx + 1 < w {
                    grad += row[xx + 1].abs_diff(row[xx - 1]) as u32;
                }
            }
        }
        if (grad as f64) < self.cfg.min_texture * (self.cfg.block * self.cfg.block) as f64 {
            return None;
        }
        let (d, [cm, c, cp], unique) = self.search(&view.left, &view.right, x, y, 1)?;
        if !unique {
            return None;
        }
        // Left–right check: the right block searched back into the left image.
        let (d_rl, _, _) = self.search(&view.right, &view.left, x - d as usize, y, -1)?;
        if (d_rl - d).abs() > 1 {
            return None;
        }
        let denom = cm as f64 - 2.0 * c as f64 + cp as f64;
        let off = if denom > 0.0 {
            (0.5 * (cm as f64 - cp as f64) / denom).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let disp = d as f64 + off;
        if disp <= 0.5 {
            return None;
        }
        let z = f * self.rect.baseline_m / disp;
        let p_rect = Vector3::new((u - cx) * z / f, (v - cy) * z / k[(1, 1)], z);
        Some(self.rect.rect_to_left(p_rect))
    }

    /// The camera translation scale s of `X_2 = R X_1 + s t̂` from stereo points of the inlier
    /// correspondences `(n1, n2)` (undistorted normalized) in the views of both keyframes; `None`
    /// (and counted in `failed`) with fewer than `min_points` consistent votes or a non-positive
    /// median.
    pub fn scale(
        &mut self,
        prev: &StereoView,
        cur: &StereoView,
        r: &Matrix3<f64>,
        t_unit: &Vector3<f64>,
        n1: &[Vector2<f64>],
        n2: &[Vector2<f64>],
    ) -> Option<f64> {
        let s = self.vote(prev, cur, r, t_unit, n1, n2);
        match s {
            Some(_) => self.scaled += 1,
            None => self.failed += 1,
        }
        s
    }

    fn vote(
        &self,
        prev: &StereoView,
        cur: &StereoView,
        r: &Matrix3<f64>,
        t_unit: &Vector3<f64>,
        n1: &[Vector2<f64>],
        n2: &[Vector2<f64>],
    ) -> Option<f64> {
        let tn = t_unit.norm();
        if !(tn > 0.5 && tn.is_finite()) {
            return None;
        }
        let t = t_unit / tn;
        let mut votes: Vec<f64> = n1
            .iter()
            .zip(n2)
            .filter_map(|(a, b)| {
                let p1 = self.point(prev, a)?;
                let p2 = self.point(cur, b)?;
                let delta = p2 - r * p1;
                let s = t.dot(&delta);
                let perp = (delta - t * s).norm();
                let bound = self.cfg.max_residual_m + self.cfg.max_residual_rel * p2.z.max(p1.z);
                (perp <= bound && s.is_finite()).then_some(s)
            })
            .collect();
        if votes.len() < self.cfg.min_points.max(1) {
            return None;
        }
        votes.sort_by(|a, b| a.total_cmp(b));
        let m = votes.len();
        let med = if m % 2 == 1 {
            votes[m / 2]
        } else {
            0.5 * (votes[m / 2 - 1] + votes[m / 2])
        };
        (med > 0.0).then_some(med)
    }
}

/// The vector of length `length_m` along (dx, dy); (dx, dy) itself when it is (near) zero.
pub fn along(dx: f64, dy: f64, length_m: f64) -> (f64, f64) {
    let n = (dx * dx + dy * dy).sqrt();
    if n > 1e-9 && length_m.is_finite() {
        (dx * length_m / n, dy * length_m / n)
    } else {
        (dx, dy)
    }
}

/// The planar body distance between keyframes implied by a camera translation `s t̂` (see the
/// module docs); the inverse of the scale choice of [`super::extrinsics::body_motion_from_camera`].
pub fn body_distance(
    mount: &CameraMount,
    r_c2c1: &Matrix3<f64>,
    t_unit: &Vector3<f64>,
    s: f64,
) -> f64 {
    let b_t_c = mount.b_t_c();
    let r_bc = b_t_c.rotation.to_rotation_matrix().into_inner();
    let p_bc = b_t_c.translation.vector;
    let r_c1c2 = r_c2c1.transpose();
    let r_b1b2 = r_bc * r_c1c2 * r_bc.transpose();
    let t_b = -(r_bc * r_c1c2 * t_unit) * s + (p_bc - r_b1b2 * p_bc);
    (t_b.x * t_b.x + t_b.y * t_b.y).sqrt()
}

#[cfg(test)]
mod tests {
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
        let mount = CameraMount {
            x_m: 0.07,
            y_m: 0.01,
            z_m: 0.15,
            yaw_deg: 5.0,
            pitch_deg: 8.0,
        };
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
        assert!(
            StereoScale::new(&c, &c, &r, &Vector3::zeros(), StereoScaleConfig::default()).is_err()
        );
    }
}
