//! Real roots of a univariate polynomial by Sturm sequences (Nistér 2004, §3.3): the number of
//! distinct real roots in (a, b] is V(a) − V(b), V the number of sign changes of the sequence
//! p₀ = p, p₁ = p′, pₖ₊₁ = −rem(pₖ₋₁, pₖ); bisection isolates each root in a bracket where p
//! changes sign, and safeguarded Newton steps (bisection when a step leaves the bracket) refine
//! it to machine precision. Roots of any size are found on a bounded interval: those in [−1, 1]
//! directly, the others as reciprocals of the roots in (−1, 1) of the reversed polynomial.

/// Maximum degree handled.
pub(super) const MAX_DEG: usize = 10;

type Coeffs = [f64; MAX_DEG + 1];

/// A Sturm sequence: `deg[k]` is the degree of polynomial k (ascending coefficients `p[k]`).
struct Sturm {
    p: [Coeffs; MAX_DEG + 1],
    deg: [usize; MAX_DEG + 1],
    len: usize,
}

/// p(t) by Horner's rule.
#[inline]
fn eval(p: &[f64], t: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, &c| acc * t + c)
}

/// Positive scaling to unit ∞-norm (keeps every sign).
fn normalize(p: &mut [f64]) {
    let m = p.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if m > 0.0 {
        let inv = 1.0 / m;
        p.iter_mut().for_each(|c| *c *= inv);
    }
}

impl Sturm {
    /// The sequence of the polynomial `p` of degree `n` (p[n] ≠ 0).
    fn new(p: &Coeffs, n: usize) -> Sturm {
        let mut s = Sturm {
            p: [[0.0; MAX_DEG + 1]; MAX_DEG + 1],
            deg: [0; MAX_DEG + 1],
            len: 2,
        };
        s.p[0][..=n].copy_from_slice(&p[..=n]);
        normalize(&mut s.p[0][..=n]);
        for i in 1..=n {
            s.p[1][i - 1] = i as f64 * s.p[0][i];
        }
        normalize(&mut s.p[1][..n]);
        (s.deg[0], s.deg[1]) = (n, n - 1);
        while s.len <= n && s.deg[s.len - 1] > 0 {
            let k = s.len;
            let (dn, dd) = (s.deg[k - 2], s.deg[k - 1]);
            // r = rem(p_{k−2}, p_{k−1}) by long division.
            let mut r = s.p[k - 2];
            let d = s.p[k - 1];
            let inv_lead = 1.0 / d[dd];
            for i in (dd..=dn).rev() {
                let q = r[i] * inv_lead;
                for j in 0..=dd {
                    r[i - dd + j] -= q * d[j];
                }
                r[i] = 0.0;
            }
            let scale = r[..dd].iter().fold(0.0_f64, |m, c| m.max(c.abs()));
            // A vanishing remainder: p has a repeated root; the sequence ends at the gcd.
            if !(scale > 1e-13) {
                break;
            }
            let mut deg = dd - 1;
            while deg > 0 && r[deg].abs() <= 1e-15 * scale {
                deg -= 1;
            }
            let neg_inv = -1.0 / scale;
            for (dst, &c) in s.p[k].iter_mut().zip(&r[..=deg]) {
                *dst = c * neg_inv;
            }
            s.deg[k] = deg;
            s.len += 1;
        }
        s
    }

    /// Number of sign changes of the sequence at t (zeros skipped). The polynomials are
    /// evaluated together (Horner over the zero-padded coefficients) so that the 11
    /// recurrences run in parallel rather than one after the other.
    fn changes(&self, t: f64) -> usize {
        let mut v = [0.0; MAX_DEG + 1];
        for i in (0..=MAX_DEG).rev() {
            for (vk, pk) in v.iter_mut().zip(&self.p) {
                *vk = *vk * t + pk[i];
            }
        }
        let (mut n, mut last) = (0, 0.0);
        for &vk in &v[..self.len] {
            if vk != 0.0 {
                n += (last * vk < 0.0) as usize;
                last = vk;
            }
        }
        n
    }
}

/// The real roots of the polynomial with ascending coefficients `p` (degree ≤ `MAX_DEG`), in no
/// particular order: the roots in [−1, 1] of p(t), and t = 1/w for the roots w in (−1, 1) of the
/// reversed polynomial wⁿ p(1/w). Both searches run on a bounded interval, whatever the size
/// of the roots (solutions of the 5-point problem can have |t| ≫ 1). `None` when `p` is not
/// finite.
pub(super) fn real_roots(p: &Coeffs) -> Option<([f64; MAX_DEG], usize)> {
    if !p.iter().all(|c| c.is_finite()) {
        return None;
    }
    let mut out = ([0.0; MAX_DEG], 0);
    let mut push = |t: f64| {
        if out.1 < MAX_DEG && t.is_finite() {
            out.0[out.1] = t;
            out.1 += 1;
        }
    };
    roots_in_unit_interval(p, &mut push);
    let mut rev = *p;
    rev.reverse();
    roots_in_unit_interval(&rev, |w| {
        if w.abs() < 1.0 && w != 0.0 {
            push(1.0 / w)
        }
    });
    Some(out)
}

