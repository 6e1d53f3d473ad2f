//! Harris and Shi–Tomasi corner responses (thesis §4.1.1, Eq 4.9–4.17).
//!
//! * Gradients: Sobel 3×3 (Eq 4.11–4.12) as a true convolution, so `I_x = I(x+1) − I(x−1)`
//!   weighted (1, 2, 1) over rows and `I_y = I(y+1) − I(y−1)` weighted over columns: both point
//!   along +x (right) and +y (down) and equal 8× the intensity slope on a linear ramp. The
//!   one-pixel image border has zero gradient.
//! * Structure tensor (Eq 4.9): `M = Σ w(x, y) [I_x², I_x I_y; I_x I_y, I_y²]` with a box window
//!   (`w = 1`) or a Gaussian window, both of half-size `radius`.
//! * Harris response (Eq 4.16): `R = det M − k tr(M)²`, k = 0.04 by default; Shi–Tomasi
//!   (Eq 4.17): the exact minimum eigenvalue `tr/2 − sqrt((a − c)²/4 + b²)` (not det/tr).

use super::Keypoint;
use crate::{GrayImage, SlamError};

/// Sobel gradients of an image (row-major, same size as the image).
#[derive(Debug, Clone, PartialEq)]
pub struct Gradients {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// ∂I/∂x (Sobel, unnormalised: 8 × slope).
    pub gx: Vec<f32>,
    /// ∂I/∂y (Sobel, unnormalised: 8 × slope).
    pub gy: Vec<f32>,
}

/// Sobel 3×3 gradients (Eq 4.11). Needs at least a 3×3 image.
pub fn sobel(img: &GrayImage) -> Result<Gradients, SlamError> {
    super::fast::check_size(img, 3)?;
    let (w, h) = (img.width(), img.height());
    let d = img.data();
    let mut gx = vec![0f32; w * h];
    let mut gy = vec![0f32; w * h];
    for y in 1..h - 1 {
        let (r0, r1, r2) = (
            &d[(y - 1) * w..y * w],
            &d[y * w..(y + 1) * w],
            &d[(y + 1) * w..],
        );
        for x in 1..w - 1 {
            let p = |r: &[u8], i: usize| r[i] as i32;
            let sx = (p(r0, x + 1) - p(r0, x - 1))
                + 2 * (p(r1, x + 1) - p(r1, x - 1))
                + (p(r2, x + 1) - p(r2, x - 1));
            let sy = (p(r2, x - 1) - p(r0, x - 1))
                + 2 * (p(r2, x) - p(r0, x))
                + (p(r2, x + 1) - p(r0, x + 1));
            gx[y * w + x] = sx as f32;
            gy[y * w + x] = sy as f32;
        }
    }
    Ok(Gradients {
        width: w,
        height: h,
        gx,
        gy,
    })
}

/// The window `w(x, y)` of Eq 4.9.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Window {
    /// Square window of side `2 radius + 1`, all weights 1.
    Box {
        /// Half-size.
        radius: usize,
    },
    /// Separable Gaussian of standard deviation `sigma_px`, truncated at `radius`.
    Gaussian {
        /// Standard deviation in pixels.
        sigma_px: f64,
        /// Half-size.
        radius: usize,
    },
}

impl Window {
    /// 1-D weights (length `2 radius + 1`); the 2-D window is their outer product.
    pub fn weights(&self) -> Vec<f64> {
        match *self {
            Window::Box { radius } => vec![1.0; 2 * radius + 1],
            Window::Gaussian { sigma_px, radius } => {
                let s2 = 2.0 * sigma_px.max(1e-6).powi(2);
                (0..=2 * radius)
                    .map(|i| {
                        let u = i as f64 - radius as f64;
                        (-u * u / s2).exp()
                    })
                    .collect()
            }
        }
    }

    fn radius(&self) -> usize {
        match *self {
            Window::Box { radius } | Window::Gaussian { radius, .. } => radius,
        }
    }
}

/// The 2×2 structure tensor `[sxx, sxy; sxy, syy]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructureTensor {
    /// Σ w I_x².
    pub sxx: f64,
    /// Σ w I_x I_y.
    pub sxy: f64,
    /// Σ w I_y².
    pub syy: f64,
}

