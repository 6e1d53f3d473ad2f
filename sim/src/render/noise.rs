//! Fast, portable, counter-based Gaussian pixel noise.
//!
//! Each image row has its own stream, seeded by [`super::row_noise_seed`] (seed, "pixel",
//! frame, row), so rows render in parallel and the image is identical for any thread count.
//! Within a row, pixel i draws the SplitMix64 output number i + 1 of the row seed:
//! h = mix64(seed + (i + 1)·γ) with γ = 0x9E37_79B9_7F4A_7C15 — a counter-based generator
//! whose value needs no sequential state, so the loop has no dependency chain.
//!
//! The standard normal variate is the quantile table entry indexed by the top 13 bits of h:
//! z_k = Φ⁻¹((k + ½)/8192), k = 0 … 8191, rescaled so that the discrete distribution has
//! exactly zero mean (by symmetry) and unit variance. It is truncated at ±3.8σ
//! (Φ⁻¹(1 − 1/16384)) and quantised in steps ≤ 3·10⁻⁴ σ near the centre — far below the
//! rounding of the gray levels to integers. Φ⁻¹ is Acklam's rational approximation
//! (relative error < 1.2·10⁻⁹).

/// log2 of the table size.
const BITS: u32 = 13;
/// Number of table entries.
pub(super) const N: usize = 1 << BITS;
/// SplitMix64 increment (2⁶⁴ / golden ratio).
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// Inverse standard normal CDF Φ⁻¹(p) for p in (0, 1) (Acklam's approximation).
pub fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

/// SplitMix64 finaliser (also the sensor's counter-based generator, `crate::sensor`).
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The quantile table of the unit Gaussian, already multiplied by σ.
#[derive(Debug, Clone)]
pub struct GaussTable {
    table: Box<[f32; N]>,
}

impl GaussTable {
    /// Table for noise of standard deviation `sigma` (gray levels).
    pub fn new(sigma: f64) -> GaussTable {
        let z: Vec<f64> = (0..N)
            .map(|k| inverse_normal_cdf((k as f64 + 0.5) / N as f64))
            .collect();
        // Symmetrise exactly (z_{N−1−k} = −z_k) and normalise to unit variance.
        let z: Vec<f64> = (0..N).map(|k| 0.5 * (z[k] - z[N - 1 - k])).collect();
        let var = z.iter().map(|v| v * v).sum::<f64>() / N as f64;
        let scale = sigma / var.sqrt();
        let mut table = Box::new([0.0f32; N]);
        for (t, v) in table.iter_mut().zip(&z) {
            *t = (v * scale) as f32;
        }
        GaussTable { table }
    }

    /// The table: entry k is σ·z_k.
    pub(super) fn quantiles(&self) -> &[f32; N] {
        &self.table
    }

    /// The noise value (gray levels) of pixel `i` in the row stream `row_seed`.
    #[inline(always)]
    pub fn sample(&self, row_seed: u64, i: usize) -> f32 {
        let h = mix64(row_seed.wrapping_add((i as u64 + 1).wrapping_mul(GAMMA)));
        self.table[(h >> (64 - BITS)) as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_known_values() {
        for (p, z) in [
            (0.5, 0.0),
            (0.841_344_746_068_543, 1.0),
            (0.975, 1.959_963_984_540_054),
            (0.001, -3.090_232_306_167_813),
            (0.999_968_328_758_166_9, 4.0),
        ] {
            assert!((inverse_normal_cdf(p) - z).abs() < 1e-8, "{p}");
        }
    }

    #[test]
    fn noise_has_the_requested_moments_and_is_seeded() {
        let g = GaussTable::new(2.0);
        let (mut s1, mut s2, mut s4, mut n) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut lag = 0.0f64;
        for row in 0..200u64 {
            let seed = mix64(row ^ 0xABCD);
            let mut prev = 0.0f64;
            for i in 0..1000 {
                let v = f64::from(g.sample(seed, i));
                s1 += v;
                s2 += v * v;
                s4 += v.powi(4);
                lag += v * prev;
                prev = v;
                n += 1.0;
            }
        }
        let (mean, var) = (s1 / n, s2 / n - (s1 / n).powi(2));
        let kurt = s4 / n / (var * var);
        // 200 000 draws: standard errors 0.0045 (mean), 0.0063 (σ), 0.011 (kurtosis).
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((var.sqrt() - 2.0).abs() < 0.02, "sd {}", var.sqrt());
        assert!((kurt - 3.0).abs() < 0.06, "kurtosis {kurt}");
        assert!(
            (lag / n / var).abs() < 0.01,
            "lag-1 correlation {}",
            lag / n / var
        );
        assert_ne!(g.sample(1, 0), g.sample(2, 0));
        assert_eq!(g.sample(7, 5), GaussTable::new(2.0).sample(7, 5));
    }
}
