use super::super::subpixel::*;
use crate::GrayImage;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// erf, Abramowitz–Stegun 7.1.26 (|error| < 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let p = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    (1.0 - p * (-x * x).exp()).copysign(x)
}

/// Pixel value of the ±1 step at `c` (sign(u − c)), blurred by a Gaussian PSF of `sigma` and
/// averaged exactly over the pixel [x − ½, x + ½] (∫ erf = t erf t + e^{−t²}/√π).
fn step(x: f64, c: f64, sigma: f64) -> f64 {
    if sigma == 0.0 {
        return 2.0 * (x + 0.5 - c).clamp(0.0, 1.0) - 1.0;
    }
    let k = sigma * std::f64::consts::SQRT_2;
    let f = |t: f64| t * erf(t) + (-t * t).exp() / std::f64::consts::PI.sqrt();
    (f((x + 0.5 - c) / k) - f((x - 0.5 - c) / k)) * k
}

/// Checkerboard corner at (cx, cy) (white where (x − cx)(y − cy) > 0), analytically box-filtered
/// over each pixel after a Gaussian PSF of `sigma` px; the checker is separable, so the value is
/// `130 + 90 S(x) S(y)` with S the filtered step. Optional additive Gaussian noise.
fn corner(cx: f64, cy: f64, sigma: f64, noise: Option<(f64, u64)>) -> GrayImage {
    let mut rng = ChaCha8Rng::seed_from_u64(noise.map_or(0, |n| n.1));
    let n = Normal::new(0.0, noise.map_or(1.0, |n| n.0)).unwrap();
    GrayImage::from_fn(41, 41, |x, y| {
        let v = 130.0 + 90.0 * step(x as f64, cx, sigma) * step(y as f64, cy, sigma);
        let e = if noise.is_some() {
            n.sample(&mut rng)
        } else {
            0.0
        };
        (v + e).round().clamp(0.0, 255.0) as u8
    })
}

#[test]
fn refines_rendered_corner_to_two_hundredths() {
    let cfg = SubPixConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut errs = Vec::new();
    for k in 0..25 {
        let (cx, cy) = if k == 0 {
            (20.0, 20.0)
        } else {
            (
                20.0 + rng.random_range(-1.0..1.0),
                20.0 + rng.random_range(-1.0..1.0),
            )
        };
        let img = corner(cx, cy, 0.7, None);
        let r = refine_corner(&img, cx.round() + 1.0, cy.round() - 1.0, &cfg).unwrap();
        assert!(r.converged, "{r:?}");
        errs.push((r.x - cx).hypot(r.y - cy));
    }
    errs.sort_by(f64::total_cmp);
    eprintln!(
        "sub-pixel error: median {:.4} worst {:.4} px",
        errs[12], errs[24]
    );
    assert!(errs[24] < 0.02, "worst error {}", errs[24]);
}

#[test]
fn resample_mode_reproduces_opencv_corner_subpix() {
    // OpenCV 5.1 cornerSubPix(win 5×5, zero zone off, 40 iterations, eps 0.001) on the same
    // images (pure pixel box filter, no PSF), started at (round(cx) + 1, round(cy) − 1).
    let cfg = SubPixConfig {
        method: SubPixMethod::Resample,
        ..SubPixConfig::default()
    };
    let cases = [
        ((20.37, 19.71), (20.424_326, 19.639_341)),
        ((20.9, 20.1), (20.838_463, 20.161_537)),
        ((21.23, 18.86), (21.305_72, 18.789_225)),
    ];
    for ((cx, cy), (ox, oy)) in cases {
        let img = corner(cx, cy, 0.0, None);
        let r = refine_corner(&img, f64::round(cx) + 1.0, f64::round(cy) - 1.0, &cfg).unwrap();
        assert!((r.x - ox).abs() < 2e-5 && (r.y - oy).abs() < 2e-5, "{r:?}");
    }
}

#[test]
fn noisy_corner_within_a_tenth() {
    let cfg = SubPixConfig::default();
    for seed in 0..5 {
        let (cx, cy) = (20.0 + 0.17 * seed as f64, 20.6 - 0.13 * seed as f64);
        let img = corner(cx, cy, 0.7, Some((3.0, seed)));
        let r = refine_corners(&img, &[(cx.round(), cy.round())], &cfg).unwrap()[0];
        assert!((r.x - cx).hypot(r.y - cy) < 0.1, "{r:?} vs {cx} {cy}");
    }
}

#[test]
fn bad_inputs_are_errors_and_flat_image_does_not_move() {
    let img = corner(20.3, 20.3, 0.7, None);
    let cfg = SubPixConfig::default();
    assert!(refine_corner(&img, f64::NAN, 3.0, &cfg).is_err());
    assert!(refine_corner(&img, -1.0, 3.0, &cfg).is_err());
    assert!(refine_corner(
        &img,
        3.0,
        3.0,
        &SubPixConfig {
            half_window: 0,
            ..cfg
        }
    )
    .is_err());
    assert!(refine_corner(&GrayImage::filled(8, 8, 1), 4.0, 4.0, &cfg).is_err());
    for method in [SubPixMethod::Resample, SubPixMethod::PixelGrid] {
        let c = SubPixConfig { method, ..cfg };
        let r = refine_corner(&GrayImage::filled(30, 30, 9), 14.2, 15.0, &c).unwrap();
        assert_eq!((r.x, r.y, r.converged), (14.2, 15.0, false));
    }
}
