//! The renderer's ray table (optical frame, per supersample and per pixel centre) as a
//! structure of arrays, so that the row passes load x, y and z of eight rays with one
//! instruction each instead of de-interleaving `[f32; 3]` triples. The values are those of
//! [`crate::camera_model::RayTable`], copied once when the renderer is built.

use std::ops::Range;

/// Unit rays, one array per coordinate; `[0, 0, 0]` marks an invalid ray.
#[derive(Debug, Clone, Default)]
pub(super) struct SoaRays {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

/// A range of a [`SoaRays`].
#[derive(Debug, Clone, Copy)]
pub(super) struct Rays<'a> {
    /// Optical-frame x.
    pub x: &'a [f32],
    /// Optical-frame y.
    pub y: &'a [f32],
    /// Optical-frame z (0 = invalid ray).
    pub z: &'a [f32],
}

impl SoaRays {
    /// The coordinates of `rays`, split.
    pub fn new(rays: &[[f32; 3]]) -> SoaRays {
        let axis = |i: usize| rays.iter().map(|r| r[i]).collect();
        SoaRays {
            x: axis(0),
            y: axis(1),
            z: axis(2),
        }
    }

    /// Rays `r`.
    #[inline(always)]
    pub fn range(&self, r: Range<usize>) -> Rays<'_> {
        Rays {
            x: &self.x[r.clone()],
            y: &self.y[r.clone()],
            z: &self.z[r],
        }
    }
}

impl<'a> Rays<'a> {
    /// Rays `r` of this range.
    #[inline(always)]
    pub fn range(&self, r: Range<usize>) -> Rays<'a> {
        Rays {
            x: &self.x[r.clone()],
            y: &self.y[r.clone()],
            z: &self.z[r],
        }
    }

    /// Number of rays.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.z.len()
    }
}
