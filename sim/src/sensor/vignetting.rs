//! Vignetting: the cos⁴ law of natural illumination falloff, with a strength.
//!
//! The irradiance a lens delivers to an image point at field angle θ falls as cos⁴θ (one cos
//! for the tilt of the exit pupil as seen from the point, one for the tilt of the image plane,
//! two for the larger distance squared). For a pixel (u, v) of a camera with focal length fx and
//! principal point (cx, cy), tan²θ = ((u − cx)² + (v − cy)²) / fx², so cos⁴θ = 1 / (1 + tan²θ)²
//! and the gain is
//!
//! V = 1 − k·(1 − cos⁴θ),
//!
//! k = `strength` (1 = the ideal thin-lens law, 0 = none; larger k adds falloff such as
//! mechanical vignetting or the microlens angle response).
//!
//! Why cos⁴ and not the renderer's quadratic 1 − v·(r / r_corner)²: the quadratic is
//! normalised to the image corner, so its amount is a free parameter whatever the lens; cos⁴ is
//! fixed by the field of view and gives the right magnitude without tuning — for the thesis
//! camera (fx 816.2, 640×480) 0.63 at the farthest corner (θ = 27°). The pixel coordinates are
//! the distorted ones and fy is taken equal to fx (the C270 calibration: fy / fx = 0.992), which
//! makes θ at the farthest corner 0.7° too large (27.0° instead of 26.3°, cos⁴ 0.630 instead of
//! 0.647, 2.5 % low) with the thesis's k1 = 0.016, k2 = 0.48.

use super::{check, SensorError};
use crate::spec::sensor::VignettingSpec;

impl VignettingSpec {
    /// Checks the value (the corner bound needs the camera, checked by `Sensor::new`).
    pub fn validate(&self) -> Result<(), SensorError> {
        check(
            "vignetting.strength",
            self.strength,
            |v| v >= 0.0,
            "must be >= 0",
        )
    }
}

/// Precomputed vignetting of one camera.
#[derive(Debug, Clone)]
pub(crate) struct Vignetting {
    strength: f32,
    /// ((u − cx) / fx)² per column.
    dx2: Vec<f32>,
    /// ((v − cy) / fx)² per row.
    dy2: Vec<f32>,
}

/// One row's view of the vignetting.
pub(crate) struct VignettingRow<'a> {
    strength: f32,
    dx2: &'a [f32],
    dy2: f32,
}

impl VignettingRow<'_> {
    /// Gain of column `i`.
    #[inline(always)]
    pub(crate) fn gain(&self, i: usize) -> f32 {
        let c2 = 1.0 / (1.0 + self.dx2[i] + self.dy2);
        1.0 - self.strength * (1.0 - c2 * c2)
    }
}

impl Vignetting {
    /// The vignetting of a `w`×`h` camera; errors if the gain would go negative at a pixel.
    pub(crate) fn new(
        spec: &VignettingSpec,
        w: usize,
        h: usize,
        fx: f64,
        cx: f64,
        cy: f64,
    ) -> Result<Vignetting, SensorError> {
        spec.validate()?;
        let sq = |d: f64| ((d / fx) * (d / fx)) as f32;
        let v = Vignetting {
            strength: spec.strength as f32,
            dx2: (0..w).map(|i| sq(i as f64 - cx)).collect(),
            dy2: (0..h).map(|j| sq(j as f64 - cy)).collect(),
        };
        // The farthest pixel centre from the principal point has the largest falloff.
        let max2 = |d: &[f32]| d.iter().copied().fold(0.0f32, f32::max);
        let (mx, my) = (max2(&v.dx2), max2(&v.dy2));
        let c4 = (1.0 / (1.0 + f64::from(mx) + f64::from(my))).powi(2);
        check(
            "vignetting.strength",
            spec.strength,
            |k| 1.0 - k * (1.0 - c4) >= 0.0,
            format!(
                "must be <= 1 / (1 - cos⁴θ) = {:.3} for this camera (farthest pixel cos⁴θ = {c4:.4})",
                1.0 / (1.0 - c4).max(1e-12)
            ),
        )?;
        Ok(v)
    }

    /// True when the strength is 0.
    pub(crate) fn is_off(&self) -> bool {
        self.strength == 0.0
    }

    /// Row `j`.
    pub(crate) fn row(&self, j: usize) -> VignettingRow<'_> {
        VignettingRow {
            strength: self.strength,
            dx2: &self.dx2,
            dy2: self.dy2[j],
        }
    }

    /// Gain of pixel (`i`, `j`).
    pub(crate) fn gain(&self, i: usize, j: usize) -> f32 {
        self.row(j).gain(i)
    }
}
