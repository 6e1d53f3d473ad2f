//! Inverted-index database: query results equal brute force over all stored frames.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::place::{BowVector, Database, PlaceError, PlaceId, Weighting};

fn brute_force(
    stored: &[(PlaceId, BowVector)],
    q: &BowVector,
    max: usize,
    exclude: impl Fn(PlaceId) -> bool,
) -> Vec<(PlaceId, f64)> {
    let mut all: Vec<(PlaceId, f64)> = stored
        .iter()
        .filter(|(id, _)| !exclude(*id))
        .map(|(id, v)| (*id, q.similarity(v)))
        .filter(|&(_, s)| s > 0.0)
        .collect();
    all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    all.truncate(max);
    all
}

#[test]
fn query_equals_brute_force_ranking() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let vocab = 3000u32;
    let mut stored: Vec<(PlaceId, BowVector)> = Vec::new();
    let mut db = Database::new();
    // 400 frames in 40 "places": frames of one place share most words.
    let places: Vec<Vec<u32>> = (0..40)
        .map(|_| (0..120).map(|_| rng.random_range(0..vocab)).collect())
        .collect();
    let frame = |rng: &mut ChaCha8Rng, p: usize| -> Vec<u32> {
        let mut w: Vec<u32> = places[p]
            .iter()
            .copied()
            .filter(|_| rng.random_bool(0.8))
            .collect();
        w.extend((0..20).map(|_| rng.random_range(0..vocab)));
        w
    };
    for id in 0..400 {
        let p = rng.random_range(0..40);
        let v = BowVector::from_words(&frame(&mut rng, p), Weighting::Tf, &[]);
        // Ids with gaps, added out of order of value.
        let image_id = PlaceId(1000 + 3 * ((id * 7) % 400));
        db.add(image_id, &v).unwrap();
        stored.push((image_id, v));
    }
    assert_eq!(db.len(), 400);
    // Exact duplicates of a stored vector produce ties broken by id.
    db.add(PlaceId(5), &stored[0].1).unwrap();
    stored.push((PlaceId(5), stored[0].1.clone()));
    for q_i in 0..60 {
        let p = q_i % 40;
        let q = BowVector::from_words(&frame(&mut rng, p), Weighting::Tf, &[]);
        for (max, gap) in [(10, 0usize), (3, 600), (1000, 1)] {
            let excl = |id: PlaceId| (id.index() / 3) % (gap + 1) == 1;
            let got = db.query(&q, max, excl);
            let want = brute_force(&stored, &q, max, excl);
            assert_eq!(got, want, "query {q_i} max {max}");
        }
    }
    let top = db.query(&stored[0].1, 2, |_| false);
    assert!((top[0].1 - 1.0).abs() < 1e-12);
    assert_eq!(top[0].1, top[1].1);
    assert_eq!(top[0].0, PlaceId(5), "ties broken by increasing id");
}

#[test]
fn tfidf_vectors_and_query_older() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let idf: Vec<f64> = (0..500).map(|_| rng.random_range(0.0..3.0)).collect();
    let mut db = Database::new();
    let mut stored = Vec::new();
    for id in 0..100 {
        let words: Vec<u32> = (0..60).map(|_| rng.random_range(0..500)).collect();
        let v = BowVector::from_words(&words, Weighting::TfIdf, &idf);
        db.add(PlaceId(id), &v).unwrap();
        stored.push((PlaceId(id), v));
    }
    let q = stored[50].1.clone();
    // Older than 70 by at least 10 → ids ≤ 60.
    let got = db.query_older(&q, 200, PlaceId(70), 10);
    assert_eq!(got, brute_force(&stored, &q, 200, |id| id > PlaceId(60)));
    assert_eq!(got[0].0, PlaceId(50));
    assert!((got[0].1 - 1.0).abs() < 1e-12);
    assert!(got.iter().all(|&(id, _)| id <= PlaceId(60)));
    assert!(db.query(&q, 0, |_| false).is_empty());
    assert!(Database::new().query(&q, 5, |_| false).is_empty());
    assert!(matches!(
        db.add(PlaceId(7), &q),
        Err(PlaceError::DuplicateId(PlaceId(7)))
    ));
    assert_eq!(db.len(), 100);
}
