//! Central finite-difference Jacobians, used to check analytic Jacobians.

use nalgebra::{SMatrix, SVector};

/// Jacobian `∂f/∂x` at `x` by central differences with step `h` (per component, scaled by
/// `max(1, |x_i|)`). Truncation error is O(h²).
pub fn numerical_jacobian<const N: usize, const M: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    x: &SVector<f64, N>,
    h: f64,
) -> SMatrix<f64, M, N> {
    let mut j = SMatrix::<f64, M, N>::zeros();
    for i in 0..N {
        let step = h * x[i].abs().max(1.0);
        let mut xp = *x;
        let mut xm = *x;
        xp[i] += step;
        xm[i] -= step;
        let d = (f(&xp) - f(&xm)) / (2.0 * step);
        j.set_column(i, &d);
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    #[test]
    fn exact_on_quadratic() {
        let f = |x: &Vector2<f64>| Vector2::new(x[0] * x[0] + 3.0 * x[1], x[0] * x[1]);
        let x = Vector2::new(1.5, -2.0);
        let j = numerical_jacobian(f, &x, 1e-5);
        let exact = Matrix2::new(3.0, 3.0, -2.0, 1.5);
        assert!((j - exact).abs().max() < 1e-9);
    }
}
