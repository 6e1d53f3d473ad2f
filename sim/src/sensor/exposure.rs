//! Exposure time, analog gain and auto exposure (AE) with a first-order lag.
//!
//! Brightness model: the renderer's grey level L is what the sensor outputs at the exposure
//! `nominal_exposure_s` t_nom and gain 1. At exposure t and gain g the collected signal scales by
//! t / t_nom and the output by b = t·g / t_nom. So t_nom fixes how bright the rendered world
//! is in absolute terms: a world of mean grey 60 with t_nom = 10 ms is a scene that fills a
//! 10 ms exposure to 60 / 255 of the full well.
//!
//! Auto exposure acts on the product E = t·g (seconds at gain 1). After each captured frame k,
//! with mean grey m_k of its quantised pixels, the exposure that would have hit the target T is
//! E*_k = E_k·T / m_k (the response is linear until it clips), clamped to
//! [t_min, t_max·g_max] (E*_k = t_max·g_max when m_k is 0). The exposure then follows a
//! first-order lag towards it, dE/dt = (E* − E)/τ, so after n frames of period Δt
//!
//! E_{k+n} = E*_k + (E_k − E*_k)·exp(−n·Δt / τ),
//!
//! which for n = 1 is the discrete filter E_{k+1} = E_k + α·(E*_k − E_k), α = 1 − exp(−Δt/τ).
//! Frames that are not captured (the runner renders only the frames some estimator uses) keep
//! the last E*. With a static scene after a step, the frame mean therefore covers the fraction
//! 1 − exp(−n·Δt/τ) of the step from its first frame to the target after n frames, 1 − e⁻¹ ≈
//! 63.2 % after one time constant.
//!
//! E is split exposure first, as webcams do to keep the noise low: t = clamp(E, t_min, t_max),
//! then g = clamp(E / t, 1, g_max). The bound t_max must not exceed the frame period (a video
//! sensor cannot integrate longer than one frame; UVC's absolute exposure is limited by the
//! frame interval as well).
//!
//! No published C270 AE figures exist (Logitech's RightLight algorithm is not documented); the
//! lag and target are modelling choices.

use super::{check, SensorError};
use crate::spec::sensor::{ExposureControl, ExposureSpec, TimeConstant};

impl ExposureSpec {
    /// Checks the settings against the frame period.
    pub fn validate(&self, frame_period_s: f64) -> Result<(), SensorError> {
        check(
            "exposure.nominal_exposure_s",
            self.nominal_exposure_s,
            |v| v > 0.0,
            "must be > 0 s",
        )?;
        let within_frame = format!("must be in (0, {frame_period_s}] s (the frame period)");
        match &self.control {
            ExposureControl::Fixed { exposure_s, gain } => {
                check(
                    "exposure.control.exposure_s",
                    *exposure_s,
                    |v| v > 0.0 && v <= frame_period_s,
                    within_frame,
                )?;
                check("exposure.control.gain", *gain, |v| v >= 1.0, "must be >= 1")?;
            }
            ExposureControl::Auto {
                target_mean,
                max_exposure_s,
                min_exposure_s,
                max_gain,
                time_constant,
                initial_exposure_s,
            } => {
                check(
                    "exposure.control.target_mean",
                    *target_mean,
                    |v| v > 0.0 && v < 255.0,
                    "must be in (0, 255) grey levels",
                )?;
                check(
                    "exposure.control.max_exposure_s",
                    *max_exposure_s,
                    |v| v > 0.0 && v <= frame_period_s,
                    within_frame,
                )?;
                check(
                    "exposure.control.min_exposure_s",
                    *min_exposure_s,
                    |v| v > 0.0 && v <= *max_exposure_s,
                    format!("must be in (0, {max_exposure_s}] s (max_exposure_s)"),
                )?;
                check(
                    "exposure.control.max_gain",
                    *max_gain,
                    |v| v >= 1.0,
                    "must be >= 1",
                )?;
                let (name, tau) = match time_constant {
                    TimeConstant::Frames(v) => ("exposure.control.time_constant.Frames", *v),
                    TimeConstant::Seconds(v) => ("exposure.control.time_constant.Seconds", *v),
                };
                check(name, tau, |v| v >= 0.0, "must be >= 0")?;
                if let Some(t0) = initial_exposure_s {
                    check(
                        "exposure.control.initial_exposure_s",
                        *t0,
                        |v| v >= *min_exposure_s && v <= *max_exposure_s,
                        format!("must be in [{min_exposure_s}, {max_exposure_s}] s"),
                    )?;
                }
            }
        }
        Ok(())
    }
}

