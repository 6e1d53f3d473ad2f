//! The one PNG reader and the one PNG writer of the workspace (the `image` crate, PNG and JPEG
//! codecs only): 8-bit gray images, 16-bit depth images in the TUM RGB-D convention (depth_png =
//! depth_m · scale, scale = 5000 per metre, 0 = no measurement), 8-bit RGB pictures, and a general
//! PNG → 8-bit luminance reader for PNG textures and images given to the harness (gray or RGB(A),
//! palette, 1–16 bit; 16-bit samples keep their high byte; luminance
//! Y = round((299 R + 587 G + 114 B) / 1000), as OpenCV). Images cross this module as planes,
//! `(width, height, row-major samples)`: the image types are the renderer's
//! [`crate::render::RenderedFrame`] here and `slam`'s own on the other side of the bridge.
//!
//! Every reader checks the header's size against [`MAX_PNG_SIDE`] and [`MAX_PNG_PIXELS`] (and the
//! caller's side limit) before a pixel buffer exists.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::Path;

use image::codecs::png::{CompressionType, FilterType, PngDecoder, PngEncoder};
use image::{DynamicImage, ExtendedColorType, ImageDecoder, ImageEncoder, Limits};

/// The TUM RGB-D depth scale: 5000 PNG units per metre.
pub const TUM_DEPTH_SCALE: f64 = 5000.0;

/// Largest side of a PNG this module decodes, pixels.
pub const MAX_PNG_SIDE: u32 = 16384;

/// Largest PNG this module decodes, pixels: 64 Mpx (8192 × 8192). The decode buffer holds up to
/// 8 bytes per pixel (16-bit RGBA), 512 MiB at the limit, under the 2 GiB any single allocation
/// may take; the header is checked before anything is allocated, so a file that merely claims a
/// huge size is refused, not decoded.
pub const MAX_PNG_PIXELS: u64 = 8192 * 8192;

