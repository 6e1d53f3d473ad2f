//! Photon shot noise (Poisson) and read noise (Gaussian), in electrons.
//!
//! Signal model (EMVA 1288's linear camera model): a pixel of radiance L grey levels collects on
//! average μ = L·(t / t_nom)·FW / 255 electrons (the full well FW maps to grey 255 at the
//! nominal exposure and gain 1), the count is n = min(Poisson(μ), FW) (the well saturates), the
//! readout adds r ~ N(0, σ_read²) electrons, and the output is D = K·(n + r) grey levels with the
//! conversion gain K = g·255 / FW per electron. Hence E[D] = K·μ and
//!
//! Var[D] = K·E[D] + K²·σ_read²,
//!
//! the photon-transfer line; rounding to integers adds 1/12 (Sheppard) once σ_D ≳ 0.5. Dark
//! current, fixed-pattern noise (DSNU, PRNU) and the ISP's denoising are not modelled.
//!
//! Figures — what is known and where from:
//! - *C270 (measured or published)*: none. Logitech does not name the sensor or publish noise
//!   data. Community figures: pixel pitch 2.8 µm (INDI's v4l2 driver table, indilib/indi
//!   pull request 1154; FabScanPi-Server issue 62, which also gives a 4 mm focal length).
//! - *Comparable sensors (suggested values)*: Sony IMX290 (2.9 µm pixel, 1/2.8″, rolling
//!   shutter), ZWO ASI290MM SDK: 3.584 e⁻/ADU at gain 0 with a 12-bit ADC, so a saturation
//!   capacity of 3.584 × 4095 ≈ 14 680 e⁻ (ZWO forum thread 8396); scaled by pixel area to
//!   2.8 µm: 14 680 × (2.8 / 2.9)² ≈ **13 700 e⁻** (`full_well_e`). Read noise: **3 e⁻** at base
//!   gain, the photon-transfer measurement of the Sony IMX477 (1.55 µm, Raspberry Pi HQ camera;
//!   strollswithmydog.com "Pi HQ Cam Sensor Performance": 3 e⁻ at gain 1, clipping at 8 180 e⁻,
//!   0.47 DN/e⁻) (`read_noise_e`). Neither is an EMVA 1288 datasheet of the C270's own sensor:
//!   the C270 is a 2010 front-side-illuminated design, so its real read noise is likely higher.
//! - The values apply to one *output* pixel. If the 640×480 mode averages 2×2 native pixels of a
//!   1280×960 array, the averaged pixel has 4·FW of signal range and 2·σ_read of read noise in
//!   the same units (use 54 800 e⁻ and 6 e⁻); whether the C270 bins or skips is not published.
//!
//! Sampling: for μ < 10 Poisson variates come from inversion by sequential search (one uniform);
//! for μ ≥ 10 from Hörmann's transformed rejection PTRS (W. Hörmann, "The transformed rejection
//! method for generating Poisson random variables", Insurance: Mathematics and Economics 12,
//! 1993), exact up to floating point. The uniforms are SplitMix64 outputs of a per-row counter
//! (`render::noise::mix64`): row j of frame f draws mix64(s + k·γ), k = 1, 2, … with
//! s = FNV-1a(seed ‖ "sensor.shot" ‖ f ‖ j), sequentially along the row, so rows are independent
//! and can run on any thread. Read noise is `render::noise::GaussTable` (the renderer's pixel
//! noise table, σ = σ_read electrons) on the stream "sensor.read".

use super::{check, SensorError};
use crate::render::noise::{mix64, GAMMA};
use crate::rng::fnv1a64;
use crate::spec::sensor::NoiseSpec;

impl NoiseSpec {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), SensorError> {
        check(
            "noise.full_well_e",
            self.full_well_e,
            |v| v >= 1.0,
            "must be >= 1 electron",
        )?;
        check(
            "noise.read_noise_e",
            self.read_noise_e,
            |v| v >= 0.0,
            "must be >= 0 electrons",
        )
    }
}

/// Seed of the `stream` ("sensor.shot", "sensor.read") of image row `row` in frame `frame`:
/// FNV-1a of seed ‖ stream ‖ frame ‖ row (little-endian).
pub fn row_seed(seed: u64, stream: &str, frame: u64, row: u32) -> u64 {
    let mut bytes = Vec::with_capacity(8 + stream.len() + 12);
    bytes.extend_from_slice(&seed.to_le_bytes());
    bytes.extend_from_slice(stream.as_bytes());
    bytes.extend_from_slice(&frame.to_le_bytes());
    bytes.extend_from_slice(&row.to_le_bytes());
    fnv1a64(&bytes)
}

/// A counter-based stream of uniforms: the k-th draw is mix64(seed + k·γ).
#[derive(Debug, Clone)]
pub struct RowStream {
    seed: u64,
    k: u64,
}