/// The auto-exposure parameters once validated.
#[derive(Debug, Clone)]
pub(crate) struct Auto {
    target: f64,
    t_min: f64,
    t_max: f64,
    g_max: f64,
    /// τ in frames (0 = no lag).
    tau_frames: f64,
}

impl Auto {
    /// Exposure-first split of the product E into (t, g).
    fn split(&self, e: f64) -> (f64, f64) {
        let t = e.clamp(self.t_min, self.t_max);
        (t, (e / t).clamp(1.0, self.g_max))
    }
}

/// The exposure state of a sensor.
#[derive(Debug, Clone)]
pub(crate) enum ExposureState {
    /// No exposure model: brightness as rendered, exposure 0.
    Off,
    /// Fixed exposure.
    Fixed { t_nom: f64, t: f64, g: f64 },
    /// Auto exposure.
    Auto {
        t_nom: f64,
        p: Auto,
        /// E = t·g of the last captured frame (before any: the initial exposure).
        e_last: f64,
        /// E* from the last captured frame (before any: `e_last`).
        e_target: f64,
        /// Index of the last captured frame.
        last: Option<u64>,
    },
}

impl ExposureState {
    /// The state of a validated spec (`None` = off).
    pub(crate) fn new(spec: Option<&ExposureSpec>, frame_period_s: f64) -> ExposureState {
        let Some(s) = spec else {
            return ExposureState::Off;
        };
        match &s.control {
            ExposureControl::Fixed { exposure_s, gain } => ExposureState::Fixed {
                t_nom: s.nominal_exposure_s,
                t: *exposure_s,
                g: *gain,
            },
            ExposureControl::Auto {
                target_mean,
                max_exposure_s,
                min_exposure_s,
                max_gain,
                time_constant,
                initial_exposure_s,
            } => {
                let tau_frames = match time_constant {
                    TimeConstant::Frames(f) => *f,
                    TimeConstant::Seconds(s) => s / frame_period_s,
                };
                let e0 = initial_exposure_s
                    .unwrap_or(s.nominal_exposure_s)
                    .clamp(*min_exposure_s, *max_exposure_s);
                ExposureState::Auto {
                    t_nom: s.nominal_exposure_s,
                    p: Auto {
                        target: *target_mean,
                        t_min: *min_exposure_s,
                        t_max: *max_exposure_s,
                        g_max: *max_gain,
                        tau_frames,
                    },
                    e_last: e0,
                    e_target: e0,
                    last: None,
                }
            }
        }
    }

    /// True when the brightness is the rendered one, always.
    pub(crate) fn is_unity(&self) -> bool {
        match self {
            ExposureState::Off => true,
            ExposureState::Fixed { t_nom, t, g } => t * g == *t_nom && *g == 1.0,
            ExposureState::Auto { .. } => false,
        }
    }

    /// (t, g) of frame `frame`.
    pub(crate) fn at(&self, frame: u64) -> (f64, f64) {
        match self {
            ExposureState::Off => (0.0, 1.0),
            ExposureState::Fixed { t, g, .. } => (*t, *g),
            ExposureState::Auto {
                p,
                e_last,
                e_target,
                last,
                ..
            } => {
                let n = last.map_or(0, |l| frame.saturating_sub(l)) as f64;
                let decay = if n == 0.0 {
                    1.0
                } else if p.tau_frames == 0.0 {
                    0.0
                } else {
                    (-n / p.tau_frames).exp()
                };
                p.split(e_target + (e_last - e_target) * decay)
            }
        }
    }

    /// (t, g) of the frame after the last captured one (the first frame before any capture).
    pub(crate) fn next(&self) -> (f64, f64) {
        match self {
            ExposureState::Auto { last, .. } => self.at(last.map_or(0, |l| l.saturating_add(1))),
            _ => self.at(0),
        }
    }

    /// (t / t_nom, t·g / t_nom) for exposure t and gain g: the signal and the output scale.
    pub(crate) fn relative(&self, t: f64, g: f64) -> (f64, f64) {
        match self {
            ExposureState::Off => (1.0, 1.0),
            ExposureState::Fixed { t_nom, .. } | ExposureState::Auto { t_nom, .. } => {
                (t / t_nom, t * g / t_nom)
            }
        }
    }

    /// Records that frame `frame` was captured and had mean grey `mean`.
    pub(crate) fn update(&mut self, frame: u64, mean: f64) {
        let (t, g) = self.at(frame);
        if let ExposureState::Auto {
            p,
            e_last,
            e_target,
            last,
            ..
        } = self
        {
            let e = t * g;
            let e_max = p.t_max * p.g_max;
            *e_last = e;
            *e_target = if mean > 1e-3 {
                (e * p.target / mean).clamp(p.t_min, e_max)
            } else {
                e_max
            };
            *last = Some(frame);
        }
    }
}
