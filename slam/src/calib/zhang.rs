//! Zhang's closed-form calibration from views of a planar target (thesis §4.2, Eq 4.28–4.57).
//!
//! Board frame: the target lies in its own plane Z = 0 with metric coordinates (X, Y). For each
//! view, the homography H = λ K [r1 r2 t] maps (X, Y, 1) to pixels (Eq 4.28). Orthonormality of
//! r1, r2 gives two linear constraints on B = K⁻ᵀK⁻¹ per view: v12ᵀ b = 0 and (v11 − v22)ᵀ b = 0
//! (Eq 4.49–4.52, with v_ij built from columns h_i, h_j). We assume zero skew (as OpenCV), which
//! adds the row [0 1 0 0 0 0] (B12 = 0). b is the right singular vector of V for the smallest
//! singular value; then cy, λ, fx, fy, cx follow in closed form (Eq 4.53–4.57, skew-free form:
//! cx = −B13 fx²/λ). Extrinsics: r1 = s K⁻¹h1, r2 = s K⁻¹h2, r3 = r1 × r2, t = s K⁻¹h3 with
//! s = 1/‖K⁻¹h1‖, R projected onto SO(3). Radial distortion k1, k2 by the linear least squares of
//! Eq 4.61–4.63.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector2, Vector3};

use super::homography::board_homography;
use super::CalibError;

/// Intrinsics without distortion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// K.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }
}

/// Pose of the board in a camera: X_cam = R X_board + t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardPose {
    /// Rotation.
    pub r: Rotation3<f64>,
    /// Translation, metres.
    pub t: Vector3<f64>,
}

/// Views whose second-smallest singular value of V, relative to the largest, falls below this
/// do not determine the intrinsics (the null space of V is more than one-dimensional).
pub const DEGENERACY_RATIO: f64 = 1e-4;

fn v_ij(h: &Matrix3<f64>, i: usize, j: usize) -> [f64; 6] {
    let (hi, hj) = (h.column(i), h.column(j));
    [
        hi[0] * hj[0],
        hi[0] * hj[1] + hi[1] * hj[0],
        hi[1] * hj[1],
        hi[2] * hj[0] + hi[0] * hj[2],
        hi[2] * hj[1] + hi[1] * hj[2],
        hi[2] * hj[2],
    ]
}

/// Closed-form intrinsics from per-view homographies (Eq 4.40–4.57).
///
/// For conditioning, pixels are first mapped by N (image centre to the origin, scale 2/(w+h)):
/// the homographies N·H are those of the camera N·K, which keeps the zero-skew form, and
/// K = N⁻¹ (N K) at the end.
pub fn intrinsics_from_homographies(
    hs: &[Matrix3<f64>],
    width: usize,
    height: usize,
) -> Result<Intrinsics, CalibError> {
    if hs.len() < 3 {
        return Err(CalibError::TooFewViews(hs.len()));
    }
    let s = 2.0 / (width + height).max(2) as f64;
    let (ox, oy) = (width as f64 / 2.0, height as f64 / 2.0);
    let n = Matrix3::new(s, 0.0, -s * ox, 0.0, s, -s * oy, 0.0, 0.0, 1.0);
    let hs: Vec<Matrix3<f64>> = hs.iter().map(|h| n * h).collect();
    let hs = &hs[..];
    // Scale each H so its entries are O(1), then condition the columns of V.
    let mut v = DMatrix::<f64>::zeros(2 * hs.len() + 1, 6);
    for (k, h) in hs.iter().enumerate() {
        let h = h / h.norm();
        let a = v_ij(&h, 0, 1);
        let b11 = v_ij(&h, 0, 0);
        let b22 = v_ij(&h, 1, 1);
        for c in 0..6 {
            v[(2 * k, c)] = a[c];
            v[(2 * k + 1, c)] = b11[c] - b22[c];
        }
    }
    // Zero skew: B12 = 0, weighted like one strong observation.
    let w = v.norm() / (v.nrows() as f64).sqrt();
    v[(2 * hs.len(), 1)] = w.max(1e-300);
    let svd = v.clone().svd(false, true);
    let vt = svd
        .v_t
        .ok_or_else(|| CalibError::Numerical("SVD of V failed".into()))?;
    let sv = &svd.singular_values;
    let mut idx: Vec<usize> = (0..sv.len()).collect();
    idx.sort_by(|&a, &b| sv[a].total_cmp(&sv[b]));
    let (smin, s2, smax) = (sv[idx[0]], sv[idx[1]], sv[idx[sv.len() - 1]]);
    if !(smax > 0.0) || s2 / smax < DEGENERACY_RATIO {
        return Err(degeneracy_reason(hs));
    }
    let _ = smin;
    let row = vt.row(idx[0]);
    let mut b: Vec<f64> = row.iter().copied().collect();
    if b[0] < 0.0 {
        b.iter_mut().for_each(|x| *x = -*x);
    }
    let (b11, b12, b22, b13, b23, b33) = (b[0], b[1], b[2], b[3], b[4], b[5]);
    let den = b11 * b22 - b12 * b12;
    if !(den > 0.0) || !(b11 > 0.0) {
        return Err(degeneracy_reason(hs));
    }
    let cy = (b12 * b13 - b11 * b23) / den;
    let lambda = b33 - (b13 * b13 + cy * (b12 * b13 - b11 * b23)) / b11;
    if !(lambda / b11 > 0.0) {
        return Err(degeneracy_reason(hs));
    }
    let fx = (lambda / b11).sqrt();
    let fy = (lambda * b11 / den).sqrt();
    let cx = -b13 * fx * fx / lambda;
    // Undo the normalization.
    let k = Intrinsics {
        fx: fx / s,
        fy: fy / s,
        cx: cx / s + ox,
        cy: cy / s + oy,
    };
    if ![fx, fy, cx, cy].iter().all(|x| x.is_finite()) {
        return Err(degeneracy_reason(hs));
    }
    Ok(k)
}

