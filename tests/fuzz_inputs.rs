//! Fuzz targets of the harness's inputs (issue #17 item 8): scenario RON parse + validate (and a
//! short simulation of what validates), sweep specifications, calibration YAML and PNG loading;
//! plus the property that a sweep's shards, merged, are the whole sweep (item 10). Corpus first
//! (`tests/corpus/`), then generated inputs from a fixed seed. The gate: no crash, no input over
//! 10 s, no allocation over 2 GiB (see `fuzz_common`).

mod fuzz_common;

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Inputs each target accepted (parsed and validated), to show the mutations reach past parsing.
static ACCEPTED: [AtomicUsize; 3] = [
    AtomicUsize::new(0),
    AtomicUsize::new(0),
    AtomicUsize::new(0),
];

fn report_accepted(i: usize, name: &str) {
    let accepted = ACCEPTED[i].load(Ordering::Relaxed);
    eprintln!("fuzz {name}: {accepted} inputs accepted");
    assert!(accepted > 0, "{name}: no input got past parsing");
}

use fuzz_common::{cases, corpus, corpus_bytes, mutate_text, mutations, run_target, CappedAlloc};
use proptest::prelude::*;

#[global_allocator]
static ALLOC: CappedAlloc = CappedAlloc;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Seed texts: the committed corpus, then every standard scenario.
fn scenario_seeds() -> Vec<String> {
    let mut v: Vec<String> = corpus("scenario")
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("corpus"))
        .collect();
    let mut std_files: Vec<_> = std::fs::read_dir(root().join("scenarios"))
        .expect("scenarios")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    std_files.sort();
    v.extend(
        std_files
            .iter()
            .map(|p| std::fs::read_to_string(p).expect("scenario")),
    );
    v
}

/// Parse + validate; what validates is simulated (physics only) for 2 s of robot time.
fn scenario_target(text: String) {
    let base = fuzz_common::corpus_dir("scenario");
    if let Ok(s) = sim::spec::scenario::Scenario::from_str(&text, "fuzz.ron", &base) {
        ACCEPTED[0].fetch_add(1, Ordering::Relaxed);
        let (t, _) = s.nominal_duration_s();
        assert!(t <= s.limits.max_sim_seconds, "validated a {t} s script");
        if let Ok(mut sim) = sim::simulation::Simulation::new(&s) {
            while sim.time_s() < 2.0 && sim.advance_frame().is_some() {}
        }
    }
}

#[test]
fn fuzz_scenario_parse_and_validate() {
    let seeds = scenario_seeds();
    let n = seeds.len();
    let seeds2 = seeds.clone();
    let strategy = (0..n, mutations(6)).prop_map(move |(i, m)| mutate_text(&seeds2[i], &m));
    run_target("scenario", seeds, strategy, cases(10_000), scenario_target);
    report_accepted(0, "scenario");
}

