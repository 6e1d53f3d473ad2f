//! Running integrals of the reference image along rows and columns: the exact integral of the
//! bilinear image along axis-parallel lines, and the mean along a segment from them.

/// Most row pieces of a segment integrated eight pixels at a time.
pub(super) const MAX_PIECES: usize = 8;

/// Running integrals of the reference's piecewise-linear rows and columns: for row j,
/// `row_run[j·W + i]` = ∫₀ⁱ g(u, j) du with g linear between pixel centres (trapezoids);
/// likewise `col_run[i·H + j]` = ∫₀ʲ g(i, v) dv; `val` holds g row-major as f32. The integral of
/// the bilinear image along an axis-parallel line is then two look-ups per bounding row or
/// column.
pub(super) struct Integrals {
    pub(super) row_run: Vec<f32>,
    /// Built on first use: most frames (a turn, straight driving) integrate along rows only.
    pub(super) col_run: std::sync::OnceLock<Vec<f32>>,
    pub(super) val: Vec<f32>,
    pub(super) w: usize,
    pub(super) h: usize,
}

impl Integrals {
    #[inline(never)]
    pub(super) fn new(gray: &[u8], w: usize, h: usize) -> Self {
        let val: Vec<f32> = gray.iter().map(|&g| f32::from(g)).collect();
        let mut row_run = vec![0f32; w * h];
        for j in 0..h {
            let g = &val[j * w..(j + 1) * w];
            let r = &mut row_run[j * w..(j + 1) * w];
            for i in 1..w {
                r[i] = r[i - 1] + 0.5 * (g[i - 1] + g[i]);
            }
        }
        Integrals {
            row_run,
            col_run: std::sync::OnceLock::new(),
            val,
            w,
            h,
        }
    }

    /// The column integrals, built on first use.
    fn col_run(&self) -> &[f32] {
        self.col_run.get_or_init(|| {
            let (w, h) = (self.w, self.h);
            let mut col_run = vec![0f32; w * h];
            for i in 0..w {
                let c = &mut col_run[i * h..(i + 1) * h];
                for j in 1..h {
                    c[j] = c[j - 1] + 0.5 * (self.val[(j - 1) * w + i] + self.val[j * w + i]);
                }
            }
            col_run
        })
    }

    /// The cell and fraction of coordinate `u` on a line of `n` ≥ 2 samples.
    #[inline(always)]
    pub(super) fn cell(u: f32, n: usize) -> (usize, f32) {
        let u = u.clamp(0.0, (n - 1) as f32);
        // Truncation is the floor of the clamped, non-negative u (NaN casts to 0).
        let i = (u as usize).min(n - 2);
        (i, u - i as f32)
    }

    /// ∫₀ᵘ at `u = i + a` of the line whose running integral at sample k is `run[k]` and whose
    /// value is `val[base + k·step]`.
    #[inline(always)]
    pub(super) fn running(
        &self,
        run: &[f32],
        base: usize,
        step: usize,
        (i, a): (usize, f32),
    ) -> f32 {
        let (g0, g1) = (self.val[base + i * step], self.val[base + (i + 1) * step]);
        run[i] + a * g0 + 0.5 * a * a * (g1 - g0)
    }

    /// ∫ from u0 to u1 of the bilinear image along the row line v.
    #[inline(always)]
    pub(super) fn along_row(&self, u0: f32, u1: f32, v: f32) -> f32 {
        let (j, b) = Self::cell(v, self.h);
        let (c0, c1) = (Self::cell(u0, self.w), Self::cell(u1, self.w));
        let w = self.w;
        let (ra, rb) = (
            &self.row_run[j * w..(j + 1) * w],
            &self.row_run[(j + 1) * w..],
        );
        let top = self.running(ra, j * w, 1, c1) - self.running(ra, j * w, 1, c0);
        let bottom = self.running(rb, (j + 1) * w, 1, c1) - self.running(rb, (j + 1) * w, 1, c0);
        (1.0 - b) * top + b * bottom
    }

    /// ∫ from v0 to v1 of the bilinear image along the column line u.
    #[inline(always)]
    pub(super) fn along_col(&self, v0: f32, v1: f32, u: f32) -> f32 {
        let (i, a) = Self::cell(u, self.w);
        let (c0, c1) = (Self::cell(v0, self.h), Self::cell(v1, self.h));
        let (h, w) = (self.h, self.w);
        let cols = self.col_run();
        let (ca, cb) = (&cols[i * h..(i + 1) * h], &cols[(i + 1) * h..]);
        let left = self.running(ca, i, w, c1) - self.running(ca, i, w, c0);
        let right = self.running(cb, i + 1, w, c1) - self.running(cb, i + 1, w, c0);
        (1.0 - a) * left + a * right
    }

    /// Mean of the bilinear image along the path start → middle → end, each half traversed at
    /// constant speed in half the time.
    #[inline(always)]
    pub(super) fn mean_along_path(
        &self,
        p0: (f32, f32, f32),
        pm: (f32, f32, f32),
        p1: (f32, f32, f32),
    ) -> f32 {
        0.5 * (self.mean_along(p0.0, p0.1, pm.0, pm.1) + self.mean_along(pm.0, pm.1, p1.0, p1.1))
    }

    /// Whether [`Self::mean_along`] integrates the segment along rows in at most
    /// [`MAX_PIECES`] pieces (the case [`Reference::mean_x8`] evaluates).
    #[inline(always)]
    pub(super) fn is_row_segment(u0: f32, v0: f32, u1: f32, v1: f32) -> bool {
        let (du, dv) = ((u1 - u0).abs(), (v1 - v0).abs());
        du >= dv && du >= 1e-3 && dv <= 0.5 * MAX_PIECES as f32
    }

    /// Mean of the bilinear image along the segment (u0, v0)–(u1, v1), traversed at constant
    /// speed: integrated along its dominant axis in pieces that each span at most ½ px of the
    /// other axis, every piece taken at its middle line.
    #[inline(always)]
    pub(super) fn mean_along(&self, u0: f32, v0: f32, u1: f32, v1: f32) -> f32 {
        let (du, dv) = (u1 - u0, v1 - v0);
        let (major, minor) = (du.abs().max(dv.abs()), du.abs().min(dv.abs()));
        if major < 1e-3 {
            return self.along_row(u0 - 5e-4, u0 + 5e-4, v0) / 1e-3;
        }
        let n = ((minor / 0.5).ceil() as usize).clamp(1, 64);
        let mut sum = 0f32;
        let inv_n = 1.0 / n as f32;
        for p in 0..n {
            let (f0, f1) = (p as f32 * inv_n, (p + 1) as f32 * inv_n);
            let fm = 0.5 * (f0 + f1);
            sum += if du.abs() >= dv.abs() {
                self.along_row(u0 + f0 * du, u0 + f1 * du, v0 + fm * dv)
            } else {
                self.along_col(v0 + f0 * dv, v0 + f1 * dv, u0 + fm * du)
            };
        }
        sum / if du.abs() >= dv.abs() { du } else { dv }
    }
}
