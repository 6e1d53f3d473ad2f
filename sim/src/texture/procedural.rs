//! Procedural rasters: multi-scale value noise and bricks with mortar.
//!
//! Value noise: octave o has lattice spacing scale_m / 2^o and amplitude 2^−o; lattice values
//! come from a portable hash of (seed, octave, cell) and are blended with a smoothstep. The
//! baked tile spans 16 coarsest cells and every lattice is periodic over it, so the tile repeats
//! seamlessly. Bricks: rows of `brick_m` bricks, odd rows offset by half a brick, mortar lines of
//! `mortar_m` on the lower/left side of each brick, per-brick shade from a hash of (seed, row,
//! column), plus a faint per-texel grain. Each texel is 4×4 supersampled.

use super::{
    hash_words, mix64, positive, texel_count, unit_from_hash, Texture, TextureError, Wrap,
};
use rayon::prelude::*;

/// Coarsest noise cells per tile side.
const NOISE_CELLS: usize = 16;
/// Bricks per tile row and rows per tile.
const BRICK_TILE: (usize, usize) = (8, 8);

/// floor(x) for |x| < 2⁶³ without a libm call (identical to `f64::floor` there).
#[inline]
fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    i - i64::from(x < i as f64)
}

fn smooth(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// Bakes multi-scale value noise (`octaves` in 1..=8) with `texel_m` metres per texel.
pub fn value_noise(
    seed: u64,
    scale_m: f64,
    octaves: u32,
    texel_m: f64,
) -> Result<Texture, TextureError> {
    positive("scale_m", scale_m)?;
    positive("texel_m", texel_m)?;
    if !(1..=8).contains(&octaves) {
        return Err(TextureError::BadParameter {
            name: "octaves",
            value: f64::from(octaves),
        });
    }
    let tile_m = scale_m * NOISE_CELLS as f64;
    let n = texel_count(tile_m, texel_m, 0.0)?;
    let texel = tile_m / n as f64;
    let amp_sum: f64 = (0..octaves).map(|o| 0.5f64.powi(o as i32)).sum();
    let seed_h = mix64(seed ^ 0x4E01_5E00);
    let mut data = vec![0u8; n * n];
    data.par_chunks_mut(n).enumerate().for_each(|(j, row)| {
        for (i, out) in row.iter_mut().enumerate() {
            let (x, y) = ((i as f64 + 0.5) * texel, (j as f64 + 0.5) * texel);
            let mut v = 0.0;
            for o in 0..octaves {
                let cells = (NOISE_CELLS << o) as i64;
                let cell_m = tile_m / cells as f64;
                let (gx, gy) = (x / cell_m, y / cell_m);
                let (ix, iy) = (floor_i64(gx), floor_i64(gy));
                let (fx, fy) = (smooth(gx - ix as f64), smooth(gy - iy as f64));
                // Lattice value in [−1, 1] from (seed, octave, cell), cells < 2²⁴.
                let lat = |a: i64, b: i64| {
                    let key = (u64::from(o) << 56)
                        | ((a.rem_euclid(cells) as u64) << 28)
                        | b.rem_euclid(cells) as u64;
                    2.0 * unit_from_hash(mix64(seed_h ^ key)) - 1.0
                };
                let top = lat(ix, iy) + fx * (lat(ix + 1, iy) - lat(ix, iy));
                let bot = lat(ix, iy + 1) + fx * (lat(ix + 1, iy + 1) - lat(ix, iy + 1));
                v += (1.0 / f64::from(1u32 << o)) * (top + fy * (bot - top));
            }
            let g = 128.0 + 127.0 * (1.8 * v / amp_sum).clamp(-1.0, 1.0);
            *out = g.round() as u8;
        }
    });
    Ok(Texture {
        width: n,
        height: n,
        data,
        texel_m: (texel, texel),
        wrap: Wrap::Repeat,
    })
}

/// Bakes a brick wall tile of `BRICK_TILE` bricks.
pub fn bricks(
    brick_m: (f64, f64),
    mortar_m: f64,
    seed: u64,
    texel_m: f64,
) -> Result<Texture, TextureError> {
    let (bl, bh) = (
        positive("brick_m.0", brick_m.0)?,
        positive("brick_m.1", brick_m.1)?,
    );
    positive("texel_m", texel_m)?;
    if !mortar_m.is_finite() || mortar_m < 0.0 || mortar_m >= bl.min(bh) {
        return Err(TextureError::BadParameter {
            name: "mortar_m",
            value: mortar_m,
        });
    }
    let (tw_m, th_m) = (bl * BRICK_TILE.0 as f64, bh * BRICK_TILE.1 as f64);
    let h_guess = th_m / texel_m;
    let w = texel_count(tw_m, texel_m, h_guess)?;
    let h = texel_count(th_m, texel_m, 0.0)?;
    let (tu, tv) = (tw_m / w as f64, th_m / h as f64);
    let shade = |row: i64, col: i64| {
        let col = col.rem_euclid(BRICK_TILE.0 as i64);
        let row = row.rem_euclid(BRICK_TILE.1 as i64);
        70.0 + 80.0 * unit_from_hash(hash_words(&[seed, 0xB41C, row as u64, col as u64]))
    };
    let mut data = Vec::with_capacity(w * h);
    const SS: usize = 4;
    for j in 0..h {
        for i in 0..w {
            let mut acc = 0.0;
            for sj in 0..SS {
                for si in 0..SS {
                    let u = (i as f64 + (si as f64 + 0.5) / SS as f64) * tu;
                    let v = (j as f64 + (sj as f64 + 0.5) / SS as f64) * tv;
                    let row = (v / bh).floor() as i64;
                    let off = if row & 1 == 1 { 0.5 * bl } else { 0.0 };
                    let col = ((u - off) / bl).floor() as i64;
                    let lu = u - off - col as f64 * bl;
                    let lv = v - row as f64 * bh;
                    acc += if lu < mortar_m || lv > bh - mortar_m {
                        200.0
                    } else {
                        shade(row, col)
                    };
                }
            }
            let grain =
                12.0 * (unit_from_hash(hash_words(&[seed, 0x6A1, i as u64, j as u64])) - 0.5);
            let g = acc / (SS * SS) as f64 + grain;
            data.push(g.round().clamp(0.0, 255.0) as u8);
        }
    }
    Ok(Texture {
        width: w,
        height: h,
        data,
        texel_m: (tu, tv),
        wrap: Wrap::Repeat,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_seeded_seamless_and_validated() {
        let a = value_noise(7, 0.05, 3, 0.01).unwrap();
        let b = value_noise(7, 0.05, 3, 0.01).unwrap();
        let c = value_noise(8, 0.05, 3, 0.01).unwrap();
        assert_eq!(a.width, 80);
        assert_eq!(a.data, b.data);
        assert_ne!(a.data, c.data);
        // Seamless: the wrap-around difference is like an interior neighbour difference.
        let n = a.width;
        let diff = |x0: usize, x1: usize| -> f64 {
            (0..n)
                .map(|j| (f64::from(a.data[j * n + x0]) - f64::from(a.data[j * n + x1])).abs())
                .sum::<f64>()
                / n as f64
        };
        assert!(diff(n - 1, 0) < 3.0 * diff(n / 2, n / 2 + 1) + 1.0);
        let (mn, mx) = (a.data.iter().min().unwrap(), a.data.iter().max().unwrap());
        assert!(mx - mn > 100, "contrast {mn}..{mx}");
        assert!(value_noise(7, 0.05, 0, 0.01).is_err());
        assert!(value_noise(7, -1.0, 2, 0.01).is_err());
        assert!(matches!(
            value_noise(7, 10.0, 2, 0.001),
            Err(TextureError::TooLarge { .. })
        ));
    }

    #[test]
    fn bricks_have_mortar_lines() {
        let t = bricks((0.2, 0.1), 0.02, 3, 0.005).unwrap();
        assert_eq!((t.width, t.height), (320, 160));
        // Column 1 (u ≈ 0.0075 m) of row 0 lies in the mortar.
        assert!(t.data[1] > 185);
        // Brick interior (u = 0.1, v = 0.04) is darker.
        assert!(t.data[8 * t.width + 20] < 165);
        assert!(bricks((0.2, 0.1), 0.2, 3, 0.005).is_err());
    }
}
