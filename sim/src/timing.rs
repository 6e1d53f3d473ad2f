//! Camera timing as the robot's software sees it: when a frame is captured, when it reaches the
//! SLAM process (and with which timestamp), and whether it arrives at all.
//!
//! The camera triggers frame n at c_n = n / rate_hz (the start of row 0's exposure). Its last row
//! finishes exposing at c_n + readout + exposure; the frame then crosses USB (MJPEG) and the
//! driver and reaches the reading process after a transfer delay τ_n. The SLAM stamps it on
//! arrival:
//!
//!   s_n = c_n + readout + exposure + τ_n,   τ_n ~ Gamma(k = (μ/σ)², θ = σ²/μ)
//!
//! so the delay has mean μ = `latency_s` and standard deviation σ = `jitter_s`, and is never
//! negative (a Gaussian would be, for σ close to μ). With σ = 0 it is exactly μ. Frames are
//! delivered in order: s_n ≥ s_{n−1} + 1 µs. A frame is dropped with probability `drop_rate`
//! (independently). The thesis read frames and 0.1 s encoder windows in two processes on a
//! Raspberry Pi, so the SLAM pairs each frame with the windows that had closed by s_n, not by
//! the capture time — the association error this module exists to reproduce.
//!
//! One random stream (`"camera.timing"`), drawn in a fixed order per frame (delay, then drop), so
//! the timing is identical for any thread count and independent of every other noise source.

use crate::spec::timing::TimingSpec;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Gamma};

/// Why a timing section is invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// A field out of its range.
    #[error("camera.timing.{field} = {value}: {why}")]
    Field {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        why: &'static str,
    },
}

/// Longest allowed mean delay, seconds.
pub const MAX_LATENCY_S: f64 = 10.0;

impl TimingSpec {
    /// True when frames are stamped at capture and never dropped.
    pub fn is_off(&self) -> bool {
        self.latency_s == 0.0 && self.jitter_s == 0.0 && self.drop_rate == 0.0
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TimingError> {
        let bad = |field, value, why| Err(TimingError::Field { field, value, why });
        if !(self.latency_s >= 0.0 && self.latency_s <= MAX_LATENCY_S) {
            return bad("latency_s", self.latency_s, "must be in [0, 10] s");
        }
        if !(self.jitter_s >= 0.0 && self.jitter_s <= MAX_LATENCY_S) {
            return bad("jitter_s", self.jitter_s, "must be in [0, 10] s");
        }
        if self.jitter_s > 0.0 && self.latency_s == 0.0 {
            return bad(
                "jitter_s",
                self.jitter_s,
                "needs latency_s > 0 (the delay is Gamma with that mean)",
            );
        }
        if !(self.drop_rate >= 0.0 && self.drop_rate < 1.0) {
            return bad("drop_rate", self.drop_rate, "must be in [0, 1)");
        }
        Ok(())
    }
}

/// When one frame was captured and delivered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTiming {
    /// Start of row 0's exposure (the trigger), seconds.
    pub capture_s: f64,
    /// Timestamp the SLAM sees (arrival), seconds.
    pub stamp_s: f64,
    /// The frame never arrived.
    pub dropped: bool,
}

/// Draws the delivery of successive frames.
#[derive(Debug, Clone)]
pub struct FrameClock {
    spec: TimingSpec,
    gamma: Option<Gamma<f64>>,
    rng: ChaCha8Rng,
    last_stamp_s: f64,
}

impl FrameClock {
    /// A clock for `spec` (validated) drawing from the scenario seed's `"camera.timing"` stream.
    pub fn new(spec: TimingSpec, seed: u64) -> Result<Self, TimingError> {
        spec.validate()?;
        let gamma = if spec.jitter_s > 0.0 {
            let k = (spec.latency_s / spec.jitter_s).powi(2);
            let theta = spec.jitter_s * spec.jitter_s / spec.latency_s;
            Some(Gamma::new(k, theta).map_err(|_| TimingError::Field {
                field: "jitter_s",
                value: spec.jitter_s,
                why: "gives no valid Gamma distribution with latency_s",
            })?)
        } else {
            None
        };
        Ok(FrameClock {
            spec,
            gamma,
            rng: crate::rng::stream(seed, "camera.timing"),
            last_stamp_s: f64::NEG_INFINITY,
        })
    }

