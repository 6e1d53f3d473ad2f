//! Hartley normalization (Hartley 1997, "In defense of the eight-point algorithm").
//!
//! Each image's points are translated so that their centroid is the origin and scaled
//! isotropically so that the mean distance to the origin is √2:
//! x̂ = T x with T = [[s, 0, −s·c_x], [0, s, −s·c_y], [0, 0, 1]], s = √2 / mean‖x − c‖.
//! A model estimated on normalized points is mapped back by F = T2ᵀ F̂ T1 (epipolar) or
//! H = T2⁻¹ Ĥ T1 (homography). It conditions the 8-point and DLT systems (thesis Eq 4.91,
//! Eq 4.29–4.34) so that their least-squares solutions are accurate.

use nalgebra::{Matrix3, Vector2};

use crate::error::SlamError;

/// A similarity x̂ = s (x − c) that normalizes a point set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalization {
    /// Centroid c of the original points.
    pub centroid: Vector2<f64>,
    /// Isotropic scale s.
    pub scale: f64,
}

impl Normalization {
    /// The 3×3 homogeneous matrix T.
    pub fn matrix(&self) -> Matrix3<f64> {
        let s = self.scale;
        Matrix3::new(
            s,
            0.0,
            -s * self.centroid.x,
            0.0,
            s,
            -s * self.centroid.y,
            0.0,
            0.0,
            1.0,
        )
    }

    /// T⁻¹ in closed form.
    pub fn inverse_matrix(&self) -> Matrix3<f64> {
        let s = 1.0 / self.scale;
        Matrix3::new(
            s,
            0.0,
            self.centroid.x,
            0.0,
            s,
            self.centroid.y,
            0.0,
            0.0,
            1.0,
        )
    }

    /// Applies the normalization to one point.
    #[inline]
    pub fn apply(&self, p: &Vector2<f64>) -> Vector2<f64> {
        (p - self.centroid) * self.scale
    }
}

/// Computes the Hartley normalization of a point set.
///
/// Errors: [`SlamError::TooFewPoints`] for an empty set, [`SlamError::NonFinite`] for NaN/∞,
/// [`SlamError::Degenerate`] when all points coincide.
pub fn hartley(points: &[Vector2<f64>]) -> Result<Normalization, SlamError> {
    if points.is_empty() {
        return Err(SlamError::TooFewPoints { got: 0, needed: 1 });
    }
    if points.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
        return Err(SlamError::NonFinite("point coordinates"));
    }
    let n = points.len() as f64;
    let (mut sx, mut sy) = (0.0, 0.0);
    for p in points {
        sx += p.x;
        sy += p.y;
    }
    let centroid = Vector2::new(sx / n, sy / n);
    let mut sd = 0.0;
    for p in points {
        let (dx, dy) = (p.x - centroid.x, p.y - centroid.y);
        sd += (dx * dx + dy * dy).sqrt();
    }
    let mean_dist = sd / n;
    if !(mean_dist > 1e-12 * centroid.norm().max(1e-300)) {
        return Err(SlamError::Degenerate("coincident points"));
    }
    Ok(Normalization {
        centroid,
        scale: std::f64::consts::SQRT_2 / mean_dist,
    })
}

/// Normalizes a point set, returning the normalized points and the transform.
pub fn normalize_points(
    points: &[Vector2<f64>],
) -> Result<(Vec<Vector2<f64>>, Normalization), SlamError> {
    let t = hartley(points)?;
    Ok((points.iter().map(|p| t.apply(p)).collect(), t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroid_zero_mean_distance_sqrt2_and_inverse() {
        let pts: Vec<Vector2<f64>> = (0..50)
            .map(|i| Vector2::new(100.0 + 7.0 * i as f64, 40.0 + ((i * i) % 17) as f64 * 9.0))
            .collect();
        let (np, t) = normalize_points(&pts).unwrap();
        let c = np.iter().fold(Vector2::zeros(), |a, p| a + p) / np.len() as f64;
        let md = np.iter().map(|p| p.norm()).sum::<f64>() / np.len() as f64;
        assert!(c.norm() < 1e-12, "{c}");
        assert!((md - std::f64::consts::SQRT_2).abs() < 1e-12, "{md}");
        let err = (t.matrix() * t.inverse_matrix() - Matrix3::identity()).norm();
        assert!(err < 1e-14, "{err}");
    }

    #[test]
    fn coincident_and_nan_are_rejected() {
        let pts = vec![Vector2::new(3.0, 4.0); 10];
        assert_eq!(
            hartley(&pts),
            Err(SlamError::Degenerate("coincident points"))
        );
        let bad = vec![Vector2::new(f64::NAN, 4.0), Vector2::new(1.0, 2.0)];
        assert!(matches!(hartley(&bad), Err(SlamError::NonFinite(_))));
    }
}
