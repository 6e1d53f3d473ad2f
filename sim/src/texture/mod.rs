//! Surface textures: every [`crate::spec::texture::TextureSpec`] baked once into a [`Material`] that the renderer
//! samples by metric surface coordinates (u_m, v_m).
//!
//! Thesis §5.6: the real environment was a square of boards with printed images; the
//! [`crate::spec::texture::TextureSpec::Poster`] material imitates those prints (random filled shapes, rich in
//! corners). Checkerboards are sampled analytically with a box filter of the sample's footprint
//! (sharp, unbiased edges for the projection-exactness test); raster textures (noise, posters,
//! bricks, PNG files) are baked into a mip chain of [`Texture`]s sampled bilinearly.
//!
//! Texture coordinates: u and v in metres on the surface, v increasing downwards on the printed
//! image (row index). All procedural textures are seeded and deterministic.

mod batch;
mod checker;
mod poster;
mod procedural;
mod raster;
#[cfg(target_arch = "x86_64")]
mod simd;

pub(crate) use batch::run_end;
pub use batch::SampleScratch;
pub use checker::Checker;
pub use raster::{MipTexture, Texture, Wrap};

use crate::spec::texture::TextureSpec;
use std::path::Path;

/// Largest side of a baked texture, texels.
pub const MAX_TEXTURE_SIDE: usize = 8192;

/// Why a texture could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// A size, scale or texel parameter is not finite and positive (or out of range).
    #[error("invalid texture parameter {name} = {value}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The baked texture would exceed [`MAX_TEXTURE_SIDE`] texels on a side.
    #[error("texture too large: {width}x{height} texels (max side {MAX_TEXTURE_SIDE})")]
    TooLarge {
        /// Requested width, texels.
        width: f64,
        /// Requested height, texels.
        height: f64,
    },
    /// The PNG file is missing or cannot be decoded.
    #[error("PNG texture {path}: {source}")]
    Png {
        /// Resolved path.
        path: String,
        /// The underlying error.
        #[source]
        source: crate::image_io::ImageIoError,
    },
    /// Drawing the poster failed (tiny-skia refused the pixmap size).
    #[error("poster drawing failed: {0}")]
    Draw(String),
}

/// A baked surface material, sampled in gray levels (0–255, f32).
#[derive(Debug, Clone)]
pub enum Material {
    /// Uniform gray.
    Uniform(f32),
    /// Analytic, box-filtered checkerboard.
    Checker(Checker),
    /// Baked raster with mip levels.
    Raster(MipTexture),
}

impl Material {
    /// Bakes `spec` for a surface of `extent_m` = (u extent, v extent) in metres (`f64::INFINITY`
    /// for unbounded surfaces such as the floor); the extent only matters for a checker margin.
    /// PNG paths resolve against `base_dir`.
    pub fn bake(
        spec: &TextureSpec,
        extent_m: (f64, f64),
        base_dir: &Path,
    ) -> Result<Material, TextureError> {
        match spec {
            TextureSpec::Uniform { gray } => Ok(Material::Uniform(f32::from(*gray))),
            TextureSpec::Checker {
                square_m,
                dark,
                light,
                margin_m,
            } => Ok(Material::Checker(Checker::new(
                *square_m, *dark, *light, *margin_m, extent_m,
            )?)),
            TextureSpec::Noise {
                seed,
                scale_m,
                octaves,
                texel_m,
            } => Ok(Material::Raster(MipTexture::new(procedural::value_noise(
                *seed, *scale_m, *octaves, *texel_m,
            )?))),
            TextureSpec::Poster {
                seed,
                shapes,
                texel_m,
                tile_m,
            } => Ok(Material::Raster(MipTexture::new(poster::poster(
                *seed, *shapes, *texel_m, *tile_m,
            )?))),
            TextureSpec::Bricks {
                brick_m,
                mortar_m,
                seed,
                texel_m,
            } => Ok(Material::Raster(MipTexture::new(procedural::bricks(
                *brick_m, *mortar_m, *seed, *texel_m,
            )?))),
            TextureSpec::Png { path, texel_m } => {
                positive("texel_m", *texel_m)?;
                let full = base_dir.join(path);
                let (width, height, data) =
                    crate::image_io::read_png_luma(&full).map_err(|source| TextureError::Png {
                        path: full.display().to_string(),
                        source,
                    })?;
                Ok(Material::Raster(MipTexture::new(Texture {
                    width: width as usize,
                    height: height as usize,
                    data,
                    texel_m: (*texel_m, *texel_m),
                    wrap: Wrap::Repeat,
                })))
            }
        }
    }

    /// Gray level at (u_m, v_m), box-filtered over a footprint of `footprint_m` metres.
    #[inline(always)]
    pub fn sample(&self, u_m: f32, v_m: f32, footprint_m: f32) -> f32 {
        match self {
            Material::Uniform(g) => *g,
            Material::Checker(c) => c.sample(u_m, v_m, footprint_m),
            Material::Raster(t) => t.sample(u_m, v_m, footprint_m),
        }
    }
}

/// Checks that `value` is finite and > 0.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, TextureError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TextureError::BadParameter { name, value })
    }
}

/// Number of texels covering `len_m` at `texel_m`, at least 1, checked against the size limit.
pub(crate) fn texel_count(len_m: f64, texel_m: f64, other: f64) -> Result<usize, TextureError> {
    let n = (len_m / texel_m).round().max(1.0);
    if n > MAX_TEXTURE_SIDE as f64 || other > MAX_TEXTURE_SIDE as f64 {
        return Err(TextureError::TooLarge {
            width: n,
            height: other,
        });
    }
    Ok(n as usize)
}

/// SplitMix64 finaliser: a portable, well-mixed hash of a 64-bit word.
#[inline]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Portable hash of a few integers.
#[inline]
pub(crate) fn hash_words(words: &[u64]) -> u64 {
    words
        .iter()
        .fold(0x51_7C_C1_B7_27_22_0A_95, |h, &w| mix64(h ^ mix64(w)))
}

/// Uniform in [0, 1) from a hash.
#[inline]
pub(crate) fn unit_from_hash(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
