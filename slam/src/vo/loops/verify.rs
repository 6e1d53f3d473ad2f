//! Verification of a loop candidate (the gates of the parent module's docs) and the longer-
//! baseline re-triangulation of keyframe landmarks it relies on.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::ba::{refine_window, PartnerPrior, WindowPoint};
use super::pnp::{planar_pnp, PnpPoint};
use super::{KeyframeId, LoopCloser};
use crate::camera::Calibration;
use crate::features::matching::match_descriptors;
use crate::se2::{between, wrap_angle};
use crate::vo::extrinsics::CameraMount;
use crate::vo::frontend::{relative_motion, FrontendConfig};
use crate::vo::landmarks::{depth_sigma, triangulate_pairs, FeatureId, Landmark};

impl LoopCloser {
    /// Re-triangulates the landmarks of keyframe `id − landmark_span` against keyframe `id`
    /// with their graph relative pose (see the module docs of `landmarks`); the reprojection
    /// check in both views filters the matches.
    pub(super) fn retriangulate(
        &mut self,
        id: KeyframeId,
        cal: &Calibration,
        frontend: &FrontendConfig,
        mount: &CameraMount,
    ) {
        let span = self.cfg.landmark_span;
        if span == 0 || id.index() < span {
            return;
        }
        let (i, id) = (id.index() - span, id.index());
        let u = between(&self.nodes[i], &self.nodes[id]);
        if u.xy().norm() < self.cfg.min_landmark_baseline_m {
            return;
        }
        let sigma_angle = self.cfg.keypoint_sigma_px / cal.fx;
        let (a, b) = (&self.features[i], &self.features[id]);
        let matches = match_descriptors(&a.descriptors, &b.descriptors, &frontend.matching);
        let n1: Vec<Vector2<f64>> = matches
            .iter()
            .map(|m| cal.pixel_to_normalized(a.points_px[m.query]))
            .collect();
        let n2: Vec<Vector2<f64>> = matches
            .iter()
            .map(|m| cal.pixel_to_normalized(b.points_px[m.train]))
            .collect();
        let pts = triangulate_pairs(
            mount,
            &u,
            &n1,
            &n2,
            self.cfg.min_parallax_deg.to_radians(),
            2.0 / cal.fx,
        );
        let fresh: Vec<Landmark> = matches
            .iter()
            .zip(pts)
            .zip(&n2)
            .filter_map(|((m, p), o)| {
                p.map(|(p_c, parallax)| Landmark {
                    feature: FeatureId(m.query),
                    p_c,
                    sigma_depth_m: depth_sigma(p_c.norm(), parallax, sigma_angle),
                    partner_offset: span as isize,
                    partner_obs: *o,
                })
            })
            .collect();
        if fresh.len() >= self.cfg.min_pnp_inliers {
            // The longer baseline wins: its landmarks replace the consecutive-pair ones.
            self.landmarks[i] = fresh;
        }
    }

