//! Feature front-end benchmarks on a procedurally textured 640×480 frame (single thread).
//!
//! Anchors (task): FAST-9 t = 10 with NMS 4.3 ms; BRIEF-256 for ~5.6k keypoints 7.2 ms (OpenCV
//! ORB-like, goal 3.6 ms); brute-force cross-checked matching 5.6k × 5.6k 210 ms (OpenCV, goal
//! 21 ms).

use divan::{black_box, Bencher};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::features::*;
use slam::{Descriptor, GrayImage};
use std::sync::OnceLock;

const W: usize = 640;
const H: usize = 480;

/// Value noise (cell 4 px, ±50) under ~3000 random filled rectangles and discs, plus noise.
fn textured(seed: u64, shift: (f32, f32), noise: f32) -> GrayImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cell = 10.0f32;
    let gw = (W as f32 / cell) as usize + 4;
    let grid: Vec<f32> = (0..gw * ((H as f32 / cell) as usize + 4))
        .map(|_| rng.random_range(-40.0f32..40.0))
        .collect();
    let shapes: Vec<(f32, f32, f32, f32, u32)> = (0..1100)
        .map(|_| {
            (
                rng.random_range(0.0..W as f32),
                rng.random_range(0.0..H as f32),
                rng.random_range(2.0f32..14.0),
                rng.random_range(0.0f32..255.0),
                rng.random_range(0..2u32),
            )
        })
        .collect();
    let mut nrng = ChaCha8Rng::seed_from_u64(seed ^ 0xABCD ^ shift.0.to_bits() as u64);
    GrayImage::from_fn(W, H, |x, y| {
        // Scene point seen at this pixel (the second frame is the scene shifted by `shift`).
        let (sx, sy) = (x as f32 + shift.0, y as f32 + shift.1);
        let (fx, fy) = ((sx / cell).max(0.0), (sy / cell).max(0.0));
        let (x0, y0) = (fx as usize, fy as usize);
        let (ax, ay) = (fx - x0 as f32, fy - y0 as f32);
        let g = |i: usize, j: usize| grid[j * gw + i];
        let mut v = 128.0
            + (g(x0, y0) * (1.0 - ax) + g(x0 + 1, y0) * ax) * (1.0 - ay)
            + (g(x0, y0 + 1) * (1.0 - ax) + g(x0 + 1, y0 + 1) * ax) * ay;
        for &(cx, cy, s, gray, kind) in &shapes {
            let (dx, dy) = (sx - cx, sy - cy);
            if dx.abs() > s || dy.abs() > s {
                continue;
            }
            let inside = if kind == 0 {
                dy.abs() < 0.6 * s
            } else {
                dx * dx + dy * dy < s * s
            };
            if inside {
                v = 0.35 * v + 0.65 * gray;
            }
        }
        (v + nrng.random_range(-noise..=noise)).clamp(0.0, 255.0) as u8
    })
}

struct Data {
    img: GrayImage,
    img2: GrayImage,
    kps: Vec<Keypoint>,
    smoothed: GrayImage,
    extractor: BriefExtractor,
    d1: Vec<Descriptor>,
    d2: Vec<Descriptor>,
    /// Positions of the described keypoints of frame 1 and frame 2, pixels.
    p1: Vec<nalgebra::Vector2<f64>>,
    p2: Vec<nalgebra::Vector2<f64>>,
}

/// Frame 2 is the scene shifted by (2, 1) px, so a keypoint at p appears at p − (2, 1): its
/// epipolar line is the line through p along (2, 1), F = [e]ₓ with e = (2, 1, 0).
const SHIFT: (f64, f64) = (2.0, 1.0);

fn shift_fundamental() -> nalgebra::Matrix3<f64> {
    nalgebra::Vector3::new(SHIFT.0, SHIFT.1, 0.0).cross_matrix()
}

/// Band of the guided-matching bench, pixels.
const BAND_PX: f64 = 2.0;

