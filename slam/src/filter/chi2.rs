//! χ² distribution: CDF, quantiles and NEES bounds (used for innovation gating and the
//! filter-consistency tests).
//!
//! The CDF is the regularized lower incomplete gamma function `P(k/2, x/2)`, evaluated by its
//! power series for `x < a + 1` and by Lentz's continued fraction for the complement otherwise;
//! `ln Γ` uses the Lanczos approximation (g = 7, 9 terms, ~1e-15 relative). The quantile inverts
//! the CDF by bisection (to ~1e-12 relative). The Wilson–Hilferty approximation
//! `χ²_k(p) ≈ k (1 − 2/(9k) + z_p √(2/(9k)))³` is also provided (relative error < 1e-3 for
//! k ≥ 10).
//!
//! NEES bounds: for `N` independent runs of a consistent filter with `d`-dimensional error, the
//! sum of the NEES values is `χ²_{dN}`; the two-sided `c` bounds of the *average* NEES are
//! `χ²_{dN}((1 ∓ c)/2) / N`.

use crate::error::SlamError;

const LANCZOS: [f64; 9] = [
    0.999_999_999_999_809_9,
    676.520_368_121_885_1,
    -1_259.139_216_722_402_8,
    771.323_428_777_653_1,
    -176.615_029_162_140_6,
    12.507_343_278_686_905,
    -0.138_571_095_265_720_12,
    9.984_369_578_019_572e-6,
    1.505_632_735_149_311_6e-7,
];

/// `ln Γ(a)` for `a > 0` (Lanczos).
pub fn ln_gamma(a: f64) -> f64 {
    if a < 0.5 {
        // Reflection: Γ(a)Γ(1−a) = π / sin(πa).
        let pi = std::f64::consts::PI;
        return (pi / (pi * a).sin()).ln() - ln_gamma(1.0 - a);
    }
    let a = a - 1.0;
    let mut s = LANCZOS[0];
    let t = a + 7.5;
    for (i, c) in LANCZOS.iter().enumerate().skip(1) {
        s += c / (a + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (a + 0.5) * t.ln() - t + s.ln()
}

/// Regularized lower incomplete gamma `P(a, x)`, `a > 0`, `x ≥ 0`.
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let log_pref = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        let mut ap = a;
        let mut del = 1.0 / a;
        let mut sum = del;
        for _ in 0..100_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum * log_pref.exp()).min(1.0)
    } else {
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - log_pref.exp() * h).max(0.0)
    }
}

/// CDF of the χ² distribution with `dof` degrees of freedom at `x`.
pub fn chi2_cdf(x: f64, dof: usize) -> f64 {
    if dof == 0 || x <= 0.0 {
        return if x >= 0.0 && dof == 0 { 1.0 } else { 0.0 };
    }
    gamma_p(dof as f64 / 2.0, x / 2.0)
}

fn check_args(p: f64, dof: usize) -> Result<(), SlamError> {
    if !(p > 0.0 && p < 1.0) {
        return Err(SlamError::InvalidParameter {
            name: "p",
            reason: format!("probability must be in (0, 1), got {p}"),
        });
    }
    if dof == 0 {
        return Err(SlamError::InvalidParameter {
            name: "dof",
            reason: "must be at least 1".into(),
        });
    }
    Ok(())
}

