use super::super::*;
use super::texture;
use crate::{GrayImage, SlamError};

#[test]
fn detect_and_describe_errors_flat_and_shift() {
    let cfg = FeatureConfig::default();
    assert_eq!(cfg.fast.threshold, 20);
    assert_eq!(cfg.fast.max_keypoints, Some(1000));
    assert_eq!(cfg.fast.grid, Some((8, 6)));
    assert!(cfg.brief.steered);
    assert!(matches!(
        detect_and_describe(&GrayImage::filled(30, 100, 0), &cfg),
        Err(SlamError::ImageTooSmall { min: 31, .. })
    ));
    let (k, d) = detect_and_describe(&GrayImage::filled(64, 48, 100), &cfg).unwrap();
    assert!(k.is_empty() && d.is_empty());

    // A frame and the same scene seen shifted by (+3, −2) px (b = a moved right 3, up 2):
    // cross-checked matches must agree
    // with the shift.
    let big = texture(360, 280, 17);
    let a = GrayImage::from_fn(320, 240, |x, y| big.get(x + 10, y + 20));
    let b = GrayImage::from_fn(320, 240, |x, y| big.get(x + 7, y + 22));
    let fc = FeatureConfig {
        fast: FastConfig {
            max_keypoints: Some(500),
            ..FastConfig::default()
        },
        ..cfg
    };
    let (ka, da) = detect_and_describe(&a, &fc).unwrap();
    let (kb, db) = detect_and_describe(&b, &fc).unwrap();
    assert_eq!(ka.len(), da.len());
    assert_eq!(ka.len(), 500);
    assert!(ka
        .iter()
        .all(|k| k.x >= 15.0 && k.y >= 15.0 && k.x <= 304.0 && k.y <= 224.0));
    let m = match_descriptors(&da, &db, &MatchConfig::default());
    let good = m
        .iter()
        .filter(|m| kb[m.train].x - ka[m.query].x == 3.0 && kb[m.train].y - ka[m.query].y == -2.0)
        .count();
    assert!(m.len() > 150, "{} matches", m.len());
    assert!(good as f64 > 0.95 * m.len() as f64, "{good} of {}", m.len());
}
