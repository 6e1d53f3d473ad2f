//! Central finite-difference Jacobians, used to check analytic Jacobians: the one helper of
//! every Jacobian test in the workspace ([`numerical_jacobian`]), and [`continuous_angle`] for
//! functions whose output holds a wrapped angle.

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

/// `f` with its output component `k`, an angle wrapped to (−π, π], unwrapped next to its value
/// at `x0`, so that central differences about `x0` never straddle the ±π cut (the derivative is
/// unchanged).
pub fn continuous_angle<const N: usize, const M: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    x0: &SVector<f64, N>,
    k: usize,
) -> impl Fn(&SVector<f64, N>) -> SVector<f64, M> {
    let a0 = f(x0)[k];
    move |x| {
        let mut v = f(x);
        v[k] = a0 + crate::se2::wrap_angle(v[k] - a0);
        v
    }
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

    #[test]
    fn continuous_angle_differentiates_across_the_cut() {
        // θ ↦ wrap(θ + 0.5) at θ = π − 0.5 + 1e-9: a plain difference jumps by 2π.
        let f =
            |x: &nalgebra::Vector1<f64>| nalgebra::Vector1::new(crate::se2::wrap_angle(x[0] + 0.5));
        let x = nalgebra::Vector1::new(std::f64::consts::PI - 0.5 + 1e-9);
        assert!(numerical_jacobian(f, &x, 1e-6)[0].abs() > 1e5);
        let j = numerical_jacobian(continuous_angle(f, &x, 0), &x, 1e-6)[0];
        assert!((j - 1.0).abs() < 1e-9, "{j}");
    }
}
