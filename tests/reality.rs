//! The twin against the thesis's real robot on `scenarios/thesis_real.ron`, seeds 1–3 (the full
//! 20-seed table is `twin reality`, committed under `scenarios/sweeps/results/reality/`).
//! Bounds are ±1.5× the medians measured on seeds 1–3 when this test was written; the thesis's
//! VO figure lies outside the twin's band, and this test records that (README, "The twin against
//! the real robot").

use twin::reality::{band, run_row, THESIS_M};

#[test]
fn thesis_real_seeds_1_to_3_stay_near_the_measured_figures() {
    let s = sim::spec::scenario::Scenario::from_path(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_real.ron"),
    )
    .expect("thesis_real");
    let rows: Vec<_> = (1..=3)
        .map(|seed| run_row(&s, seed).expect("run"))
        .collect();
    let med = |f: fn(&twin::reality::RealityRow) -> f64| band(&rows, f)[1];
    let enc = med(|r| r.encoder_corner_m);
    let vo = med(|r| r.thesis_vo_corner_m);
    let fused = med(|r| r.fused_ate_m);
    println!("encoders {enc:.4} m, thesis VO corner {vo:.4} m, fused ATE {fused:.4} m");
    // Measured medians (seeds 1–3, `blur: Reprojected`): encoders 5.51 cm, thesis VO corner 38.59 cm,
    // fused 3.62 cm.
    for (name, got, measured) in [
        ("encoder corner RMSE", enc, 0.0551),
        ("thesis VO corner RMSE", vo, 0.38589),
        ("fused ATE", fused, 0.0362),
    ] {
        assert!(
            got >= measured / 1.5 && got <= measured * 1.5,
            "{name}: {got} m, measured {measured} m"
        );
    }
    // The thesis's VO figure (10.33 cm) is far below the twin's thesis pipeline: the unrefined
    // 8-point F on the planar boards (README). A change that brings it near must update the README.
    assert!(
        vo > 2.0 * THESIS_M[1],
        "thesis VO {vo} m is now near the thesis's figure"
    );
    // The project's fused estimate beats the thesis pipeline by an order of magnitude.
    assert!(fused < 0.2 * vo);
}
