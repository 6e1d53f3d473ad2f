//! Real roots of a univariate polynomial by Sturm sequences (Nistér 2004, §3.3): the number of
//! distinct real roots in (a, b] is V(a) − V(b), V the number of sign changes of the sequence
//! p₀ = p, p₁ = p′, pₖ₊₁ = −rem(pₖ₋₁, pₖ); bisection isolates each root in a bracket where p
//! changes sign, and safeguarded Newton steps (bisection when a step leaves the bracket) refine
//! it to machine precision.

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
        p.iter_mut().for_each(|c| *c /= m);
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
            for i in (dd..=dn).rev() {
                let q = r[i] / d[dd];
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
            for (dst, &c) in s.p[k].iter_mut().zip(&r[..=deg]) {
                *dst = -c / scale;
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

/// The real roots of the polynomial with ascending coefficients `p` (degree `MAX_DEG`, leading
/// coefficient not negligible), in increasing order; `None` when `p` is not finite or its
/// leading coefficient is below 1e-10 of its largest one (a root near infinity: the caller
/// falls back to another method).
pub(super) fn real_roots(p: &Coeffs) -> Option<([f64; MAX_DEG], usize)> {
    let n = MAX_DEG;
    let big = p.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if !(big.is_finite() && p[n].abs() > 1e-10 * big) {
        return None;
    }
    let monic: Coeffs = p.map(|c| c / p[n]);
    // Fujiwara's bound: every root has |t| ≤ 2 max(|a₉|, |a₈|^½, …, |a₁|^⅑, |a₀/2|^⅒) (monic).
    let bound = (0..n)
        .fold(0.0_f64, |m, i| {
            let a = if i == 0 {
                0.5 * monic[0].abs()
            } else {
                monic[i].abs()
            };
            m.max(a.powf(1.0 / (n - i) as f64))
        })
        .max(1e-12)
        * 2.0
        * (1.0 + 1e-12);
    let s = Sturm::new(&monic, n);
    let mut out = ([0.0; MAX_DEG], 0);
    // Stack of brackets (lo, hi, V(lo), V(hi), depth), processed left to right.
    let mut stack = [(0.0, 0.0, 0, 0, 0); 64];
    stack[0] = (-bound, bound, s.changes(-bound), s.changes(bound), 0);
    let mut top = 1;
    while top > 0 {
        top -= 1;
        let (lo, hi, vlo, vhi, depth) = stack[top];
        let count = vlo.saturating_sub(vhi);
        if count == 0 {
            continue;
        }
        let mid = 0.5 * (lo + hi);
        let tiny = hi - lo <= 1e-14 * (1.0 + mid.abs());
        if count == 1 || depth >= 60 || tiny || top + 2 > stack.len() {
            if let Some(t) = refine(&monic, lo, hi) {
                if out.1 < MAX_DEG {
                    out.0[out.1] = t;
                    out.1 += 1;
                }
            }
            continue;
        }
        let vmid = s.changes(mid);
        // Right half first so that the left one is processed first.
        stack[top] = (mid, hi, vmid, vhi, depth + 1);
        stack[top + 1] = (lo, mid, vlo, vmid, depth + 1);
        top += 2;
    }
    Some(out)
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