/// Calls `found` with each root of `p` in [−1, 1]. Leading coefficients below 1e-13 of the
/// largest one are dropped first: on [−1, 1] they change p by less than its rounding error,
/// and they only carry roots far outside the interval.
fn roots_in_unit_interval(p: &Coeffs, mut found: impl FnMut(f64)) {
    let big = p.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if !(big > 0.0) {
        return;
    }
    let mut n = MAX_DEG;
    while n > 0 && p[n].abs() <= 1e-13 * big {
        n -= 1;
    }
    if n == 0 {
        return;
    }
    let mut q: Coeffs = [0.0; MAX_DEG + 1];
    let inv = 1.0 / big;
    for (qi, &pi) in q.iter_mut().zip(&p[..=n]) {
        *qi = pi * inv;
    }
    let s = Sturm::new(&q, n);
    // Stack of brackets (lo, hi, V(lo), V(hi), depth), processed left to right.
    let mut stack = [(0.0, 0.0, 0, 0, 0); 64];
    stack[0] = (-1.0, 1.0, s.changes(-1.0), s.changes(1.0), 0);
    let mut top = 1;
    while top > 0 {
        top -= 1;
        let (lo, hi, vlo, vhi, depth) = stack[top];
        let count = vlo.saturating_sub(vhi);
        if count == 0 {
            continue;
        }
        if count == 1 || depth >= 50 || top + 2 > stack.len() {
            if let Some(t) = refine(&q, lo, hi) {
                found(t);
            }
            continue;
        }
        let mid = 0.5 * (lo + hi);
        let vmid = s.changes(mid);
        // Right half first so that the left one is processed first.
        stack[top] = (mid, hi, vmid, vhi, depth + 1);
        stack[top + 1] = (lo, mid, vlo, vmid, depth + 1);
        top += 2;
    }
}

/// p(t) and p′(t) by Horner's rule.
#[inline]
fn eval_d(p: &Coeffs, t: f64) -> (f64, f64) {
    let (mut f, mut df) = (0.0, 0.0);
    for &c in p.iter().rev() {
        df = df * t + f;
        f = f * t + c;
    }
    (f, df)
}

/// The root of p in [lo, hi] when p changes sign there: Newton steps, replaced by a bisection
/// step when the Newton step leaves the bracket or does not halve the previous step (the
/// `rtsafe` safeguard of Numerical Recipes §9.4).
fn refine(p: &Coeffs, lo: f64, hi: f64) -> Option<f64> {
    let (flo, fhi) = (eval(p, lo), eval(p, hi));
    if flo == 0.0 {
        return Some(lo);
    }
    if fhi == 0.0 {
        return Some(hi);
    }
    if flo * fhi > 0.0 {
        return None;
    }
    // Orient so that p(a) < 0 < p(b).
    let (mut a, mut b) = if flo < 0.0 { (lo, hi) } else { (hi, lo) };
    let mut t = 0.5 * (lo + hi);
    let (mut dx_old, mut dx) = ((hi - lo).abs(), (hi - lo).abs());
    let (mut f, mut df) = eval_d(p, t);
    for _ in 0..200 {
        let out_of_range = ((t - b) * df - f) * ((t - a) * df - f) > 0.0;
        if out_of_range || (2.0 * f).abs() > (dx_old * df).abs() {
            dx_old = dx;
            dx = 0.5 * (b - a);
            t = a + dx;
        } else {
            dx_old = dx;
            dx = f / df;
            t -= dx;
        }
        if dx.abs() <= 1e-13 * (1.0 + t.abs()) {
            return Some(t);
        }
        (f, df) = eval_d(p, t);
        if f == 0.0 {
            return Some(t);
        }
        if f < 0.0 {
            a = t;
        } else {
            b = t;
        }
    }
    Some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(roots: &[f64], quadratics: &[[f64; 3]]) -> Coeffs {
        let c = crate::geometry::eigenvalues::poly_from_factors(roots, quadratics);
        let mut out = [0.0; MAX_DEG + 1];
        out[..c.len()].copy_from_slice(&c);
        out
    }

    #[test]
    fn roots_of_all_sizes_are_found_to_machine_precision() {
        // 8 real roots from 1e-3 to 3e4 in magnitude and a complex pair (degree 10).
        let real = [-3.0e4, -2.5, -0.3, 1e-3, 0.7, 1.5, 250.0, 800.0];
        let p = from_roots(&real, &[[1.0, 0.0, 1.0]]);
        let (r, n) = real_roots(&p).unwrap();
        let mut got = r[..n].to_vec();
        got.sort_by(f64::total_cmp);
        assert_eq!(got.len(), real.len(), "{got:?}");
        for (g, w) in got.iter().zip(&real) {
            assert!((g - w).abs() <= 1e-11 * w.abs(), "{g} vs {w}");
        }
        // A single complex pair and a double root: no spurious real roots, no panic.
        let p = from_roots(&[0.5, 0.5], &[[2.0, 1.0, 1.0]; 4]);
        let (r, n) = real_roots(&p).unwrap();
        assert!(
            r[..n].iter().all(|t| (t - 0.5).abs() < 1e-6),
            "{:?}",
            &r[..n]
        );
        // Degenerate inputs.
        assert_eq!(real_roots(&[0.0; MAX_DEG + 1]).unwrap().1, 0);
        let mut t10 = [0.0; MAX_DEG + 1];
        t10[MAX_DEG] = 1.0;
        assert!(real_roots(&t10).unwrap().0[..]
            .iter()
            .all(|t| t.abs() < 1e-3));
        let mut bad = t10;
        bad[3] = f64::NAN;
        assert!(real_roots(&bad).is_none());
    }
}
