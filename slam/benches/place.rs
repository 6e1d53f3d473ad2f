//! Place-recognition speed (thesis §3.5, §5.4): vocabulary lookup, vocabulary loading,
//! inverted-index queries and vocabulary training.
//!
//! Goals: lookup of 1,000 descriptors in a k = 10, L = 4 tree ≤ 1 ms; a query against 10,000
//! stored frames of ~500 words ≤ 5 ms; loading a k = 10, L = 4 vocabulary well under 10 ms; a
//! relocalization query (the lost keyframe's 500 descriptors quantized with the project's default
//! vocabulary, then the database of 1,000 keyframes queried for its best 5) ≤ 5 ms (#15).

use std::sync::LazyLock;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::place::{
    BowVector, Database, LoopConfig, LoopDetector, PlaceId, VocabConfig, Vocabulary, Weighting,
};
use slam::Descriptor;

fn main() {
    divan::main();
}

fn random_descs(n: usize, seed: u64) -> Vec<Descriptor> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| [rng.random(), rng.random(), rng.random(), rng.random()])
        .collect()
}

/// 100,000 random training descriptors split into 200 "images" of 500.
fn training_images(n: usize) -> Vec<Vec<Descriptor>> {
    random_descs(n, 1).chunks(500).map(|c| c.to_vec()).collect()
}

fn config_10x4() -> VocabConfig {
    let mut cfg = VocabConfig::new(10, 4);
    cfg.kmedoids.restarts = 2;
    cfg.kmedoids.max_iter = 20;
    cfg.kmedoids.medoid_sample_cap = 64;
    cfg.kmedoids.swap_candidate_cap = 64;
    cfg.kmedoids.max_swap_passes = 1;
    cfg
}

static TREE_10X4: LazyLock<Vocabulary> = LazyLock::new(|| {
    let t = std::time::Instant::now();
    let v = Vocabulary::train(&training_images(100_000), &config_10x4()).expect("training");
    eprintln!(
        "[setup] k=10 L=4 tree from 100k descriptors: {} words, {} nodes, trained in {:.2?}",
        v.num_words(),
        v.num_nodes(),
        t.elapsed()
    );
    v
});

static TREE_10X4_BYTES: LazyLock<Vec<u8>> = LazyLock::new(|| {
    let mut b = Vec::new();
    TREE_10X4.save(&mut b).expect("save");
    b
});

static QUERY_DESCS: LazyLock<Vec<Descriptor>> = LazyLock::new(|| random_descs(1000, 2));

/// 10,000 frames of 500 random words over a 10,000-word vocabulary, plus query vectors.
static DATABASE: LazyLock<(Database, Vec<BowVector>)> = LazyLock::new(|| {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let frame = |rng: &mut ChaCha8Rng| {
        let words: Vec<u32> = (0..500).map(|_| rng.random_range(0..10_000)).collect();
        BowVector::from_words(&words, Weighting::Tf, &[])
    };
    let mut db = Database::new();
    for id in 0..10_000 {
        db.add(PlaceId(id), &frame(&mut rng)).expect("unique ids");
    }
    let queries = (0..16).map(|_| frame(&mut rng)).collect();
    (db, queries)
});

#[divan::bench]
fn lookup_1000_descriptors_k10_l4(bencher: divan::Bencher) {
    let tree = &*TREE_10X4;
    let descs = &*QUERY_DESCS;
    bencher.bench(|| tree.lookup_all(divan::black_box(descs)));
}

#[divan::bench]
fn transform_1000_descriptors_k10_l4(bencher: divan::Bencher) {
    let tree = &*TREE_10X4;
    let descs = &*QUERY_DESCS;
    bencher.bench(|| tree.transform(divan::black_box(descs), Weighting::TfIdf));
}

#[divan::bench]
fn load_k10_l4(bencher: divan::Bencher) {
    let bytes = TREE_10X4_BYTES.as_slice();
    bencher.bench(|| Vocabulary::load(&mut divan::black_box(bytes)).expect("load"));
}

#[divan::bench]
fn query_10k_frames_500_words(bencher: divan::Bencher) {
    let (db, queries) = &*DATABASE;
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % queries.len();
        db.query(&queries[i], 10, |_| false)
    });
}

/// The project's default vocabulary (the one `twin run` closes loops with).
const DEFAULT_VOCABULARY: &[u8] = include_bytes!("../../scenarios/vocab/default.voc");

/// A loop detector holding 1,000 keyframes of 500 descriptors each, drawn from one pool of
/// 20,000 (a scene seen again and again: the words repeat across keyframes, so the posting
/// lists are long, as in a mapped room), and 16 query keyframes from the same pool.
static KEYFRAMES_1000: LazyLock<(LoopDetector, Vec<Vec<Descriptor>>)> = LazyLock::new(|| {
    let vocabulary = Vocabulary::load(&mut &DEFAULT_VOCABULARY[..]).expect("default vocabulary");
    let pool = random_descs(20_000, 4);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let keyframe = |rng: &mut ChaCha8Rng| -> Vec<Descriptor> {
        (0..500)
            .map(|_| pool[rng.random_range(0..pool.len())])
            .collect()
    };
    let mut det = LoopDetector::new(vocabulary, LoopConfig::default()).expect("detector");
    for id in 0..1000 {
        det.process(PlaceId(id), &keyframe(&mut rng))
            .expect("increasing ids");
    }
    let queries = (0..16).map(|_| keyframe(&mut rng)).collect();
    (det, queries)
});

#[divan::bench]
fn relocalization_query_1000_keyframes(bencher: divan::Bencher) {
    let (det, queries) = &*KEYFRAMES_1000;
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % queries.len();
        det.scores(PlaceId(2000), divan::black_box(&queries[i]), 5)
    });
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn train_10x2_from_2600(bencher: divan::Bencher) {
    let images = training_images(2600);
    bencher.bench(|| Vocabulary::train(&images, &VocabConfig::new(10, 2)).expect("training"));
}

#[divan::bench(sample_count = 1, sample_size = 1)]
fn train_10x4_from_100k(bencher: divan::Bencher) {
    let images = training_images(100_000);
    bencher.bench(|| Vocabulary::train(&images, &config_10x4()).expect("training"));
}
