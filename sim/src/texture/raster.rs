//! Baked grayscale raster textures with bilinear sampling and a box-filtered mip chain.
//!
//! Texel (i, j) covers u ∈ [i·tu, (i+1)·tu), v ∈ [j·tv, (j+1)·tv) metres; its value sits at the
//! texel centre, bilinear interpolation in between. Level l+1 halves the resolution by 2×2
//! averaging; a sample picks the level whose texel best matches its footprint (nearest in log2).

/// Behaviour outside the texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    /// Tile the texture periodically.
    Repeat,
    /// Extend the border texels.
    Clamp,
}

/// A grayscale raster texture.
#[derive(Debug, Clone)]
pub struct Texture {
    /// Width, texels.
    pub width: usize,
    /// Height, texels.
    pub height: usize,
    /// Row-major gray levels, `width·height` bytes.
    pub data: Vec<u8>,
    /// Metres per texel along u and v.
    pub texel_m: (f64, f64),
    /// Wrap mode.
    pub wrap: Wrap,
}

impl Texture {
    #[inline]
    fn index(&self, i: i64, n: usize) -> usize {
        match self.wrap {
            Wrap::Repeat => i.rem_euclid(n as i64) as usize,
            Wrap::Clamp => i.clamp(0, n as i64 - 1) as usize,
        }
    }

    /// Bilinear sample at metric coordinates (u_m, v_m), gray levels.
    #[inline]
    pub fn sample_bilinear(&self, u_m: f32, v_m: f32) -> f32 {
        let x = u_m / self.texel_m.0 as f32 - 0.5;
        let y = v_m / self.texel_m.1 as f32 - 0.5;
        let (xf, yf) = (x.floor(), y.floor());
        let (ax, ay) = (x - xf, y - yf);
        let (xi, yi) = (xf as i64, yf as i64);
        let x0 = self.index(xi, self.width);
        let x1 = self.index(xi + 1, self.width);
        let y0 = self.index(yi, self.height) * self.width;
        let y1 = self.index(yi + 1, self.height) * self.width;
        let d = &self.data;
        let g = |k: usize| f32::from(d[k]);
        let top = g(y0 + x0) + ax * (g(y0 + x1) - g(y0 + x0));
        let bot = g(y1 + x0) + ax * (g(y1 + x1) - g(y1 + x0));
        top + ay * (bot - top)
    }

    /// Half-resolution version (2×2 box filter), keeping the metric size of the whole texture.
    fn downsample(&self) -> Texture {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut data = Vec::with_capacity(w * h);
        // Wrapped source columns/rows, computed once (no modulo per texel).
        let cols: Vec<[usize; 2]> = (0..w)
            .map(|i| [0, 1].map(|d| self.index((2 * i + d) as i64, self.width)))
            .collect();
        for j in 0..h {
            let [r0, r1] = [0, 1].map(|d| self.index((2 * j + d) as i64, self.height) * self.width);
            let (a, b) = (
                &self.data[r0..r0 + self.width],
                &self.data[r1..r1 + self.width],
            );
            data.extend(cols.iter().map(|&[x0, x1]| {
                let acc = u32::from(a[x0]) + u32::from(a[x1]) + u32::from(b[x0]) + u32::from(b[x1]);
                ((acc + 2) / 4) as u8
            }));
        }
        Texture {
            width: w,
            height: h,
            data,
            texel_m: (
                self.texel_m.0 * self.width as f64 / w as f64,
                self.texel_m.1 * self.height as f64 / h as f64,
            ),
            wrap: self.wrap,
        }
    }
}

/// Floor of `x` as i32 without a libm call (valid for |x| < 2³¹).
#[inline]
pub(crate) fn ffloor(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from(x < i as f32)
}

/// floor(q) for |q| < 2²² without an integer round trip: q + 1.5·2²³ rounds q to the nearest
/// integer exactly (unit ulp there), and the comparison corrects round-up. Outside that range
/// the result is some finite or non-finite value that callers clamp.
#[inline(always)]
fn floor_f32(q: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0;
    let r = (q + MAGIC) - MAGIC;
    r - if r > q { 1.0 } else { 0.0 }
}

