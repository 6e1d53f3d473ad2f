//! Navigation gates (the "Navigation on the SLAM estimate" issue): `scenarios/navigate_square.ron`
//! and `scenarios/navigate_boxes.ron` on the fused estimator's pose (`Slam`), on that
//! estimator's own dead reckoning of the noisy encoder readings (`Odometry`), on the robot
//! controller's exact tick counts (`Ticks`) and on the truth. Every number is the TRUE
//! position at the instant the robot believed it had arrived, against the goal; medians over
//! seeds 1–5. `cargo test --release --test navigation -- --nocapture` prints the distributions.

use std::path::Path;

use sim::simulation::Simulation;
use sim::spec::scenario::Scenario;
use twin::runner::nav_report::NavReport;
use twin::runner::report::report;
use twin::runner::{run_vslam, RunOptions};

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn text(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    std::fs::read_to_string(p).expect("scenario text")
}

fn scenario(name: &str, on: &str) -> Scenario {
    let t = text(name).replace("on: Slam", &format!("on: {on}"));
    Scenario::from_str(&t, name, Path::new("scenarios")).expect("scenario parses")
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

fn nav_runs(name: &str, on: &str) -> Vec<NavReport> {
    nav_runs_with_consistency(name, on)
        .into_iter()
        .map(|(r, _)| r)
        .collect()
}

/// How far the estimator's reported position covariance P (its 2 × 2 block) is from the
/// truth over one run: the mean position NEES e_xyᵀ P⁻¹ e_xy over frames (2 for a consistent
/// filter) and the largest |e_xy| / √λ_max(P), the k a belief-space margin k·σ would have needed.
/// Also the VO heading changes the fusion accepted (keyframe steps with `Status::Tracking`):
/// the sum of z² = (Δθ_vo − Δθ_true)² / r, r the VSLAM's own variance σ₀² + (k·|Δθ_vo|)² (its
/// default `vo_heading_sigma_deg` and `vo_heading_sigma_rel`), and their number.
#[derive(Debug, Clone, Copy)]
struct Consistency {
    mean_nees: f64,
    max_error_over_sigma: f64,
    vo_z2_sum: f64,
    vo_steps: usize,
}

fn consistency(rec: &twin::runner::RunRecord) -> Consistency {
    let (mut sum, mut n, mut k_max) = (0.0, 0usize, 0.0f64);
    for (i, p) in rec.estimate_cov.iter().enumerate() {
        let e = (rec.estimate[i] - rec.truth[i])
            .fixed_rows::<2>(0)
            .into_owned();
        let p2 = p.fixed_view::<2, 2>(0, 0).into_owned();
        let Some(inv) = p2.try_inverse() else {
            continue; // the start, where P = 0
        };
        sum += (e.transpose() * inv * e)[0];
        n += 1;
        let sigma = p2.symmetric_eigenvalues().max().sqrt();
        k_max = k_max.max(e.norm() / sigma);
    }
    let cfg = slam::vo::VslamConfig::default();
    let wrap = slam::se2::wrap_angle;
    let keyframes: Vec<usize> = (0..rec.keyframe.len())
        .filter(|&i| rec.keyframe[i])
        .collect();
    let (mut vo_z2_sum, mut vo_steps) = (0.0, 0usize);
    for w in keyframes.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !matches!(rec.results[b].status, slam::vo::Status::Tracking { .. }) {
            continue;
        }
        let truth = wrap(rec.truth[b][2] - rec.truth[a][2]);
        let vo = wrap(rec.results[b].vo_open_loop[2] - rec.results[a].vo_open_loop[2]);
        let r = cfg.vo_heading_sigma_deg.to_radians().powi(2)
            + (cfg.vo_heading_sigma_rel * vo.abs()).powi(2);
        vo_z2_sum += wrap(vo - truth).powi(2) / r;
        vo_steps += 1;
    }
    Consistency {
        mean_nees: sum / n.max(1) as f64,
        max_error_over_sigma: k_max,
        vo_z2_sum,
        vo_steps,
    }
}

/// The pooled mean z² of the accepted VO heading changes (1 when the VO heading model holds).
fn vo_mean_z2(cons: &[Consistency]) -> f64 {
    let n: usize = cons.iter().map(|c| c.vo_steps).sum();
    cons.iter().map(|c| c.vo_z2_sum).sum::<f64>() / n.max(1) as f64
}

fn nav_runs_with_consistency(name: &str, on: &str) -> Vec<(NavReport, Consistency)> {
    SEEDS
        .iter()
        .map(|&seed| {
            let opts = RunOptions {
                seed: Some(seed),
                ..Default::default()
            };
            let rec = run_vslam(scenario(name, on), &opts).expect("run completes");
            let nav = report(&rec, 10).navigation.expect("a navigation report");
            (nav, consistency(&rec))
        })
        .collect()
}

