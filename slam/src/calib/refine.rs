//! Levenberg–Marquardt refinement of all calibration parameters, minimizing the reprojection
//! error Σ ‖π(K, d, R_i, t_i, X_j) − x_ij‖² (thesis §4.2: "camera parameters and distortion
//! coefficients can be further refined using non-linear minimization").
//!
//! Parameters: fx, fy, cx, cy, k1, k2 and optionally p1, p2, k3; per view a rotation (updated on
//! the left, R ← exp([δω]×) R) and a translation. The projection is the OpenCV model of
//! `crate::camera`; its analytic Jacobian is checked against central differences in the tests.

use nalgebra::{DMatrix, DVector, Matrix2x3, Matrix3, Rotation3, Vector2, Vector3};

use super::zhang::BoardPose;
use super::CalibError;

/// Which distortion terms are estimated (k1 and k2 always).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DistortionModel {
    /// Estimate the tangential p1, p2.
    pub tangential: bool,
    /// Estimate k3.
    pub k3: bool,
}

/// Camera parameters in refinement order: fx, fy, cx, cy, k1, k2, p1, p2, k3.
pub type CameraParams = [f64; 9];

/// Projects a board point; returns the pixel, d(pixel)/d(camera params) and d(pixel)/d(point in camera).
pub fn project_with_jacobian(
    c: &CameraParams,
    pc: &Vector3<f64>,
) -> (
    Vector2<f64>,
    nalgebra::Matrix2x6<f64>,
    nalgebra::Matrix2x3<f64>,
    Matrix2x3<f64>,
) {
    let [fx, fy, _cx, _cy, k1, k2, p1, p2, k3] = *c;
    let iz = 1.0 / pc.z;
    let (x, y) = (pc.x * iz, pc.y * iz);
    let r2 = x * x + y * y;
    let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    let uv = Vector2::new(fx * xd + c[2], fy * yd + c[3]);
    // d(u, v)/d(fx, fy, cx, cy, k1, k2)
    let (r4, r6) = (r2 * r2, r2 * r2 * r2);
    let j_int = nalgebra::Matrix2x6::new(
        xd,
        0.0,
        1.0,
        0.0,
        fx * x * r2,
        fx * x * r4,
        0.0,
        yd,
        0.0,
        1.0,
        fy * y * r2,
        fy * y * r4,
    );
    // d(u, v)/d(p1, p2, k3)
    let j_extra = nalgebra::Matrix2x3::new(
        fx * 2.0 * x * y,
        fx * (r2 + 2.0 * x * x),
        fx * x * r6,
        fy * (r2 + 2.0 * y * y),
        fy * 2.0 * x * y,
        fy * y * r6,
    );
    let dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
    let j00 = radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x;
    let j01 = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
    let j10 = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
    let j11 = radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x;
    let jd = nalgebra::Matrix2::new(fx * j00, fx * j01, fy * j10, fy * j11);
    let jn = Matrix2x3::new(iz, 0.0, -x * iz, 0.0, iz, -y * iz);
    (uv, j_int, j_extra, jd * jn)
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Result of the refinement.
#[derive(Debug, Clone)]
pub struct Refined {
    /// fx, fy, cx, cy, k1, k2, p1, p2, k3.
    pub camera: CameraParams,
    /// Board pose per view.
    pub poses: Vec<BoardPose>,
    /// RMS reprojection error per view, pixels.
    pub view_rms_px: Vec<f64>,
    /// RMS over all points, pixels.
    pub rms_px: f64,
    /// LM iterations.
    pub iterations: usize,
}

fn residuals(
    c: &CameraParams,
    poses: &[BoardPose],
    board: &[Vector2<f64>],
    obs: &[Vec<Vector2<f64>>],
) -> Vec<f64> {
    let mut r = Vec::with_capacity(2 * board.len() * obs.len());
    for (pose, o) in poses.iter().zip(obs) {
        for (xb, uv) in board.iter().zip(o) {
            let pc = pose.r * Vector3::new(xb.x, xb.y, 0.0) + pose.t;
            let (p, _, _, _) = project_with_jacobian(c, &pc);
            r.push(p.x - uv.x);
            r.push(p.y - uv.y);
        }
    }
    r
}

/// Levenberg–Marquardt over all parameters.
pub fn refine(
    camera: CameraParams,
    poses: Vec<BoardPose>,
    board: &[Vector2<f64>],
    observed: &[Vec<Vector2<f64>>],
    model: DistortionModel,
    max_iters: usize,
) -> Result<Refined, CalibError> {
    // Free camera parameters.
    let mut free: Vec<usize> = vec![0, 1, 2, 3, 4, 5];
    if model.tangential {
        free.extend([6, 7]);
    }
    if model.k3 {
        free.push(8);
    }
    let nc = free.len();
    let np = nc + 6 * poses.len();
    let (mut cam, mut poses) = (camera, poses);
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let mut r = residuals(&cam, &poses, board, observed);
    let mut c0 = cost(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for it in 0..max_iters {
        iterations = it + 1;
        // Normal equations JᵀJ δ = −Jᵀr, assembled point by point.
        let mut jtj = DMatrix::<f64>::zeros(np, np);
        let mut jtr = DVector::<f64>::zeros(np);
        let mut k = 0;
        for (v, (pose, o)) in poses.iter().zip(observed).enumerate() {
            for xb in board.iter().take(o.len()) {
                let xw = Vector3::new(xb.x, xb.y, 0.0);
                let rx = pose.r * xw;
                let pc = rx + pose.t;
                let (_, j_int, j_extra, j_pc) = project_with_jacobian(&cam, &pc);
                let mut row = DMatrix::<f64>::zeros(2, np);
                for (col, &p) in free.iter().enumerate() {
                    let jc = if p < 6 {
                        j_int.column(p).into_owned()
                    } else {
                        j_extra.column(p - 6).into_owned()
                    };
                    row.set_column(col, &jc);
                }
                let jw = j_pc * (-skew(&rx));
                let base = nc + 6 * v;
                for c in 0..3 {
                    row.set_column(base + c, &jw.column(c));
                    row.set_column(base + 3 + c, &j_pc.column(c));
                }
                let res = nalgebra::Vector2::new(r[k], r[k + 1]);
                jtj += row.transpose() * &row;
                jtr += row.transpose() * res;
                k += 2;
            }
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for i in 0..np {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let delta = chol.solve(&(-&jtr));
            let mut cam_new = cam;
            for (col, &p) in free.iter().enumerate() {
                cam_new[p] += delta[col];
            }
            let poses_new: Vec<BoardPose> = poses
                .iter()
                .enumerate()
                .map(|(v, p)| {
                    let b = nc + 6 * v;
                    let dw = Vector3::new(delta[b], delta[b + 1], delta[b + 2]);
                    let dt = Vector3::new(delta[b + 3], delta[b + 4], delta[b + 5]);
                    BoardPose {
                        r: Rotation3::new(dw) * p.r,
                        t: p.t + dt,
                    }
                })
                .collect();
            let r_new = residuals(&cam_new, &poses_new, board, observed);
            let c_new = cost(&r_new);
            if c_new.is_finite() && c_new <= c0 {
                let rel = (c0 - c_new) / c0.max(1e-300);
                cam = cam_new;
                poses = poses_new;
                r = r_new;
                c0 = c_new;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                if rel < 1e-15 || delta.norm() < 1e-14 {
                    return Ok(summarize(cam, poses, board, observed, iterations));
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    if !c0.is_finite() {
        return Err(CalibError::Numerical("refinement diverged".into()));
    }
    Ok(summarize(cam, poses, board, observed, iterations))
}

fn summarize(
    cam: CameraParams,
    poses: Vec<BoardPose>,
    board: &[Vector2<f64>],
    obs: &[Vec<Vector2<f64>>],
    iterations: usize,
) -> Refined {
    let mut view_rms = Vec::new();
    let (mut total, mut n) = (0.0, 0usize);
    for (pose, o) in poses.iter().zip(obs) {
        let r = residuals(
            &cam,
            std::slice::from_ref(pose),
            board,
            std::slice::from_ref(o),
        );
        let s: f64 = r.iter().map(|x| x * x).sum();
        view_rms.push((s / (r.len() / 2).max(1) as f64).sqrt());
        total += s;
        n += r.len() / 2;
    }
    Refined {
        camera: cam,
        poses,
        view_rms_px: view_rms,
        rms_px: (total / n.max(1) as f64).sqrt(),
        iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::numerical_jacobian;
    use nalgebra::SVector;

    #[test]
    fn projection_jacobian_matches_finite_differences() {
        let c: CameraParams = [
            816.2478, 809.7487, 301.3167, 242.6526, 0.016, 0.4792, 1e-3, -2e-3, 0.05,
        ];
        let pc = Vector3::new(0.12, -0.08, 0.6);
        let (_, ji, je, jp) = project_with_jacobian(&c, &pc);
        let of_params = |v: &SVector<f64, 9>| {
            let a: CameraParams = std::array::from_fn(|i| v[i]);
            project_with_jacobian(&a, &pc).0
        };
        let num_c = numerical_jacobian(of_params, &SVector::from(c), 1e-6);
        for p in 0..9 {
            let num = num_c.column(p).into_owned();
            let ana = if p < 6 {
                ji.column(p).into_owned()
            } else {
                je.column(p - 6).into_owned()
            };
            assert!(
                (num - ana).norm() < 1e-6 * ana.norm().max(1.0),
                "param {p}: {num} vs {ana}"
            );
        }
        let num_p = numerical_jacobian(|q| project_with_jacobian(&c, q).0, &pc, 1e-7);
        for k in 0..3 {
            let num = num_p.column(k);
            assert!(
                (num - jp.column(k)).norm() < 1e-4,
                "point {k}: {num} vs {}",
                jp.column(k)
            );
        }
    }

    #[test]
    fn rotation_perturbation_jacobian_matches_finite_differences() {
        let c: CameraParams = [
            816.2478, 809.7487, 301.3167, 242.6526, 0.016, 0.4792, 0.0, 0.0, 0.0,
        ];
        let r = Rotation3::from_euler_angles(0.3, -0.2, 0.1);
        let t = Vector3::new(-0.1, 0.05, 0.5);
        let xw = Vector3::new(0.1, 0.075, 0.0);
        let rx = r * xw;
        let (_, _, _, jp) = project_with_jacobian(&c, &(rx + t));
        let jw = jp * (-skew(&rx));
        let f = |d: &Vector3<f64>| project_with_jacobian(&c, &(Rotation3::new(*d) * r * xw + t)).0;
        let num_w = numerical_jacobian(f, &Vector3::zeros(), 1e-7);
        for k in 0..3 {
            let num = num_w.column(k);
            assert!(
                (num - jw.column(k)).norm() < 1e-4,
                "{num} vs {}",
                jw.column(k)
            );
        }
    }
}