fn sweep_target(text: String) {
    let dir = std::env::temp_dir().join(format!(
        "vslam-twin-fuzz-sweep-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).expect("tmp");
    let p = dir.join("spec.ron");
    std::fs::write(&p, &text).expect("write");
    if let Ok(spec) = twin::sweep::SweepSpec::load(&p) {
        ACCEPTED[1].fetch_add(1, Ordering::Relaxed);
        let n = spec
            .run_count()
            .expect("a loaded spec has a bounded run count");
        assert!(n <= twin::sweep::spec::MAX_SWEEP_RUNS);
        let runs = spec.runs().expect("runs");
        assert_eq!(runs.len(), n);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fuzz_sweep_specs() {
    let mut seeds: Vec<String> = corpus("sweep")
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("corpus"))
        .collect();
    for e in std::fs::read_dir(root().join("scenarios/sweeps"))
        .expect("sweeps")
        .flatten()
    {
        if e.path().extension().is_some_and(|x| x == "ron") {
            seeds.push(std::fs::read_to_string(e.path()).expect("spec"));
        }
    }
    let n = seeds.len();
    let seeds2 = seeds.clone();
    let strategy = (0..n, mutations(6)).prop_map(move |(i, m)| mutate_text(&seeds2[i], &m));
    run_target("sweep", seeds, strategy, cases(5_000), sweep_target);
    report_accepted(1, "sweep");
}

fn calibration_target(text: String) {
    if let Ok(cal) = twin::calibration_io::parse_opencv_yaml(&text) {
        ACCEPTED[2].fetch_add(1, Ordering::Relaxed);
        let _ = cal.validate();
    }
}

#[test]
fn fuzz_calibration_yaml() {
    let seeds: Vec<String> = corpus("calibration")
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("corpus"))
        .collect();
    let n = seeds.len();
    let seeds2 = seeds.clone();
    let strategy = (0..n, mutations(6)).prop_map(move |(i, m)| mutate_text(&seeds2[i], &m));
    run_target(
        "calibration",
        seeds,
        strategy,
        cases(10_000),
        calibration_target,
    );
    report_accepted(2, "calibration");
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG mutation: set a header field (width, height, bit depth, colour type; the CRC is fixed
/// so that the decoder gets past it), flip a byte, or truncate.
#[derive(Debug, Clone)]
enum PngMut {
    Header(u8, u32),
    Flip(f64, u8),
    Truncate(f64),
}

fn apply_png(mut b: Vec<u8>, muts: &[PngMut]) -> Vec<u8> {
    for m in muts {
        match *m {
            PngMut::Header(field, v) if b.len() >= 33 => {
                match field % 4 {
                    0 => b[16..20].copy_from_slice(&v.to_be_bytes()),
                    1 => b[20..24].copy_from_slice(&v.to_be_bytes()),
                    2 => b[24] = [1, 2, 4, 8, 16, 3][v as usize % 6],
                    _ => b[25] = [0, 2, 3, 4, 6, 7][v as usize % 6],
                }
                let crc = crc32(&b[12..29]);
                b[29..33].copy_from_slice(&crc.to_be_bytes());
            }
            PngMut::Flip(pos, x) if !b.is_empty() => {
                let i = ((pos * b.len() as f64) as usize).min(b.len() - 1);
                b[i] ^= x;
            }
            PngMut::Truncate(pos) => {
                let n = (pos * b.len() as f64) as usize;
                b.truncate(n);
            }
            _ => {}
        }
    }
    b
}

fn png_target(bytes: Vec<u8>) {
    let p = std::env::temp_dir().join(format!(
        "vslam-twin-fuzz-{}-{:?}.png",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&p, &bytes).expect("write");
    let a = sim::image_io::read_png_luma(&p);
    let b = twin::imageio::read_gray(&p);
    let c = sim::image_io::png_dimensions(&p, sim::texture::MAX_TEXTURE_SIDE as u32);
    if let Ok((w, h, data)) = &a {
        assert_eq!(data.len(), *w as usize * *h as usize);
        assert!(u64::from(*w) * u64::from(*h) <= sim::image_io::MAX_PNG_PIXELS);
    }
    if let Ok(img) = &b {
        assert_eq!(img.data().len(), img.width() * img.height());
    }
    if let (Ok(size), Ok((w, h, _))) = (&c, &a) {
        assert_eq!(*size, (*w, *h));
    }
    let _ = std::fs::remove_file(&p);
}

#[test]
fn fuzz_png_loading() {
    let seeds = corpus_bytes("png");
    let n = seeds.len();
    let seeds2 = seeds.clone();
    let one = prop_oneof![
        (
            any::<u8>(),
            prop_oneof![
                Just(0u32),
                Just(1),
                Just(8193),
                Just(16385),
                Just(100_000),
                Just(u32::MAX),
                Just(1 << 31),
                0u32..70_000
            ]
        )
            .prop_map(|(f, v)| PngMut::Header(f, v)),
        (0.0f64..1.0, 1u8..=255).prop_map(|(p, x)| PngMut::Flip(p, x)),
        (0.0f64..1.0).prop_map(PngMut::Truncate),
    ];
    let strategy = (0..n, proptest::collection::vec(one, 1..4))
        .prop_map(move |(i, m)| apply_png(seeds2[i].clone(), &m));
    run_target("png", seeds, strategy, cases(3_000), png_target);
}

/// Property (item 10): every run belongs to exactly one shard, and shards merged with
/// `twin sweep merge` give the unsharded `runs.csv` byte for byte, whatever the axes, seeds and
/// shard count.
#[test]
fn sweep_shards_merged_are_the_whole_sweep() {
    let strategy = (
        proptest::collection::vec(1usize..5, 0..3),
        proptest::collection::vec(1u64..100, 1..4),
        1usize..6,
    );
    run_target(
        "sweep shards",
        Vec::new(),
        strategy,
        cases(48),
        |(axes, seeds, n_shards)| {
            let axes_ron: Vec<String> = axes
                .iter()
                .enumerate()
                .map(|(k, len)| {
                    format!(
                        "(path: \"noise.encoder_sigma_rpm{k}\", values: Range(start: 0.0, end: 1.0, steps: {len}))"
                    )
                })
                .collect();
            let text = format!(
                "SweepSpec(name: \"p\", base: \"b.ron\", axes: [{}], seeds: {seeds:?})",
                axes_ron.join(", ")
            );
            let dir = std::env::temp_dir().join(format!(
                "vslam-twin-prop-shards-{}-{:?}",
                std::process::id(),
                std::thread::current().id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).expect("tmp");
            let sp = dir.join("spec.ron");
            std::fs::write(&sp, &text).expect("spec");
            let spec = twin::sweep::SweepSpec::load(&sp).expect("spec loads");
            let runs = spec.runs().expect("runs");
            let header = twin::sweep::exec::header(&spec);
            let line = |k: &twin::sweep::spec::RunKey| {
                let mut r = vec![k.index.to_string()];
                r.extend(k.values.iter().map(twin::sweep::spec::cell));
                r.push(k.seed.to_string());
                r.extend(
                    (0..twin::sweep::exec::METRICS.len())
                        .map(|m| format!("{:.9}", (k.index * 31 + m * 7) as f64 / 13.0)),
                );
                r.join(",")
            };
            let mut owners = vec![0usize; runs.len()];
            let mut shard_dirs = Vec::new();
            for si in 0..n_shards {
                let d = dir.join(format!("shard{si}"));
                std::fs::create_dir_all(&d).expect("shard dir");
                let mut s = format!("{header}\n");
                for k in runs.iter().filter(|k| k.index % n_shards == si) {
                    owners[k.index] += 1;
                    s += &line(k);
                    s.push('\n');
                }
                std::fs::write(d.join("runs.csv"), s).expect("shard rows");
                shard_dirs.push(d);
            }
            assert!(
                owners.iter().all(|&o| o == 1),
                "each run in exactly one shard"
            );
            let whole: String = std::iter::once(header.clone())
                .chain(runs.iter().map(line))
                .map(|l| l + "\n")
                .collect();
            let refs: Vec<&Path> = shard_dirs.iter().map(|p| p.as_path()).collect();
            let out = dir.join("merged");
            let missing = twin::sweep::merge(&spec, &refs, &out).expect("merge");
            assert!(missing.is_empty(), "every run is in a shard: {missing:?}");
            let merged = std::fs::read_to_string(out.join("runs.csv")).expect("merged");
            assert_eq!(merged, whole);
            let _ = std::fs::remove_dir_all(&dir);
        },
    );
}
