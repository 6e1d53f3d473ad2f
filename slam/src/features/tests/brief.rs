use super::super::blur::Smoothing;
use super::super::brief::*;
use super::super::fast::detect_fast;
use super::super::Keypoint;
use super::texture;
use crate::{hamming, GrayImage, SlamError};

#[test]
fn pattern_is_gaussian_inside_the_disc_and_deterministic() {
    let ex = BriefExtractor::new(BriefConfig::default()).unwrap();
    let p = ex.pattern();
    assert_eq!(p.len(), 256);
    let coords: Vec<f64> = p.iter().flat_map(|t| t.iter().map(|&c| c as f64)).collect();
    assert!(p
        .iter()
        .all(|t| (t[0] as i32).pow(2) + (t[1] as i32).pow(2) <= 225
            && (t[2] as i32).pow(2) + (t[3] as i32).pow(2) <= 225));
    let mean = coords.iter().sum::<f64>() / coords.len() as f64;
    let sd = (coords.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / coords.len() as f64).sqrt();
    // σ = S / 5 = 6.2 px, slightly reduced by clipping to the disc (≈ 5 % of points).
    assert!(
        mean.abs() < 0.6 && (5.4..6.6).contains(&sd),
        "mean {mean} sd {sd}"
    );
    let again = BriefExtractor::new(BriefConfig::default()).unwrap();
    assert_eq!(again.pattern(), p);
    let other = BriefExtractor::new(BriefConfig {
        seed: 1,
        ..BriefConfig::default()
    })
    .unwrap();
    assert_ne!(other.pattern(), p);
    assert!(BriefExtractor::new(BriefConfig {
        patch_size: 30,
        ..BriefConfig::default()
    })
    .is_err());
}

#[test]
fn bits_follow_the_intensity_test() {
    // With no smoothing on the image I = 2x + 3y + 20, bit i = 1 iff 2x1 + 3y1 < 2x2 + 3y2.
    let cfg = BriefConfig {
        smoothing: Smoothing::None,
        steered: false,
        ..BriefConfig::default()
    };
    let ex = BriefExtractor::new(cfg).unwrap();
    let img = GrayImage::from_fn(40, 40, |x, y| (2 * x + 3 * y + 20) as u8);
    let d = ex
        .describe(&img, &[Keypoint::new(20.0, 19.6, 1.0)])
        .unwrap();
    for (i, t) in ex.pattern().iter().enumerate() {
        let (a, b) = (
            2 * t[0] as i32 + 3 * t[1] as i32,
            2 * t[2] as i32 + 3 * t[3] as i32,
        );
        assert_eq!(
            (d.descriptors[0][i / 64] >> (i % 64)) & 1 == 1,
            a < b,
            "bit {i}"
        );
    }
}

#[test]
fn identical_patches_give_distance_zero_and_border_points_are_dropped() {
    let src = texture(80, 80, 1);
    // Paste the 41×41 patch around (30, 30) at (60, 45) of another, different image.
    let mut dst = texture(100, 90, 2);
    for dy in 0..41 {
        for dx in 0..41 {
            dst.set(40 + dx, 25 + dy, src.get(10 + dx, 10 + dy));
        }
    }
    for steered in [false, true] {
        let ex = BriefExtractor::new(BriefConfig {
            steered,
            ..BriefConfig::default()
        })
        .unwrap();
        // Smoothing of radius 3 only sees pixels of the patch within 20 − 3 of its centre.
        let a = ex
            .describe(&src, &[Keypoint::new(30.0, 30.0, 0.0)])
            .unwrap();
        let b = ex
            .describe(&dst, &[Keypoint::new(60.0, 45.0, 0.0)])
            .unwrap();
        assert_eq!(hamming(&a.descriptors[0], &b.descriptors[0]), 0);
        assert_eq!(a.keypoints[0].angle, b.keypoints[0].angle);
        let other = ex
            .describe(&dst, &[Keypoint::new(30.0, 60.0, 0.0)])
            .unwrap();
        assert!(hamming(&a.descriptors[0], &other.descriptors[0]) > 60);
    }
    let ex = BriefExtractor::new(BriefConfig::default()).unwrap();
    let kps = [
        Keypoint::new(14.0, 40.0, 0.0),
        Keypoint::new(15.0, 40.0, 0.0),
        Keypoint::new(64.0, 64.0, 0.0),
        Keypoint::new(65.0, 64.0, 0.0),
        Keypoint::new(40.0, 14.6, 0.0),
    ];
    let d = ex.describe(&src, &kps).unwrap();
    assert_eq!(d.kept, vec![1, 2, 4]);
    assert_eq!(d.descriptors.len(), 3);
    assert!(matches!(
        ex.describe(&GrayImage::filled(30, 60, 0), &kps),
        Err(SlamError::ImageTooSmall { min: 31, .. })
    ));
}

/// Rotates `img` by `theta` about (cx, cy) with bilinear interpolation into a 64×64 patch
/// centred at (32, 32): J(p) = I(R(−θ)(p − c) + c).
fn rotated_patch(img: &GrayImage, cx: f64, cy: f64, theta: f64) -> GrayImage {
    let (s, c) = theta.sin_cos();
    GrayImage::from_fn(64, 64, |x, y| {
        let (u, v) = (x as f64 - 32.0, y as f64 - 32.0);
        let (sx, sy) = (c * u + s * v + cx, -s * u + c * v + cy);
        img.sample_bilinear(sx, sy).round() as u8
    })
}

#[test]
fn steered_brief_survives_a_thirty_degree_rotation() {
    let img = texture(400, 300, 21);
    let kps: Vec<Keypoint> = detect_fast(&img, 20, true)
        .unwrap()
        .into_iter()
        .filter(|k| k.x > 50.0 && k.y > 50.0 && k.x < 350.0 && k.y < 250.0)
        .step_by(3)
        .take(100)
        .collect();
    assert_eq!(kps.len(), 100);
    let centre = [Keypoint::new(32.0, 32.0, 0.0)];
    let mut means = Vec::new();
    for steered in [false, true] {
        let ex = BriefExtractor::new(BriefConfig {
            steered,
            ..BriefConfig::default()
        })
        .unwrap();
        let mut total = 0u32;
        for k in &kps {
            let a = ex
                .describe(&rotated_patch(&img, k.x, k.y, 0.0), &centre)
                .unwrap();
            let b = ex
                .describe(&rotated_patch(&img, k.x, k.y, 30f64.to_radians()), &centre)
                .unwrap();
            total += hamming(&a.descriptors[0], &b.descriptors[0]);
        }
        means.push(total as f64 / kps.len() as f64);
    }
    let (unsteered, steered) = (means[0], means[1]);
    eprintln!("mean Hamming distance after 30°: unsteered {unsteered:.1}, steered {steered:.1}");
    assert!(unsteered > 50.0, "unsteered {unsteered}");
    assert!(
        steered < 0.5 * unsteered,
        "steered {steered} vs unsteered {unsteered}"
    );
}