/// [`Level::axis`] of a repeating texture.
#[inline(always)]
pub(super) fn axis_repeat(x: f32, n: i32, nf: f32, inv_nf: f32) -> (usize, u32) {
    let xw = x - nf * floor_f32(x * inv_nf); // [0, n] up to rounding
                                             // Texel centres at half-integers: i = floor(xw − ½) ∈ [−1, n − 1] (+ rounding).
    let fixed = (xw * 256.0) as i32 + 128;
    // Unsigned min also maps garbage (NaN, huge) into the padded range.
    (
        ((fixed >> 8) as u32).min(n as u32) as usize,
        (fixed & 255) as u32,
    )
}

/// [`Level::axis`] of a clamped texture.
#[inline(always)]
pub(super) fn axis_clamp(x: f32, nf: f32) -> (usize, u32) {
    let fixed = ((x - 0.5).clamp(0.0, nf - 1.0) * 256.0) as i32 + 256;
    ((fixed >> 8) as usize, (fixed & 255) as u32)
}

/// One mip level with the constants of the fast sampler. The texels are stored padded with one
/// column/row before and two after (the wrapped or clamped neighbours), so the bilinear pair of
/// texel index i ∈ [−1, n] is (i, i + 1) at padded index i + 1, without wrap tests.
#[derive(Debug, Clone)]
pub(super) struct Level {
    pub(super) tex: Texture,
    pub(super) padded: Vec<u8>,
    pub(super) stride: usize,
    pub(super) inv_tu: f32,
    pub(super) inv_tv: f32,
    pub(super) w: i32,
    pub(super) h: i32,
    pub(super) wf: f32,
    pub(super) hf: f32,
    pub(super) inv_wf: f32,
    pub(super) inv_hf: f32,
}

impl Level {
    fn new(tex: Texture) -> Level {
        let (w, h) = (tex.width as i32, tex.height as i32);
        let stride = tex.width + 3;
        let mut padded = Vec::with_capacity(stride * (tex.height + 3));
        let cols: Vec<usize> = (-1..=tex.width as i64 + 1)
            .map(|i| tex.index(i, tex.width))
            .collect();
        for j in -1..=tex.height as i64 + 1 {
            let row = &tex.data[tex.index(j, tex.height) * tex.width..][..tex.width];
            padded.extend(cols.iter().map(|&c| row[c]));
        }
        Level {
            inv_tu: (1.0 / tex.texel_m.0) as f32,
            inv_tv: (1.0 / tex.texel_m.1) as f32,
            w,
            h,
            wf: w as f32,
            hf: h as f32,
            inv_wf: 1.0 / w as f32,
            inv_hf: 1.0 / h as f32,
            padded,
            stride,
            tex,
        }
    }

    /// Padded index of the first texel of the bilinear pair (texel i at i + 1) and the 8-bit
    /// fixed-point fraction along one axis at texel coordinate x.
    #[inline(always)]
    pub(super) fn axis(&self, x: f32, n: i32, nf: f32, inv_nf: f32) -> (usize, u32) {
        match self.tex.wrap {
            Wrap::Repeat => axis_repeat(x, n, nf, inv_nf),
            Wrap::Clamp => axis_clamp(x, nf),
        }
    }

    /// Fixed-point bilinear sample (8-bit fractions) at metric (u_m, v_m).
    #[inline(always)]
    pub(super) fn sample(&self, u_m: f32, v_m: f32) -> f32 {
        let (x0, ax) = self.axis(u_m * self.inv_tu, self.w, self.wf, self.inv_wf);
        let (y0, ay) = self.axis(v_m * self.inv_tv, self.h, self.hf, self.inv_hf);
        let k = y0 * self.stride + x0;
        let d = &self.padded[k..k + self.stride + 2];
        debug_assert!(x0 <= self.w as usize && y0 <= self.h as usize);
        let g = |k: usize| u32::from(d[k]);
        let top = g(0) * (256 - ax) + g(1) * ax;
        let bot = g(self.stride) * (256 - ax) + g(self.stride + 1) * ax;
        (top * (256 - ay) + bot * ay) as f32 * (1.0 / 65536.0)
    }
}

