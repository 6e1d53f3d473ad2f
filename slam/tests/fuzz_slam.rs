//! Fuzz targets of the SLAM crate (issue #17 item 8): g2o / TORO graph files, vocabulary files,
//! FAST + BRIEF on arbitrary images, F / E / H RANSAC on arbitrary point sets and the pose-graph
//! solver on random graphs. Corpus first (`tests/corpus/`), then generated inputs from a fixed
//! seed; no crash, no input over 10 s, no allocation over 2 GiB (see `fuzz_common`).

#[path = "../../tests/fuzz_common/mod.rs"]
mod fuzz_common;

use fuzz_common::{cases, corpus_bytes, mutate_text, mutations, run_target, CappedAlloc};
use nalgebra::{Matrix3, Vector2};
use proptest::prelude::*;
use slam::geometry::{ransac_essential, ransac_fundamental, ransac_homography, RansacConfig};
use slam::graph::{optimize, parse_graph, Edge, Format, NodeId, PoseGraph, Se2, SolverOptions};

#[global_allocator]
static ALLOC: CappedAlloc = CappedAlloc;

fn graph_target((text, fmt): (String, u8)) {
    let format = [Format::G2o, Format::Toro, Format::Auto][fmt as usize % 3];
    if let Ok(p) = parse_graph(&text, format) {
        let mut g = p.graph;
        if g.validate().is_ok() && g.poses.len() <= 64 {
            let opts = SolverOptions {
                max_iterations: 20,
                ..SolverOptions::default()
            };
            let _ = optimize(&mut g, &opts);
        }
    }
}

#[test]
fn fuzz_g2o_and_toro_files() {
    let mut seeds: Vec<String> = corpus_bytes("g2o")
        .into_iter()
        .chain(corpus_bytes("toro"))
        .map(|b| String::from_utf8_lossy(&b).to_string())
        .collect();
    seeds.push(String::new());
    let n = seeds.len();
    let s2 = seeds.clone();
    let strategy =
        (0..n, mutations(8), any::<u8>()).prop_map(move |(i, m, f)| (mutate_text(&s2[i], &m), f));
    let corpus: Vec<(String, u8)> = seeds.into_iter().map(|s| (s, 2)).collect();
    run_target("graph files", corpus, strategy, cases(10_000), graph_target);
}

fn vocab_target(bytes: Vec<u8>) {
    if let Ok(v) = slam::place::Vocabulary::load(&mut bytes.as_slice()) {
        let d: slam::Descriptor = [0x5555_5555_5555_5555; 4];
        let _ = v.lookup(&d);
        let _ = v.transform(&[d], slam::place::Weighting::TfIdf);
    }
}

#[test]
fn fuzz_vocabulary_files() {
    let seeds = corpus_bytes("vocab");
    assert!(!seeds.is_empty(), "vocabulary corpus");
    let n = seeds.len();
    let s2 = seeds.clone();
    let strategy = (
        0..n,
        proptest::collection::vec((0.0f64..1.0, any::<u8>()), 1..6),
        prop::option::of(0.0f64..1.0),
    )
        .prop_map(move |(i, flips, cut)| {
            let mut b = s2[i].clone();
            for (p, x) in flips {
                let k = ((p * b.len() as f64) as usize).min(b.len().saturating_sub(1));
                if let Some(v) = b.get_mut(k) {
                    *v ^= x;
                }
            }
            if let Some(c) = cut {
                b.truncate((c * b.len() as f64) as usize);
            }
            b
        });
    run_target("vocabulary", seeds, strategy, cases(10_000), vocab_target);
}

/// An image: size and pixels (random noise, a constant, or stripes).
fn image() -> impl Strategy<Value = (usize, usize, Vec<u8>)> {
    (0usize..96, 0usize..96, 0u8..3, any::<u64>()).prop_map(|(w, h, kind, seed)| {
        let mut x = seed | 1;
        let data = (0..w * h)
            .map(|i| match kind {
                0 => {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x >> 24) as u8
                }
                1 => (seed % 256) as u8,
                _ => {
                    if (i % w.max(1)) / 3 % 2 == 0 {
                        255
                    } else {
                        0
                    }
                }
            })
            .collect();
        (w, h, data)
    })
}

fn features_target((w, h, data): (usize, usize, Vec<u8>)) {
    let Ok(img) = slam::GrayImage::new(w, h, data) else {
        return;
    };
    let cfg = slam::features::FeatureConfig::default();
    if let Ok((kp, d)) = slam::features::detect_and_describe(&img, &cfg) {
        assert_eq!(kp.len(), d.len());
        for k in &kp {
            assert!(
                k.x >= 0.0 && k.y >= 0.0 && k.x < w as f64 && k.y < h as f64,
                "{k:?}"
            );
        }
    }
    for t in [0u8, 20, 255] {
        let _ = slam::features::fast::detect_fast(&img, t, true);
    }
}

#[test]
fn fuzz_fast_and_brief_on_arbitrary_images() {
    let seeds = vec![
        (0, 0, vec![]),
        (7, 7, vec![0; 49]),
        (31, 31, vec![255; 961]),
    ];
    run_target("fast+brief", seeds, image(), cases(3_000), features_target);
}

/// A coordinate: ordinary, huge, tiny or non-finite.
fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -500.0f64..500.0,
        1 => prop_oneof![
            Just(0.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(-f64::INFINITY),
            Just(1e308),
            Just(-1e300),
            Just(1e-320)
        ],
    ]
}