impl RowStream {
    /// The stream of `seed`, at its start.
    pub fn new(seed: u64) -> RowStream {
        RowStream { seed, k: 0 }
    }

    /// The next uniform in (0, 1) (53-bit, never 0 or 1).
    #[inline(always)]
    pub fn uniform(&mut self) -> f64 {
        self.k = self.k.wrapping_add(1);
        let h = mix64(self.seed.wrapping_add(self.k.wrapping_mul(GAMMA)));
        ((h >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }
}

/// ln k! (exact sum below 16, Stirling's series above: error < 10⁻¹²).
fn ln_factorial(k: f64) -> f64 {
    if k < 16.0 {
        (2..=k as u32).map(|i| f64::from(i).ln()).sum()
    } else {
        let (n2, n) = (k * k, k);
        n * n.ln() - n + 0.5 * (std::f64::consts::TAU * n).ln() + 1.0 / (12.0 * n)
            - 1.0 / (360.0 * n * n2)
            + 1.0 / (1260.0 * n * n2 * n2)
    }
}

/// A Poisson variate of mean `mu` (≤ 0 or NaN → 0), as f64.
pub fn poisson(mu: f64, rng: &mut RowStream) -> f64 {
    if !(mu > 0.0) {
        return 0.0;
    }
    if mu < 10.0 {
        // Inversion: the smallest k with F(k) ≥ u.
        let u = rng.uniform();
        let mut p = (-mu).exp();
        let (mut k, mut f) = (0.0, p);
        while u > f && k < 200.0 {
            k += 1.0;
            p *= mu / k;
            f += p;
        }
        return k;
    }
    // PTRS (Hörmann 1993); the logarithms only for the rare squeeze-rejected tries.
    let smu = mu.sqrt();
    let b = 0.931 + 2.53 * smu;
    let a = -0.059 + 0.02483 * b;
    let v_r = 0.9277 - 3.6224 / (b - 2.0);
    for _ in 0..1000 {
        let u = rng.uniform() - 0.5;
        let v = rng.uniform();
        let us = 0.5 - u.abs();
        let k = ((2.0 * a / us + b) * u + mu + 0.43).floor();
        if us >= 0.07 && v <= v_r {
            return k;
        }
        if k < 0.0 || (us < 0.013 && v > us) {
            continue;
        }
        let inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
        if v.ln() + inv_alpha.ln() - (a / (us * us) + b).ln() <= -mu + k * mu.ln() - ln_factorial(k)
        {
            return k;
        }
    }
    // Unreachable in practice (acceptance > 0.9 per try): the mean.
    mu.round()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensor_ln_factorial_is_exact_enough() {
        let exact = |k: u32| (2..=k).map(|i| f64::from(i).ln()).sum::<f64>();
        for k in [16u32, 17, 30, 100, 1000] {
            let e = exact(k);
            assert!(
                (ln_factorial(f64::from(k)) - e).abs() < 1e-9 * e.max(1.0),
                "{k}"
            );
        }
        assert_eq!(ln_factorial(0.0), 0.0);
        assert_eq!(ln_factorial(1.0), 0.0);
    }

    /// Mean, variance and (for small μ) P(0) of 200 000 draws against the Poisson law.
    #[test]
    fn sensor_poisson_sampler_has_poisson_moments() {
        let n = 200_000usize;
        for &mu in &[0.3, 2.5, 9.9, 10.0, 37.0, 1000.0, 13_700.0] {
            let mut rng = RowStream::new(row_seed(3, "sensor.shot", 1, mu as u32));
            let xs: Vec<f64> = (0..n).map(|_| poisson(mu, &mut rng)).collect();
            assert!(xs.iter().all(|x| x.fract() == 0.0 && *x >= 0.0));
            let mean = xs.iter().sum::<f64>() / n as f64;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            // 5σ bounds: SE(mean) = √(μ/n); SE(var) = √((2μ² + μ)/n) (Poisson 4th cumulant = μ).
            let se_mean = (mu / n as f64).sqrt();
            let se_var = ((2.0 * mu * mu + mu) / n as f64).sqrt();
            assert!((mean - mu).abs() < 5.0 * se_mean, "μ {mu}: mean {mean}");
            assert!((var - mu).abs() < 5.0 * se_var, "μ {mu}: var {var}");
            if mu < 3.0 {
                let p0 = xs.iter().filter(|&&x| x == 0.0).count() as f64 / n as f64;
                let e0 = (-mu).exp();
                assert!(
                    (p0 - e0).abs() < 5.0 * (e0 * (1.0 - e0) / n as f64).sqrt(),
                    "μ {mu}: P(0) {p0} vs {e0}"
                );
            }
        }
        assert_eq!(poisson(0.0, &mut RowStream::new(1)), 0.0);
        assert_eq!(poisson(f64::NAN, &mut RowStream::new(1)), 0.0);
        assert_eq!(poisson(-4.0, &mut RowStream::new(1)), 0.0);
    }
}