    /// The transfer delay of the next frame, seconds.
    pub fn draw_delay_s(&mut self) -> f64 {
        match &self.gamma {
            Some(g) => g.sample(&mut self.rng),
            None => self.spec.latency_s,
        }
    }

    /// Timing of a frame triggered at `capture_s` whose last row ends exposing
    /// `readout_s + exposure_s` later.
    pub fn next(&mut self, capture_s: f64, readout_s: f64, exposure_s: f64) -> FrameTiming {
        let delay = self.draw_delay_s();
        let dropped = self.spec.drop_rate > 0.0 && self.rng.random::<f64>() < self.spec.drop_rate;
        let stamp_s = (capture_s + readout_s + exposure_s + delay).max(self.last_stamp_s + 1e-6);
        self.last_stamp_s = stamp_s;
        FrameTiming {
            capture_s,
            stamp_s,
            dropped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(v: &[f64]) -> (f64, f64) {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, var.sqrt())
    }

    #[test]
    fn latency_and_jitter_statistics_match_the_spec_over_10000_frames() {
        for (lat, jit) in [(0.05, 0.01), (0.03, 0.02), (0.08, 0.05)] {
            let spec = TimingSpec {
                latency_s: lat,
                jitter_s: jit,
                drop_rate: 0.0,
            };
            let mut c = FrameClock::new(spec, 7).expect("clock");
            let d: Vec<f64> = (0..10_000).map(|_| c.draw_delay_s()).collect();
            let (m, s) = stats(&d);
            assert!((m / lat - 1.0).abs() < 0.05, "mean {m} vs {lat}");
            assert!((s / jit - 1.0).abs() < 0.05, "std {s} vs {jit}");
            assert!(d.iter().all(|&x| x >= 0.0));
        }
    }

    #[test]
    fn stamps_are_ordered_and_drops_follow_the_rate() {
        let spec = TimingSpec {
            latency_s: 0.05,
            jitter_s: 0.05,
            drop_rate: 0.1,
        };
        let mut c = FrameClock::new(spec, 3).expect("clock");
        let mut last = f64::NEG_INFINITY;
        let mut drops = 0;
        for n in 0..10_000 {
            let t = c.next(n as f64 * 0.1, 0.03, 0.02);
            assert!(t.stamp_s > last);
            assert!(t.stamp_s >= t.capture_s + 0.05);
            last = t.stamp_s;
            drops += usize::from(t.dropped);
        }
        // Binomial(10000, 0.1): σ = 30; ±4σ.
        assert!((880..=1120).contains(&drops), "drops {drops}");
    }

    #[test]
    fn zero_jitter_is_a_fixed_delay_and_off_is_the_capture_time() {
        let mut c = FrameClock::new(TimingSpec::default(), 1).expect("clock");
        assert_eq!(c.next(0.3, 0.0, 0.0).stamp_s, 0.3);
        let spec = TimingSpec {
            latency_s: 0.04,
            ..Default::default()
        };
        let mut c = FrameClock::new(spec, 1).expect("clock");
        assert_eq!(c.next(1.0, 0.01, 0.02).stamp_s, 1.0 + 0.01 + 0.02 + 0.04);
    }

    #[test]
    fn bad_timing_names_the_field() {
        for (spec, field) in [
            (
                TimingSpec {
                    jitter_s: -0.01,
                    latency_s: 0.1,
                    ..Default::default()
                },
                "jitter_s",
            ),
            (
                TimingSpec {
                    latency_s: f64::NAN,
                    ..Default::default()
                },
                "latency_s",
            ),
            (
                TimingSpec {
                    jitter_s: 0.01,
                    ..Default::default()
                },
                "jitter_s",
            ),
            (
                TimingSpec {
                    drop_rate: 1.0,
                    ..Default::default()
                },
                "drop_rate",
            ),
        ] {
            let e = spec.validate().expect_err("invalid");
            assert!(e.to_string().contains(field), "{e}");
        }
    }
}
