//! The camera sensor: a linear radiance image (and its depth map) in, the 8-bit frame the robot
//! receives out.
//!
//! The renderer (with its own vignetting and noise off) produces radiance `L` in grey levels
//! 0–255, row-major, f32 — possibly averaged over several sub-exposure renders for motion blur —
//! and depth `z` in metres (0 = no hit). [`Sensor::capture`] applies, in this order:
//!
//! 1. **defocus** ([`defocus`]): thin-lens circle of confusion per pixel from `z`,
//!    c = f²·|z − s| / (N·z·(s − f)), blurred with a Gaussian of σ = c / (4·p) pixels
//!    (the second moment of the uniform disc of diameter c);
//! 2. **vignetting** ([`vignetting`]): L ← L·(1 − k·(1 − cos⁴θ)), θ the field angle of the pixel,
//!    tan θ = √((u − cx)² + (v − cy)²) / fx;
//! 3. **exposure** ([`exposure`]): with exposure time t and analog gain g, the brightness scales
//!    by b = t·g / t_nom, `nominal_exposure_s` t_nom being the exposure at which the renderer's
//!    grey levels are the sensor's output (gain 1). Auto exposure moves t, then g, towards a target
//!    mean with a first-order lag;
//! 4. **photon and read noise** ([`photon`]): mean electrons μ = L·(t / t_nom)·FW / 255 (full
//!    well FW ↔ grey level 255 at gain 1), n = min(Poisson(μ), FW), output
//!    D = g·(255 / FW)·(n + r), r ~ N(0, σ_read²) electrons. Per grey level:
//!    E[D] = K·μ, Var[D] = K·E[D] + (K·σ_read)² with K = g·255 / FW grey levels per electron
//!    (plus 1/12 from the rounding below);
//! 5. **quantisation**: ⌊clamp(D, 0, 255) + ½⌋, the renderer's own rounding (NaN → 0);
//! 6. **MJPEG** ([`jpeg`]): a real baseline JPEG encode and decode of the 8-bit grey frame at the
//!    `jpeg_quality` setting (the C270 streams MJPEG; the thesis used that mode, §5);
//! 7. the auto exposure then measures the mean of the frame of step 5 and sets the exposure of
//!    the next frame.
//!
//! Every effect is an `Option` that defaults to off: with [`crate::spec::sensor::SensorSpec::default`] the sensor is
//! the identity (step 5 only) and [`Sensor::exposure_s`] is 0 (an instantaneous exposure).
//!
//! Determinism: noise is counter-based, one stream per row seeded from (seed, "sensor.shot" or
//! "sensor.read", frame, row) with FNV-1a, so rows run in parallel (rayon) and the frame is
//! byte-identical for any thread count; the JPEG codecs are built without their SIMD paths, so
//! the bytes are the same on every CPU.

/// Defocus of a fixed-focus lens.
pub mod defocus;
/// Exposure time, analog gain and auto exposure (AE) with a first-order lag.
pub mod exposure;
/// The MJPEG round trip.
pub mod jpeg;
/// Photon shot noise (Poisson) and read noise (Gaussian), in electrons.
pub mod photon;
/// Vignetting.
pub mod vignetting;

use std::borrow::Cow;

use rayon::prelude::*;

use crate::render::noise::GaussTable;
use crate::spec::sensor::{NoiseSpec, SensorSpec};
use defocus::Defocus;
use exposure::ExposureState;
use photon::RowStream;
use vignetting::Vignetting;

/// Why a sensor could not be built or a frame not captured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// A setting outside its allowed range; `field` is its path under `camera.sensor` (or the
    /// constructor argument).
    #[error("sensor.{field} = {value}: {limit}")]
    BadSetting {
        /// Field path, e.g. `exposure.control.max_exposure_s`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The limit it breaks.
        limit: String,
    },
    /// A buffer handed to [`Sensor::try_capture`] has the wrong length.
    #[error("sensor: {what} has {got} values, expected {expected}")]
    BufferLength {
        /// `radiance` or `depth_m`.
        what: &'static str,
        /// Its length.
        got: usize,
        /// width × height.
        expected: usize,
    },
    /// The JPEG encoder or decoder failed.
    #[error("sensor.jpeg_quality: {0}")]
    Jpeg(String),
}

