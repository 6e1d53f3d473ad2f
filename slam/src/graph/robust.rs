//! Robust kernels for iteratively reweighted least squares (IRLS).
//!
//! Each edge's squared Mahalanobis error `s = eᵀ Ω e` enters the cost through a kernel `ρ(s)`
//! instead of `s` itself. At every linearization the solver replaces Ω by `w Ω` with
//! `w = ρ'(s)`, which gives the gradient of the robust cost exactly; one Gauss–Newton (or LM) step
//! on the reweighted system is one IRLS step. So a wrong loop closure with a huge error gets a
//! tiny weight instead of pulling the whole map.
//!
//! Width conventions (`width > 0`):
//! - Huber, width k in Mahalanobis units (√s): `ρ = s` for `s ≤ k²`, else `2k√s − k²`; `w = min(1, k/√s)`.
//! - Cauchy, width k (√s units): `ρ = k² ln(1 + s/k²)`; `w = 1 / (1 + s/k²)`.
//! - Dynamic covariance scaling (Agarwal et al., ICRA 2013), width Φ in χ² units: the error is
//!   scaled by `c = min(1, 2Φ/(Φ + s))`, i.e. `w = c²`; `ρ = s` for `s ≤ Φ`, else
//!   `Φ(3s − Φ)/(Φ + s)` (so `ρ' = c²`).

/// A robust kernel choice.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum RobustKernel {
    /// Plain least squares: `ρ(s) = s`.
    #[default]
    None,
    /// Huber with width k (Mahalanobis distance units).
    Huber(f64),
    /// Cauchy with width k (Mahalanobis distance units).
    Cauchy(f64),
    /// Dynamic covariance scaling with parameter Φ (χ² units).
    Dcs(f64),
}

impl RobustKernel {
    /// Default widths: Huber `k = √7.815` (95 % of χ²₃), Cauchy `k = 1`, DCS `Φ = 10`
    /// (Agarwal et al. use Φ = 1; with 3-dof edges, whose inlier χ² averages 3, Φ = 1 already
    /// down-weights correct loops ×4 and, in the synthetic tests, lets the estimate drift; Φ = 10
    /// leaves inliers (χ² < 10, 98 % of them) untouched).
    pub const DEFAULT_HUBER: f64 = 2.795_533_9;
    /// Default Cauchy width.
    pub const DEFAULT_CAUCHY: f64 = 1.0;
    /// Default DCS Φ.
    pub const DEFAULT_DCS: f64 = 10.0;

    /// The robust cost `ρ(s)` of a squared Mahalanobis error `s ≥ 0`.
    pub fn rho(&self, s: f64) -> f64 {
        match *self {
            RobustKernel::None => s,
            RobustKernel::Huber(k) => {
                if s <= k * k {
                    s
                } else {
                    2.0 * k * s.sqrt() - k * k
                }
            }
            RobustKernel::Cauchy(k) => k * k * (s / (k * k)).ln_1p(),
            RobustKernel::Dcs(phi) => {
                if s <= phi {
                    s
                } else {
                    phi * (3.0 * s - phi) / (phi + s)
                }
            }
        }
    }

    /// The IRLS weight `w = ρ'(s)` in (0, 1].
    pub fn weight(&self, s: f64) -> f64 {
        match *self {
            RobustKernel::None => 1.0,
            RobustKernel::Huber(k) => {
                if s <= k * k {
                    1.0
                } else {
                    k / s.sqrt()
                }
            }
            RobustKernel::Cauchy(k) => 1.0 / (1.0 + s / (k * k)),
            RobustKernel::Dcs(phi) => {
                let c = (2.0 * phi / (phi + s)).min(1.0);
                c * c
            }
        }
    }

    /// The same kernel with its width multiplied by `factor` in Mahalanobis units
    /// (Huber/Cauchy `k·factor`, DCS `Φ·factor²`).
    pub fn widened(&self, factor: f64) -> RobustKernel {
        match *self {
            RobustKernel::None => RobustKernel::None,
            RobustKernel::Huber(k) => RobustKernel::Huber(k * factor),
            RobustKernel::Cauchy(k) => RobustKernel::Cauchy(k * factor),
            RobustKernel::Dcs(phi) => RobustKernel::Dcs(phi * factor * factor),
        }
    }

    /// The kernel's width parameter, if any.
    pub fn width(&self) -> Option<f64> {
        match *self {
            RobustKernel::None => None,
            RobustKernel::Huber(w) | RobustKernel::Cauchy(w) | RobustKernel::Dcs(w) => Some(w),
        }
    }

    /// True when the width is finite and positive (or there is none).
    pub fn is_valid(&self) -> bool {
        self.width().is_none_or(|w| w.is_finite() && w > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::numerical_jacobian;
    use nalgebra::Vector1;

    #[test]
    fn weight_is_derivative_of_rho() {
        let kernels = [
            RobustKernel::None,
            RobustKernel::Huber(1.5),
            RobustKernel::Cauchy(0.7),
            RobustKernel::Dcs(2.0),
        ];
        for k in kernels {
            for &s in &[0.01f64, 0.5, 1.9, 2.5, 10.0, 400.0, 1e5] {
                let rho = |v: &Vector1<f64>| Vector1::new(k.rho(v[0]));
                let num = numerical_jacobian(rho, &Vector1::new(s), 1e-6)[0];
                let w = k.weight(s);
                assert!(
                    (num - w).abs() < 1e-6 * w.max(1e-3),
                    "{k:?} s={s}: {num} vs {w}"
                );
                assert!(w > 0.0 && w <= 1.0);
            }
            assert!(k.rho(0.0).abs() < 1e-15);
        }
        // Outliers are suppressed.
        assert!(RobustKernel::Dcs(1.0).weight(1e4) < 1e-7);
        assert!(RobustKernel::Cauchy(1.0).weight(1e4) < 1e-3);
    }
}