/// PNG input/output failures.
#[derive(Debug, thiserror::Error)]
pub enum ImageIoError {
    /// File could not be opened or written.
    #[error("io: {0}")]
    Io(#[from] std::io::Error),
    /// PNG decoding or encoding failed.
    #[error("png: {0}")]
    Codec(#[from] image::ImageError),
    /// The buffer length does not match width·height, or a size is zero.
    #[error("buffer of {len} values does not match {width}x{height}")]
    BadSize {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Buffer length.
        len: usize,
    },
    /// The file has an unexpected pixel format.
    #[error("unexpected PNG format: {0}")]
    Format(String),
    /// The depth scale must be finite and positive.
    #[error("invalid depth scale {0}")]
    BadScale(f64),
    /// The header claims a size beyond the limits ([`MAX_PNG_SIDE`], [`MAX_PNG_PIXELS`] or the
    /// caller's side limit).
    #[error("PNG header claims {width}x{height} pixels, beyond the limit of {max_side} per side and {max_pixels} in all")]
    TooLarge {
        /// Width in the header.
        width: u32,
        /// Height in the header.
        height: u32,
        /// The side limit applied.
        max_side: u32,
        /// The pixel-count limit applied.
        max_pixels: u64,
    },
}

/// Refuses a header size beyond `max_side` (capped at [`MAX_PNG_SIDE`]) or [`MAX_PNG_PIXELS`].
pub fn check_png_size(width: u32, height: u32, max_side: u32) -> Result<(), ImageIoError> {
    let max_side = max_side.min(MAX_PNG_SIDE);
    if width > max_side
        || height > max_side
        || u64::from(width) * u64::from(height) > MAX_PNG_PIXELS
    {
        return Err(ImageIoError::TooLarge {
            width,
            height,
            max_side,
            max_pixels: MAX_PNG_PIXELS,
        });
    }
    Ok(())
}

/// Opens a PNG and reads its header (nothing else), its size checked against `max_side` and the
/// module's limits; the decoder also refuses to allocate more than a full-size 16-bit RGBA image.
fn open(path: &Path, max_side: u32) -> Result<PngDecoder<BufReader<File>>, ImageIoError> {
    let mut limits = Limits::no_limits();
    limits.max_alloc = Some(8 * MAX_PNG_PIXELS);
    let dec = PngDecoder::with_limits(BufReader::new(File::open(path)?), limits)?;
    let (width, height) = dec.dimensions();
    check_png_size(width, height, max_side)?;
    Ok(dec)
}

/// The size in a PNG's header (nothing else is decoded), checked against `max_side` and the
/// module's limits.
pub fn png_dimensions(path: &Path, max_side: u32) -> Result<(u32, u32), ImageIoError> {
    Ok(open(path, max_side)?.dimensions())
}

/// The one PNG reader: any PNG (gray, gray+alpha, RGB, RGBA, palette; 1–16 bit), sub-byte depths
/// and palettes expanded to 8 bits, 16-bit samples kept as they are.
fn decode(path: &Path) -> Result<DynamicImage, ImageIoError> {
    Ok(DynamicImage::from_decoder(open(path, MAX_PNG_SIDE)?)?)
}

fn check_len(width: u32, height: u32, len: usize) -> Result<(), ImageIoError> {
    if width == 0 || height == 0 || len != width as usize * height as usize {
        return Err(ImageIoError::BadSize { width, height, len });
    }
    Ok(())
}

/// The one PNG writer; 16-bit samples in native order. Balanced deflate and adaptive filters, the
/// `png` crate's defaults (the `image` crate's own default is its fast setting), so the files are
/// byte for byte those the `png` crate wrote before (#18).
fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    color: ExtendedColorType,
    bytes: &[u8],
) -> Result<(), ImageIoError> {
    let file = BufWriter::new(File::create(path)?);
    PngEncoder::new_with_quality(file, CompressionType::Default, FilterType::Adaptive)
        .write_image(bytes, width, height, color)?;
    Ok(())
}

/// Writes an 8-bit grayscale PNG.
pub fn write_gray_png(
    path: &Path,
    width: u32,
    height: u32,
    gray: &[u8],
) -> Result<(), ImageIoError> {
    check_len(width, height, gray.len())?;
    write_png(path, width, height, ExtendedColorType::L8, gray)
}

/// Writes an 8-bit RGB PNG from row-major `r g b` bytes.
pub fn write_rgb_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ImageIoError> {
    if !rgb.len().is_multiple_of(3) {
        return Err(ImageIoError::BadSize {
            width,
            height,
            len: rgb.len(),
        });
    }
    check_len(width, height, rgb.len() / 3)?;
    write_png(path, width, height, ExtendedColorType::Rgb8, rgb)
}

/// Writes a 16-bit depth PNG: value = round(depth_m · scale), clamped to 65535; non-finite or
/// non-positive depths (no hit) are written as 0.
pub fn write_depth_png(
    path: &Path,
    width: u32,
    height: u32,
    depth_m: &[f32],
    scale: f64,
) -> Result<(), ImageIoError> {
    check_len(width, height, depth_m.len())?;
    if !scale.is_finite() || scale <= 0.0 {
        return Err(ImageIoError::BadScale(scale));
    }
    let mut bytes = Vec::with_capacity(depth_m.len() * 2);
    for &d in depth_m {
        let v = if d.is_finite() && d > 0.0 {
            (f64::from(d) * scale).round().min(65535.0) as u16
        } else {
            0
        };
        bytes.extend_from_slice(&v.to_ne_bytes());
    }
    write_png(path, width, height, ExtendedColorType::L16, &bytes)
}

/// Luminance of 8-bit R, G, B (Y = round((299 R + 587 G + 114 B) / 1000)).
fn luma(r: u8, g: u8, b: u8) -> u8 {
    let y = 299 * u32::from(r) + 587 * u32::from(g) + 114 * u32::from(b);
    ((y + 500) / 1000) as u8
}

/// 8-bit luminance of interleaved samples, `channels` per pixel (1–2 gray, 3–4 colour; alpha is
/// ignored), each sample mapped to 8 bits by `to8`.
fn luma_of<T: Copy>(samples: &[T], channels: usize, to8: impl Fn(T) -> u8) -> Vec<u8> {
    samples
        .chunks_exact(channels)
        .map(|px| {
            if channels < 3 {
                to8(px[0])
            } else {
                luma(to8(px[0]), to8(px[1]), to8(px[2]))
            }
        })
        .collect()
}

/// Reads any PNG (gray, gray+alpha, RGB, RGBA, palette; 1–16 bit) as 8-bit luminance (16-bit
/// samples keep their high byte; alpha is ignored): `(width, height, row-major gray levels)`.
pub fn read_png_luma(path: &Path) -> Result<(u32, u32, Vec<u8>), ImageIoError> {
    let img = decode(path)?;
    let (w, h) = (img.width(), img.height());
    let hi = |v: u16| (v >> 8) as u8;
    let data = match &img {
        DynamicImage::ImageLuma8(b) => b.as_raw().clone(),
        DynamicImage::ImageLumaA8(b) => luma_of(b.as_raw(), 2, |v| v),
        DynamicImage::ImageRgb8(b) => luma_of(b.as_raw(), 3, |v| v),
        DynamicImage::ImageRgba8(b) => luma_of(b.as_raw(), 4, |v| v),
        DynamicImage::ImageLuma16(b) => luma_of(b.as_raw(), 1, hi),
        DynamicImage::ImageLumaA16(b) => luma_of(b.as_raw(), 2, hi),
        DynamicImage::ImageRgb16(b) => luma_of(b.as_raw(), 3, hi),
        DynamicImage::ImageRgba16(b) => luma_of(b.as_raw(), 4, hi),
        other => {
            return Err(ImageIoError::Format(format!(
                "pixel format {:?}",
                other.color()
            )))
        }
    };
    check_len(w, h, data.len())?;
    Ok((w, h, data))
}

/// Reads an 8-bit grayscale PNG written by [`write_gray_png`] (other formats are converted to
/// luminance by [`read_png_luma`]).
pub fn read_gray_png(path: &Path) -> Result<(u32, u32, Vec<u8>), ImageIoError> {
    read_png_luma(path)
}

/// Reads a 16-bit grayscale depth PNG back to metres (0 stays 0 = no hit):
/// `(width, height, row-major depths)`.
pub fn read_depth_png(path: &Path, scale: f64) -> Result<(u32, u32, Vec<f32>), ImageIoError> {
    if !scale.is_finite() || scale <= 0.0 {
        return Err(ImageIoError::BadScale(scale));
    }
    let DynamicImage::ImageLuma16(img) = decode(path)? else {
        return Err(ImageIoError::Format("depth PNG must be 16-bit gray".into()));
    };
    let depth = img
        .as_raw()
        .iter()
        .map(|&v| (f64::from(v) / scale) as f32)
        .collect();
    Ok((img.width(), img.height(), depth))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gray_and_depth_round_trip() {
        let dir = std::env::temp_dir().join(format!("sim_image_io_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let gray: Vec<u8> = (0..12u8).map(|i| i * 20).collect();
        let gp = dir.join("g.png");
        write_gray_png(&gp, 4, 3, &gray).unwrap();
        let (w, h, back) = read_gray_png(&gp).unwrap();
        assert_eq!((w, h), (4, 3));
        assert_eq!(back, gray);
        let depth: Vec<f32> = vec![0.0, 1.0, 2.5002, f32::INFINITY, 13.107, 0.0002];
        let dp = dir.join("d.png");
        write_depth_png(&dp, 3, 2, &depth, TUM_DEPTH_SCALE).unwrap();
        let (w, h, d) = read_depth_png(&dp, TUM_DEPTH_SCALE).unwrap();
        assert_eq!((w, h), (3, 2));
        let expect = [0.0, 1.0, 2.5002, 0.0, 13.107, 0.0002];
        for (a, b) in d.iter().zip(expect) {
            assert!(
                (f64::from(*a) - b).abs() <= 0.5 / TUM_DEPTH_SCALE + 1e-6,
                "{a} vs {b}"
            );
        }
        assert!(matches!(
            write_gray_png(&gp, 5, 3, &gray),
            Err(ImageIoError::BadSize { .. })
        ));
        assert!(read_depth_png(&gp, TUM_DEPTH_SCALE).is_err());
        assert!(matches!(
            read_gray_png(&dir.join("missing.png")),
            Err(ImageIoError::Io(_))
        ));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn colour_and_16_bit_pngs_read_as_luminance_of_the_high_byte() {
        let dir = std::env::temp_dir().join(format!("sim_image_io_rgb_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("rgb.png");
        write_rgb_png(&p, 3, 1, &[255, 0, 0, 0, 255, 0, 10, 20, 30]).unwrap();
        assert_eq!(read_png_luma(&p).unwrap(), (3, 1, vec![76, 150, 18]));
        assert!(write_rgb_png(&p, 2, 1, &[1, 2, 3]).is_err());
        // 16-bit gray: 0x12ff keeps 0x12 (no rounding to 0x13), as the `png` crate's STRIP_16.
        let d = dir.join("d16.png");
        write_png(
            &d,
            2,
            1,
            ExtendedColorType::L16,
            &[0x12ff_u16.to_ne_bytes(), 0xff00_u16.to_ne_bytes()].concat(),
        )
        .unwrap();
        assert_eq!(read_png_luma(&d).unwrap(), (2, 1, vec![0x12, 0xff]));
        std::fs::remove_dir_all(&dir).ok();
    }
}
