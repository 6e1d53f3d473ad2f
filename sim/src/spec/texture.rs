//! A surface's texture: uniform, checkerboard, fractal noise, poster, bricks or a PNG file.
//! Every variant is seeded or deterministic. Sizes in metres; `texel_m` is metres per texel of
//! the baked texture ([`crate::texture`]).

use serde::{Deserialize, Serialize};

use super::P2;

/// A texture: procedural or a PNG file. Every variant is seeded or deterministic.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum TextureSpec {
    /// Uniform gray: a textureless surface.
    Uniform {
        /// Gray level 0–255.
        gray: u8,
    },
    /// Checkerboard of squares `square_m` wide, starting with a dark square at (u, v) = (0, 0).
    Checker {
        /// Square side, metres (> 0).
        square_m: f64,
        /// Dark gray level.
        #[serde(default)]
        dark: u8,
        /// Light gray level.
        #[serde(default = "white")]
        light: u8,
        /// Optional white margin around the board, metres (for a calibration target).
        #[serde(default)]
        margin_m: f64,
    },
    /// Multi-scale value noise (fractal): `octaves` octaves starting at feature size `scale_m`.
    Noise {
        /// Seed of the noise lattice.
        seed: u64,
        /// Largest feature size, metres (> 0).
        scale_m: f64,
        /// Number of octaves (1–8).
        #[serde(default = "four")]
        octaves: u32,
        /// Metres per texel of the baked texture (> 0).
        texel_m: f64,
    },
    /// A "poster": random filled shapes (circles, rectangles, triangles) drawn with tiny-skia,
    /// like the thesis's boards with printed images.
    Poster {
        /// Seed of the shape layout.
        seed: u64,
        /// Number of shapes.
        shapes: u32,
        /// Metres per texel (> 0).
        texel_m: f64,
        /// Poster tile size in metres (width, height); the pattern repeats beyond it.
        #[serde(default = "poster_tile")]
        tile_m: P2,
    },
    /// Bricks with mortar lines.
    Bricks {
        /// Brick size (length, height), metres (> 0).
        brick_m: P2,
        /// Mortar width, metres (≥ 0).
        mortar_m: f64,
        /// Seed for the per-brick shade variation.
        #[serde(default)]
        seed: u64,
        /// Metres per texel (> 0).
        texel_m: f64,
    },
    /// An 8-bit grayscale (or RGB, converted) PNG file; relative paths resolve against the scenario file.
    Png {
        /// Path to the PNG.
        path: String,
        /// Metres per texel (> 0).
        texel_m: f64,
    },
}

fn white() -> u8 {
    255
}

fn four() -> u32 {
    4
}

fn poster_tile() -> P2 {
    (0.6, 0.45)
}
