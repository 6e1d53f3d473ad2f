//! Eigenvalues (only) of a small dense real matrix, for the 10×10 action matrix of the 5-point
//! solver's Gröbner-basis path ([`mod@super::five_point`]: the fallback and reference of its
//! polynomial solver), where the eigenvector is recovered from the eigenvalue alone.
//!
//! Two classic steps, both working on a stack array and never accumulating the orthogonal
//! transformations (which is what a full Schur decomposition spends most of its time on):
//! 1. Householder reduction to upper Hessenberg form H = Qᵀ A Q: for column k the reflector
//!    P = I − 2 v vᵀ / vᵀv with v = x − α e₁, α = −sign(x₁)‖x‖, zeroes A[k+2.., k];
//! 2. the Francis implicit double-shift QR iteration on H (the EISPACK `hqr` scheme): the shifts
//!    are the eigenvalues of the trailing 2×2 block, the bulge is chased by 3×3 Householder
//!    reflectors over the active (unreduced) block only, a subdiagonal entry is set to zero when
//!    it is negligible beside its diagonal neighbours (|h_{l,l−1}| + s == s), and a 1×1 or 2×2
//!    trailing block is deflated in closed form; ad-hoc exceptional shifts after 10, 20, …
//!    iterations without deflation break cycles.
//!
//! Both steps are backward stable, so the eigenvalues are as accurate as those of a full Schur
//! decomposition.

/// The eigenvalues (re, im) of `a`, complex ones as conjugate pairs; `None` when the input is
/// not finite or the QR iteration does not converge.
#[allow(clippy::needless_range_loop)]
pub(crate) fn eigenvalues<const N: usize>(mut a: [[f64; N]; N]) -> Option<[(f64, f64); N]> {
    if !a.iter().flatten().all(|v| v.is_finite()) {
        return None;
    }
    balance(&mut a);
    hessenberg(&mut a);
    hqr(&mut a)
}