/// Matches whose train lies within 1.5 px of where the query's scene point went.
fn true_matches(d: &Data, m: &[Match]) -> usize {
    m.iter()
        .filter(|m| {
            let want = d.p1[m.query] - nalgebra::Vector2::new(SHIFT.0, SHIFT.1);
            (d.p2[m.train] - want).norm() < 1.5
        })
        .count()
}

fn data() -> &'static Data {
    static D: OnceLock<Data> = OnceLock::new();
    D.get_or_init(|| {
        let img = textured(1, (0.0, 0.0), 4.0);
        let img2 = textured(1, (2.0, 1.0), 4.0);
        let mut kps = detect_fast(&img, 10, true).expect("fast");
        let extractor = BriefExtractor::new(BriefConfig::default()).expect("brief");
        compute_orientations(&img, &mut kps, 15);
        let smoothed = smooth(&img, &extractor.config().smoothing);
        let e1 = extractor.describe(&img, &kps).expect("d1");
        let k2 = detect_fast(&img2, 10, true).expect("fast2");
        let e2 = extractor.describe(&img2, &k2).expect("d2");
        let at = |k: &[Keypoint]| k.iter().map(|k| nalgebra::Vector2::new(k.x, k.y)).collect();
        let (p1, p2) = (at(&e1.keypoints), at(&e2.keypoints));
        let (d1, d2) = (e1.descriptors, e2.descriptors);
        Data {
            img,
            img2,
            kps,
            smoothed,
            extractor,
            d1,
            d2,
            p1,
            p2,
        }
    })
}

fn main() {
    let d = data();
    let m = match_descriptors(&d.d1, &d.d2, &MatchConfig::default());
    eprintln!(
        "frame 640x480: FAST-9 t=10 NMS corners = {} (frame 2: {}); described {} / {}; \
         cross-checked matches (<= 40 bits) = {}; backend Avx512 available = {}, Avx2 available = {}",
        d.kps.len(),
        detect_fast(&d.img2, 10, true).map(|k| k.len()).unwrap_or(0),
        d.d1.len(),
        d.d2.len(),
        m.len(),
        MatchBackend::Avx512.available(),
        MatchBackend::Avx2.available()
    );
    let g = match_guided(
        &d.p1,
        &d.d1,
        &d.p2,
        &d.d2,
        &shift_fundamental(),
        BAND_PX,
        &MatchConfig::default(),
    )
    .expect("guided");
    eprintln!(
        "cross-checked matches: brute force {} ({} true within 1.5 px), guided in a {BAND_PX} px band {} ({} true)",
        m.len(),
        true_matches(d, &m),
        g.len(),
        true_matches(d, &g)
    );
    cpu_report(d);
    divan::main();
}

/// On-CPU time of this thread (ns), robust to other processes competing for the cores
/// (divan's wall-clock figures are inflated on a loaded machine).
#[cfg(target_os = "linux")]
fn cpu_ns() -> Option<u64> {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clk: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: plain libc call writing into a valid, properly laid out timespec.
    let r = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    (r == 0).then(|| t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64)
}

#[cfg(not(target_os = "linux"))]
fn cpu_ns() -> Option<u64> {
    None
}

fn cpu_time(name: &str, iters: usize, mut f: impl FnMut()) {
    f();
    let mut t: Vec<u64> = Vec::with_capacity(iters);
    for _ in 0..iters {
        let (Some(a), _, Some(b)) = (cpu_ns(), f(), cpu_ns()) else {
            return;
        };
        t.push(b - a);
    }
    t.sort_unstable();
    eprintln!(
        "  cpu-time {name:<36} min {:8.3} ms  median {:8.3} ms",
        t[0] as f64 * 1e-6,
        t[t.len() / 2] as f64 * 1e-6
    );
}