fn show(what: &str, reps: &[NavReport]) {
    let col = |f: fn(&NavReport) -> f64| reps.iter().map(f).collect::<Vec<f64>>();
    println!("{what} over seeds {SEEDS:?}");
    println!(
        "  goal error max cm: {:.2?}",
        col(|r| 100.0 * r.nav_goal_error_max_m)
    );
    println!(
        "  goal error median cm: {:.2?}",
        col(|r| 100.0 * r.nav_goal_error_median_m)
    );
    println!("  goals missed: {:?}", col(|r| r.nav_goals_missed as f64));
    println!(
        "  goals within tolerance: {:?}",
        col(|r| r.nav_goals_success as f64)
    );
    println!("  collisions: {:?}", col(|r| r.nav_collisions as f64));
    println!(
        "  min clearance cm: {:.2?}",
        col(|r| 100.0 * r.nav_min_clearance_m)
    );
    println!("  path / planned: {:.3?}", col(|r| r.nav_path_ratio));
}

/// `v` within 1.5× of the measured value either way (a stale README figure fails too).
fn near(v: f64, measured: f64, what: &str) {
    assert!(
        v <= 1.5 * measured && v >= measured / 1.5,
        "{what} {v:.5} outside [{:.5}, {:.5}] (1.5× around the measured {measured})",
        measured / 1.5,
        1.5 * measured
    );
}

fn every_goal_reached_without_collision(reps: &[NavReport], what: &str) {
    for r in reps {
        assert_eq!(r.nav_goals_missed, 0, "{what}: a goal was not reached");
        assert_eq!(r.nav_collisions, 0, "{what}: collisions");
    }
}

#[test]
fn navigate_square_on_slam_odometry_ticks_and_truth() {
    let (slam, cons): (Vec<NavReport>, Vec<Consistency>) =
        nav_runs_with_consistency("navigate_square.ron", "Slam")
            .into_iter()
            .unzip();
    show("navigate_square on Slam", &slam);
    // On the boards the VO heading model holds: mean z² of the accepted VO heading changes
    // measured 0.66 over 342 keyframe steps (against 5.32 in the box room); the position NEES
    // 2.31, 0.81, 3.36, 0.61, 2.54 (median 2.31, 2 when consistent).
    let z2 = vo_mean_z2(&cons);
    println!("  position consistency: {cons:.2?}; VO heading mean z² {z2:.2}");
    near(z2, 0.66, "Slam: mean z² of the accepted VO heading changes");
    let odo = nav_runs("navigate_square.ron", "Odometry");
    show("navigate_square on Odometry", &odo);
    let ticks = nav_runs("navigate_square.ron", "Ticks");
    show("navigate_square on Ticks", &ticks);
    let truth = nav_runs("navigate_square.ron", "Truth");
    show("navigate_square on Truth", &truth);
    let all = [
        (&slam, "Slam"),
        (&odo, "Odometry"),
        (&ticks, "Ticks"),
        (&truth, "Truth"),
    ];
    for (reps, what) in all {
        every_goal_reached_without_collision(reps, what);
        assert!(reps.iter().all(|r| r.nav_goals_total == 8), "{what}");
    }
    let med = |reps: &[NavReport]| median(reps.iter().map(|r| r.nav_goal_error_max_m).collect());
    // The gate: median over seeds of each run's largest goal error ≤ 2 cm.
    // Measured (seeds 1–5): max 0.82, 2.44, 3.44, 1.14, 1.64 cm → median 1.64 cm.
    let m = med(&slam);
    assert!(m <= 0.02, "median largest goal error {m} m > 2 cm");
    near(m, 0.0164, "Slam: median largest goal error, m");
    // The estimator's own dead reckoning (Eq 2.30 on the noisy RPM windows the SLAM is given,
    // σ 1.144 RPM), fed back as the SLAM is: measured 6.61, 8.37, 2.91, 2.65, 3.56
    // cm → median 3.56 cm: the fused VO + odometry (1.64 cm) halves it.
    near(med(&odo), 0.0356, "Odometry: median largest goal error, m");
    // The robot's own controller on exact tick counts with the nominal geometry equal to the
    // true one (no E_d, E_b here): measured 0.05, 0.08, 0.05, 0.07, 0.05 cm → median 0.05 cm. It says
    // nothing of the estimators: it is the floor set by the controller and the arrival rule.
    near(med(&ticks), 0.0005, "Ticks: median largest goal error, m");
    // A perfect localiser: measured 0.05, 0.07, 0.04, 0.08, 0.06 cm → median 0.06 cm.
    near(med(&truth), 0.0006, "Truth: median largest goal error, m");
    // Turn-then-drive drives the plan nearly exactly: path at most 3 % longer than planned.
    for r in slam.iter().chain(&odo).chain(&ticks).chain(&truth) {
        assert!(
            (1.0..1.03).contains(&r.nav_path_ratio),
            "{}",
            r.nav_path_ratio
        );
    }
}

