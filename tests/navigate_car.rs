//! Navigation of an Ackermann car (`scenarios/navigate_car.ron`): a car cannot turn in place, so
//! `Navigate` follows each plan by pure pursuit on the bicycle model (`sim::nav::car`,
//! δ = atan(2 L sin α / ℓd) clamped to ±δ_max, the servo rate-limited by the simulation). On
//! the truth, on the robot controller's exact tick counts (`Ticks`), on the fused estimator's
//! pose (`Slam`, which reads the steering encoder through `slam::odometry::ackermann`) and on
//! that estimator's own dead reckoning (`Odometry`), seeds 1–5: every goal reached, no
//! collision, and the goal errors (TRUE position when the car believed it had arrived, against
//! the goal) within 1.5× of the measured medians. `cargo test --release --test navigate_car --
//! --nocapture` prints the distributions.

use std::path::Path;

use sim::spec::scenario::Scenario;
use twin::runner::nav_report::NavReport;
use twin::runner::{run_vslam, RunOptions};

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn text() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/navigate_car.ron");
    std::fs::read_to_string(p).expect("scenario text")
}

fn parse(t: &str) -> Result<Scenario, String> {
    Scenario::from_str(t, "navigate_car", Path::new("scenarios")).map_err(|e| e.to_string())
}

fn scenario(on: &str) -> Scenario {
    parse(&text().replace("on: Slam", &format!("on: {on}"))).expect("scenario parses")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn nav_runs(on: &str) -> Vec<NavReport> {
    SEEDS
        .iter()
        .map(|&seed| {
            let opts = RunOptions {
                seed: Some(seed),
                ..Default::default()
            };
            let rec = run_vslam(scenario(on), &opts).expect("run");
            twin::runner::nav_report::nav_report(&rec).expect("a navigate run")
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
    println!("  time s: {:.1?}", col(|r| r.nav_time_s));
}

/// `v` within 1.5× of the measured value either way (a stale README figure fails too).
fn near(v: f64, measured: f64, what: &str) {
    assert!(
        v <= 1.5 * measured && v >= measured / 1.5,
        "{what} {v:.6} outside [{:.6}, {:.6}] (1.5× around the measured {measured})",
        measured / 1.5,
        1.5 * measured
    );
}

#[test]
fn navigate_car_on_truth_ticks_slam_and_odometry() {
    // Measured (seeds 1–5), each run's largest goal error (mm) → the median over seeds:
    // - Truth 0.339, 0.296, 0.151, 0.221, 0.363 → 0.296 mm: the pursuit arc ends on the goal,
    //   the floor set by the 10 Hz steering updates and the servo's 60°/s;
    // - Ticks (the controller's dead reckoning of its exact rear-wheel ticks) 0.433, 0.445,
    //   0.396, 0.382, 0.360 → 0.396 mm;
    // - Slam (the fused VO + Ackermann odometry) 6.548, 2.416, 6.184, 1.878, 7.410 → 6.18 mm;
    // - Odometry (that estimator's dead reckoning of the noisy rear wheels and steering
    //   encoder) 6.686, 5.570, 6.472, 3.737, 9.910 → 6.47 mm.
    // Every goal reached within the 5 cm tolerance, no contact (Dynamic mode: Rapier chassis),
    // least clearance of the true path 57.3–58.0 cm (gate > 50 cm). Gates: 1.5× either way.
    let want = [
        ("Truth", 0.000296),
        ("Ticks", 0.000396),
        ("Slam", 0.00618),
        ("Odometry", 0.00647),
    ];
    let mut medians = Vec::new();
    for (on, measured) in want {
        let reps = nav_runs(on);
        show(&format!("navigate_car on {on}"), &reps);
        let worst: Vec<f64> = reps.iter().map(|r| r.nav_goal_error_max_m).collect();
        println!(
            "  largest goal error mm: {:.3?}",
            worst.iter().map(|v| 1000.0 * v).collect::<Vec<_>>()
        );
        for r in &reps {
            assert_eq!(r.nav_goals_total, 6, "{on}");
            assert_eq!(r.nav_goals_missed, 0, "{on}: a goal was not reached");
            assert_eq!(
                r.nav_goals_success, 6,
                "{on}: a goal outside the 5 cm tolerance"
            );
            assert_eq!(r.nav_collisions, 0, "{on}: collisions");
            assert!(
                r.nav_min_clearance_m > 0.5,
                "{on}: clearance {}",
                r.nav_min_clearance_m
            );
        }
        medians.push((on, median(worst), measured));
    }
    for (on, m, measured) in medians {
        near(m, measured, &format!("{on}: median largest goal error, m"));
    }
}

#[test]
fn navigate_car_on_slam_is_deterministic_whatever_the_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let opts = RunOptions {
            seed: Some(3),
            ..Default::default()
        };
        let rec = pool
            .install(|| run_vslam(scenario("Slam"), &opts))
            .expect("run");
        (
            rec.estimate.clone(),
            rec.truth.clone(),
            rec.navigation.clone(),
        )
    };
    let one = run(1);
    assert_eq!(one.2.len(), 6, "six goals");
    assert_eq!(one, run(2));
}

#[test]
fn bad_navigate_steps_on_a_car_are_errors_naming_the_field() {
    let t = text();
    let pp = "controller: PurePursuit(lookahead_m: 0.45),";
    assert!(t.contains(pp));
    let cases = [
        (pp.to_string(), "motion[0].controller"),
        (
            "controller: TurnThenDrive,".to_string(),
            "motion[0].controller",
        ),
        (
            "controller: PurePursuit(lookahead_m: 0.0),".to_string(),
            "motion[0].controller.lookahead_m",
        ),
        (
            "controller: PurePursuit(lookahead_m: -0.3),".to_string(),
            "motion[0].controller.lookahead_m",
        ),
    ];
    for (to, field) in cases {
        // The first case drops the controller: the default turn-then-drive turns in place.
        let src = if to == pp {
            t.replace(pp, "")
        } else {
            t.replace(pp, &to)
        };
        let e = parse(&src).expect_err(&to);
        assert!(e.contains(field), "{to}: {e}");
        if field == "motion[0].controller" {
            assert!(e.contains("cannot turn in place"), "{e}");
        }
    }
}
