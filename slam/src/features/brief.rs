//! BRIEF and steered BRIEF descriptors (thesis §4.1.3–4.1.4, Eq 4.18–4.19, 4.23–4.24).
//!
//! * Test pattern: 256 point pairs drawn once from a seeded ChaCha8 RNG, every coordinate
//!   i.i.d. Gaussian with `σ² = S²/25` (Eq 4.18, S = patch size, 31 by default), rounded to
//!   integer pixels and clipped radially to the disc of radius `S/2` inscribed in the S×S patch,
//!   so that every rotation of the pattern stays inside the same patch.
//! * Bit i (word i / 64, bit i % 64 of the [`Descriptor`]) is 1 iff `I(p1) < I(p2)` (Eq 4.19) on
//!   the smoothed image (box or Gaussian, see [`Smoothing`]).
//! * Steered BRIEF: the pattern is rotated by the keypoint angle (Eq 4.23–4.24,
//!   `S_θ = R_θ S`). Like ORB, rotated patterns are precomputed for 30 discrete angles (12°
//!   steps) with the rotated coordinates rounded to pixels; a keypoint uses the nearest bin.
//!   The angle is the intensity centroid of the unsmoothed image ([`super::orientation`]).
//! * Keypoints are rounded to the nearest pixel; those within `S/2` of the border are dropped and
//!   [`Described::kept`] says which input keypoints survive.

use super::blur::{smooth, Smoothing};
use super::orientation::compute_orientations;
use super::Keypoint;
use crate::{Descriptor, GrayImage, SlamError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Number of discrete angles of the steered pattern (12° apart).
pub const ANGLE_BINS: usize = 30;
/// Number of binary tests (bits) per descriptor.
pub const BRIEF_BITS: usize = 256;

/// BRIEF settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BriefConfig {
    /// Patch side S in pixels (odd, 5–127).
    pub patch_size: usize,
    /// Smoothing before the tests.
    pub smoothing: Smoothing,
    /// Rotate the pattern by the intensity-centroid angle (steered BRIEF).
    pub steered: bool,
    /// Seed of the test pattern.
    pub seed: u64,
}

impl Default for BriefConfig {
    fn default() -> Self {
        BriefConfig {
            patch_size: 31,
            smoothing: Smoothing::Gaussian {
                sigma_px: 2.0,
                radius: 3,
            },
            steered: true,
            seed: 0x4252_4945_4621,
        }
    }
}

/// Descriptors with the keypoints they belong to.
#[derive(Debug, Clone, PartialEq)]
pub struct Described {
    /// Surviving keypoints (with `angle` set when steered).
    pub keypoints: Vec<Keypoint>,
    /// One descriptor per surviving keypoint.
    pub descriptors: Vec<Descriptor>,
    /// Index into the input keypoints of each survivor.
    pub kept: Vec<usize>,
}

/// A BRIEF extractor with its fixed (and, when steered, pre-rotated) test pattern.
#[derive(Debug, Clone)]
pub struct BriefExtractor {
    cfg: BriefConfig,
    /// `ANGLE_BINS` patterns (only bin 0 when not steered) of `[x1, y1, x2, y2]`.
    patterns: Vec<Vec<[i8; 4]>>,
}

impl BriefExtractor {
    /// Draws the pattern. Errors when the patch size is even or outside 5–127.
    pub fn new(cfg: BriefConfig) -> Result<Self, SlamError> {
        if cfg.patch_size.is_multiple_of(2) || !(5..=127).contains(&cfg.patch_size) {
            return Err(SlamError::InvalidParameter {
                name: "patch_size",
                reason: format!("{} is not odd in 5..=127", cfg.patch_size),
            });
        }
        let half = (cfg.patch_size / 2) as f64;
        let sigma = cfg.patch_size as f64 / 5.0;
        let normal = Normal::new(0.0, sigma).map_err(|e| SlamError::InvalidParameter {
            name: "patch_size",
            reason: e.to_string(),
        })?;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let mut point = || {
            let (x, y): (f64, f64) = (normal.sample(&mut rng), normal.sample(&mut rng));
            let r = x.hypot(y);
            let mut s = if r > half { half / r } else { 1.0 };
            loop {
                let (px, py) = ((x * s).round(), (y * s).round());
                if px * px + py * py <= half * half {
                    break (px, py);
                }
                s *= 0.99;
            }
        };
        let base: Vec<[f64; 4]> = (0..BRIEF_BITS)
            .map(|_| {
                let (a, b) = point();
                let (c, d) = point();
                [a, b, c, d]
            })
            .collect();
        let bins = if cfg.steered { ANGLE_BINS } else { 1 };
        let patterns = (0..bins)
            .map(|b| {
                let th = b as f64 * std::f64::consts::TAU / ANGLE_BINS as f64;
                let (s, c) = th.sin_cos();
                let rot = |x: f64, y: f64| {
                    let rx = (c * x - s * y).round().clamp(-half, half);
                    let ry = (s * x + c * y).round().clamp(-half, half);
                    (rx as i8, ry as i8)
                };
                base.iter()
                    .map(|p| {
                        let (x1, y1) = rot(p[0], p[1]);
                        let (x2, y2) = rot(p[2], p[3]);
                        [x1, y1, x2, y2]
                    })
                    .collect()
            })
            .collect();
        Ok(BriefExtractor { cfg, patterns })
    }