/// Quantile `x` with `P(χ²_dof ≤ x) = p` (bisection on [`chi2_cdf`]).
pub fn chi2_quantile(p: f64, dof: usize) -> Result<f64, SlamError> {
    check_args(p, dof)?;
    let k = dof as f64;
    let mut lo = 0.0;
    let mut hi = k + 10.0 * (2.0 * k).sqrt() + 10.0;
    while chi2_cdf(hi, dof) < p {
        lo = hi;
        hi *= 2.0;
        if !hi.is_finite() {
            return Err(SlamError::Numerical("chi2 quantile bracket".into()));
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(mid, dof) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Standard normal quantile from the exact χ²₁ quantile: `z_p = ±√χ²₁(|2p − 1|)`.
pub fn normal_quantile(p: f64) -> Result<f64, SlamError> {
    check_args(p, 1)?;
    if p == 0.5 {
        return Ok(0.0);
    }
    let z = chi2_quantile((2.0 * p - 1.0).abs(), 1)?.sqrt();
    Ok(if p > 0.5 { z } else { -z })
}

/// Wilson–Hilferty approximation of [`chi2_quantile`].
pub fn chi2_quantile_wilson_hilferty(p: f64, dof: usize) -> Result<f64, SlamError> {
    check_args(p, dof)?;
    let k = dof as f64;
    let z = normal_quantile(p)?;
    let c = 2.0 / (9.0 * k);
    Ok(k * (1.0 - c + z * c.sqrt()).powi(3))
}

/// Two-sided `confidence` bounds `(lo, hi)` of the average NEES over `runs` independent runs of a
/// `dim`-dimensional consistent estimator.
pub fn mean_nees_bounds(dim: usize, runs: usize, confidence: f64) -> Result<(f64, f64), SlamError> {
    if runs == 0 {
        return Err(SlamError::InvalidParameter {
            name: "runs",
            reason: "must be at least 1".into(),
        });
    }
    check_args(confidence, dim)?;
    let dof = dim * runs;
    let a = 0.5 * (1.0 - confidence);
    let n = runs as f64;
    Ok((chi2_quantile(a, dof)? / n, chi2_quantile(1.0 - a, dof)? / n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_exact_half_integers() {
        // Γ(n) = (n−1)!, Γ(n + ½) = √π (2n)! / (4ⁿ n!).
        let mut fact = 1.0f64;
        for n in 1..20 {
            if n > 1 {
                fact *= (n - 1) as f64;
            }
            assert!((ln_gamma(n as f64) - fact.ln()).abs() < 1e-12, "n = {n}");
        }
        let mut g = std::f64::consts::PI.sqrt(); // Γ(½)
        for i in 0..20 {
            let a = i as f64 + 0.5;
            assert!(
                (ln_gamma(a) - g.ln()).abs() < 1e-12 * (1.0 + g.ln().abs()),
                "a = {a}"
            );
            g *= a;
        }
    }

    #[test]
    fn quantiles_match_tables() {
        // Closed forms: χ²₂(p) = −2 ln(1 − p); χ²₁(0.95) = 1.959963984540054².
        for p in [0.5, 0.9, 0.95, 0.99, 0.999] {
            let q = chi2_quantile(p, 2).unwrap();
            assert!((q + 2.0 * (1.0 - p).ln()).abs() < 1e-10, "p={p} q={q}");
        }
        let z = 1.959_963_984_540_054;
        assert!((chi2_quantile(0.95, 1).unwrap() - z * z).abs() < 1e-10);
        assert!((normal_quantile(0.975).unwrap() - z).abs() < 1e-10);
        // Tabulated values (Abramowitz & Stegun Table 26.8).
        assert!((chi2_quantile(0.95, 3).unwrap() - 7.814_727_903).abs() < 1e-8);
        assert!((chi2_quantile(0.99, 3).unwrap() - 11.344_866_73).abs() < 1e-7);
        assert!((chi2_quantile(0.975, 100).unwrap() - 129.561_2).abs() < 1e-3);
        assert!((chi2_quantile(0.025, 100).unwrap() - 74.221_9).abs() < 1e-3);
        // Wilson–Hilferty is close for large k.
        for k in [30usize, 150, 300] {
            for p in [0.025, 0.975] {
                let e = chi2_quantile(p, k).unwrap();
                let wh = chi2_quantile_wilson_hilferty(p, k).unwrap();
                assert!(((wh - e) / e).abs() < 1e-3, "k={k} p={p} {wh} {e}");
            }
        }
        assert!(chi2_quantile(1.0, 3).is_err());
        assert!(chi2_quantile(0.5, 0).is_err());
    }
}
