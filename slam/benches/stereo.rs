//! Stereo block matching speed: 640×480, disparities [0, 64), block 9, SAD, single thread.
//! Exhaustive search (incremental box sums) vs diamond search (Zhu–Ma, both passes of the LR
//! check included); goal: diamond ≥ 3× faster. Also the rectification resampling of one image.
//!
//! `main` first prints, per configuration, the median single-thread CPU time of 15 frames
//! (configurations of one table interleaved, so a varying machine load hits them alike), the
//! valid fraction and the block costs computed per pixel; divan's wall-clock figures follow.
//! `STEREO_PROFILE=diamond|exhaustive|band|mse` times one search only; `STEREO_HASH=1` prints a
//! hash of every output field per configuration (the bit-identity check of optimisations); `STEREO_DUMP=dir` writes the pair
//! as PGM (used to time OpenCV's StereoBM on the same images).
//!
//! Findings (2-core machine shared by several jobs, thread-CPU medians, before → after the
//! diamond bookkeeping work, same binary build of each interleaved): exhaustive SAD with LR
//! ≈ 64–65 ms (unchanged), diamond 29.4–29.9 → 21.9–22.1 ms, i.e. 2.15× → 2.97× (the 3× goal is
//! reached within noise, not with margin); without LR 20.2 → 14.7 ms (2.07× → 2.90×); MAD as SAD;
//! MSE 31 → 25.5 ms (2.09× → 2.55×); the band search (max_dy 1) went 79 → 91 ms (its 2D path was
//! not specialised and lost inlining). The diamond computes ≈ 4.5 block costs per pixel against
//! 56 (≈ 12× fewer), 98 % of them as a two-row update of the pixel above's cost; what remains is
//! data-dependent scalar control (pattern steps, table look-ups, uniqueness and sub-pixel
//! arithmetic). Outputs (every field, every configuration) are bit-identical before and after
//! (`STEREO_HASH=1`). Exhaustive timings move by up to ±8 ms between builds from code layout
//! alone, so compare within one build. Anchor: OpenCV 5.1 `StereoBM` (64 disparities, block 9,
//! one thread, no LR check) takes ≈ 13 ms on the same pair.
//!
//! Scene: a textured board at 1.5 m in front of a textured wall at 3 m, rendered by ray casting
//! for a rectified pair with f = 600 px, b = 0.1 m (disparities 40 and 20 px).

use std::sync::OnceLock;

use nalgebra::{Rotation3, Vector3};
use slam::stereo::{match_blocks, rectify_rig, remap_bilinear, BlockMatchConfig, Cost, Search};
use slam::{Calibration, GrayImage};

const W: usize = 640;
const H: usize = 480;
const F: f64 = 600.0;
const B: f64 = 0.1;

#[path = "common/cpu.rs"]
mod cpu;
use cpu::thread_cpu_s;

