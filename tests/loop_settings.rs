//! #10: the loop settings of `scenarios/umbmark.ron` (keypoint noise alone, the precision bound
//! and the graph check) against the library defaults on the other loop scenarios, and the loop
//! precision on `thesis_real`: the figures of the README's UMBmark and thesis_real sections.
//! Each seed is one simulation feeding both settings. The runs are deterministic, so the
//! counts are exact and the ATE medians are held within 2 % of their measured values.

use std::path::Path;

use slam::vo::VslamConfig;
use twin::runner::report::{report, RunReport};
use twin::runner::run_vslam_shared;

fn scenario(name: &str, seed: u64) -> sim::spec::scenario::Scenario {
    let mut s = sim::spec::scenario::Scenario::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .expect("scenario");
    s.seed = seed;
    s
}

/// The scenario's configuration with loops on: the defaults, and umbmark's settings.
fn settings(s: &sim::spec::scenario::Scenario) -> (VslamConfig, VslamConfig) {
    let mut base = twin::bridge::slam_config(s).expect("config");
    base.loop_closure.enabled = true;
    let mut umb = base.clone();
    umb.loop_closure.model_error_px = 0.0;
    umb.loop_closure.max_sigma_m = Some(0.025);
    umb.loop_closure.max_sigma_deg = Some(1.0);
    umb.loop_closure.residual_chi2 = Some(16.27);
    (base, umb)
}

/// Both settings on seeds `seeds` of `name`.
fn runs(name: &str, seeds: std::ops::RangeInclusive<u64>) -> Vec<(RunReport, RunReport)> {
    seeds
        .map(|seed| {
            let s = scenario(name, seed);
            let cal = twin::bridge::true_calibration(&s);
            let (base, umb) = settings(&s);
            let recs = run_vslam_shared(s, &[(cal, base), (cal, umb)], false).expect("run");
            (report(&recs[0], 10), report(&recs[1], 10))
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn near(what: &str, got: f64, measured: f64) {
    assert!(
        (got - measured).abs() <= 0.02 * measured,
        "{what}: {got} (measured {measured})"
    );
}

fn median_ate(r: &[(RunReport, RunReport)], umb: bool) -> f64 {
    median(
        r.iter()
            .map(|(b, u)| if umb { u.ate_rmse_m } else { b.ate_rmse_m })
            .collect(),
    )
}

/// The thesis square's one-wall revisit: keypoint noise alone is over-confident there (loop NEES
/// median 0.5–26 per seed) and the umbmark settings make the estimate worse, which is why they
/// are not the defaults.
#[test]
fn thesis_square_is_worse_on_the_umbmark_settings() {
    let r = runs("thesis_square.ron", 1..=5);
    let (b, u) = (median_ate(&r, false), median_ate(&r, true));
    println!(
        "thesis_square median ATE {:.2} → {:.2} cm",
        100.0 * b,
        100.0 * u
    );
    near("default", b, 0.0055);
    near("umbmark settings", u, 0.0080);
    for (_, u) in &r {
        assert_eq!(u.loops_false, 0);
        let nees: Vec<f64> = u.loop_errors.iter().filter_map(|e| e.nees).collect();
        assert!(!nees.is_empty() && median(nees) > 0.4);
    }
}

/// `corridor_loop`: about the same ATE, and seed 1's two false loops are gone.
#[test]
fn corridor_loop_on_the_umbmark_settings() {
    let r = runs("corridor_loop.ron", 1..=5);
    let (b, u) = (median_ate(&r, false), median_ate(&r, true));
    println!(
        "corridor_loop median ATE {:.2} → {:.2} cm",
        100.0 * b,
        100.0 * u
    );
    near("default", b, 0.0347);
    near("umbmark settings", u, 0.0358);
    let false_loops: Vec<(usize, usize)> = r
        .iter()
        .map(|(b, u)| (b.loops_false, u.loops_false))
        .collect();
    assert_eq!(false_loops, [(2, 0), (0, 0), (0, 0), (0, 0), (0, 0)]);
    let worst: Vec<f64> = r[0]
        .0
        .loop_errors
        .iter()
        .filter(|e| !e.is_true())
        .map(|e| e.translation_m)
        .collect();
    assert!(worst.len() == 2 && worst.iter().all(|&t| (0.07..0.14).contains(&t)));
}

/// `thesis_real`, seeds 1–10: with the defaults 6 loops close, one per seed on 6 seeds, and 3
/// of them are false (13.6–20.4 cm off) with NEES 10.8–177 (over-confident); the umbmark
/// settings close 4, one false, and raise the median ATE.
#[test]
fn thesis_real_loop_precision() {
    let r = runs("thesis_real.ron", 1..=10);
    let closed: usize = r.iter().map(|(b, _)| b.loops_closed).sum();
    let wrong: Vec<f64> = r
        .iter()
        .flat_map(|(b, _)| b.loop_errors.iter().filter(|e| !e.is_true()))
        .map(|e| e.translation_m)
        .collect();
    let nees: Vec<f64> = r
        .iter()
        .flat_map(|(b, _)| b.loop_errors.iter().filter_map(|e| e.nees))
        .collect();
    println!("thesis_real: {closed} loops, false {wrong:?}, NEES {nees:?}");
    assert_eq!(closed, 6);
    assert_eq!(wrong.len(), 3);
    assert!(
        wrong.iter().all(|&t| (0.13..0.21).contains(&t)),
        "{wrong:?}"
    );
    assert!(nees.len() == 6 && nees.iter().all(|&d| (10.0..180.0).contains(&d)));
    let (uc, uf): (usize, usize) = r.iter().fold((0, 0), |a, (_, u)| {
        (a.0 + u.loops_closed, a.1 + u.loops_false)
    });
    assert_eq!((uc, uf), (4, 1));
    let (b, u) = (median_ate(&r, false), median_ate(&r, true));
    println!(
        "thesis_real median ATE {:.2} → {:.2} cm",
        100.0 * b,
        100.0 * u
    );
    near("default", b, 0.0188);
    near("umbmark settings", u, 0.0264);
}