    /// The verification gates of the module docs; the loop pose, its covariance, the PnP
    /// inliers and the consistency χ². With `reloc` bounds (a relocalization: the graph's
    /// prediction is meaningless across the lost gap) the consistency test is skipped and the
    /// revisit bounds are the tighter of the two; every other gate holds.
    pub(super) fn verify(
        &mut self,
        i: KeyframeId,
        j: KeyframeId,
        cal: &Calibration,
        frontend: &FrontendConfig,
        mount: &CameraMount,
        reloc: Option<super::RelocLimits>,
    ) -> Option<(Vector3<f64>, Matrix3<f64>, usize, f64)> {
        let cfg = &self.cfg;
        let (max_distance_m, max_angle_deg) = match reloc {
            Some(r) => (
                r.max_distance_m.min(cfg.max_distance_m),
                r.max_angle_deg.min(cfg.max_angle_deg),
            ),
            None => (cfg.max_distance_m, cfg.max_angle_deg),
        };
        let (old, cur) = (&self.features[i.index()], &self.features[j.index()]);
        let two_view = relative_motion(old, cur, cal, frontend)
            .ok()
            .filter(|m| m.inliers >= cfg.min_inliers);
        let Some(m) = two_view else {
            self.rejections.epipolar += 1;
            return None;
        };
        // Heading change of the body from the camera rotation.
        let r_bc = mount.b_t_c().rotation.to_rotation_matrix().into_inner();
        let r_b = r_bc * m.r.transpose() * r_bc.transpose();
        let theta0 = r_b[(1, 0)].atan2(r_b[(0, 0)]);
        // 2D–3D matches: keyframe i's landmarks against keyframe j's keypoints.
        let lms = &self.landmarks[i.index()];
        let descs: Vec<_> = lms
            .iter()
            .map(|l| old.descriptors[l.feature.index()])
            .collect();
        let matches = match_descriptors(&descs, &cur.descriptors, &frontend.matching);
        let pts: Vec<PnpPoint> = matches
            .iter()
            .map(|mm| PnpPoint {
                p_c: lms[mm.query].p_c,
                sigma_depth_m: lms[mm.query].sigma_depth_m,
                obs: cal.pixel_to_normalized(cur.points_px[mm.train]),
            })
            .collect();
        let sigma = cfg.keypoint_sigma_px / cal.fx;
        let pnp = planar_pnp(mount, &pts, theta0, sigma, cfg.pnp_chi2).filter(|p| {
            p.inliers >= cfg.min_pnp_inliers
                && p.inliers as f64 >= cfg.min_inlier_ratio * matches.len() as f64
        });
        let Some(p) = pnp else {
            self.rejections.pnp += 1;
            return None;
        };
        // Window refinement of the loop motion, the partner keyframes' motions and the inlier
        // landmarks' distances (see `ba`: removes the bias of PnP on landmarks
        // triangulated with the odometry's relative pose).
        let mut partner_ids: Vec<KeyframeId> = Vec::new();
        let mut window: Vec<WindowPoint> = Vec::new();
        for &k in &p.inlier_set {
            let l = &lms[matches[k].query];
            let Some(node) = i.index().checked_add_signed(l.partner_offset) else {
                continue;
            };
            let node = KeyframeId(node);
            if node.index() >= self.nodes.len() || node == i {
                continue;
            }
            let slot = match partner_ids.iter().position(|&q| q == node) {
                Some(s) => s,
                None => {
                    partner_ids.push(node);
                    partner_ids.len() - 1
                }
            };
            window.push(WindowPoint {
                ray_i: l.p_c.normalize(),
                distance_m: l.p_c.norm(),
                obs_j: pts[k].obs,
                partner: slot,
                obs_p: l.partner_obs,
            });
        }
        let priors: Vec<PartnerPrior> = partner_ids
            .iter()
            .map(|&q| PartnerPrior {
                motion: between(&self.nodes[i.index()], &self.nodes[q.index()]),
                cov: self.relative_covariance(i, q),
            })
            .collect();
        let fit = refine_window(mount, &p.motion, &priors, &window, sigma)
            .filter(|_| window.len() >= cfg.min_pnp_inliers);
        let Some(fit) = fit else {
            self.rejections.pnp += 1;
            return None;
        };
        let (z, cov_pnp) = (
            fit.motion,
            fit.covariance_with_model_error(cfg.model_error_px / cal.fx),
        );
        let dist = z.xy().norm();
        let s = cfg.sigma_scale_rel * dist;
        let cov_z = cov_pnp + Matrix3::from_diagonal(&Vector3::new(s * s, s * s, 0.0));
        if dist > max_distance_m
            || wrap_angle(z.z).abs().to_degrees() > max_angle_deg
            || !revisit_is_certain(&cov_z, max_distance_m, max_angle_deg)
        {
            self.rejections.not_revisit += 1;
            return None;
        }
        if !is_precise(&cov_z, cfg.max_sigma_m, cfg.max_sigma_deg) {
            self.rejections.uncertain += 1;
            return None;
        }
        let pred = between(&self.nodes[i.index()], &self.nodes[j.index()]);
        let mut e = z - pred;
        e.z = wrap_angle(e.z);
        let s_tot = self.predicted_covariance(i, j) + cov_z;
        let d2 = s_tot
            .try_inverse()
            .map(|si| (e.transpose() * si * e)[0])
            .unwrap_or(f64::INFINITY);
        if reloc.is_none() && !(d2 <= cfg.gate_chi2) {
            self.rejections.inconsistent += 1;
            return None;
        }
        Some((z, cov_z, p.inliers, d2))
    }
}

/// A measured loop can only show a revisit when its own uncertainty is inside the revisit gate:
/// the 3σ extent of its position (the largest eigenvalue of the translation block) within
/// `max_distance_m`, and 3σ of its heading within `max_angle_deg`. A loop that the window
/// refinement can place only to ±1 m (a periodic texture seen along one wall, a near-degenerate
/// landmark layout) is no evidence of having been there, whatever its distance to the graph's
/// prediction.
fn revisit_is_certain(cov: &Matrix3<f64>, max_distance_m: f64, max_angle_deg: f64) -> bool {
    let r = max_distance_m / 3.0;
    let t = (max_angle_deg / 3.0).to_radians();
    position_variance_major(cov) <= r * r && cov[(2, 2)] <= t * t
}

/// The largest eigenvalue of the translation block of `cov`, m².
fn position_variance_major(cov: &Matrix3<f64>) -> f64 {
    let (a, b, d) = (cov[(0, 0)], 0.5 * (cov[(0, 1)] + cov[(1, 0)]), cov[(1, 1)]);
    0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt()
}

/// The precision bound of a loop (`LoopClosureConfig::max_sigma_m` / `max_sigma_deg`): 1σ of
/// its position along the major axis, and of its heading, within the bounds given. NaN
/// variances fail.
fn is_precise(cov: &Matrix3<f64>, max_sigma_m: Option<f64>, max_sigma_deg: Option<f64>) -> bool {
    let position = max_sigma_m.is_none_or(|s| position_variance_major(cov) <= s * s);
    let heading = max_sigma_deg.is_none_or(|s| cov[(2, 2)] <= s.to_radians().powi(2));
    position && heading
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precision_bounds_the_major_axis_and_the_heading() {
        // σ = (3 cm, 1 cm) rotated 30°, and 0.8° of heading: the major axis is 3 cm whatever
        // the rotation.
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let r = nalgebra::Matrix2::new(c, -s, s, c);
        let block = r * nalgebra::Matrix2::new(9e-4, 0.0, 0.0, 1e-4) * r.transpose();
        let mut cov = Matrix3::zeros();
        cov.fixed_view_mut::<2, 2>(0, 0).copy_from(&block);
        cov[(2, 2)] = 0.8f64.to_radians().powi(2);
        assert!((position_variance_major(&cov) - 9e-4).abs() < 1e-15);
        assert!(is_precise(&cov, None, None));
        assert!(is_precise(&cov, Some(0.0301), Some(0.81)));
        assert!(!is_precise(&cov, Some(0.0299), Some(0.81)));
        assert!(!is_precise(&cov, Some(0.0301), Some(0.79)));
        assert!(is_precise(&cov, None, Some(0.81)));
        let mut nan = cov;
        nan[(0, 0)] = f64::NAN;
        assert!(!is_precise(&nan, Some(1.0), None));
    }
}