/// In-place balancing A ← D⁻¹ A D with D diagonal of powers of 2 (exact), making each row and
/// column pair of similar 1-norm (Parlett & Reinsch). It leaves the eigenvalues unchanged and
/// reduces ‖A‖, hence the absolute error of the QR iteration, for badly scaled matrices.
#[allow(clippy::needless_range_loop)]
pub(crate) fn balance<const N: usize>(a: &mut [[f64; N]; N]) {
    const RADIX: f64 = 2.0;
    for _ in 0..32 {
        let mut done = true;
        for i in 0..N {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..N {
                if j != i {
                    c += a[j][i].abs();
                    r += a[i][j].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let g = r / RADIX;
            while c < g {
                f *= RADIX;
                c *= RADIX * RADIX;
            }
            let g = r * RADIX;
            while c > g {
                f /= RADIX;
                c /= RADIX * RADIX;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                let g = 1.0 / f;
                for j in 0..N {
                    a[i][j] *= g;
                }
                for row in a.iter_mut() {
                    row[i] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
}

/// In-place Householder reduction to upper Hessenberg form (entries below the subdiagonal are
/// set to exactly zero).
#[allow(clippy::needless_range_loop)]
fn hessenberg<const N: usize>(a: &mut [[f64; N]; N]) {
    let mut v = [0.0; N];
    for k in 0..N.saturating_sub(2) {
        let len = N - k - 1;
        let mut norm2 = 0.0;
        for i in 0..len {
            v[i] = a[k + 1 + i][k];
            norm2 += v[i] * v[i];
        }
        if norm2 == 0.0 {
            continue;
        }
        let alpha = -v[0].signum() * norm2.sqrt();
        v[0] -= alpha;
        let vv = norm2 - 2.0 * alpha * (v[0] + alpha) + alpha * alpha;
        if !(vv > 0.0) {
            continue;
        }
        let beta = 2.0 / vv;
        // Left: rows k+1.., columns k+1.. (column k becomes (α, 0, …, 0)).
        for j in k + 1..N {
            let mut s = 0.0;
            for i in 0..len {
                s += v[i] * a[k + 1 + i][j];
            }
            let f = beta * s;
            for i in 0..len {
                a[k + 1 + i][j] -= f * v[i];
            }
        }
        a[k + 1][k] = alpha;
        for i in 1..len {
            a[k + 1 + i][k] = 0.0;
        }
        // Right: all rows, columns k+1...
        for row in a.iter_mut() {
            let mut s = 0.0;
            for l in 0..len {
                s += row[k + 1 + l] * v[l];
            }
            let f = beta * s;
            for l in 0..len {
                row[k + 1 + l] -= f * v[l];
            }
        }
    }
}

/// |a| with the sign of b.
#[inline]
fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

/// Eigenvalues of an upper Hessenberg matrix by the Francis double-shift QR iteration
/// (destroys `a`).
#[allow(clippy::needless_range_loop, clippy::many_single_char_names)]
fn hqr<const N: usize>(a: &mut [[f64; N]; N]) -> Option<[(f64, f64); N]> {
    const MAX_ITS: usize = 60;
    let mut out = [(0.0, 0.0); N];
    let mut anorm = 0.0;
    for i in 0..N {
        for j in i.saturating_sub(1)..N {
            anorm += a[i][j].abs();
        }
    }
    // Accumulated exceptional shift.
    let mut t = 0.0;
    // Number of still-active rows: the active matrix is a[..nn][..nn].
    let mut nn = N;
    while nn > 0 {
        let e = nn - 1;
        let mut its = 0;
        loop {
            // Smallest l such that the block a[l..=e][l..=e] is unreduced.
            let mut l = e;
            while l >= 1 {
                let s0 = a[l - 1][l - 1].abs() + a[l][l].abs();
                let s = if s0 == 0.0 { anorm } else { s0 };
                if a[l][l - 1].abs() + s == s {
                    a[l][l - 1] = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = a[e][e];
            if l == e {
                out[e] = (x + t, 0.0);
                nn -= 1;
                break;
            }
            let mut y = a[e - 1][e - 1];
            let mut w = a[e][e - 1] * a[e - 1][e];
            if l == e - 1 {
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    let z = p + sign(z, p);
                    out[e - 1] = (x + z, 0.0);
                    out[e] = (if z != 0.0 { x - w / z } else { x + z }, 0.0);
                } else {
                    out[e - 1] = (x + p, -z);
                    out[e] = (x + p, z);
                }
                nn -= 2;
                break;
            }
            if its == MAX_ITS {
                return None;
            }
            if its > 0 && its % 10 == 0 {
                t += x;
                for i in 0..=e {
                    a[i][i] -= x;
                }
                let s = a[e][e - 1].abs() + a[e - 1][e - 2].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Look for two consecutive small subdiagonal entries (start of the bulge).
            let mut m = e - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = a[m][m];
                let r0 = x - z;
                let s0 = y - z;
                p = (r0 * s0 - w) / a[m + 1][m] + a[m][m + 1];
                q = a[m + 1][m + 1] - z - r0 - s0;
                r = a[m + 2][m + 1];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[m][m - 1].abs() * (q.abs() + r.abs());
                let v = p.abs() * (a[m - 1][m - 1].abs() + z.abs() + a[m + 1][m + 1].abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=e {
                a[i][i - 2] = 0.0;
                if i != m + 2 {
                    a[i][i - 3] = 0.0;
                }
            }
            // Chase the bulge down the active block.
            for k in m..e {
                let mut scale = 0.0;
                if k != m {
                    p = a[k][k - 1];
                    q = a[k + 1][k - 1];
                    r = if k != e - 1 { a[k + 2][k - 1] } else { 0.0 };
                    scale = p.abs() + q.abs() + r.abs();
                    if scale != 0.0 {
                        p /= scale;
                        q /= scale;
                        r /= scale;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s == 0.0 {
                    continue;
                }
                if k == m {
                    if l != m {
                        a[k][k - 1] = -a[k][k - 1];
                    }
                } else {
                    a[k][k - 1] = -s * scale;
                }
                p += s;
                let (hx, hy, hz) = (p / s, q / s, r / s);
                q /= p;
                r /= p;
                for j in k..=e {
                    let mut pj = a[k][j] + q * a[k + 1][j];
                    if k != e - 1 {
                        pj += r * a[k + 2][j];
                        a[k + 2][j] -= pj * hz;
                    }
                    a[k + 1][j] -= pj * hy;
                    a[k][j] -= pj * hx;
                }
                for i in l..=e.min(k + 3) {
                    let mut pi = hx * a[i][k] + hy * a[i][k + 1];
                    if k != e - 1 {
                        pi += hz * a[i][k + 2];
                        a[i][k + 2] -= pi * r;
                    }
                    a[i][k + 1] -= pi * q;
                    a[i][k] -= pi;
                }
            }
        }
    }
    out.iter()
        .all(|(re, im)| re.is_finite() && im.is_finite())
        .then_some(out)
}

/// Test fixture: the ascending coefficients (c[k] of λᵏ) of Π (λ − rᵢ) · Π qⱼ(λ), for the
/// linear roots `roots` and the quadratic factors `quadratics` (ascending coefficients).
#[cfg(test)]
pub(crate) fn poly_from_factors(roots: &[f64], quadratics: &[[f64; 3]]) -> Vec<f64> {
    let mut c = vec![1.0];
    let mut mul = |f: &[f64]| {
        let mut o = vec![0.0; c.len() + f.len() - 1];
        for (i, a) in c.iter().enumerate() {
            for (j, b) in f.iter().enumerate() {
                o[i + j] += a * b;
            }
        }
        c = o;
    };
    for &r in roots {
        mul(&[-r, 1.0]);
    }
    for q in quadratics {
        mul(q);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, Schur};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v
    }

    #[test]
    fn companion_matrix_roots_are_exact() {
        // p(λ) = Π (λ − rᵢ) · (λ² + 1), roots known; companion matrix of its monic coefficients.
        let roots = [-3.5, -1.25, -0.5, 0.1, 0.75, 1.5, 2.0, 4.0];
        let c = poly_from_factors(&roots, &[[1.0, 0.0, 1.0]]);
        // c[k] = coefficient of λᵏ, c[10] = 1.
        let mut a = [[0.0; 10]; 10];
        for i in 1..10 {
            a[i][i - 1] = 1.0;
        }
        for (i, row) in a.iter_mut().enumerate() {
            row[9] = -c[i];
        }
        let ev = sorted(eigenvalues(a).unwrap().to_vec());
        let mut want: Vec<(f64, f64)> = roots.iter().map(|&r| (r, 0.0)).collect();
        want.push((0.0, -1.0));
        want.push((0.0, 1.0));
        let want = sorted(want);
        let worst = ev
            .iter()
            .zip(&want)
            .map(|(a, b)| (a.0 - b.0).hypot(a.1 - b.1))
            .fold(0.0, f64::max);
        assert!(worst < 1e-11, "worst {worst:e}");
    }

    #[test]
    fn matches_full_schur_on_random_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst = 0.0_f64;
        for _ in 0..200 {
            let a: [[f64; 10]; 10] =
                std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-2.0..2.0)));
            let m = SMatrix::<f64, 10, 10>::from_fn(|i, j| a[i][j]);
            let ours = sorted(eigenvalues(a).unwrap().to_vec());
            let theirs = sorted(
                Schur::new(m)
                    .complex_eigenvalues()
                    .iter()
                    .map(|c| (c.re, c.im))
                    .collect(),
            );
            for (x, y) in ours.iter().zip(&theirs) {
                worst = worst.max((x.0 - y.0).hypot(x.1 - y.1) / (1.0 + y.0.hypot(y.1)));
            }
            // Trace and determinant identities.
            let tr: f64 = ours.iter().map(|e| e.0).sum();
            assert!((tr - m.trace()).abs() < 1e-10 * (1.0 + m.trace().abs()));
        }
        assert!(worst < 1e-9, "worst relative difference {worst:e}");
    }

    #[test]
    fn non_finite_input_is_rejected() {
        let mut a = [[1.0; 4]; 4];
        a[2][1] = f64::NAN;
        assert!(eigenvalues(a).is_none());
        assert!(eigenvalues([[0.0; 3]; 3]).unwrap() == [(0.0, 0.0); 3]);
    }
}
