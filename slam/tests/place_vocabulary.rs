//! Vocabulary tree (thesis §5.4): descent, IDF, file format.

mod common;

use common::{flip, random_desc};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::place::{PlaceError, VocabConfig, Vocabulary};
use slam::Descriptor;

/// Two-level synthetic structure: 10 random top centres, 10 sub-centres each (24 bits away),
/// `m` members per sub-centre within ≤ 3 bits. Returns (sub-centres, members per sub-centre).
fn hierarchy(m: usize, seed: u64) -> (Vec<Descriptor>, Vec<Vec<Descriptor>>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut subs = Vec::new();
    let mut members = Vec::new();
    for _ in 0..10 {
        let top = random_desc(&mut rng);
        for _ in 0..10 {
            let sub = flip(&top, 24, &mut rng);
            let ms: Vec<Descriptor> = (0..m)
                .map(|_| {
                    let r = rng.random_range(0..=3);
                    flip(&sub, r, &mut rng)
                })
                .collect();
            subs.push(sub);
            members.push(ms);
        }
    }
    (subs, members)
}

#[test]
fn ten_by_ten_tree_recovers_the_synthetic_words() {
    let (subs, members) = hierarchy(26, 1); // 2,600 descriptors, the thesis training size
                                            // Five "images", each holding a fifth of every cluster's members.
    let mut images = vec![Vec::new(); 5];
    for ms in &members {
        for (i, d) in ms.iter().enumerate() {
            images[i % 5].push(*d);
        }
    }
    let vocab = Vocabulary::train(&images, &VocabConfig::new(10, 2)).unwrap();
    assert_eq!(vocab.num_words(), 100);
    assert_eq!(vocab.num_nodes(), 111);
    let mut words_used = Vec::new();
    for ms in &members {
        let w = vocab.lookup(&ms[0]);
        for d in ms {
            assert_eq!(
                vocab.lookup(d),
                w,
                "one synthetic cluster split across words"
            );
        }
        words_used.push(w);
    }
    words_used.sort_unstable();
    words_used.dedup();
    assert_eq!(
        words_used.len(),
        100,
        "two synthetic clusters merged into one word"
    );
    // Fresh descriptors near a sub-centre (2 bits) descend to that cluster's leaf.
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for (sub, ms) in subs.iter().zip(&members) {
        let q = flip(sub, 2, &mut rng);
        assert_eq!(vocab.lookup(&q), vocab.lookup(&ms[0]));
    }
    // Every word appears in every image → idf = ln(5/5) = 0.
    assert!(vocab.idf().iter().all(|&v| v == 0.0));
}

#[test]
fn leaf_medoids_descend_to_their_own_leaf_on_unstructured_data() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut data: Vec<Descriptor> = (0..3000).map(|_| random_desc(&mut rng)).collect();
    data.extend_from_within(0..50); // duplicates must not create duplicate words
    let vocab = Vocabulary::train(&[data.clone()], &VocabConfig::new(10, 3)).unwrap();
    assert!(
        vocab.num_words() <= 1000 && vocab.num_words() > 500,
        "{}",
        vocab.num_words()
    );
    for w in 0..vocab.num_words() as u32 {
        let d = vocab.word_descriptor(w).unwrap();
        assert_eq!(vocab.lookup(&d), w);
    }
    assert_eq!(vocab.word_descriptor(vocab.num_words() as u32), None);
}