fn cpu_report(d: &Data) {
    if std::env::var_os("FEATURES_NO_CPU_TIME").is_some() {
        return;
    }
    let n = 15;
    cpu_time("fast9_t10_nms", n, || {
        black_box(detect_fast(black_box(&d.img), 10, true).ok());
    });
    let fc = FastConfig {
        threshold: 10,
        ..FastConfig::default()
    };
    cpu_time("fast_spread_1000_grid8x6 (FAST+Harris)", n, || {
        black_box(detect_fast_spread(black_box(&d.img), &fc).ok());
    });
    let s = d.extractor.config().smoothing;
    cpu_time("blur_gaussian7x7", n, || {
        black_box(smooth(black_box(&d.img), &s));
    });
    cpu_time("orientation_all_corners", n, || {
        let mut k = d.kps.clone();
        black_box(compute_orientations(black_box(&d.img), &mut k, 15));
    });
    cpu_time("brief256_steered_descriptors_only", n, || {
        black_box(d.extractor.describe_smoothed(&d.smoothed, &d.kps).ok());
    });
    cpu_time("brief256_steered_full", n, || {
        black_box(d.extractor.describe(&d.img, &d.kps).ok());
    });
    let cfg = MatchConfig::default();
    for b in [
        MatchBackend::Avx512,
        MatchBackend::Avx2,
        MatchBackend::Popcnt,
        MatchBackend::Portable,
    ] {
        if b.available() {
            cpu_time(&format!("match_crosscheck {b:?}"), 5, || {
                black_box(match_descriptors_with(&d.d1, &d.d2, &cfg, b).ok());
            });
        }
    }
    let f = shift_fundamental();
    cpu_time("match_guided band 2 px", 15, || {
        black_box(match_guided(&d.p1, &d.d1, &d.p2, &d.d2, &f, BAND_PX, &cfg).ok());
    });
}

#[divan::bench(sample_count = 30)]
fn fast9_t10_nms(b: Bencher) {
    let d = data();
    b.bench(|| detect_fast(black_box(&d.img), 10, true).map(|k| k.len()));
}

#[divan::bench(sample_count = 30)]
fn fast_spread_1000_grid8x6(b: Bencher) {
    let d = data();
    let cfg = FastConfig {
        threshold: 10,
        ..FastConfig::default()
    };
    b.bench(|| detect_fast_spread(black_box(&d.img), &cfg).map(|k| k.len()));
}

#[divan::bench(sample_count = 30)]
fn blur_gaussian7x7(b: Bencher) {
    let d = data();
    let s = d.extractor.config().smoothing;
    b.bench(|| smooth(black_box(&d.img), &s));
}

#[divan::bench(sample_count = 30)]
fn orientation_all_corners(b: Bencher) {
    let d = data();
    b.bench(|| {
        let mut k = d.kps.clone();
        compute_orientations(black_box(&d.img), &mut k, 15)
    });
}

#[divan::bench(sample_count = 30)]
fn brief256_steered_descriptors_only(b: Bencher) {
    let d = data();
    b.bench(|| {
        d.extractor
            .describe_smoothed(black_box(&d.smoothed), &d.kps)
            .map(|o| o.kept.len())
    });
}

#[divan::bench(sample_count = 30)]
fn brief256_steered_full(b: Bencher) {
    let d = data();
    b.bench(|| {
        d.extractor
            .describe(black_box(&d.img), &d.kps)
            .map(|o| o.kept.len())
    });
}

#[divan::bench(sample_count = 30)]
fn match_guided_band_2px(b: Bencher) {
    let d = data();
    let (f, cfg) = (shift_fundamental(), MatchConfig::default());
    b.bench(|| {
        match_guided(black_box(&d.p1), &d.d1, &d.p2, &d.d2, &f, BAND_PX, &cfg).map(|m| m.len())
    });
}

#[divan::bench(sample_count = 10, args = [MatchBackend::Auto, MatchBackend::Avx2, MatchBackend::Popcnt, MatchBackend::Portable])]
fn match_crosscheck(b: Bencher, backend: MatchBackend) {
    let d = data();
    if !backend.available() {
        return;
    }
    let cfg = MatchConfig::default();
    b.bench(|| {
        match_descriptors_with(black_box(&d.d1), black_box(&d.d2), &cfg, backend).map(|m| m.len())
    });
}