    /// The configuration.
    pub fn config(&self) -> &BriefConfig {
        &self.cfg
    }

    /// The unrotated test pattern `[x1, y1, x2, y2]` (pixels relative to the keypoint).
    pub fn pattern(&self) -> &[[i8; 4]] {
        &self.patterns[0]
    }

    /// Keypoints closer than this to the border are dropped (`S/2`).
    pub fn border(&self) -> usize {
        self.cfg.patch_size / 2
    }

    /// Smooths the image, computes orientations on the raw image when steered, and describes.
    pub fn describe(
        &self,
        img: &GrayImage,
        keypoints: &[Keypoint],
    ) -> Result<Described, SlamError> {
        self.check(img)?;
        let mut kps = keypoints.to_vec();
        if self.cfg.steered {
            compute_orientations(img, &mut kps, self.border());
        }
        let smoothed = smooth(img, &self.cfg.smoothing);
        self.describe_smoothed(&smoothed, &kps)
    }

    /// Describes on an already smoothed image using the keypoints' `angle` when steered.
    pub fn describe_smoothed(
        &self,
        smoothed: &GrayImage,
        keypoints: &[Keypoint],
    ) -> Result<Described, SlamError> {
        self.check(smoothed)?;
        let (w, h) = (smoothed.width(), smoothed.height());
        let half = self.border() as f64;
        let offsets: Vec<Vec<[i32; 2]>> = self
            .patterns
            .iter()
            .map(|p| {
                p.iter()
                    .map(|t| {
                        [
                            t[0] as i32 + t[1] as i32 * w as i32,
                            t[2] as i32 + t[3] as i32 * w as i32,
                        ]
                    })
                    .collect()
            })
            .collect();
        let mut out = Described {
            keypoints: Vec::with_capacity(keypoints.len()),
            descriptors: Vec::with_capacity(keypoints.len()),
            kept: Vec::with_capacity(keypoints.len()),
        };
        let d = smoothed.data();
        for (i, kp) in keypoints.iter().enumerate() {
            let (x, y) = (kp.x.round(), kp.y.round());
            if !(x >= half && y >= half && x + half <= (w - 1) as f64 && y + half <= (h - 1) as f64)
            {
                continue;
            }
            let bin = if self.cfg.steered && kp.angle.is_finite() {
                let b = (kp.angle as f64 / std::f64::consts::TAU * ANGLE_BINS as f64).round();
                (b as i64).rem_euclid(ANGLE_BINS as i64) as usize
            } else {
                0
            };
            let c = y as usize * w + x as usize;
            // SAFETY: every pattern offset is within S/2 of the centre in x and y, and the
            // centre is at least S/2 inside the image, so all reads are in bounds.
            let desc = unsafe { describe_at(d, c, &offsets[bin]) };
            out.keypoints.push(*kp);
            out.descriptors.push(desc);
            out.kept.push(i);
        }
        Ok(out)
    }

    fn check(&self, img: &GrayImage) -> Result<(), SlamError> {
        super::fast::check_size(img, self.cfg.patch_size)?;
        // Pixel offsets are i32: reject absurdly wide images instead of overflowing.
        if img.width() > (i32::MAX as usize) / 256 {
            return Err(SlamError::InvalidParameter {
                name: "image width",
                reason: "too wide for 32-bit pattern offsets".into(),
            });
        }
        Ok(())
    }
}

/// The 256 tests at linear index `c`.
///
/// # Safety
/// `c + o[0]` and `c + o[1]` must be valid indices of `d` for every offset pair.
#[inline]
unsafe fn describe_at(d: &[u8], c: usize, offs: &[[i32; 2]]) -> Descriptor {
    let base = d.as_ptr().add(c);
    let mut desc = [0u64; 4];
    for (word, chunk) in desc.iter_mut().zip(offs.chunks_exact(64)) {
        let mut bits = 0u64;
        for (b, o) in chunk.iter().enumerate() {
            let p1 = *base.offset(o[0] as isize);
            let p2 = *base.offset(o[1] as isize);
            bits |= ((p1 < p2) as u64) << b;
        }
        *word = bits;
    }
    desc
}
