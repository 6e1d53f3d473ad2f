//! Image files for the harness: any PNG `sim::image_io` reads, as a `slam::GrayImage`, and the
//! harness's one RGB image type ([`Rgb`]: overlays and plots), written by `sim::image_io`.

use std::path::Path;

use anyhow::{Context, Result};
use slam::GrayImage;

/// Reads a PNG as 8-bit gray (luminance of colour images, see `sim::image_io::read_png_luma`);
/// errors name the file, and a header claiming a size beyond the limits is refused before
/// anything is decoded.
pub fn read_gray(path: &Path) -> Result<GrayImage> {
    let (w, h, data) = sim::image_io::read_png_luma(path)
        .with_context(|| format!("reading PNG {}", path.display()))?;
    Ok(GrayImage::new(w as usize, h as usize, data)?)
}

/// An RGB canvas for overlays.
pub struct Rgb {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Row-major RGB bytes.
    pub data: Vec<u8>,
}

impl Rgb {
    /// A canvas showing a gray image.
    pub fn from_gray(img: &GrayImage) -> Self {
        let mut data = Vec::with_capacity(img.data().len() * 3);
        for &g in img.data() {
            data.extend_from_slice(&[g, g, g]);
        }
        Rgb {
            width: img.width(),
            height: img.height(),
            data,
        }
    }

    /// A blank canvas of one colour.
    pub fn filled(width: usize, height: usize, c: [u8; 3]) -> Self {
        let mut data = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            data.extend_from_slice(&c);
        }
        Rgb {
            width,
            height,
            data,
        }
    }

    /// Sets one pixel (ignored outside the canvas).
    pub fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.data[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A line (Bresenham).
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: [u8; 3]) {
        let (mut x, mut y) = (x0.round() as i64, y0.round() as i64);
        let (xe, ye) = (x1.round() as i64, y1.round() as i64);
        let dx = (xe - x).abs();
        let dy = -(ye - y).abs();
        let sx = if x < xe { 1 } else { -1 };
        let sy = if y < ye { 1 } else { -1 };
        let mut err = dx + dy;
        let mut guard = 0;
        loop {
            self.put(x, y, c);
            if (x == xe && y == ye) || guard > 100_000 {
                break;
            }
            guard += 1;
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// A circle outline.
    pub fn circle(&mut self, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
        let n = ((r * 8.0).ceil() as usize).max(8);
        let mut prev = (cx + r, cy);
        for k in 1..=n {
            let a = k as f64 / n as f64 * std::f64::consts::TAU;
            let p = (cx + r * a.cos(), cy + r * a.sin());
            self.line(prev.0, prev.1, p.0, p.1, c);
            prev = p;
        }
    }

    /// Writes the canvas as an RGB PNG.
    pub fn save(&self, path: &Path) -> Result<()> {
        sim::image_io::write_rgb_png(path, self.width as u32, self.height as u32, &self.data)
            .with_context(|| format!("writing {}", path.display()))
    }
}
