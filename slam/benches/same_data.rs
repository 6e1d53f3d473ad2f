//! Two-view RANSAC and stereo block matching on the committed twin fixtures — the very inputs
//! `tools/scripts/opencv_same_data.py` gives OpenCV, so the two can be compared side by side
//! (issue 20 item 3). Regenerate the fixtures with the commands in `benches/data/README.md`.
//!
//! - `matches_stereo_square_f0_f10.txt`: 2,170 cross-checked BRIEF matches between frames 0 and
//!   10 of `scenarios/stereo_square.ron` (thesis webcam), with their undistorted normalized
//!   coordinates. 5-point E RANSAC on the normalized coordinates, threshold 1 px / mean focal;
//!   8-point F RANSAC on the undistorted pixels `fx·xn + cx, fy·yn + cy`, threshold 1 px;
//!   confidence 0.999, at most 2,000 samples (what `estimate_two_view` uses).
//! - `stereo_square_f0_{left,right}_rect.png`: the rectified pair `twin stereo
//!   scenarios/stereo_square.ron --frame 0` writes; SAD, block 9, disparities [0, 64), one
//!   thread, the `twin stereo` defaults (LR check, sub-pixel).
//!
//! `main` first prints the thread-CPU median of 15 runs of each (the configurations of one group
//! interleaved, so a varying machine load hits them alike), with inlier counts and valid
//! fractions; divan's wall-clock figures follow.
//!
//! Findings (2-core machine shared by five jobs, load 8–13, thread-CPU medians, ours and
//! `opencv_same_data.py` alternated in one sitting; OpenCV 5.1, one thread): 5-point 0.518 ms,
//! 1,677 inliers, against `findEssentialMat` 5.41 ms, 1,678 inliers (0.096×); 8-point 0.399 ms,
//! 2,095 inliers, against `findFundamentalMat` 0.387 ms, 1,956 inliers under OpenCV's own
//! distance (1.03×); exhaustive stereo 53.3 → 16.0 ms (packed LR minima, AVX2 build, 16-bit
//! lanes; output hash unchanged), valid 49.05 %, against `StereoBM` 16.0 ms, valid 56.10 %
//! (1.00×), `StereoSGBM` 54.5 ms, 79.58 %; diamond 31.0 ms, valid 49.17 % (now slower than
//! the exhaustive search).

#[path = "common/cpu.rs"]
mod cpu;
#[path = "same_data/fixture.rs"]
mod fixture;

use cpu::thread_cpu_s;
use fixture::{load_matches, load_pair, Matches};
use slam::geometry::{ransac_essential, ransac_fundamental, RansacConfig};
use slam::stereo::{match_blocks, BlockMatchConfig, Search};

/// One timed two-view estimator: its inlier count and sample count.
type Run<'a> = Box<dyn Fn() -> Option<(usize, usize)> + 'a>;

fn main() {
    let m = load_matches();
    let (l, r) = load_pair();
    let px = (l.width() * l.height()) as f64;
    println!(
        "fixture: {} matches; rectified pair {}x{}",
        m.n1.len(),
        l.width(),
        l.height()
    );
    let (e, f) = (essential_cfg(&m), fundamental_cfg());
    let runs: [(&str, Run); 2] = [
        (
            "ransac_essential (5-point)",
            Box::new(|| {
                ransac_essential(&m.n1, &m.n2, &e)
                    .ok()
                    .map(|r| (r.n_inliers, r.iterations))
            }),
        ),
        (
            "ransac_fundamental (8-point)",
            Box::new(|| {
                ransac_fundamental(&m.u1, &m.u2, &f)
                    .ok()
                    .map(|r| (r.n_inliers, r.iterations))
            }),
        ),
    ];
    let mut times = vec![Vec::new(); runs.len()];
    for _ in 0..15 {
        for (t, (_, run)) in times.iter_mut().zip(&runs) {
            let t0 = thread_cpu_s();
            divan::black_box(run());
            t.push(1e3 * (thread_cpu_s() - t0));
        }
    }
    for (t, (name, run)) in times.into_iter().zip(&runs) {
        let (n_in, iters) = run().unwrap_or((0, 0));
        println!(
            "{name}: {:.3} ms CPU, {n_in} inliers of {}, {iters} samples",
            fixture::median(t),
            m.n1.len()
        );
    }
    let searches = [Search::Exhaustive, Search::Diamond { max_dy: 0 }];
    let mut times = vec![Vec::new(); searches.len()];
    for _ in 0..15 {
        for (t, &s) in times.iter_mut().zip(&searches) {
            let t0 = thread_cpu_s();
            divan::black_box(
                match_blocks(l, r, &stereo_cfg(s))
                    .map(|d| d.valid_count())
                    .ok(),
            );
            t.push(1e3 * (thread_cpu_s() - t0));
        }
    }
    for (t, &s) in times.into_iter().zip(&searches) {
        let d = match_blocks(l, r, &stereo_cfg(s)).ok();
        let valid = d.as_ref().map_or(0, |d| d.valid_count());
        println!(
            "stereo {s:?}: {:.1} ms CPU, valid {:.2} %, output hash {:016x}",
            fixture::median(t),
            100.0 * valid as f64 / px,
            d.as_ref().map_or(0, fixture::digest)
        );
    }
    divan::main();
}

/// 5-point settings: 1 px Sampson threshold in normalized units (1 / mean focal).
fn essential_cfg(m: &Matches) -> RansacConfig {
    RansacConfig {
        threshold: 1.0 / (0.5 * (m.fx + m.fy)),
        confidence: 0.999,
        max_iters: 2000,
        ..Default::default()
    }
}

/// 8-point settings: 1 px Sampson threshold on undistorted pixels.
fn fundamental_cfg() -> RansacConfig {
    RansacConfig {
        threshold: 1.0,
        confidence: 0.999,
        max_iters: 2000,
        ..Default::default()
    }
}

/// The `twin stereo` defaults with the given search.
fn stereo_cfg(search: Search) -> BlockMatchConfig {
    BlockMatchConfig {
        search,
        ..BlockMatchConfig::default()
    }
}

#[divan::bench]
fn ransac_essential_fixture(bencher: divan::Bencher) {
    let m = load_matches();
    let c = essential_cfg(&m);
    bencher.bench(|| ransac_essential(divan::black_box(&m.n1), divan::black_box(&m.n2), &c));
}

#[divan::bench]
fn ransac_fundamental_fixture(bencher: divan::Bencher) {
    let m = load_matches();
    let c = fundamental_cfg();
    bencher.bench(|| ransac_fundamental(divan::black_box(&m.u1), divan::black_box(&m.u2), &c));
}

#[divan::bench(sample_count = 10)]
fn stereo_exhaustive_fixture(bencher: divan::Bencher) {
    let (l, r) = load_pair();
    let c = stereo_cfg(Search::Exhaustive);
    bencher.bench(|| {
        match_blocks(divan::black_box(l), divan::black_box(r), &c).map(|d| d.valid_count())
    });
}

#[divan::bench(sample_count = 10)]
fn stereo_diamond_fixture(bencher: divan::Bencher) {
    let (l, r) = load_pair();
    let c = stereo_cfg(Search::Diamond { max_dy: 0 });
    bencher.bench(|| {
        match_blocks(divan::black_box(l), divan::black_box(r), &c).map(|d| d.valid_count())
    });
}