#[test]
fn navigate_boxes_on_truth_slam_odometry_and_ticks() {
    let truth = nav_runs("navigate_boxes.ron", "Truth");
    show("navigate_boxes on Truth", &truth);
    let (slam, cons): (Vec<NavReport>, Vec<Consistency>) =
        nav_runs_with_consistency("navigate_boxes.ron", "Slam")
            .into_iter()
            .unzip();
    show("navigate_boxes on Slam", &slam);
    println!("  position consistency: {cons:.2?}");
    let odo = nav_runs("navigate_boxes.ron", "Odometry");
    show("navigate_boxes on Odometry", &odo);
    let ticks = nav_runs("navigate_boxes.ron", "Ticks");
    show("navigate_boxes on Ticks", &ticks);
    every_goal_reached_without_collision(&truth, "Truth");
    every_goal_reached_without_collision(&slam, "Slam");
    every_goal_reached_without_collision(&ticks, "Ticks");
    // On the truth the planner's 8 cm margin is kept to within a cell: measured clearance
    // 8.50–8.83 cm (gate ≥ 5 cm), goal errors ≤ 0.22 cm.
    for r in &truth {
        assert!(r.nav_min_clearance_m >= 0.05, "{}", r.nav_min_clearance_m);
        assert!(r.nav_min_clearance_m >= 0.08 - 0.02 * std::f64::consts::SQRT_2);
        assert!(r.nav_goal_error_max_m < 0.005, "{}", r.nav_goal_error_max_m);
    }
    // On the SLAM the clearance gate (≥ 5 cm) is NOT met: the fused estimate in this world is
    // off by 2–9 cm (ATE), and the robot keeps its margin around where it believes it is.
    // Measured clearance 4.57, 5.64, 4.27, 1.66, 6.34 cm → median 4.57 cm (0.43 cm short);
    // largest goal errors 7.58, 5.20, 7.93, 13.47, 3.54 cm → median 7.58 cm.
    let c = median(slam.iter().map(|r| r.nav_min_clearance_m).collect());
    near(c, 0.0457, "Slam: median least clearance, m");
    let e = median(slam.iter().map(|r| r.nav_goal_error_max_m).collect());
    near(e, 0.0758, "Slam: median largest goal error, m");
    // Why the margin is not kept, and why inflating the plan by k·σ of the estimator's own
    // position covariance (belief-space planning) is no fix with this estimator: that
    // covariance is over-confident here. Mean position NEES over the frames (2 when
    // consistent) measured 5.90, 3.73, 1.19, 14.84, 1.78 → median 3.73; the largest
    // |error| / σ_max 3.62, 3.72, 2.53, 4.77, 3.05 → median 3.62, while σ_max itself reaches
    // 3.8–6.5 cm late in the runs: a k·σ margin covering the error (3.62 × 5 cm ≈ 18 cm) is more
    // than the 13.9 cm of slack each side of the 68 cm gap between the two far boxes (and the
    // 43–45 cm passages by the walls have 1.5–2.5 cm). The error is a heading error (−4.4° at the end of seed 4) from
    // visual heading changes the χ² gate accepts: e.g. seed 4's keyframe step at t = 2.0 s,
    // true Δθ 0.04°, VO −1.18° from a 620-inlier homography of the box ahead.
    // The VO heading model (σ₀ 0.03°, k 0.01, fitted on the thesis square) does not hold in
    // this room: over the 665 accepted keyframe steps of seeds 1–5 the mean z² is 5.32 (1 when
    // consistent; 0.66 on navigate_square's 342), per seed 1.09, 12.6, 0.58, 11.1, 1.04 (a few
    // large errors in seeds 2 and 4); the rms error while driving 0.101° against 0.020° on the
    // square.
    let z2 = vo_mean_z2(&cons);
    let steps: usize = cons.iter().map(|c| c.vo_steps).sum();
    println!("  accepted VO heading steps {steps}, mean z² {z2:.2}");
    near(z2, 5.32, "Slam: mean z² of the accepted VO heading changes");
    let nees = median(cons.iter().map(|c| c.mean_nees).collect());
    near(nees, 3.73, "Slam: median of the mean position NEES");
    assert!(
        nees > 2.0,
        "the covariance is over-confident (mean NEES {nees} > 2)"
    );
    let k = median(cons.iter().map(|c| c.max_error_over_sigma).collect());
    near(k, 3.62, "Slam: median largest error / σ");
    // On the estimator's own dead reckoning (noisy RPM windows, no vision) the heading drifts
    // over the 5 goals: every goal is believed reached, but the robot meets the boxes in 3 of 5
    // seeds (12, 0, 0, 3, 1 contacts; one collision pushes seed 1 off by metres). Largest goal
    // errors 311.48, 15.33, 15.62, 94.80, 24.22 cm → median 24.22 cm.
    for r in &odo {
        assert_eq!(r.nav_goals_missed, 0, "Odometry: a goal was not reached");
    }
    let hits = odo.iter().filter(|r| r.nav_collisions > 0).count();
    assert!(
        (2..=4).contains(&hits),
        "Odometry: {hits} seeds collided (measured 3)"
    );
    let e = median(odo.iter().map(|r| r.nav_goal_error_max_m).collect());
    near(e, 0.2422, "Odometry: median largest goal error, m");
    // On exact ticks, as on the truth: largest errors 0.21, 0.08, 0.10, 0.20, 0.04 cm →
    // median 0.10 cm, clearance 8.51–8.83 cm.
    let e = median(ticks.iter().map(|r| r.nav_goal_error_max_m).collect());
    near(e, 0.0010, "Ticks: median largest goal error, m");
    for r in &ticks {
        assert!(r.nav_min_clearance_m >= 0.05, "{}", r.nav_min_clearance_m);
    }
}

