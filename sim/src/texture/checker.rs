//! Analytic checkerboard with an exact box filter.
//!
//! In square units X = u/s, Y = v/s the board is the square wave S(X)·S(Y) with S(X) = +1 on even
//! floor(X) (dark square at the origin). A box filter of width W over the separable product is the
//! product of the 1-D box-filtered waves, and the running integral of S is a triangle wave, so the
//! filtered value is exact: F(X) = (I(X + W/2) − I(X − W/2)) / W. With a margin the board covers
//! `n_u × n_v` whole squares starting at (margin, margin) on a light background; the board
//! indicator is filtered the same way.

use super::raster::ffloor;
use super::{positive, TextureError};

/// A baked checkerboard description.
#[derive(Debug, Clone)]
pub struct Checker {
    inv_square: f32,
    dark: f32,
    light: f32,
    /// Board origin in square units (margin / square).
    origin: f32,
    /// Number of squares along u and v (`f32::INFINITY` without margin).
    n: (f32, f32),
}

/// Running integral of the square wave S from 0 to x (a triangle wave of period 2).
#[inline]
fn tri(x: f32) -> f32 {
    let f = x - 2.0 * ffloor(x * 0.5) as f32;
    if f < 1.0 {
        f
    } else {
        2.0 - f
    }
}

impl Checker {
    /// Checker of `square_m` squares; `margin_m` > 0 bounds the board inside a surface of
    /// `extent_m` (whole squares only, starting at (margin, margin)).
    pub fn new(
        square_m: f64,
        dark: u8,
        light: u8,
        margin_m: f64,
        extent_m: (f64, f64),
    ) -> Result<Checker, TextureError> {
        positive("square_m", square_m)?;
        if !margin_m.is_finite() || margin_m < 0.0 {
            return Err(TextureError::BadParameter {
                name: "margin_m",
                value: margin_m,
            });
        }
        let count = |extent: f64| {
            if margin_m > 0.0 && extent.is_finite() {
                ((extent - 2.0 * margin_m) / square_m + 1e-6)
                    .floor()
                    .max(0.0) as f32
            } else {
                f32::INFINITY
            }
        };
        Ok(Checker {
            inv_square: (1.0 / square_m) as f32,
            dark: f32::from(dark),
            light: f32::from(light),
            origin: (margin_m / square_m) as f32,
            n: (count(extent_m.0), count(extent_m.1)),
        })
    }

    /// Filtered (board indicator, board·S) along one axis, at X (square units) with width w.
    #[inline]
    fn axis(x: f32, w: f32, n: f32) -> (f32, f32) {
        let bounded = n.is_finite();
        if w < 1e-4 {
            let inside = !bounded || (x >= 0.0 && x < n);
            let s = if ffloor(x) & 1 == 0 { 1.0 } else { -1.0 };
            return if inside { (1.0, s) } else { (0.0, 0.0) };
        }
        let (a, b) = (x - 0.5 * w, x + 0.5 * w);
        if bounded {
            let (ca, cb) = (a.clamp(0.0, n), b.clamp(0.0, n));
            ((cb - ca) / w, (tri(cb) - tri(ca)) / w)
        } else {
            (1.0, (tri(b) - tri(a)) / w)
        }
    }

    /// Gray level at (u_m, v_m) averaged over a square footprint of side `footprint_m`.
    #[inline]
    pub fn sample(&self, u_m: f32, v_m: f32, footprint_m: f32) -> f32 {
        let w = footprint_m * self.inv_square;
        let (bu, su) = Self::axis(u_m * self.inv_square - self.origin, w, self.n.0);
        let (bv, sv) = Self::axis(v_m * self.inv_square - self.origin, w, self.n.1);
        // Dark fraction inside the board: (1 + S_u S_v)/2, weighted by board coverage.
        let dark_frac = 0.5 * (bu * bv + su * sv);
        self.light + (self.dark - self.light) * dark_frac
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_samples_and_filter_average() {
        let c = Checker::new(0.1, 0, 200, 0.0, (1.0, 1.0)).unwrap();
        assert_eq!(c.sample(0.05, 0.05, 0.0), 0.0);
        assert_eq!(c.sample(0.15, 0.05, 0.0), 200.0);
        assert_eq!(c.sample(0.15, 0.15, 0.0), 0.0);
        // A footprint straddling one vertical edge symmetrically gives the mean.
        assert!((c.sample(0.1, 0.05, 0.02) - 100.0).abs() < 1e-3);
        // Numerically integrate the box and compare with the analytic filter.
        let (u, v, w) = (0.237f32, 0.193f32, 0.031f32);
        let n = 400;
        let mut acc = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let uu = u - w / 2.0 + (i as f32 + 0.5) * w / n as f32;
                let vv = v - w / 2.0 + (j as f32 + 0.5) * w / n as f32;
                acc += f64::from(c.sample(uu, vv, 0.0));
            }
        }
        let mean = acc / (n * n) as f64;
        assert!((mean - f64::from(c.sample(u, v, w))).abs() < 0.5);
    }

    #[test]
    fn margin_is_light_and_board_counts_whole_squares() {
        let c = Checker::new(0.1, 10, 250, 0.05, (0.43, 0.33)).unwrap();
        assert_eq!(c.n, (3.0, 2.0));
        assert_eq!(c.sample(0.02, 0.2, 0.0), 250.0);
        assert_eq!(c.sample(0.07, 0.07, 0.0), 10.0);
        assert_eq!(c.sample(0.37, 0.07, 0.0), 250.0); // beyond the 3rd column
        assert!(Checker::new(0.0, 0, 255, 0.0, (1.0, 1.0)).is_err());
        assert!(Checker::new(0.1, 0, 255, -1.0, (1.0, 1.0)).is_err());
    }
}