/// Point sets: random, or all equal, or collinear, with a few exact duplicates.
fn point_sets() -> impl Strategy<Value = (Vec<Vector2<f64>>, Vec<Vector2<f64>>, u8)> {
    (0usize..60, 0u8..3, any::<u8>()).prop_flat_map(|(n, kind, solver)| {
        (
            proptest::collection::vec((coord(), coord()), n),
            proptest::collection::vec((coord(), coord()), n),
        )
            .prop_map(move |(a, b)| {
                let shape = |v: Vec<(f64, f64)>| -> Vec<Vector2<f64>> {
                    v.into_iter()
                        .enumerate()
                        .map(|(i, (x, y))| match kind {
                            0 => Vector2::new(x, y),
                            1 => Vector2::new(3.0, 4.0),
                            _ => Vector2::new(x, 2.0 * x + (i % 2) as f64 * 1e-12),
                        })
                        .collect()
                };
                (shape(a), shape(b), solver)
            })
    })
}

fn ransac_target((x1, x2, solver): (Vec<Vector2<f64>>, Vec<Vector2<f64>>, u8)) {
    let cfg = RansacConfig {
        max_iters: 200,
        min_inliers: 8,
        ..RansacConfig::default()
    };
    let check = |m: &Matrix3<f64>| assert!(m.iter().all(|v| v.is_finite()), "{m}");
    match solver % 3 {
        0 => {
            if let Ok(r) = ransac_fundamental(&x1, &x2, &cfg) {
                check(&r.model);
                assert_eq!(r.inliers.len(), x1.len());
            }
        }
        1 => {
            let s = |v: &[Vector2<f64>]| v.iter().map(|p| p / 800.0).collect::<Vec<_>>();
            let c = RansacConfig {
                threshold: 1.0 / 800.0,
                ..cfg
            };
            if let Ok(r) = ransac_essential(&s(&x1), &s(&x2), &c) {
                check(&r.model);
                assert_eq!(r.inliers.len(), x1.len());
            }
        }
        _ => {
            if let Ok(r) = ransac_homography(&x1, &x2, &cfg) {
                check(&r.model);
                assert_eq!(r.inliers.len(), x1.len());
            }
        }
    }
}

#[test]
fn fuzz_fundamental_essential_homography_ransac() {
    let seeds = vec![
        (vec![], vec![], 0u8),
        (vec![], vec![], 1),
        (vec![], vec![], 2),
    ];
    run_target(
        "F/E/H RANSAC",
        seeds,
        point_sets(),
        cases(10_000),
        ransac_target,
    );
}

/// Random graphs: up to 30 poses (some far away or degenerate), chains plus random loops, some
/// edges with singular or indefinite information.
fn graphs() -> impl Strategy<Value = GraphInput> {
    (1usize..30).prop_flat_map(|n| {
        (
            proptest::collection::vec((coord(), coord(), -10.0f64..10.0), n),
            proptest::collection::vec(
                (
                    0..n,
                    0..n,
                    (coord(), coord(), -4.0f64..4.0),
                    1e-6f64..1e6,
                    0u8..8,
                ),
                0..2 * n,
            ),
        )
    })
}

/// Poses (x, y, θ) and edges (from, to, measurement, information weight, information kind).
type GraphInput = (Vec<(f64, f64, f64)>, Vec<GraphEdge>);

/// An edge of a [`GraphInput`].
type GraphEdge = (usize, usize, (f64, f64, f64), f64, u8);

fn pose_graph_target((poses, edges): GraphInput) {
    let poses: Vec<Se2> = poses.iter().map(|&(x, y, t)| Se2::new(x, y, t)).collect();
    let edges: Vec<Edge> = edges
        .iter()
        .map(|&(a, b, (x, y, t), w, kind)| {
            let info = match kind {
                0 => Matrix3::zeros(),
                1 => -Matrix3::identity(),
                2 => Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0),
                _ => Matrix3::identity() * w,
            };
            Edge::new(NodeId(a), NodeId(b), Se2::new(x, y, t), info)
        })
        .collect();
    let mut g = PoseGraph::new(poses, edges);
    if g.validate().is_ok() {
        let opts = SolverOptions {
            max_iterations: 30,
            ..SolverOptions::default()
        };
        if optimize(&mut g, &opts).is_ok() {
            assert!(
                g.poses.iter().all(|p| p.is_finite()),
                "a solve returned non-finite poses"
            );
        }
    }
}

#[test]
fn fuzz_pose_graph_on_random_graphs() {
    let square = (
        vec![
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 1.5),
            (1.0, 1.0, 3.0),
            (0.0, 1.0, -1.5),
        ],
        vec![
            (0, 1, (1.0, 0.0, std::f64::consts::FRAC_PI_2), 100.0, 7),
            (1, 2, (1.0, 0.0, std::f64::consts::FRAC_PI_2), 100.0, 7),
            (2, 3, (1.0, 0.0, std::f64::consts::FRAC_PI_2), 100.0, 7),
            (3, 0, (1.0, 0.0, std::f64::consts::FRAC_PI_2), 100.0, 7),
        ],
    );
    run_target(
        "pose graph",
        vec![square],
        graphs(),
        cases(3_000),
        pose_graph_target,
    );
}
