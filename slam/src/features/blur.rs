//! Fast separable smoothing of 8-bit images (the pre-filter of BRIEF, thesis §4.1.3).
//!
//! Box or Gaussian kernel, applied as a vertical then a horizontal 1-D pass with integer
//! weights: the Gaussian is quantised to weights summing to 256 per pass (16-bit arithmetic,
//! rounded to 8 bits after each pass, so within ±1 gray level of the exact filter); the box uses
//! exact unit weights, a running sum and one final rounding. Borders are reflected without repeating the edge pixel
//! (OpenCV's `BORDER_REFLECT_101`).

use crate::GrayImage;

/// The smoothing applied before the binary tests.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Smoothing {
    /// No smoothing.
    None,
    /// Box filter of side `2 radius + 1`.
    Box {
        /// Half-size.
        radius: usize,
    },
    /// Gaussian of standard deviation `sigma_px`, truncated at `radius`.
    Gaussian {
        /// Standard deviation in pixels.
        sigma_px: f64,
        /// Half-size.
        radius: usize,
    },
}

/// Reflect-101 index into `0..n`.
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let mut m = i.rem_euclid(period);
    if m >= n {
        m = period - m;
    }
    m as usize
}

/// Integer 1-D weights and their sum.
fn weights(s: &Smoothing) -> Option<(Vec<u32>, u32)> {
    match *s {
        Smoothing::None => None,
        Smoothing::Box { radius } => Some((vec![1; 2 * radius + 1], 2 * radius as u32 + 1)),
        Smoothing::Gaussian { sigma_px, radius } => {
            let s2 = 2.0 * sigma_px.max(1e-3).powi(2);
            let f: Vec<f64> = (0..=2 * radius)
                .map(|i| {
                    let u = i as f64 - radius as f64;
                    (-u * u / s2).exp()
                })
                .collect();
            let total: f64 = f.iter().sum();
            let mut w: Vec<u32> = f
                .iter()
                .map(|v| (v / total * 256.0).round() as u32)
                .collect();
            let sum: u32 = w.iter().sum();
            // Put the rounding remainder on the centre tap so that the weights sum to 256.
            w[radius] = (w[radius] + 256).saturating_sub(sum);
            Some((w, 256))
        }
    }
}

/// Smooths an image; `Smoothing::None` (or radius 0) returns a copy.
pub fn smooth(img: &GrayImage, s: &Smoothing) -> GrayImage {
    let Some((k, ksum)) = weights(s) else {
        return img.clone();
    };
    let r = k.len() / 2;
    if r == 0 {
        return img.clone();
    }
    let (w, h) = (img.width(), img.height());
    let mut out = GrayImage::filled(w, h, 0);
    if ksum == 256 {
        gaussian_u16(img, &k, out.data_mut());
    } else {
        box_u32(img, r, out.data_mut());
    }
    out
}

/// Reflect-101 padding of `buf[r..r + w]` into its `r` cells on each side.
fn pad<T: Copy>(buf: &mut [T], r: usize, w: usize) {
    for i in 0..r {
        buf[r - 1 - i] = buf[r + reflect(-(i as isize) - 1, w)];
        buf[r + w + i] = buf[r + reflect((w + i) as isize, w)];
    }
}

/// Weights summing to 256: both passes fit u16 (≤ 255 · 256) and round back to u8, which
/// lets the compiler vectorise them with 16-bit multiplies.
fn gaussian_u16(img: &GrayImage, k: &[u32], out: &mut [u8]) {
    let (w, h) = (img.width(), img.height());
    let r = k.len() / 2;
    let d = img.data();
    let k16: Vec<u16> = k.iter().map(|&v| v as u16).collect();
    let mut acc = vec![0u16; w];
    let mut vrow = vec![0u8; w + 2 * r];
    for y in 0..h {
        acc.fill(0);
        for (j, &kw) in k16.iter().enumerate() {
            let yy = reflect(y as isize + j as isize - r as isize, h);
            for (a, &p) in acc.iter_mut().zip(&d[yy * w..(yy + 1) * w]) {
                *a += kw * p as u16;
            }
        }
        for (v, &a) in vrow[r..r + w].iter_mut().zip(&acc) {
            *v = ((a as u32 + 128) >> 8) as u8;
        }
        pad(&mut vrow, r, w);
        acc.fill(0);
        for (j, &kw) in k16.iter().enumerate() {
            for (a, &p) in acc.iter_mut().zip(&vrow[j..j + w]) {
                *a += kw * p as u16;
            }
        }
        for (o, &a) in out[y * w..(y + 1) * w].iter_mut().zip(&acc) {
            *o = ((a as u32 + 128) >> 8) as u8;
        }
    }
}

/// Exact box average (unit weights), one final rounding.
fn box_u32(img: &GrayImage, r: usize, out: &mut [u8]) {
    let (w, h) = (img.width(), img.height());
    let d = img.data();
    let n = 2 * r + 1;
    let inv = 1.0 / (n * n) as f32;
    let mut acc = vec![0u32; w + 2 * r];
    for y in 0..h {
        acc[r..r + w].fill(0);
        for j in 0..n {
            let yy = reflect(y as isize + j as isize - r as isize, h);
            for (a, &p) in acc[r..r + w].iter_mut().zip(&d[yy * w..(yy + 1) * w]) {
                *a += p as u32;
            }
        }
        pad(&mut acc, r, w);
        let mut s: u32 = acc[..n - 1].iter().sum();
        for (x, o) in out[y * w..(y + 1) * w].iter_mut().enumerate() {
            s += acc[x + n - 1];
            *o = (s as f32 * inv + 0.5) as u8;
            s -= acc[x];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect_101() {
        assert_eq!(reflect(-1, 5), 1);
        assert_eq!(reflect(-2, 5), 2);
        assert_eq!(reflect(5, 5), 3);
        assert_eq!(reflect(6, 5), 2);
        assert_eq!(reflect(3, 5), 3);
        assert_eq!(reflect(-7, 3), 1);
    }

    #[test]
    fn box_blur_matches_direct_average_and_keeps_constants() {
        let img = GrayImage::from_fn(23, 17, |x, y| ((x * 37 + y * 91) % 251) as u8);
        let r = 2usize;
        let b = smooth(&img, &Smoothing::Box { radius: r });
        for y in 0..17 {
            for x in 0..23 {
                let mut s = 0u32;
                for dy in -(r as isize)..=r as isize {
                    for dx in -(r as isize)..=r as isize {
                        let xx = reflect(x as isize + dx, 23);
                        let yy = reflect(y as isize + dy, 17);
                        s += img.get(xx, yy) as u32;
                    }
                }
                let want = (s as f64 / 25.0).round() as i32;
                assert!((b.get(x, y) as i32 - want).abs() <= 1, "({x},{y})");
            }
        }
        let flat = GrayImage::filled(9, 9, 77);
        let g = Smoothing::Gaussian {
            sigma_px: 2.0,
            radius: 3,
        };
        assert_eq!(smooth(&flat, &g), flat);
    }
}