impl StructureTensor {
    /// Harris response `det − k tr²` (Eq 4.16).
    pub fn harris(&self, k: f64) -> f64 {
        let tr = self.sxx + self.syy;
        self.sxx * self.syy - self.sxy * self.sxy - k * tr * tr
    }

    /// Eigenvalues `(λ_min, λ_max)`, exact closed form for a symmetric 2×2 matrix.
    pub fn eigenvalues(&self) -> (f64, f64) {
        let m = 0.5 * (self.sxx + self.syy);
        let r = (0.25 * (self.sxx - self.syy).powi(2) + self.sxy * self.sxy).sqrt();
        (m - r, m + r)
    }

    /// Shi–Tomasi response: the exact minimum eigenvalue (Eq 4.17 without the approximation).
    pub fn min_eigenvalue(&self) -> f64 {
        self.eigenvalues().0
    }
}

/// Structure tensor at pixel (x, y); window pixels outside the image are skipped.
pub fn structure_tensor_at(g: &Gradients, x: usize, y: usize, window: &Window) -> StructureTensor {
    let wts = window.weights();
    let r = window.radius() as isize;
    let mut t = StructureTensor {
        sxx: 0.0,
        sxy: 0.0,
        syy: 0.0,
    };
    for dy in -r..=r {
        let yy = y as isize + dy;
        if yy < 0 || yy >= g.height as isize {
            continue;
        }
        for dx in -r..=r {
            let xx = x as isize + dx;
            if xx < 0 || xx >= g.width as isize {
                continue;
            }
            let wgt = wts[(dy + r) as usize] * wts[(dx + r) as usize];
            let i = yy as usize * g.width + xx as usize;
            let (ix, iy) = (g.gx[i] as f64, g.gy[i] as f64);
            t.sxx += wgt * ix * ix;
            t.sxy += wgt * ix * iy;
            t.syy += wgt * iy * iy;
        }
    }
    t
}

/// Which corner response to compute.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ResponseKind {
    /// `det − k tr²` (Eq 4.16).
    Harris {
        /// Harris constant (0.04–0.06).
        k: f64,
    },
    /// Exact minimum eigenvalue (Shi–Tomasi, Eq 4.17).
    ShiTomasi,
}

/// A per-pixel response image (row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Response values.
    pub data: Vec<f64>,
}

impl ResponseImage {
    /// Response at (x, y).
    pub fn get(&self, x: usize, y: usize) -> f64 {
        self.data[y * self.width + x]
    }
}

/// Separable weighted sum of `src` with zero padding.
fn separable(src: &[f64], w: usize, h: usize, k: &[f64]) -> Vec<f64> {
    let r = (k.len() / 2) as isize;
    let mut tmp = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (j, kw) in k.iter().enumerate() {
                let xx = x as isize + j as isize - r;
                if xx >= 0 && xx < w as isize {
                    s += kw * src[y * w + xx as usize];
                }
            }
            tmp[y * w + x] = s;
        }
    }
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for (j, kw) in k.iter().enumerate() {
            let yy = y as isize + j as isize - r;
            if yy < 0 || yy >= h as isize {
                continue;
            }
            let (o, t) = (&mut out[y * w..(y + 1) * w], &tmp[yy as usize * w..]);
            for x in 0..w {
                o[x] += kw * t[x];
            }
        }
    }
    out
}

/// Response image of the whole picture (structure tensor by separable window sums).
pub fn response_image(
    img: &GrayImage,
    window: &Window,
    kind: ResponseKind,
) -> Result<ResponseImage, SlamError> {
    let g = sobel(img)?;
    let (w, h) = (g.width, g.height);
    let k = window.weights();
    let prod = |f: &dyn Fn(usize) -> f64| (0..w * h).map(f).collect::<Vec<f64>>();
    let xx = separable(&prod(&|i| (g.gx[i] as f64).powi(2)), w, h, &k);
    let xy = separable(&prod(&|i| g.gx[i] as f64 * g.gy[i] as f64), w, h, &k);
    let yy = separable(&prod(&|i| (g.gy[i] as f64).powi(2)), w, h, &k);
    let data = (0..w * h)
        .map(|i| {
            let t = StructureTensor {
                sxx: xx[i],
                sxy: xy[i],
                syy: yy[i],
            };
            match kind {
                ResponseKind::Harris { k } => t.harris(k),
                ResponseKind::ShiTomasi => t.min_eigenvalue(),
            }
        })
        .collect();
    Ok(ResponseImage {
        width: w,
        height: h,
        data,
    })
}

