//! Loop detection on a synthetic revisit sequence (thesis §3.5, threshold 0.85).
//!
//! The world has 10 "places", each a set of 300 prototype descriptors. A frame of place p
//! re-observes each prototype with probability 0.95 (with `noise_bits` random bit flips) and adds
//! 5 % clutter descriptors seen nowhere else. The robot visits places 0..9 for 3 frames each
//! (ids 0..29) and then returns to place 0 (ids 30, 31). The vocabulary is trained on one
//! clean exploration image per place (as the thesis trained on images of the home).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::place::Weighting;
use slam::place::{
    LoopCandidate, LoopConfig, LoopDetector, PlaceError, PlaceId, VocabConfig, Vocabulary,
};
use slam::Descriptor;

fn random_desc(rng: &mut ChaCha8Rng) -> Descriptor {
    [rng.random(), rng.random(), rng.random(), rng.random()]
}

fn flip(d: &Descriptor, n: usize, rng: &mut ChaCha8Rng) -> Descriptor {
    let mut out = *d;
    for _ in 0..n {
        let b: usize = rng.random_range(0..256);
        out[b / 64] ^= 1 << (b % 64);
    }
    out
}

struct World {
    places: Vec<Vec<Descriptor>>,
}

impl World {
    fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let places = (0..10)
            .map(|_| (0..300).map(|_| random_desc(&mut rng)).collect())
            .collect();
        Self { places }
    }

    fn frame(&self, place: usize, noise_bits: usize, rng: &mut ChaCha8Rng) -> Vec<Descriptor> {
        let mut f = Vec::new();
        for d in &self.places[place] {
            if rng.random_bool(0.95) {
                f.push(flip(d, noise_bits, rng));
            }
        }
        f.extend((0..15).map(|_| random_desc(rng)));
        f
    }
}

/// Place visited by each frame id.
fn sequence() -> Vec<usize> {
    let mut s: Vec<usize> = (0..10).flat_map(|p| [p; 3]).collect();
    s.extend([0, 0]);
    s
}

struct Outcome {
    candidates: Vec<LoopCandidate>,
    /// Best raw score of every frame against older-than-gap frames of a *different* place.
    worst_false: f64,
    /// Best raw score of the revisit frames against the first visit.
    revisit_best: Vec<f64>,
}

fn run(noise_bits: usize, cfg: LoopConfig, vocab_depth: usize) -> Outcome {
    let world = World::new(1);
    let vocab = Vocabulary::train(&world.places, &VocabConfig::new(10, vocab_depth)).unwrap();
    let mut det = LoopDetector::new(vocab, cfg).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let seq = sequence();
    let mut candidates = Vec::new();
    let mut worst_false = 0.0f64;
    let mut revisit_best = Vec::new();
    for (id, &place) in seq.iter().enumerate() {
        let f = world.frame(place, noise_bits, &mut rng);
        for (m, s) in det.scores(PlaceId(id), &f, 100) {
            if seq[m.index()] != place {
                worst_false = worst_false.max(s);
            } else if id >= 30 {
                revisit_best.push(s);
            }
        }
        candidates.extend(det.process(PlaceId(id), &f).unwrap());
    }
    Outcome {
        candidates,
        worst_false,
        revisit_best,
    }
}

fn config() -> LoopConfig {
    LoopConfig {
        exclude_recent: 5,
        ..LoopConfig::default()
    }
}

fn assert_only_revisits(o: &Outcome, threshold: f64) {
    assert!(!o.candidates.is_empty(), "revisit not found");
    for c in &o.candidates {
        assert!(
            c.query >= PlaceId(30) && c.match_id < PlaceId(3),
            "false candidate {c:?}"
        );
        assert!(c.score >= threshold);
    }
    for q in [30, 31] {
        assert!(
            o.candidates.iter().any(|c| c.query == PlaceId(q)),
            "frame {q} missed"
        );
    }
}

#[test]
fn finds_the_revisit_and_nothing_else_clean_descriptors() {
    let o = run(0, config(), 3);
    println!(
        "clean: {} candidates, scores {:?}, worst false {:.3}",
        o.candidates.len(),
        o.candidates
            .iter()
            .map(|c| (c.query, c.match_id, c.score))
            .collect::<Vec<_>>(),
        o.worst_false
    );
    assert_only_revisits(&o, 0.85);
    assert!(o.worst_false < 0.85);
}

