//! Board-to-image homography by the normalized DLT (thesis Eq 4.29–4.34): each correspondence
//! (X, Y) ↔ (u, v) gives the two rows of L in L h = 0; h is the right singular vector of L for the
//! smallest singular value. Both point sets are first Hartley-normalized (centroid at the origin,
//! mean distance √2) so that L is well conditioned, and the normalization is undone afterwards.

use nalgebra::{DMatrix, Matrix3, Vector2};

use super::CalibError;

fn normalizer(p: &[Vector2<f64>]) -> Result<Matrix3<f64>, CalibError> {
    let n = p.len() as f64;
    let c = p.iter().fold(Vector2::zeros(), |a, b| a + b) / n;
    let d = p.iter().map(|q| (q - c).norm()).sum::<f64>() / n;
    if !(d > 1e-12) || !d.is_finite() {
        return Err(CalibError::Degenerate("coincident points in a view".into()));
    }
    let s = std::f64::consts::SQRT_2 / d;
    Ok(Matrix3::new(
        s,
        0.0,
        -s * c.x,
        0.0,
        s,
        -s * c.y,
        0.0,
        0.0,
        1.0,
    ))
}

/// The homography H with (u, v, 1) ∝ H (X, Y, 1), normalized so that H[2,2] = 1 when possible.
pub fn board_homography(
    board: &[Vector2<f64>],
    image: &[Vector2<f64>],
) -> Result<Matrix3<f64>, CalibError> {
    if board.len() != image.len() {
        return Err(CalibError::Input(format!(
            "{} board points but {} image points",
            board.len(),
            image.len()
        )));
    }
    if board.len() < 4 {
        return Err(CalibError::Input(format!(
            "a homography needs 4 points, got {}",
            board.len()
        )));
    }
    if board
        .iter()
        .chain(image)
        .any(|p| !p.x.is_finite() || !p.y.is_finite())
    {
        return Err(CalibError::Input("non-finite point".into()));
    }
    let ta = normalizer(board)?;
    let tb = normalizer(image)?;
    let n = board.len();
    let mut l = DMatrix::<f64>::zeros(2 * n.max(5), 9);
    for (i, (a, b)) in board.iter().zip(image).enumerate() {
        let pa = ta * a.push(1.0);
        let pb = tb * b.push(1.0);
        let (x, y) = (pa.x, pa.y);
        let (u, v) = (pb.x, pb.y);
        let r = 2 * i;
        l.row_mut(r)
            .copy_from_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u]);
        l.row_mut(r + 1)
            .copy_from_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v]);
    }
    let svd = l.svd(false, true);
    let vt = svd
        .v_t
        .ok_or_else(|| CalibError::Numerical("SVD failed".into()))?;
    let sv = &svd.singular_values;
    let imin = (0..sv.len())
        .min_by(|&a, &b| sv[a].total_cmp(&sv[b]))
        .unwrap_or(0);
    let h = vt.row(imin);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let tb_inv = tb
        .try_inverse()
        .ok_or_else(|| CalibError::Numerical("normalizer".into()))?;
    let mut hm = tb_inv * hn * ta;
    if hm[(2, 2)].abs() > 1e-300 {
        hm /= hm[(2, 2)];
    }
    if !hm.iter().all(|v| v.is_finite()) {
        return Err(CalibError::Degenerate("collinear points in a view".into()));
    }
    Ok(hm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dlt_is_exact_on_exact_data() {
        let h = Matrix3::new(800.0, 20.0, 300.0, -10.0, 790.0, 240.0, 0.1, -0.05, 1.0);
        let board: Vec<Vector2<f64>> = (0..6)
            .flat_map(|i| (0..4).map(move |j| Vector2::new(i as f64 * 0.025, j as f64 * 0.025)))
            .collect();
        let img: Vec<Vector2<f64>> = board
            .iter()
            .map(|p| (h * p.push(1.0)).xy() / (h * p.push(1.0)).z)
            .collect();
        let est = board_homography(&board, &img).unwrap();
        assert!((est - h).norm() / h.norm() < 1e-10, "{est}");
    }
}
