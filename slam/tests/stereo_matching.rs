//! Block matching on synthetic rectified stereo pairs rendered by exact ray casting of textured
//! planes (fronto-parallel at 2 m and 3 m, slanted 30° spanning ≈1.5–2.9 m), checked against the
//! true disparity and depth; SAD, MAD, MSE; diamond vs exhaustive; bad input.

use nalgebra::{Matrix3, Vector3};
use slam::stereo::{
    disparity_to_depth, match_blocks, point_cloud, BlockMatchConfig, Cost, Disparity, Search,
};
use slam::{GrayImage, SlamError};

const W: usize = 320;
const H: usize = 240;
const F: f64 = 300.0;
const CX: f64 = 159.5;
const CY: f64 = 119.5;
const B: f64 = 0.2;

/// Lattice value in [0, 1) from a hash of (i, j, seed) (SplitMix64 finaliser).
fn lattice(i: i64, j: i64, seed: u64) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ seed.wrapping_mul(0x1656_67B1_9E37_79F9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Smooth value noise (smoothstep interpolation), three octaves with cells 6, 3 and 1.5 cm.
fn texture(s: f64, t: f64) -> f64 {
    let mut v = 0.0;
    for (k, (cell, amp)) in [(0.06, 0.5), (0.03, 0.3), (0.015, 0.2)].iter().enumerate() {
        let (x, y) = (s / cell, t / cell);
        let (i, j) = (x.floor(), y.floor());
        let (fx, fy) = (x - i, y - j);
        let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
        let (i, j) = (i as i64, j as i64);
        let seed = 17 + k as u64;
        let a = lattice(i, j, seed);
        let b = lattice(i + 1, j, seed);
        let c = lattice(i, j + 1, seed);
        let d = lattice(i + 1, j + 1, seed);
        v += amp * ((a * (1.0 - sx) + b * sx) * (1.0 - sy) + (c * (1.0 - sx) + d * sx) * sy);
    }
    v
}

/// A textured plane n·P = h (left camera frame) with texture axes e1, e2, optionally bounded to
/// a rectangle [s0, s1] × [t0, t1] in texture coordinates.
struct Plane {
    n: Vector3<f64>,
    h: f64,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    bounds: Option<[f64; 4]>,
}

impl Plane {
    fn fronto(z: f64) -> Plane {
        Plane {
            n: Vector3::z(),
            h: z,
            e1: Vector3::x(),
            e2: Vector3::y(),
            bounds: None,
        }
    }

    /// Plane through (0, 0, z0) turned by `deg` about the vertical (camera y) axis.
    fn slanted(z0: f64, deg: f64) -> Plane {
        let a = deg.to_radians();
        let n = Vector3::new(-a.sin(), 0.0, a.cos());
        let e1 = Vector3::new(a.cos(), 0.0, a.sin());
        Plane {
            n,
            h: z0 * a.cos(),
            e1,
            e2: Vector3::y(),
            bounds: None,
        }
    }

    /// Distance along `dir` from `c` to the plane (inside its bounds), if in front.
    fn intersect(&self, c: &Vector3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        let lambda = (self.h - self.n.dot(c)) / self.n.dot(dir);
        if lambda.is_nan() || lambda <= 0.0 {
            return None;
        }
        let p = c + dir * lambda;
        match self.bounds {
            Some([s0, s1, t0, t1]) => {
                let (s, t) = (p.dot(&self.e1), p.dot(&self.e2));
                (s >= s0 && s <= s1 && t >= t0 && t <= t1).then_some(lambda)
            }
            None => Some(lambda),
        }
    }
}

/// Planes ray-cast by cameras aligned with the left one (nearest hit wins).
struct Scene(Vec<Plane>);

impl Scene {
    /// Nearest hit of the ray from camera centre `c` through pixel (u, v): (point, plane index).
    fn hit(&self, c: &Vector3<f64>, u: f64, v: f64) -> Option<(Vector3<f64>, usize)> {
        let dir = Vector3::new((u - CX) / F, (v - CY) / F, 1.0);
        let mut best: Option<(f64, usize)> = None;
        for (k, pl) in self.0.iter().enumerate() {
            if let Some(l) = pl.intersect(c, &dir) {
                if best.is_none_or(|(b, _)| l < b) {
                    best = Some((l, k));
                }
            }
        }
        best.map(|(l, k)| (c + dir * l, k))
    }

    /// Renders the camera at centre `c` (3×3 supersampling of the pixel area).
    fn render(&self, c: &Vector3<f64>, dv: f64) -> GrayImage {
        GrayImage::from_fn(W, H, |x, y| {
            let mut acc = 0.0;
            for sy in 0..3 {
                for sx in 0..3 {
                    let u = x as f64 + (sx as f64 - 1.0) / 3.0;
                    let v = y as f64 + (sy as f64 - 1.0) / 3.0 - dv;
                    if let Some((p, k)) = self.hit(c, u, v) {
                        let pl = &self.0[k];
                        acc += texture(p.dot(&pl.e1) + 7.0 * k as f64, p.dot(&pl.e2));
                    }
                }
            }
            (20.0 + 215.0 * acc / 9.0).round().clamp(0.0, 255.0) as u8
        })
    }

    /// Left and right rectified images (right camera at (B, 0, 0)); `dv` shifts the right image
    /// down by that many rows (simulated misrectification).
    fn pair(&self, dv: f64) -> (GrayImage, GrayImage) {
        (
            self.render(&Vector3::zeros(), 0.0),
            self.render(&Vector3::new(B, 0.0, 0.0), dv),
        )
    }

    fn true_depth(&self, x: usize, y: usize) -> f64 {
        self.hit(&Vector3::zeros(), x as f64, y as f64)
            .map_or(f64::INFINITY, |(p, _)| p.z)
    }
}

struct Score {
    valid_frac: f64,
    median_rel: f64,
    p90_rel: f64,
    gross_frac: f64,
}

/// Scores a disparity map over every pixel where the full range is evaluable.
fn score(plane: &Scene, disp: &Disparity, cfg: &BlockMatchConfig) -> Score {
    let r = cfg.block / 2;
    let (mut n, mut valid, mut gross) = (0usize, 0usize, 0usize);
    let mut rel = Vec::new();
    for y in r + 1..H - r - 1 {
        for x in r + cfg.max_disp as usize..W - r {
            n += 1;
            if let Some(d) = disp.get(x, y) {
                valid += 1;
                let z_true = plane.true_depth(x, y);
                let d_true = F * B / z_true;
                if (d as f64 - d_true).abs() > 1.0 {
                    gross += 1;
                }
                let z = F * B / d as f64;
                rel.push(((z - z_true) / z_true).abs());
            }
        }
    }
    rel.sort_by(f64::total_cmp);
    let pick = |q: f64| {
        rel.get(((rel.len() as f64 - 1.0) * q) as usize)
            .copied()
            .unwrap_or(1.0)
    };
    Score {
        valid_frac: valid as f64 / n as f64,
        median_rel: pick(0.5),
        p90_rel: pick(0.9),
        gross_frac: gross as f64 / valid.max(1) as f64,
    }
}

fn cfg(cost: Cost, search: Search) -> BlockMatchConfig {
    BlockMatchConfig {
        cost,
        search,
        ..BlockMatchConfig::default()
    }
}

fn scenes() -> Vec<(&'static str, Scene)> {
    // A 60 cm × 40 cm board at 1.5 m in front of a wall at 3 m: depth edges and occlusions.
    let board = Plane {
        bounds: Some([-0.3, 0.3, -0.2, 0.2]),
        ..Plane::fronto(1.5)
    };
    vec![
        ("fronto 2 m", Scene(vec![Plane::fronto(2.0)])),
        ("fronto 3 m", Scene(vec![Plane::fronto(3.0)])),
        ("slanted 30°", Scene(vec![Plane::slanted(2.1, 30.0)])),
        ("board+wall", Scene(vec![board, Plane::fronto(3.0)])),
    ]
}

fn assert_good(name: &str, what: &str, s: &Score) {
    println!(
        "{name:12} {what:16} valid {:.1} %  median |dZ|/Z {:.2} %  p90 {:.2} %  gross {:.2} %",
        100.0 * s.valid_frac,
        100.0 * s.median_rel,
        100.0 * s.p90_rel,
        100.0 * s.gross_frac
    );
    assert!(
        s.valid_frac >= 0.90,
        "{name} {what}: valid {}",
        s.valid_frac
    );
    assert!(
        s.median_rel <= 0.02,
        "{name} {what}: median {}",
        s.median_rel
    );
    assert!(
        s.gross_frac <= 0.02,
        "{name} {what}: gross {}",
        s.gross_frac
    );
}

#[test]
fn sad_mad_mse_recover_depth_of_textured_planes() {
    for (name, plane) in scenes() {
        let (l, r) = plane.pair(0.0);
        let sad_cfg = cfg(Cost::Sad, Search::Exhaustive);
        let sad = match_blocks(&l, &r, &sad_cfg).unwrap();
        assert_good(name, "SAD exhaustive", &score(&plane, &sad, &sad_cfg));
        // MAD = SAD / S²: same arg-min, same checks, same disparities; costs scaled by 1/81.
        let mad = match_blocks(&l, &r, &cfg(Cost::Mad, Search::Exhaustive)).unwrap();
        assert_eq!(mad.valid, sad.valid);
        assert_eq!(mad.values, sad.values);
        for (a, b) in mad.cost.iter().zip(&sad.cost) {
            assert!((a * 81.0 - b).abs() <= 1e-3 * b.max(1.0));
        }
        let mse_cfg = cfg(Cost::Mse, Search::Exhaustive);
        let mse = match_blocks(&l, &r, &mse_cfg).unwrap();
        assert_good(name, "MSE exhaustive", &score(&plane, &mse, &mse_cfg));
    }
}

#[test]
fn diamond_agrees_with_exhaustive() {
    for (name, plane) in scenes() {
        let (l, r) = plane.pair(0.0);
        for cost in [Cost::Sad, Cost::Mse] {
            let ex = match_blocks(&l, &r, &cfg(cost, Search::Exhaustive)).unwrap();
            let dcfg = cfg(cost, Search::Diamond { max_dy: 0 });
            let di = match_blocks(&l, &r, &dcfg).unwrap();
            let (mut both, mut same) = (0usize, 0usize);
            for i in 0..ex.valid.len() {
                if ex.valid[i] && di.valid[i] {
                    both += 1;
                    if ex.values[i].round() == di.values[i].round() {
                        same += 1;
                    }
                }
            }
            let rate = same as f64 / both as f64;
            let per_px = |d: &Disparity| d.evaluations as f64 / ((W - 72) * (H - 8)) as f64;
            println!(
                "{name:12} {cost:?}: diamond = exhaustive on {:.2} % of {both} pixels valid in both; \
                 valid {} vs {}; candidates/pixel {:.1} ({:.0} % incremental) vs {:.1}",
                100.0 * rate,
                di.valid_count(),
                ex.valid_count(),
                per_px(&di),
                100.0 * di.shifted as f64 / di.evaluations as f64,
                per_px(&ex)
            );
            assert!(rate >= 0.98, "{name} {cost:?}: agreement {rate}");
            assert!(di.valid_count() as f64 >= 0.95 * ex.valid_count() as f64);
            assert_good(
                name,
                &format!("{cost:?} diamond"),
                &score(&plane, &di, &dcfg),
            );
            assert!(
                di.evaluations * 3 < ex.evaluations,
                "diamond visits far fewer candidates"
            );
        }
    }
}

#[test]
fn band_diamond_absorbs_one_row_of_misrectification() {
    let plane = Scene(vec![Plane::fronto(2.0)]);
    let (l, r) = plane.pair(1.0); // right image content one row lower: dy = +1
    let band_cfg = cfg(Cost::Sad, Search::Diamond { max_dy: 1 });
    let band = match_blocks(&l, &r, &band_cfg).unwrap();
    let s = score(&plane, &band, &band_cfg);
    let dy_one = (0..band.valid.len())
        .filter(|&i| band.valid[i] && band.dy[i] == 1)
        .count();
    let dy_frac = dy_one as f64 / band.valid_count() as f64;
    println!(
        "band diamond, 1 row misrectified: dy = 1 on {:.1} % of valid pixels",
        100.0 * dy_frac
    );
    assert!(dy_frac > 0.98);
    assert_good("fronto 2 m", "SAD band dy=1", &s);
}

#[test]
fn flat_images_give_no_disparity() {
    let l = GrayImage::filled(W, H, 128);
    for search in [Search::Exhaustive, Search::Diamond { max_dy: 0 }] {
        let d = match_blocks(&l, &l, &cfg(Cost::Sad, search)).unwrap();
        assert_eq!(d.valid_count(), 0, "{search:?}");
        assert!(d.values.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn depth_and_point_cloud_from_disparity() {
    let pl = Plane::slanted(2.1, 30.0);
    let (n, h) = (pl.n, pl.h);
    let plane = Scene(vec![pl]);
    let (l, r) = plane.pair(0.0);
    let c = cfg(Cost::Sad, Search::Exhaustive);
    let disp = match_blocks(&l, &r, &c).unwrap();
    let depth = disparity_to_depth(&disp, F, B).unwrap();
    let k = Matrix3::new(F, 0.0, CX, 0.0, F, CY, 0.0, 0.0, 1.0);
    let cloud = point_cloud(&disp, &k, B).unwrap();
    assert_eq!(cloud.len(), disp.valid_count());
    // Points lie on the plane: median distance ≤ 1 % of the depth.
    let mut dist: Vec<f64> = cloud.iter().map(|p| (n.dot(p) - h).abs() / p.z).collect();
    dist.sort_by(f64::total_cmp);
    let med = dist[dist.len() / 2];
    println!(
        "point cloud: {} points, median plane distance {:.3} % of Z",
        cloud.len(),
        100.0 * med
    );
    assert!(med < 0.01);
    let (x, y) = (200, 120);
    let z = depth.get(x, y).unwrap() as f64;
    assert!((z - plane.true_depth(x, y)).abs() / z < 0.02);
    assert!(matches!(
        disparity_to_depth(&disp, F, 0.0),
        Err(SlamError::InvalidParameter { .. })
    ));
}

#[test]
fn bad_input_gives_typed_errors() {
    let l = GrayImage::filled(W, H, 0);
    let r = GrayImage::filled(W, H - 1, 0);
    let base = BlockMatchConfig::default();
    let invalid = |res: Result<Disparity, SlamError>, name: &str| match res {
        Err(SlamError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("expected InvalidParameter({name}), got {other:?}"),
    };
    invalid(match_blocks(&l, &r, &base), "right");
    invalid(
        match_blocks(&l, &l, &BlockMatchConfig { block: 8, ..base }),
        "block",
    );
    invalid(
        match_blocks(&l, &l, &BlockMatchConfig { block: 1, ..base }),
        "block",
    );
    invalid(
        match_blocks(&l, &l, &BlockMatchConfig { block: 301, ..base }),
        "block",
    );
    invalid(
        match_blocks(
            &l,
            &l,
            &BlockMatchConfig {
                min_disp: 10,
                max_disp: 10,
                ..base
            },
        ),
        "disparity range",
    );
    invalid(
        match_blocks(
            &l,
            &l,
            &BlockMatchConfig {
                search: Search::Diamond { max_dy: 2 },
                ..base
            },
        ),
        "max_dy",
    );
    // A block (or block + disparity range) larger than the image.
    let tiny = GrayImage::filled(40, 30, 0);
    let too_big = match_blocks(
        &tiny,
        &tiny,
        &BlockMatchConfig {
            block: 31,
            max_disp: 4,
            ..base
        },
    );
    assert!(
        matches!(too_big, Err(SlamError::ImageTooSmall { .. })),
        "{too_big:?}"
    );
    let too_wide = match_blocks(&tiny, &tiny, &base);
    assert!(matches!(too_wide, Err(SlamError::ImageTooSmall { .. })));
    let nan = match_blocks(
        &l,
        &l,
        &BlockMatchConfig {
            uniqueness: f32::NAN,
            ..base
        },
    );
    assert!(matches!(nan, Err(SlamError::NonFinite(_))));
}

/// Adds zero-mean Gaussian noise (σ gray levels) and rounds/clamps back to 8 bits.
fn noisy(img: &GrayImage, sigma: f64, seed: u64) -> GrayImage {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let normal = rand_distr::Normal::new(0.0, sigma).unwrap();
    let mut out = img.clone();
    for p in out.data_mut() {
        let v: f64 = rng.sample(normal);
        *p = (*p as f64 + v).round().clamp(0.0, 255.0) as u8;
    }
    out
}

#[test]
fn noisy_images_still_give_accurate_depth() {
    // Independent sensor noise σ = 3 gray levels in each image.
    for (name, plane) in scenes() {
        let (l, r) = plane.pair(0.0);
        let (l, r) = (noisy(&l, 3.0, 1), noisy(&r, 3.0, 2));
        for search in [Search::Exhaustive, Search::Diamond { max_dy: 0 }] {
            let c = cfg(Cost::Sad, search);
            let d = match_blocks(&l, &r, &c).unwrap();
            let what = format!("SAD {search:?} σ=3");
            assert_good(name, &what, &score(&plane, &d, &c));
        }
    }
}

#[test]
fn periodic_texture_is_rejected_as_ambiguous() {
    // Vertical stripes of period 10 px: SAD has equal minima every 10 px of disparity.
    let stripes = |x: f64| (128.0 + 80.0 * (2.0 * std::f64::consts::PI * x / 10.0).sin()) as u8;
    let l = GrayImage::from_fn(W, H, |x, _| stripes(x as f64));
    let r = GrayImage::from_fn(W, H, |x, _| stripes(x as f64 + 23.0));
    let ex = match_blocks(&l, &r, &cfg(Cost::Sad, Search::Exhaustive)).unwrap();
    let di = match_blocks(&l, &r, &cfg(Cost::Sad, Search::Diamond { max_dy: 0 })).unwrap();
    println!(
        "periodic stripes: exhaustive accepts {} pixels, diamond {} (of {})",
        ex.valid_count(),
        di.valid_count(),
        W * H
    );
    assert_eq!(
        ex.valid_count(),
        0,
        "exhaustive must see the repeated minima"
    );
    // The diamond has no valid predictor on this image, so every search starts from the
    // one-pixel exhaustive seed, which sees the repeated minima too.
    assert_eq!(
        di.valid_count(),
        0,
        "diamond seeded exhaustively must reject as well"
    );
}
