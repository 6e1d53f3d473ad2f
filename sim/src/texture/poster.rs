//! "Posters": random filled shapes drawn with tiny-skia, imitating the printed images on the
//! boards of the thesis's test environment (§5.6, Figure 27) — high-contrast, corner-rich.
//!
//! Shapes (circles, rotated rectangles, triangles) with random gray levels are drawn
//! anti-aliased in order onto a random mid-gray background. Each shape is drawn at its position
//! and shifted by ±one tile so the tile repeats seamlessly. Layout from ChaCha8 seeded by `seed`.

use super::{positive, texel_count, Texture, TextureError, Wrap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Transform};

fn unit(rng: &mut ChaCha8Rng) -> f32 {
    ((rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)) as f32
}

/// Bakes a poster tile of `tile_m` metres at `texel_m` metres per texel.
pub fn poster(
    seed: u64,
    shapes: u32,
    texel_m: f64,
    tile_m: (f64, f64),
) -> Result<Texture, TextureError> {
    draw(seed, shapes, texel_m, tile_m, true)
}

/// [`poster`], optionally drawing every shifted copy (`cull` = false, the reference).
fn draw(
    seed: u64,
    shapes: u32,
    texel_m: f64,
    tile_m: (f64, f64),
    cull: bool,
) -> Result<Texture, TextureError> {
    positive("texel_m", texel_m)?;
    positive("tile_m.0", tile_m.0)?;
    positive("tile_m.1", tile_m.1)?;
    let w = texel_count(tile_m.0, texel_m, tile_m.1 / texel_m)?;
    let h = texel_count(tile_m.1, texel_m, 0.0)?;
    let mut pix = Pixmap::new(w as u32, h as u32)
        .ok_or_else(|| TextureError::Draw(format!("cannot allocate {w}x{h} pixmap")))?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5057_4552);
    let bg = (60.0 + 120.0 * unit(&mut rng)) as u8;
    pix.fill(Color::from_rgba8(bg, bg, bg, 255));
    let (wf, hf) = (w as f32, h as f32);
    let side = wf.min(hf);
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    for _ in 0..shapes {
        let kind = rng.next_u64() % 3;
        let (cx, cy) = (unit(&mut rng) * wf, unit(&mut rng) * hf);
        let size = side * (0.03 + 0.22 * unit(&mut rng) * unit(&mut rng).sqrt());
        let angle = unit(&mut rng) * 360.0;
        let aspect = 0.4 + 1.2 * unit(&mut rng);
        let g = (255.0 * unit(&mut rng)) as u8;
        paint.set_color_rgba8(g, g, g, 255);
        let mut pb = PathBuilder::new();
        match kind {
            0 => pb.push_circle(0.0, 0.0, size * 0.5),
            1 => {
                let (hw, hh) = (size * 0.5, size * 0.5 * aspect);
                pb.move_to(-hw, -hh);
                pb.line_to(hw, -hh);
                pb.line_to(hw, hh);
                pb.line_to(-hw, hh);
                pb.close();
            }
            _ => {
                for k in 0..3 {
                    let a = (k as f32 * 120.0 + 40.0 * unit(&mut rng)).to_radians();
                    let r = size * (0.4 + 0.3 * unit(&mut rng));
                    if k == 0 {
                        pb.move_to(r * a.cos(), r * a.sin());
                    } else {
                        pb.line_to(r * a.cos(), r * a.sin());
                    }
                }
                pb.close();
            }
        }
        let Some(path) = pb.finish() else { continue };
        // Radius bound of every shape about its centre (rectangle half-diagonal ≤ 0.95·size,
        // triangle ≤ 0.7·size) plus an anti-aliasing margin: copies entirely outside the tile
        // draw nothing and are skipped.
        let reach = 0.95 * size + 2.0;
        let visible = |c: f32, n: f32| c + reach >= 0.0 && c - reach <= n;
        for dy in [-hf, 0.0, hf] {
            for dx in [-wf, 0.0, wf] {
                if cull && (!visible(cx + dx, wf) || !visible(cy + dy, hf)) {
                    continue;
                }
                let ts = Transform::from_rotate(angle).post_translate(cx + dx, cy + dy);
                pix.fill_path(&path, &paint, FillRule::Winding, ts, None);
            }
        }
    }
    // Opaque gray shapes on an opaque background: R = G = B = gray.
    let data = pix.data().chunks_exact(4).map(|p| p[0]).collect();
    Ok(Texture {
        width: w,
        height: h,
        data,
        texel_m: (tile_m.0 / w as f64, tile_m.1 / h as f64),
        wrap: Wrap::Repeat,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poster_is_seeded_and_varied() {
        let a = poster(1, 40, 0.002, (0.6, 0.45)).unwrap();
        let b = poster(1, 40, 0.002, (0.6, 0.45)).unwrap();
        let c = poster(2, 40, 0.002, (0.6, 0.45)).unwrap();
        assert_eq!((a.width, a.height), (300, 225));
        assert_eq!(a.data, b.data);
        assert_ne!(a.data, c.data);
        // Skipping the copies outside the tile changes no texel.
        assert_eq!(a.data, draw(1, 40, 0.002, (0.6, 0.45), false).unwrap().data);
        let big = poster(5, 300, 0.003, (0.5, 0.3)).unwrap();
        assert_eq!(
            big.data,
            draw(5, 300, 0.003, (0.5, 0.3), false).unwrap().data
        );
        let mut hist = [0usize; 8];
        for &g in &a.data {
            hist[usize::from(g / 32)] += 1;
        }
        assert!(hist.iter().filter(|&&n| n > 500).count() >= 4, "{hist:?}");
        assert!(poster(1, 4, 0.0, (0.6, 0.45)).is_err());
        assert!(poster(1, 4, 0.01, (0.6, -0.45)).is_err());
    }
}