#[test]
fn navigation_on_slam_is_deterministic() {
    let run = || {
        let opts = RunOptions {
            seed: Some(3),
            ..Default::default()
        };
        let rec = run_vslam(scenario("navigate_square.ron", "Slam"), &opts).expect("run");
        (
            rec.estimate.clone(),
            rec.truth.clone(),
            rec.navigation.clone(),
        )
    };
    assert_eq!(run(), run());
}

#[test]
fn a_drive_into_the_wall_is_one_collision_and_the_square_none() {
    let t = text("thesis_square.ron");
    let into_wall =
        twin::scenario::replace_motion(&t, "[Straight(metres: 2.5, rpm: 30.0)]").expect("motion");
    let count = |src: &str| {
        let sc = Scenario::from_str(src, "t", Path::new("scenarios")).expect("scenario");
        let mut sim = Simulation::new(&sc).expect("sim");
        while sim.advance_frame().is_some() {}
        sim.collisions()
    };
    // The wall is 1.8 m ahead: the chassis (radius 0.12 m) meets it at 1.68 m and stays
    // against it; one contact that begins once.
    assert_eq!(count(&into_wall), 1);
    assert_eq!(count(&t), 0);
}

#[test]
fn bad_navigate_steps_are_errors_naming_the_field() {
    let t = text("thesis_square.ron");
    let cases = [
        ("goals: []", "motion[0].goals"),
        ("goals: [(9.0, 0.0)]", "motion[0].goals[0]"),
        ("goals: [(1.75, 0.0)]", "motion[0].goals[0]"),
        (
            "goals: [(0.5, 0.0)], tolerance_m: 0.0",
            "motion[0].tolerance_m",
        ),
        ("goals: [(0.5, 0.0)], rpm: -1.0", "motion[0].rpm"),
        ("goals: [(0.5, 0.0)], cell_m: 0.0", "motion[0].cell_m"),
        ("goals: [(0.5, 0.0)], margin_m: -0.1", "motion[0].margin_m"),
        (
            "goals: [(0.5, 0.0)], controller: PurePursuit(lookahead_m: 0.0)",
            "motion[0].controller.lookahead_m",
        ),
    ];
    for (fields, field) in cases {
        // Later duplicates of tolerance_m / rpm are not allowed by RON, so defaults come last.
        let mut f = fields.to_string();
        for (k, v) in [("tolerance_m", "0.02"), ("rpm", "20.0")] {
            if !f.contains(k) {
                f += &format!(", {k}: {v}");
            }
        }
        let m = format!("[Navigate({f}, on: Odometry)]");
        let src = twin::scenario::replace_motion(&t, &m).expect("motion");
        let e = Scenario::from_str(&src, "t", Path::new("scenarios"))
            .expect_err(fields)
            .to_string();
        assert!(e.contains(field), "{fields}: {e}");
    }
    let many: Vec<String> = (0..1001).map(|_| "(0.5, 0.0)".to_string()).collect();
    let m = format!(
        "[Navigate(goals: [{}], tolerance_m: 0.02, rpm: 20.0, on: Truth)]",
        many.join(", ")
    );
    let src = twin::scenario::replace_motion(&t, &m).expect("motion");
    let e = Scenario::from_str(&src, "t", Path::new("scenarios"))
        .expect_err("too many")
        .to_string();
    assert!(e.contains("motion[0].goals") && e.contains("1001"), "{e}");
}