/// Names why a set of views does not determine the intrinsics: V has a null space of more than
/// one dimension, which happens when the board planes are all parallel (to each other, and in
/// particular to the image plane).
fn degeneracy_reason(_hs: &[Matrix3<f64>]) -> CalibError {
    CalibError::Degenerate(
        "all views are parallel to the image plane (or to each other): the board planes give no independent \
         constraints; tilt the board about both image axes"
            .into(),
    )
}

/// Rejects view sets whose board orientations differ only by rotations about one common axis:
/// the closed form is then determined in exact arithmetic but one focal length is poorly
/// conditioned, so calibrations from such sets are unreliable. `max_spread_deg` is the largest
/// angle between a relative rotation axis and the common axis still counted as "the same axis".
pub fn check_rotation_diversity(
    poses: &[BoardPose],
    max_spread_deg: f64,
) -> Result<(), CalibError> {
    let Some(first) = poses.first() else {
        return Ok(());
    };
    let axes: Vec<Vector3<f64>> = poses[1..]
        .iter()
        .filter_map(|p| {
            let rel = p.r * first.r.inverse();
            rel.axis_angle()
                .filter(|(_, a)| *a > 2f64.to_radians())
                .map(|(ax, _)| ax.into_inner())
        })
        .collect();
    let Some(a0) = axes.first() else {
        return Err(degeneracy_reason(&[]));
    };
    let cos = max_spread_deg.to_radians().cos();
    if axes.iter().all(|a| a.dot(a0).abs() >= cos) {
        return Err(CalibError::Degenerate(format!(
            "rotations about one axis only (all relative rotations within {max_spread_deg}° of axis ({:.2}, {:.2}, {:.2})): \
             tilt the board about both image axes",
            a0.x, a0.y, a0.z
        )));
    }
    Ok(())
}

/// Board pose from a homography and K (closed form, R projected onto SO(3)).
pub fn pose_from_homography(h: &Matrix3<f64>, k: &Intrinsics) -> Result<BoardPose, CalibError> {
    let kinv = k
        .k()
        .try_inverse()
        .ok_or_else(|| CalibError::Numerical("K not invertible".into()))?;
    let a = kinv * h;
    let mut s = 1.0 / a.column(0).norm();
    // The board must be in front of the camera (t_z > 0).
    if (a.column(2) * s).z < 0.0 {
        s = -s;
    }
    let r1 = a.column(0) * s;
    let r2 = a.column(1) * s;
    let r3 = r1.cross(&r2);
    let t = a.column(2) * s;
    let q = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = q.svd(true, true);
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => (u, vt),
        _ => return Err(CalibError::Numerical("SVD of R failed".into())),
    };
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        let mut d = Matrix3::identity();
        d[(2, 2)] = -1.0;
        r = u * d * vt;
    }
    Ok(BoardPose {
        r: Rotation3::from_matrix_unchecked(r),
        t,
    })
}

/// Radial k1, k2 by linear least squares (Eq 4.61–4.63) given K and the board poses.
pub fn radial_least_squares(
    k: &Intrinsics,
    poses: &[BoardPose],
    board: &[Vector2<f64>],
    observed: &[Vec<Vector2<f64>>],
) -> Result<(f64, f64), CalibError> {
    let n: usize = observed.iter().map(|o| o.len()).sum();
    let mut d = DMatrix::<f64>::zeros(2 * n, 2);
    let mut rhs = DVector::<f64>::zeros(2 * n);
    let mut row = 0;
    for (pose, obs) in poses.iter().zip(observed) {
        for (xb, uv) in board.iter().zip(obs) {
            let pc = pose.r * Vector3::new(xb.x, xb.y, 0.0) + pose.t;
            let (x, y) = (pc.x / pc.z, pc.y / pc.z);
            let r2 = x * x + y * y;
            let (u, v) = (k.fx * x + k.cx, k.fy * y + k.cy);
            d[(row, 0)] = (u - k.cx) * r2;
            d[(row, 1)] = (u - k.cx) * r2 * r2;
            rhs[row] = uv.x - u;
            d[(row + 1, 0)] = (v - k.cy) * r2;
            d[(row + 1, 1)] = (v - k.cy) * r2 * r2;
            rhs[row + 1] = uv.y - v;
            row += 2;
        }
    }
    let sol = d
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| CalibError::Numerical(format!("distortion least squares: {e}")))?;
    Ok((sol[0], sol[1]))
}

/// Homographies of every view (normalized DLT, Eq 4.29–4.34).
pub fn homographies(
    board: &[Vector2<f64>],
    observed: &[Vec<Vector2<f64>>],
) -> Result<Vec<Matrix3<f64>>, CalibError> {
    observed
        .iter()
        .map(|obs| board_homography(board, obs))
        .collect()
}