#[test]
fn tfidf_weighting_also_finds_only_the_revisit() {
    let o = run(
        0,
        LoopConfig {
            weighting: Weighting::TfIdf,
            ..config()
        },
        3,
    );
    println!(
        "tf-idf: scores {:?}, worst false {:.3}",
        o.candidates
            .iter()
            .map(|c| (c.query, c.match_id, c.score))
            .collect::<Vec<_>>(),
        o.worst_false
    );
    assert_only_revisits(&o, 0.85);
}

/// With 2 flipped bits per descriptor, unstructured random descriptors often descend to a
/// different leaf, so same-place similarity drops well below the thesis 0.85; the revisit stays
/// separated from other places and is found alone at a lower threshold.
#[test]
fn noisy_descriptors_need_a_lower_threshold() {
    let o = run(2, config(), 4);
    println!(
        "noise 2 bits, 10x4 tree at 0.85: {} candidates; revisit scores {:?}, worst false {:.3}",
        o.candidates.len(),
        o.revisit_best,
        o.worst_false
    );
    assert!(o.candidates.is_empty());
    let min_revisit = o.revisit_best.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min_revisit > 0.55 && o.worst_false < 0.3);
    let o = run(
        2,
        LoopConfig {
            min_score: 0.45,
            ..config()
        },
        4,
    );
    println!(
        "noise 2 bits at 0.45: {:?}",
        o.candidates
            .iter()
            .map(|c| (c.query, c.match_id, c.score))
            .collect::<Vec<_>>()
    );
    assert_only_revisits(&o, 0.45);
}

/// Normalized by the previous frame: frame 30 follows a jump from place 9 (similarity to the
/// previous frame below 0.5), so only frame 31 — whose predecessor shows the same place —
/// reports the revisit, with a ratio near 1.
#[test]
fn normalization_by_previous_frame() {
    let o = run(
        0,
        LoopConfig {
            normalize_by_previous: true,
            min_previous_similarity: 0.5,
            ..config()
        },
        3,
    );
    println!(
        "normalized: {:?}",
        o.candidates
            .iter()
            .map(|c| (c.query, c.match_id, c.score))
            .collect::<Vec<_>>()
    );
    assert!(!o.candidates.is_empty());
    for c in &o.candidates {
        assert_eq!(c.query, PlaceId(31));
        assert!(c.match_id < PlaceId(3));
        assert!(c.score > 0.9 && c.score < 1.1, "{}", c.score);
    }
}

#[test]
fn rejects_bad_frame_ids_and_config() {
    let world = World::new(3);
    let vocab = Vocabulary::train(&world.places[..2], &VocabConfig::new(4, 2)).unwrap();
    let bad = LoopConfig {
        min_score: f64::NAN,
        ..config()
    };
    assert!(matches!(
        LoopDetector::new(vocab.clone(), bad),
        Err(PlaceError::InvalidConfig(_))
    ));
    let mut det = LoopDetector::new(vocab, config()).unwrap();
    assert!(det
        .process(PlaceId(4), &world.places[0])
        .unwrap()
        .is_empty());
    assert!(matches!(
        det.process(PlaceId(4), &world.places[0]),
        Err(PlaceError::NonIncreasingFrame {
            id: PlaceId(4),
            previous: PlaceId(4)
        })
    ));
    assert!(det.process(PlaceId(5), &[]).unwrap().is_empty());
    // Exactly the same image, but within the recent window (9 − 4 ≤ 5): no candidate.
    assert!(det
        .process(PlaceId(9), &world.places[0])
        .unwrap()
        .is_empty());
    // Old enough (11 − 4 > 5): found with score 1; frame 9 is too recent, frame 5 is empty.
    let c = det.process(PlaceId(11), &world.places[0]).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!((c[0].query, c[0].match_id), (PlaceId(11), PlaceId(4)));
    assert!((c[0].score - 1.0).abs() < 1e-12);
    assert_eq!(det.database().len(), 4);
}

/// The thesis vocabulary size (10 × 10 = 100 words): other places share many words
/// (similarity up to ~0.75) but the revisit still stands out above 0.85.
#[test]
fn thesis_size_vocabulary_of_100_words() {
    let o = run(0, config(), 2);
    println!(
        "10x2: scores {:?}, worst false {:.3}",
        o.candidates
            .iter()
            .map(|c| (c.query, c.match_id, c.score))
            .collect::<Vec<_>>(),
        o.worst_false
    );
    assert_only_revisits(&o, 0.85);
    assert!(
        o.worst_false > 0.5,
        "100 words should make places look alike"
    );
}