/// A texture with its mip chain.
#[derive(Debug, Clone)]
pub struct MipTexture {
    pub(super) levels: Vec<Level>,
    /// √2 / (finest texel size): footprint → texel ratio, rounded in log2 by the √2.
    sqrt2_inv_texel0: f32,
}

impl MipTexture {
    /// Builds the mip chain of `base` (down to 1 texel or 12 levels).
    pub fn new(base: Texture) -> MipTexture {
        let sqrt2_inv_texel0 =
            (std::f64::consts::SQRT_2 / base.texel_m.0.min(base.texel_m.1)) as f32;
        let mut levels = vec![base];
        while levels.len() < 12 {
            let last = &levels[levels.len() - 1];
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = last.downsample();
            levels.push(next);
        }
        MipTexture {
            levels: levels.into_iter().map(Level::new).collect(),
            sqrt2_inv_texel0,
        }
    }

    /// The mip levels, full resolution first.
    pub fn level(&self, l: usize) -> Option<&Texture> {
        self.levels.get(l).map(|l| &l.tex)
    }

    /// Number of mip levels.
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// Index of the mip level matching a footprint of `footprint_m` metres.
    #[inline(always)]
    pub(super) fn level_of(&self, footprint_m: f32) -> usize {
        // Level ≈ round(log2(footprint / texel)): floor(log2(√2·ratio)) from the float exponent.
        let ratio = footprint_m * self.sqrt2_inv_texel0;
        // +∞ gives exponent 128, clamped to the coarsest level below; NaN gives level 0.
        let level = if ratio >= 2.0 {
            (((ratio.to_bits() >> 23) & 0xff) as usize).saturating_sub(127)
        } else {
            0
        };
        level.min(self.levels.len() - 1)
    }

    /// Bilinear sample from the level matching a footprint of `footprint_m` metres.
    #[inline(always)]
    pub fn sample(&self, u_m: f32, v_m: f32, footprint_m: f32) -> f32 {
        self.levels[self.level_of(footprint_m)].sample(u_m, v_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_interpolates_and_wraps() {
        let t = Texture {
            width: 2,
            height: 1,
            data: vec![0, 100],
            texel_m: (0.1, 0.1),
            wrap: Wrap::Repeat,
        };
        assert!((t.sample_bilinear(0.05, 0.05) - 0.0).abs() < 1e-4);
        assert!((t.sample_bilinear(0.15, 0.05) - 100.0).abs() < 1e-4);
        assert!((t.sample_bilinear(0.10, 0.05) - 50.0).abs() < 1e-3);
        // Between texel 1 and texel 0 of the next period.
        assert!((t.sample_bilinear(0.20, 0.05) - 50.0).abs() < 1e-3);
        assert!((t.sample_bilinear(-0.05, 0.05) - 100.0).abs() < 1e-3);
        let m = MipTexture::new(t.clone());
        assert_eq!(m.levels(), 2);
        assert!((m.sample(0.33, 0.0, 0.5) - 50.0).abs() < 1.0);
        // The fixed-point sampler agrees with the float reference to its 8-bit fraction
        // (a 100-level step quantised in 1/256 texel: ≤ 0.4 gray).
        for k in 0..200 {
            let (u, v) = (-1.0 + 0.0137 * k as f32, 0.3 - 0.011 * k as f32);
            assert!(
                (m.sample(u, v, 0.0) - t.sample_bilinear(u, v)).abs() < 0.4,
                "{u} {v}"
            );
        }
        let c = Texture {
            wrap: Wrap::Clamp,
            ..t
        };
        let mc = MipTexture::new(c.clone());
        for k in 0..200 {
            let u = -0.2 + 0.003 * k as f32;
            assert!((mc.sample(u, 0.05, 0.0) - c.sample_bilinear(u, 0.05)).abs() < 0.4);
        }
        assert!(ffloor(-0.5) == -1 && ffloor(-1.0) == -1 && ffloor(2.7) == 2);
        for k in -3000..3000 {
            let q = k as f32 * 0.37 + 0.001 * (k % 7) as f32;
            assert_eq!(floor_f32(q), q.floor(), "{q}");
        }
        assert_eq!(floor_f32(-0.0), 0.0);
        assert_eq!(floor_f32(5.0), 5.0);
        assert_eq!(floor_f32(-5.0), -5.0);
    }
}
