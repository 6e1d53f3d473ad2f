//! Baked grayscale raster textures with bilinear sampling and a box-filtered mip chain.
//!
//! Texel (i, j) covers u ∈ [i·tu, (i+1)·tu), v ∈ [j·tv, (j+1)·tv) metres; its value sits at the
//! texel centre, bilinear interpolation in between. Level l+1 halves the resolution by 2×2
//! averaging; a sample picks the level whose texel matches its footprint.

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
        for j in 0..h {
            for i in 0..w {
                let mut acc = 0u32;
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let x = self.index((2 * i + di) as i64, self.width);
                    let y = self.index((2 * j + dj) as i64, self.height);
                    acc += u32::from(self.data[y * self.width + x]);
                }
                data.push(((acc + 2) / 4) as u8);
            }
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

/// A texture with its mip chain.
#[derive(Debug, Clone)]
pub struct MipTexture {
    /// Level 0 is the full-resolution texture.
    pub levels: Vec<Texture>,
    inv_texel0: f32,
}

impl MipTexture {
    /// Builds the mip chain of `base` (down to 1 texel or 12 levels).
    pub fn new(base: Texture) -> MipTexture {
        let inv_texel0 = (1.0 / base.texel_m.0.min(base.texel_m.1)) as f32;
        let mut levels = vec![base];
        while levels.len() < 12 {
            let last = &levels[levels.len() - 1];
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = last.downsample();
            levels.push(next);
        }
        MipTexture { levels, inv_texel0 }
    }

    /// Bilinear sample from the level matching a footprint of `footprint_m` metres.
    #[inline]
    pub fn sample(&self, u_m: f32, v_m: f32, footprint_m: f32) -> f32 {
        let ratio = footprint_m * self.inv_texel0;
        let level = if ratio >= 2.0 && ratio.is_finite() {
            // floor(log2(ratio)) from the float exponent.
            (((ratio.to_bits() >> 23) & 0xff) as usize).saturating_sub(127)
        } else {
            0
        };
        self.levels[level.min(self.levels.len() - 1)].sample_bilinear(u_m, v_m)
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
        let m = MipTexture::new(t);
        assert_eq!(m.levels.len(), 2);
        assert!((m.sample(0.33, 0.0, 0.5) - 50.0).abs() < 1.0);
    }
}