impl SensorError {
    /// The field (or buffer) the error is about.
    pub fn field(&self) -> &'static str {
        match self {
            SensorError::BadSetting { field, .. } => field,
            SensorError::BufferLength { what, .. } => what,
            SensorError::Jpeg(_) => "jpeg_quality",
        }
    }

    /// What is wrong, without the field name ("must be …, got …").
    pub fn message(&self) -> String {
        match self {
            SensorError::BadSetting { value, limit, .. } => format!("{limit}, got {value}"),
            SensorError::BufferLength { got, expected, .. } => {
                format!("has {got} values, expected {expected}")
            }
            SensorError::Jpeg(m) => m.clone(),
        }
    }
}

/// `value` must be finite and inside `ok`, else a [`SensorError::BadSetting`] saying `limit`.
pub(crate) fn check(
    field: &'static str,
    value: f64,
    ok: impl Fn(f64) -> bool,
    limit: impl Into<String>,
) -> Result<(), SensorError> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(SensorError::BadSetting {
            field,
            value,
            limit: limit.into(),
        })
    }
}

impl SensorSpec {
    /// Checks every setting that does not depend on the image geometry; `frame_period_s` bounds
    /// the exposure.
    pub fn validate(&self, frame_period_s: f64) -> Result<(), SensorError> {
        check(
            "frame_period_s",
            frame_period_s,
            |v| v > 0.0,
            "must be > 0 s",
        )?;
        if let Some(e) = &self.exposure {
            e.validate(frame_period_s)?;
        }
        if let Some(v) = &self.vignetting {
            v.validate()?;
        }
        if let Some(n) = &self.noise {
            n.validate()?;
        }
        if let Some(d) = &self.defocus {
            d.validate()?;
        }
        if let Some(q) = self.jpeg_quality {
            check(
                "jpeg_quality",
                f64::from(q),
                |v| (1.0..=100.0).contains(&v),
                "must be in 1..=100",
            )?;
        }
        Ok(())
    }
}

/// The renderer's quantiser: round half up, clamp to 0–255, NaN → 0.
#[inline(always)]
pub fn quantise(v: f32) -> u8 {
    (v.clamp(0.0, 255.0) + 0.5) as u8
}

/// A camera sensor: turns radiance into 8-bit frames and keeps the auto-exposure state.
#[derive(Debug)]
pub struct Sensor {
    width: usize,
    height: usize,
    seed: u64,
    exposure: ExposureState,
    vignetting: Option<Vignetting>,
    noise: Option<(NoiseSpec, GaussTable)>,
    defocus: Option<Defocus>,
    jpeg_quality: Option<u8>,
}

