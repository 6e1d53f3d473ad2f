use super::super::harris::*;
use super::texture;
use crate::GrayImage;

#[test]
fn sobel_on_a_ramp_is_eight_times_the_slope() {
    let img = GrayImage::from_fn(20, 15, |x, y| (10 + 3 * x + 2 * y) as u8);
    let g = sobel(&img).unwrap();
    for y in 1..14 {
        for x in 1..19 {
            assert_eq!(g.gx[y * 20 + x], 24.0);
            assert_eq!(g.gy[y * 20 + x], 16.0);
        }
    }
    assert_eq!(g.gx[0], 0.0);
}

#[test]
fn structure_tensor_on_a_ramp_is_rank_one() {
    let img = GrayImage::from_fn(20, 15, |x, y| (10 + 3 * x + 2 * y) as u8);
    let g = sobel(&img).unwrap();
    let t = structure_tensor_at(&g, 8, 7, &Window::Box { radius: 2 });
    assert_eq!(
        (t.sxx, t.sxy, t.syy),
        (25.0 * 576.0, 25.0 * 384.0, 25.0 * 256.0)
    );
    let tr = 25.0 * 832.0;
    assert!((t.harris(0.04) - (-0.04 * tr * tr)).abs() < 1e-6 * tr * tr);
    assert!(t.min_eigenvalue().abs() < 1e-9 * tr);
    assert!((t.eigenvalues().1 - tr).abs() < 1e-9 * tr);
}

#[test]
fn structure_tensor_of_an_ideal_corner_matches_hand_computation() {
    // Bright quadrant x ≥ 10, y ≥ 10 (100) on 0. By hand: gx(x, y) = 100 c(x) s(y) with
    // c = 1 on x ∈ {9, 10}, s(y) = 0, 1, 3, 4 for y ≤ 8, 9, 10, ≥ 11; gy symmetric. In the 5×5
    // box at (10, 10): Σ gx² = 10⁴ · 2 · (0 + 1 + 9 + 16 + 16) = 840 000 = Σ gy²,
    // Σ gx gy = 10⁴ (s(9) + s(10))² = 160 000; eigenvalues 840 000 ± 160 000.
    let img = GrayImage::from_fn(21, 21, |x, y| if x >= 10 && y >= 10 { 100 } else { 0 });
    let g = sobel(&img).unwrap();
    let t = structure_tensor_at(&g, 10, 10, &Window::Box { radius: 2 });
    assert_eq!((t.sxx, t.sxy, t.syy), (840_000.0, 160_000.0, 840_000.0));
    assert_eq!(t.eigenvalues(), (680_000.0, 1_000_000.0));
    let want = 840_000f64.powi(2) - 160_000f64.powi(2) - 0.04 * 1_680_000f64.powi(2);
    assert!((t.harris(0.04) - want).abs() < 1e-3);
    // The corner beats an edge point of the same image.
    let edge = structure_tensor_at(&g, 16, 10, &Window::Box { radius: 2 });
    assert!(edge.min_eigenvalue() < 1e-6 && edge.harris(0.04) < 0.0);
}

#[test]
fn response_image_matches_pointwise_tensor_and_harris_at() {
    let img = texture(40, 30, 3);
    let g = sobel(&img).unwrap();
    let win = Window::Gaussian {
        sigma_px: 1.2,
        radius: 3,
    };
    let hr = response_image(&img, &win, ResponseKind::Harris { k: 0.05 }).unwrap();
    let st = response_image(&img, &win, ResponseKind::ShiTomasi).unwrap();
    for (x, y) in [(0, 0), (5, 7), (20, 15), (39, 29), (33, 4)] {
        let t = structure_tensor_at(&g, x, y, &win);
        let s = t.sxx.abs() + t.syy.abs() + 1.0;
        assert!((hr.get(x, y) - t.harris(0.05)).abs() < 1e-9 * s * s);
        assert!((st.get(x, y) - t.min_eigenvalue()).abs() < 1e-9 * s);
    }
    // harris_at is the 7×7 box Harris with k = 0.04 (interior points).
    for (x, y) in [(6, 6), (20, 15), (33, 22)] {
        let t = structure_tensor_at(&g, x, y, &Window::Box { radius: 3 });
        let want = t.harris(0.04);
        assert!((harris_at(&img, x, y) as f64 - want).abs() < 1e-5 * want.abs().max(1.0));
    }
    assert_eq!(harris_at(&img, 40, 3), 0.0);
}

#[test]
fn detects_the_four_corners_of_a_square() {
    let img = GrayImage::from_fn(40, 40, |x, y| {
        if (10..30).contains(&x) && (12..28).contains(&y) {
            200
        } else {
            30
        }
    });
    for kind in [ResponseKind::Harris { k: 0.04 }, ResponseKind::ShiTomasi] {
        let cfg = HarrisConfig {
            window: Window::Box { radius: 1 },
            kind,
            threshold: 1e5,
            nms_radius: 2,
        };
        let c = detect_harris(&img, &cfg).unwrap();
        assert_eq!(c.len(), 4, "{kind:?}: {c:?}");
        for (k, (ex, ey)) in c
            .iter()
            .zip([(9.5, 11.5), (29.5, 11.5), (9.5, 27.5), (29.5, 27.5)])
        {
            assert!((k.x - ex).abs() <= 1.0 && (k.y - ey).abs() <= 1.0, "{k:?}");
        }
    }
    assert!(
        detect_harris(&GrayImage::filled(20, 20, 7), &HarrisConfig::default())
            .unwrap()
            .is_empty()
    );
}