#[test]
fn idf_counts_images_containing_each_word() {
    let (_, members) = hierarchy(4, 2);
    // Image i contains clusters 0..=i*20+19 (cumulative), so cluster c is in the images
    // i ≥ c / 20: n_c = 5 − c/20.
    let images: Vec<Vec<Descriptor>> = (0..5)
        .map(|i| members[..(i + 1) * 20].iter().flatten().copied().collect())
        .collect();
    let vocab = Vocabulary::train(&images, &VocabConfig::new(10, 2)).unwrap();
    assert_eq!(vocab.num_words(), 100);
    for (c, ms) in members.iter().enumerate() {
        let w = vocab.lookup(&ms[0]) as usize;
        let n_c = 5 - c / 20;
        let expected = (5.0f64 / n_c as f64).ln();
        assert!((vocab.idf()[w] - expected).abs() < 1e-15, "cluster {c}");
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn with_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len() - 8;
    let sum = fnv1a(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
    bytes
}

fn small_vocab() -> Vocabulary {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let images: Vec<Vec<Descriptor>> = (0..4)
        .map(|_| (0..400).map(|_| random_desc(&mut rng)).collect())
        .collect();
    Vocabulary::train(&images, &VocabConfig::new(6, 3)).unwrap()
}

#[test]
fn save_load_round_trip_is_identical() {
    let vocab = small_vocab();
    assert!(vocab.idf().iter().any(|&v| v > 0.0));
    let mut bytes = Vec::new();
    vocab.save(&mut bytes).unwrap();
    assert_eq!(
        bytes.len(),
        28 + vocab.num_nodes() * 40 + vocab.num_words() * 8 + 8
    );
    let loaded = Vocabulary::load(&mut bytes.as_slice()).unwrap();
    assert_eq!(loaded, vocab);
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for _ in 0..2000 {
        let d = random_desc(&mut rng);
        assert_eq!(loaded.lookup(&d), vocab.lookup(&d));
    }
    // Trailing data after the vocabulary is left unread.
    bytes.extend_from_slice(b"next");
    let mut reader = bytes.as_slice();
    assert_eq!(Vocabulary::load(&mut reader).unwrap(), vocab);
    assert_eq!(reader, b"next");
}

#[test]
fn corrupted_files_give_typed_errors() {
    let vocab = small_vocab();
    let mut good = Vec::new();
    vocab.save(&mut good).unwrap();
    let load = |b: &[u8]| Vocabulary::load(&mut &b[..]);

    let mut bad = good.clone();
    bad[0] = b'X';
    assert!(matches!(load(&bad), Err(PlaceError::BadMagic)));

    let mut bad = good.clone();
    bad[8..12].copy_from_slice(&2u32.to_le_bytes());
    assert!(matches!(
        load(&bad),
        Err(PlaceError::UnsupportedVersion {
            found: 2,
            expected: 1
        })
    ));

    for len in [0, 5, 27, 28, 100, good.len() / 2, good.len() - 1] {
        assert!(
            matches!(load(&good[..len]), Err(PlaceError::Truncated)),
            "len {len}"
        );
    }

    let mut bad = good.clone();
    bad[28 + 40 * 3 + 5] ^= 0x10; // one bit of a medoid
    assert!(matches!(load(&bad), Err(PlaceError::Checksum { .. })));
    let mut bad = good.clone();
    let idf_at = good.len() - 16;
    bad[idf_at] ^= 1; // one bit of the last IDF weight
    assert!(matches!(load(&bad), Err(PlaceError::Checksum { .. })));

    // Structurally invalid content with a correct checksum.
    let mut bad = good.clone();
    bad[28 + 32..28 + 36].copy_from_slice(&u32::MAX.to_le_bytes()); // root's first child
    assert!(matches!(
        load(&with_checksum(bad)),
        Err(PlaceError::Corrupt(_))
    ));
    let mut bad = good.clone();
    bad[20..24].copy_from_slice(&u32::MAX.to_le_bytes()); // node count
    assert!(matches!(
        load(&with_checksum(bad)),
        Err(PlaceError::Corrupt(_))
    ));
    let mut bad = good.clone();
    bad[idf_at..idf_at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    assert!(matches!(
        load(&with_checksum(bad)),
        Err(PlaceError::Corrupt(_))
    ));
}

#[test]
fn training_is_deterministic_and_validates_input() {
    assert_eq!(small_vocab(), small_vocab());
    let d = [[1u64, 2, 3, 4]];
    assert!(matches!(
        Vocabulary::train(&[d.to_vec()], &VocabConfig::new(1, 2)),
        Err(PlaceError::InvalidConfig(_))
    ));
    assert!(matches!(
        Vocabulary::train(&[d.to_vec()], &VocabConfig::new(10, 0)),
        Err(PlaceError::InvalidConfig(_))
    ));
    assert!(matches!(
        Vocabulary::train(&[vec![], vec![]], &VocabConfig::new(10, 2)),
        Err(PlaceError::EmptyInput)
    ));
    // One distinct descriptor (repeated): a one-word vocabulary.
    let v = Vocabulary::train(&[vec![d[0]; 30]], &VocabConfig::new(10, 4)).unwrap();
    assert_eq!(v.num_words(), 1);
    assert_eq!(v.lookup(&[0; 4]), 0);
    // Fewer distinct descriptors than k: each becomes a word.
    let few: Vec<Descriptor> = (0..7u64).map(|i| [i, 0, 0, 0]).collect();
    let v = Vocabulary::train(std::slice::from_ref(&few), &VocabConfig::new(10, 2)).unwrap();
    assert_eq!(v.num_words(), 7);
    let mut ids: Vec<u32> = few.iter().map(|d| v.lookup(d)).collect();
    ids.sort_unstable();
    assert_eq!(ids, (0..7).collect::<Vec<u32>>());
}