impl Sensor {
    /// A sensor for `width`×`height` frames of a camera with focal length `fx` and principal point
    /// (`cx`, `cy`) in pixels, one frame every `frame_period_s` seconds; `seed` seeds its noise.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        spec: &SensorSpec,
        width: u32,
        height: u32,
        fx: f64,
        cx: f64,
        cy: f64,
        frame_period_s: f64,
        seed: u64,
    ) -> Result<Sensor, SensorError> {
        let max_side = if spec.jpeg_quality.is_some() {
            65_535.0
        } else {
            f64::from(u32::MAX)
        };
        for (field, v) in [("width", width), ("height", height)] {
            check(
                field,
                f64::from(v),
                |v| v >= 1.0 && v <= max_side,
                format!("must be in 1..={max_side} pixels"),
            )?;
        }
        check("fx", fx, |v| v > 0.0, "must be > 0 pixels")?;
        check("cx", cx, |_| true, "must be finite")?;
        check("cy", cy, |_| true, "must be finite")?;
        spec.validate(frame_period_s)?;
        let (w, h) = (width as usize, height as usize);
        let vignetting = match &spec.vignetting {
            Some(v) => Some(Vignetting::new(v, w, h, fx, cx, cy)?),
            None => None,
        };
        Ok(Sensor {
            width: w,
            height: h,
            seed,
            exposure: ExposureState::new(spec.exposure.as_ref(), frame_period_s),
            vignetting,
            noise: spec
                .noise
                .as_ref()
                .map(|n| (n.clone(), GaussTable::new(n.read_noise_e))),
            defocus: spec
                .defocus
                .as_ref()
                .map(|d| Defocus::new(d, fx))
                .transpose()?,
            jpeg_quality: spec.jpeg_quality.map(|q| q as u8),
        })
    }

    /// True when every effect is off.
    pub fn is_identity(&self) -> bool {
        self.exposure.is_unity()
            && self.vignetting.as_ref().is_none_or(|v| v.is_off())
            && self.noise.is_none()
            && self.defocus.is_none()
            && self.jpeg_quality.is_none()
    }

    /// Exposure time of the NEXT frame, seconds (auto exposure state, or the fixed setting).
    /// The next frame is the one after the last captured; 0 when exposure is off.
    pub fn exposure_s(&self) -> f64 {
        self.exposure.next().0
    }

    /// Analog gain of the next frame.
    pub fn gain(&self) -> f64 {
        self.exposure.next().1
    }

    /// (exposure time s, gain) that frame `frame_index` will be captured with: the auto
    /// exposure's lag runs on from the last captured frame for the frames in between.
    pub fn exposure_at(&self, frame_index: u64) -> (f64, f64) {
        self.exposure.at(frame_index)
    }

    /// Grey levels per electron of the next frame, K = g·255 / FW (`None` without noise).
    pub fn conversion_gain(&self) -> Option<f64> {
        let (nz, _) = self.noise.as_ref()?;
        Some(self.gain() * 255.0 / nz.full_well_e)
    }

    /// σ of the defocus blur, pixels, at depth `depth_m` (0 = nothing hit = infinity); 0 when
    /// defocus is off.
    pub fn defocus_sigma_px(&self, depth_m: f64) -> f64 {
        self.defocus.as_ref().map_or(0.0, |d| d.sigma_px(depth_m))
    }

    /// Vignetting gain of pixel column `i`, row `j` (1 when off).
    pub fn vignetting_gain(&self, i: u32, j: u32) -> f64 {
        self.vignetting
            .as_ref()
            .map_or(1.0, |v| f64::from(v.gain(i as usize, j as usize)))
    }

    /// Radiance (+ depth) → 8-bit frame: defocus, vignetting, exposure·gain scaling, Poisson–Gaussian noise,
    /// quantisation, then the MJPEG round trip if on; afterwards updates the auto exposure from this frame.
    ///
    /// Buffers shorter than width × height read as 0 beyond their end (black, and depth 0 =
    /// infinity), longer ones are cut; [`Self::try_capture`] refuses them instead. Should the
    /// codec fail (it cannot for the sizes `new` accepts), the frame is returned uncompressed.
    pub fn capture(&mut self, radiance: &[f32], depth_m: &[f32], frame_index: u64) -> Vec<u8> {
        let n = self.width * self.height;
        let fit = |b: &[f32]| -> Vec<f32> {
            let mut v = b[..b.len().min(n)].to_vec();
            v.resize(n, 0.0);
            v
        };
        let rad = if radiance.len() == n {
            Cow::Borrowed(radiance)
        } else {
            Cow::Owned(fit(radiance))
        };
        let depth = if self.defocus.is_none() || depth_m.len() == n {
            Cow::Borrowed(depth_m)
        } else {
            Cow::Owned(fit(depth_m))
        };
        let raw = self.expose(&rad, &depth, frame_index);
        match self.jpeg_quality {
            Some(q) => jpeg::round_trip(&raw, self.width, self.height, q).unwrap_or(raw),
            None => raw,
        }
    }

    /// Output brightness factor t·g / t_nom of frame `frame_index` (1 with exposure off).
    pub fn brightness_at(&self, frame_index: u64) -> f64 {
        let (t, g) = self.exposure.at(frame_index);
        self.exposure.relative(t, g).1
    }

    /// Tells the auto exposure that frame `frame_index` was metered at mean grey `mean` (used by
    /// a caller that meters every frame itself, rendered or not: [`crate::webcam`]).
    pub fn meter(&mut self, frame_index: u64, mean: f64) {
        self.exposure.update(frame_index, mean);
    }

    /// Like [`Self::capture`], but the auto exposure is left alone (the caller meters with
    /// [`Self::meter`]).
    pub fn develop(&mut self, radiance: &[f32], depth_m: &[f32], frame_index: u64) -> Vec<u8> {
        let saved = self.exposure.clone();
        let out = self.capture(radiance, depth_m, frame_index);
        self.exposure = saved;
        out
    }

    /// Like [`Self::capture`], but wrong buffer lengths and codec failures are errors (and then
    /// the auto exposure is not updated).
    pub fn try_capture(
        &mut self,
        radiance: &[f32],
        depth_m: &[f32],
        frame_index: u64,
    ) -> Result<Vec<u8>, SensorError> {
        let n = self.width * self.height;
        if radiance.len() != n {
            return Err(SensorError::BufferLength {
                what: "radiance",
                got: radiance.len(),
                expected: n,
            });
        }
        if self.defocus.is_some() && depth_m.len() != n {
            return Err(SensorError::BufferLength {
                what: "depth_m",
                got: depth_m.len(),
                expected: n,
            });
        }
        let saved = self.exposure.clone();
        let raw = self.expose(radiance, depth_m, frame_index);
        match self.jpeg_quality {
            Some(q) => jpeg::round_trip(&raw, self.width, self.height, q).inspect_err(|_| {
                self.exposure = saved;
            }),
            None => Ok(raw),
        }
    }

    /// Steps 1–5 and 7 of the module docs; `radiance` holds width × height values, `depth_m` too
    /// when defocus is on.
    fn expose(&mut self, radiance: &[f32], depth_m: &[f32], frame_index: u64) -> Vec<u8> {
        let (w, h) = (self.width, self.height);
        if self.is_identity() {
            return radiance.iter().map(|&v| quantise(v)).collect();
        }
        let blurred = match &self.defocus {
            Some(d) => Cow::Owned(d.blur(radiance, depth_m, w, h)),
            None => Cow::Borrowed(radiance),
        };
        let (t, g) = self.exposure.at(frame_index);
        let (t_rel, b) = self.exposure.relative(t, g);
        let mut out = vec![0u8; w * h];
        let (seed, vig, noise) = (self.seed, self.vignetting.as_ref(), self.noise.as_ref());
        out.par_chunks_mut(w)
            .zip(blurred.par_chunks(w))
            .enumerate()
            .for_each(|(j, (row, rad))| {
                let vig_row = vig.map(|v| v.row(j));
                let lum = |i: usize| match &vig_row {
                    Some(vr) => rad[i] * vr.gain(i),
                    None => rad[i],
                };
                match noise {
                    None => {
                        let b = b as f32;
                        for (i, o) in row.iter_mut().enumerate() {
                            *o = quantise(lum(i) * b);
                        }
                    }
                    Some((nz, read)) => {
                        let fw = nz.full_well_e;
                        let e_per_level = t_rel * fw / 255.0;
                        let k = g * 255.0 / fw;
                        let mut shot = RowStream::new(photon::row_seed(
                            seed,
                            "sensor.shot",
                            frame_index,
                            j as u32,
                        ));
                        let read_seed =
                            photon::row_seed(seed, "sensor.read", frame_index, j as u32);
                        for (i, o) in row.iter_mut().enumerate() {
                            let mu = (f64::from(lum(i)) * e_per_level).max(0.0);
                            let electrons = photon::poisson(mu.min(4.0 * fw), &mut shot).min(fw);
                            let r = f64::from(read.sample(read_seed, i));
                            *o = quantise(((electrons + r) * k) as f32);
                        }
                    }
                }
            });
        let mean = out.iter().map(|&v| u64::from(v)).sum::<u64>() as f64 / (w * h) as f64;
        self.exposure.update(frame_index, mean);
        out
    }
}