/// Harris / Shi–Tomasi detector settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HarrisConfig {
    /// Structure-tensor window.
    pub window: Window,
    /// Response function.
    pub kind: ResponseKind,
    /// Minimum response for a corner.
    pub threshold: f64,
    /// Non-maximum suppression half-size (1 = 3×3).
    pub nms_radius: usize,
}

impl Default for HarrisConfig {
    fn default() -> Self {
        HarrisConfig {
            window: Window::Box { radius: 1 },
            kind: ResponseKind::Harris { k: 0.04 },
            threshold: 1e6,
            nms_radius: 1,
        }
    }
}

/// Corners where the response exceeds `threshold` and is a local maximum: strictly greater than
/// earlier (raster-order) neighbours and not smaller than later ones, so a plateau yields one
/// corner. Border pixels (within window radius + 1) are skipped. Row-major output; `score` and
/// `response` hold the response.
pub fn detect_harris(img: &GrayImage, cfg: &HarrisConfig) -> Result<Vec<Keypoint>, SlamError> {
    let resp = response_image(img, &cfg.window, cfg.kind)?;
    let (w, h) = (resp.width, resp.height);
    let b = cfg.window.radius() + 1;
    let r = cfg.nms_radius as isize;
    let mut out = Vec::new();
    if w <= 2 * b || h <= 2 * b {
        return Ok(out);
    }
    for y in b..h - b {
        for x in b..w - b {
            let v = resp.get(x, y);
            if v.partial_cmp(&cfg.threshold) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            let mut is_max = true;
            'n: for dy in -r..=r {
                for dx in -r..=r {
                    let (xx, yy) = (x as isize + dx, y as isize + dy);
                    if (dx == 0 && dy == 0)
                        || xx < 0
                        || yy < 0
                        || xx >= w as isize
                        || yy >= h as isize
                    {
                        continue;
                    }
                    let o = resp.get(xx as usize, yy as usize);
                    let earlier = dy < 0 || (dy == 0 && dx < 0);
                    if (earlier && o >= v) || (!earlier && o > v) {
                        is_max = false;
                        break 'n;
                    }
                }
            }
            if is_max {
                let mut kp = Keypoint::new(x as f64, y as f64, v as f32);
                kp.response = v as f32;
                out.push(kp);
            }
        }
    }
    Ok(out)
}

/// Harris response (k = 0.04, 7×7 box window, Sobel gradients) at pixel (x, y), computed
/// locally, for ranking FAST keypoints like ORB. Pixels outside the image are replicated from
/// the border. Returns 0 for points outside the image.
pub fn harris_at(img: &GrayImage, x: usize, y: usize) -> f32 {
    const R: isize = 3;
    let (w, h) = (img.width() as isize, img.height() as isize);
    if x as isize >= w || y as isize >= h {
        return 0.0;
    }
    let d = img.data();
    let (xi, yi) = (x as isize, y as isize);
    let interior = xi > R && yi > R && xi + R + 1 < w && yi + R + 1 < h;
    let px = |xx: isize, yy: isize| -> i32 {
        if interior {
            d[(yy * w + xx) as usize] as i32
        } else {
            d[(yy.clamp(0, h - 1) * w + xx.clamp(0, w - 1)) as usize] as i32
        }
    };
    let (mut a, mut b, mut c) = (0i64, 0i64, 0i64);
    for yy in yi - R..=yi + R {
        for xx in xi - R..=xi + R {
            let ix = px(xx + 1, yy - 1) - px(xx - 1, yy - 1)
                + 2 * (px(xx + 1, yy) - px(xx - 1, yy))
                + px(xx + 1, yy + 1)
                - px(xx - 1, yy + 1);
            let iy = px(xx - 1, yy + 1) - px(xx - 1, yy - 1)
                + 2 * (px(xx, yy + 1) - px(xx, yy - 1))
                + px(xx + 1, yy + 1)
                - px(xx + 1, yy - 1);
            a += (ix * ix) as i64;
            b += (ix * iy) as i64;
            c += (iy * iy) as i64;
        }
    }
    let t = StructureTensor {
        sxx: a as f64,
        sxy: b as f64,
        syy: c as f64,
    };
    t.harris(0.04) as f32
}