/// Thread-CPU milliseconds of one frame.
fn cpu_ms(c: &BlockMatchConfig) -> f64 {
    let (l, r) = pair();
    let t0 = thread_cpu_s();
    let v = match_blocks(divan::black_box(l), divan::black_box(r), c).map(|d| d.valid_count());
    divan::black_box(v.ok());
    1e3 * (thread_cpu_s() - t0)
}

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    // Work counts and single-thread CPU time (median of 15 frames, the configurations of one
    // table interleaved so that a varying machine load hits them alike), printed before divan's
    // wall-clock timings, which a loaded machine inflates.
    let (l, r) = pair();
    let px = (W * H) as f64;
    // `STEREO_DUMP=dir` writes the pair as binary PGM (to time other matchers on it).
    if let Ok(dir) = std::env::var("STEREO_DUMP") {
        for (name, img) in [("left.pgm", l), ("right.pgm", r)] {
            let mut bytes = format!("P5\n{W} {H}\n255\n").into_bytes();
            bytes.extend_from_slice(img.data());
            if let Err(e) = std::fs::write(std::path::Path::new(&dir).join(name), bytes) {
                eprintln!("cannot write {name}: {e}");
            }
        }
        return;
    }
    // `STEREO_HASH=1` prints a hash of every output field of the diamond (and exhaustive)
    // matcher per configuration: the bit-identity check of optimisations.
    if std::env::var("STEREO_HASH").is_ok() {
        print_hashes(l, r);
        return;
    }
    // Profiling aid: `STEREO_PROFILE=diamond|exhaustive|band|mse` runs only that search (SAD
    // unless `mse`, LR check; `band` is the diamond with max_dy = 1).
    if let Ok(which) = std::env::var("STEREO_PROFILE") {
        let (search, cost) = match which.as_str() {
            "exhaustive" => (Search::Exhaustive, Cost::Sad),
            "band" => (Search::Diamond { max_dy: 1 }, Cost::Sad),
            "mse" => (Search::Diamond { max_dy: 0 }, Cost::Mse),
            _ => (Search::Diamond { max_dy: 0 }, Cost::Sad),
        };
        let c = BlockMatchConfig {
            cost,
            ..cfg(search)
        };
        let t: Vec<f64> = (0..40).map(|_| cpu_ms(&c)).collect();
        println!("{search:?} {cost:?}: {:.1} ms CPU/frame", median(t));
        return;
    }
    let tables: [(Cost, bool, &[Search]); 4] = [
        (
            Cost::Sad,
            true,
            &[
                Search::Exhaustive,
                Search::Diamond { max_dy: 0 },
                Search::Diamond { max_dy: 1 },
            ],
        ),
        (
            Cost::Sad,
            false,
            &[Search::Exhaustive, Search::Diamond { max_dy: 0 }],
        ),
        (
            Cost::Mad,
            true,
            &[Search::Exhaustive, Search::Diamond { max_dy: 0 }],
        ),
        (
            Cost::Mse,
            true,
            &[Search::Exhaustive, Search::Diamond { max_dy: 0 }],
        ),
    ];
    for (cost, lr_check, searches) in tables {
        let cfgs: Vec<BlockMatchConfig> = searches
            .iter()
            .map(|&search| BlockMatchConfig {
                lr_check,
                cost,
                ..cfg(search)
            })
            .collect();
        let mut times = vec![Vec::new(); cfgs.len()];
        for _ in 0..15 {
            for (t, c) in times.iter_mut().zip(&cfgs) {
                t.push(cpu_ms(c));
            }
        }
        let ms: Vec<f64> = times.into_iter().map(median).collect();
        for (c, &m) in cfgs.iter().zip(&ms) {
            let Ok(d) = match_blocks(l, r, c) else {
                continue;
            };
            println!(
                "{cost:?} {:?} lr_check {lr_check}: {m:.1} ms CPU/frame ({:.2}x vs exhaustive), valid {:.1} %, candidates/pixel {:.1} ({:.1} incremental)",
                c.search,
                ms[0] / m,
                100.0 * d.valid_count() as f64 / px,
                d.evaluations as f64 / px,
                d.shifted as f64 / px
            );
        }
    }
    divan::main();
}

/// Hash of every output field of a disparity image (values and costs by their bits).
fn digest(d: &slam::stereo::Disparity) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (d.width, d.height, d.evaluations, d.shifted).hash(&mut h);
    d.valid.hash(&mut h);
    d.dy.hash(&mut h);
    for (v, c) in d.values.iter().zip(&d.cost) {
        (v.to_bits(), c.to_bits()).hash(&mut h);
    }
    h.finish()
}

/// Prints [`digest`] of every search / cost / LR / sub-pixel configuration on the pair.
fn print_hashes(l: &GrayImage, r: &GrayImage) {
    let searches = [
        Search::Exhaustive,
        Search::Diamond { max_dy: 0 },
        Search::Diamond { max_dy: 1 },
    ];
    for search in searches {
        for cost in [Cost::Sad, Cost::Mad, Cost::Mse] {
            for lr_check in [true, false] {
                for subpixel in [true, false] {
                    let c = BlockMatchConfig {
                        cost,
                        lr_check,
                        subpixel,
                        ..cfg(search)
                    };
                    match match_blocks(l, r, &c) {
                        Ok(d) => println!(
                            "{search:?} {cost:?} lr {lr_check} sub {subpixel}: {:016x} valid {} evals {} shifted {}",
                            digest(&d),
                            d.valid_count(),
                            d.evaluations,
                            d.shifted
                        ),
                        Err(e) => println!("{search:?} {cost:?}: {e}"),
                    }
                }
            }
        }
    }
}

fn hash(i: i64, j: i64, seed: u64) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn noise(s: f64, t: f64) -> f64 {
    let mut v = 0.0;
    for (k, (cell, amp)) in [(0.03, 0.5), (0.015, 0.3), (0.008, 0.2)].iter().enumerate() {
        let (x, y) = (s / cell, t / cell);
        let (i, j) = (x.floor(), y.floor());
        let (fx, fy) = (x - i, y - j);
        let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
        let (i, j, seed) = (i as i64, j as i64, k as u64 + 1);
        let top = hash(i, j, seed) * (1.0 - sx) + hash(i + 1, j, seed) * sx;
        let bottom = hash(i, j + 1, seed) * (1.0 - sx) + hash(i + 1, j + 1, seed) * sx;
        v += amp * (top * (1.0 - sy) + bottom * sy);
    }
    v
}

