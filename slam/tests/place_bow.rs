//! Bag-of-words vectors and the Eq 3.47 similarity.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::place::bow::similarity_dense;
use slam::place::{BowVector, PlaceError, Weighting};

fn random_sparse(rng: &mut ChaCha8Rng, vocab: u32, n: usize) -> Vec<(u32, f64)> {
    (0..n)
        .map(|_| (rng.random_range(0..vocab), rng.random_range(0.0..3.0)))
        .collect()
}

fn dense(v: &[(u32, f64)], len: usize) -> Vec<f64> {
    let mut d = vec![0.0; len];
    for &(w, x) in v {
        d[w as usize] += x;
    }
    d
}

#[test]
fn identical_is_one_disjoint_is_zero() {
    let a = BowVector::from_words(&[1, 5, 5, 9], Weighting::Tf, &[]);
    assert_eq!(a.similarity(&a), 1.0);
    let b = BowVector::from_words(&[2, 3, 3], Weighting::Tf, &[]);
    assert_eq!(a.similarity(&b), 0.0);
    // Scaling does not matter: same histogram shape, twice the counts.
    let a2 = BowVector::from_words(&[9, 5, 1, 5, 1, 9, 5, 5], Weighting::Tf, &[]);
    assert!((a.similarity(&a2) - 1.0).abs() < 1e-15);
    // Half overlap: {1: .5, 2: .5} vs {1: .5, 3: .5} → 0.5.
    let c = BowVector::from_words(&[1, 2], Weighting::Tf, &[]);
    let d = BowVector::from_words(&[1, 3], Weighting::Tf, &[]);
    assert_eq!(c.similarity(&d), 0.5);
    // Empty vectors carry no evidence.
    let e = BowVector::from_words(&[], Weighting::Tf, &[]);
    assert!(e.is_empty());
    assert_eq!(e.similarity(&e), 0.0);
    assert_eq!(a.similarity(&e), 0.0);
}

#[test]
fn tf_and_tfidf_weights() {
    let v = BowVector::from_words(&[3, 1, 3, 3], Weighting::Tf, &[]);
    assert_eq!(v.entries(), &[(1, 0.25), (3, 0.75)]);
    // idf: word 1 → 2.0, word 3 → 1.0: raw (0.25·2, 0.75·1) = (0.5, 0.75) → /1.25.
    let idf = [0.0, 2.0, 0.0, 1.0];
    let v = BowVector::from_words(&[3, 1, 3, 3], Weighting::TfIdf, &idf);
    assert_eq!(v.len(), 2);
    assert!((v.entries()[0].1 - 0.4).abs() < 1e-15 && (v.entries()[1].1 - 0.6).abs() < 1e-15);
    // A word with idf 0 (present in every training image) is dropped; unknown ids get 0.
    let v = BowVector::from_words(&[0, 1, 99], Weighting::TfIdf, &idf);
    assert_eq!(v.entries(), &[(1, 1.0)]);
}

#[test]
fn sparse_formula_equals_eq_3_47_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut worst = 0.0f64;
    for trial in 0..2000 {
        let vocab = [20, 200, 5000][trial % 3];
        let na = rng.random_range(1..300);
        let nb = rng.random_range(1..300);
        let ra = random_sparse(&mut rng, vocab, na);
        let rb = random_sparse(&mut rng, vocab, nb);
        let a = BowVector::from_weights(ra.clone()).unwrap();
        let b = BowVector::from_weights(rb.clone()).unwrap();
        let s = a.similarity(&b);
        // Closed form on the raw (unnormalized) dense histograms.
        let closed = similarity_dense(&dense(&ra, vocab as usize), &dense(&rb, vocab as usize));
        worst = worst.max((s - closed).abs());
        assert!((0.0..=1.0).contains(&s));
        assert_eq!(s, b.similarity(&a), "similarity must be symmetric");
        let sum: f64 = a.entries().iter().map(|e| e.1).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(a.entries().windows(2).all(|w| w[0].0 < w[1].0));
    }
    println!("worst |sparse − closed form| = {worst:e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn invalid_weights_are_rejected() {
    assert!(matches!(
        BowVector::from_weights(vec![(1, -0.5)]),
        Err(PlaceError::InvalidBow(_))
    ));
    assert!(matches!(
        BowVector::from_weights(vec![(1, f64::NAN)]),
        Err(PlaceError::InvalidBow(_))
    ));
    assert!(matches!(
        BowVector::from_weights(vec![(1, f64::INFINITY)]),
        Err(PlaceError::InvalidBow(_))
    ));
    let z = BowVector::from_weights(vec![(1, 0.0), (2, 0.0)]).unwrap();
    assert!(z.is_empty());
    assert_eq!(similarity_dense(&[1.0, -1.0], &[1.0, 0.0]), 0.0);
    assert_eq!(similarity_dense(&[0.0], &[1.0]), 0.0);
    assert_eq!(similarity_dense(&[2.0, 2.0], &[1.0, 1.0]), 1.0);
}