/// Camera at (cam_x, 0, 0) looking along +z; board |X| ≤ 0.4, |Y| ≤ 0.3 at Z = 1.5, wall at 3.
fn render(cam_x: f64) -> GrayImage {
    GrayImage::from_fn(W, H, |u, v| {
        let (xn, yn) = ((u as f64 - 319.5) / F, (v as f64 - 239.5) / F);
        let xb = cam_x + xn * 1.5;
        let (s, t) = if xb.abs() <= 0.4 && (yn * 1.5).abs() <= 0.3 {
            (xb, yn * 1.5)
        } else {
            (cam_x + xn * 3.0 + 10.0, yn * 3.0)
        };
        (20.0 + 215.0 * noise(s, t)).round() as u8
    })
}

fn pair() -> &'static (GrayImage, GrayImage) {
    static PAIR: OnceLock<(GrayImage, GrayImage)> = OnceLock::new();
    PAIR.get_or_init(|| (render(0.0), render(B)))
}

fn cfg(search: Search) -> BlockMatchConfig {
    BlockMatchConfig {
        block: 9,
        min_disp: 0,
        max_disp: 64,
        search,
        ..BlockMatchConfig::default()
    }
}

fn run(bencher: divan::Bencher, search: Search) {
    run_cfg(bencher, cfg(search));
}

fn run_cfg(bencher: divan::Bencher, c: BlockMatchConfig) {
    let (l, r) = pair();
    bencher.bench(|| {
        match_blocks(divan::black_box(l), divan::black_box(r), &c).map(|d| d.valid_count())
    });
}

#[divan::bench(sample_count = 10)]
fn exhaustive_sad_640x480_d64_b9(bencher: divan::Bencher) {
    run(bencher, Search::Exhaustive);
}

#[divan::bench(sample_count = 10)]
fn diamond_sad_640x480_d64_b9(bencher: divan::Bencher) {
    run(bencher, Search::Diamond { max_dy: 0 });
}

#[divan::bench(sample_count = 10)]
fn diamond_band_dy1_sad_640x480_d64_b9(bencher: divan::Bencher) {
    run(bencher, Search::Diamond { max_dy: 1 });
}

/// Without the left–right check: the diamond then runs a single (left-reference) pass.
#[divan::bench(sample_count = 10)]
fn exhaustive_sad_no_lr_640x480_d64_b9(bencher: divan::Bencher) {
    run_cfg(
        bencher,
        BlockMatchConfig {
            lr_check: false,
            ..cfg(Search::Exhaustive)
        },
    );
}

/// Without the left–right check: the diamond then runs a single (left-reference) pass.
#[divan::bench(sample_count = 10)]
fn diamond_sad_no_lr_640x480_d64_b9(bencher: divan::Bencher) {
    let c = cfg(Search::Diamond { max_dy: 0 });
    run_cfg(
        bencher,
        BlockMatchConfig {
            lr_check: false,
            ..c
        },
    );
}

#[divan::bench(sample_count = 10)]
fn remap_bilinear_640x480(bencher: divan::Bencher) {
    let cal = Calibration::thesis();
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), 1f64.to_radians());
    let rig = rectify_rig(&cal, &cal, &r, &Vector3::new(-0.1, 0.0, 0.0)).expect("valid rig");
    let (l, _) = pair();
    bencher.bench(|| remap_bilinear(divan::black_box(l), &rig.map_left).map(|i| i.width()));
}

#[divan::bench(sample_count = 10)]
fn exhaustive_mad_640x480_d64_b9(bencher: divan::Bencher) {
    run_cfg(
        bencher,
        BlockMatchConfig {
            cost: Cost::Mad,
            ..cfg(Search::Exhaustive)
        },
    );
}

#[divan::bench(sample_count = 10)]
fn diamond_mad_640x480_d64_b9(bencher: divan::Bencher) {
    let c = cfg(Search::Diamond { max_dy: 0 });
    run_cfg(
        bencher,
        BlockMatchConfig {
            cost: Cost::Mad,
            ..c
        },
    );
}

#[divan::bench(sample_count = 10)]
fn exhaustive_mse_640x480_d64_b9(bencher: divan::Bencher) {
    run_cfg(
        bencher,
        BlockMatchConfig {
            cost: Cost::Mse,
            ..cfg(Search::Exhaustive)
        },
    );
}

#[divan::bench(sample_count = 10)]
fn diamond_mse_640x480_d64_b9(bencher: divan::Bencher) {
    let c = cfg(Search::Diamond { max_dy: 0 });
    run_cfg(
        bencher,
        BlockMatchConfig {
            cost: Cost::Mse,
            ..c
        },
    );
}
