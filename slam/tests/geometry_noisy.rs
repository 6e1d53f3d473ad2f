//! Noisy data: 0.5 px Gaussian noise, 30 % outliers, 200 matches, 100 seeded trials per case.
mod geometry_synth;

use geometry_synth::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::geometry::{estimate_two_view, refine_relative_pose, ModelKind, Solver, TwoViewConfig};
use slam::Calibration;

struct Stats {
    rot_deg: Vec<f64>,
    t_deg: Vec<f64>,
    recall: Vec<f64>,
    oracle_rot_deg: Vec<f64>,
    oracle_t_deg: Vec<f64>,
    failures: usize,
}

fn run(solver: Solver, robot: bool, threshold_px: f64, seed: u64) -> Stats {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = Stats {
        rot_deg: vec![],
        t_deg: vec![],
        recall: vec![],
        oracle_rot_deg: vec![],
        oracle_t_deg: vec![],
        failures: 0,
    };
    for trial in 0..100 {
        let (r, t) = if robot {
            let fwd = rng.random_range(0.05..0.10);
            let yaw = rng.random_range(-5.0_f64..5.0).to_radians();
            robot_motion(fwd, yaw)
        } else {
            let b = rng.random_range(0.2..0.5);
            generic_motion(&mut rng, 0.2, b)
        };
        let s = make_scene(
            &mut rng,
            &cal,
            r,
            t,
            200,
            0.5,
            0.3,
            Structure::Depths(1.0, 4.0),
        );
        let cfg = TwoViewConfig {
            solver,
            threshold_px,
            seed: trial,
            ..Default::default()
        };
        match estimate_two_view(&s.x1, &s.x2, &cal, &cal, &cfg) {
            Ok(res) if !res.pure_rotation && res.model != ModelKind::Homography => {
                st.rot_deg.push(rot_err(&res.r, &r).to_degrees());
                st.t_deg.push(dir_err(&res.t_unit, &t).to_degrees());
                let n_true = s.inlier.iter().filter(|&&b| b).count();
                let hit = (0..s.inlier.len())
                    .filter(|&i| s.inlier[i] && res.inliers[i])
                    .count();
                st.recall.push(hit as f64 / n_true as f64);
                // Oracle: maximum-likelihood (Sampson) refinement from the truth on the true inliers.
                let n1: Vec<_> = s.x1.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
                let n2: Vec<_> = s.x2.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
                let (ro, to) = refine_relative_pose(&r, &t, &n1, &n2, Some(&s.inlier), 50);
                st.oracle_rot_deg.push(rot_err(&ro, &r).to_degrees());
                st.oracle_t_deg.push(dir_err(&to, &t).to_degrees());
            }
            _ => st.failures += 1,
        }
    }
    st
}

fn report(name: &str, st: &Stats) {
    let (rm, rw) = median_max(&st.rot_deg);
    let (tm, tw) = median_max(&st.t_deg);
    let rec: Vec<f64> = st.recall.iter().map(|r| -r).collect();
    let (recm, recw) = median_max(&rec);
    let (orm, orw) = median_max(&st.oracle_rot_deg);
    let (otm, otw) = median_max(&st.oracle_t_deg);
    println!("{name}: oracle ML rot median {orm:.4}° worst {orw:.4}° | t median {otm:.3}° worst {otw:.3}°");
    println!(
        "{name}: rot median {rm:.4}° worst {rw:.4}° | t median {tm:.3}° worst {tw:.3}° | recall median {:.3} worst {:.3} | failures {}",
        -recm, -recw, st.failures
    );
}

/// Asserts the brief's targets on the medians (rotation < 0.1°, translation direction < 1°,
/// recall > 95 %), closeness to the maximum-likelihood oracle, and measured worst-case bounds.
fn check(name: &str, solver: Solver, robot: bool, worst_rot: f64, worst_t: f64) {
    let st = run(solver, robot, 1.5, 7);
    report(&format!("{name} (τ = 1.5 px)"), &st);
    let st1 = run(solver, robot, 1.0, 7);
    report(&format!("{name} (τ = 1.0 px)"), &st1);
    assert_eq!(st.failures, 0);
    let (rm, rw) = median_max(&st.rot_deg);
    let (tm, tw) = median_max(&st.t_deg);
    let (orm, _) = median_max(&st.oracle_rot_deg);
    let (otm, _) = median_max(&st.oracle_t_deg);
    let rec: Vec<f64> = st.recall.iter().map(|r| -r).collect();
    let (recm, _) = median_max(&rec);
    assert!(rm < 0.1 && tm < 1.0, "{name}: medians {rm}° {tm}°");
    assert!(
        rm < 1.3 * orm + 0.01 && tm < 1.3 * otm + 0.1,
        "{name}: far from the ML oracle"
    );
    assert!(-recm > 0.95, "{name}: median recall {}", -recm);
    assert!(rw < worst_rot && tw < worst_t, "{name}: worst {rw}° {tw}°");
}

#[test]
fn eight_point_robot_motion() {
    check("8-point F, robot", Solver::EightPointF, true, 0.25, 10.0);
}

#[test]
fn eight_point_generic_motion() {
    check("8-point F, generic", Solver::EightPointF, false, 0.5, 2.0);
}

#[test]
fn five_point_robot_motion() {
    check("5-point E, robot", Solver::FivePointE, true, 0.3, 10.0);
}

#[test]
fn five_point_generic_motion() {
    check("5-point E, generic", Solver::FivePointE, false, 0.5, 2.0);
}

#[test]
fn gric_robot_motion() {
    check("GRIC, robot", Solver::Gric, true, 0.25, 10.0);
}
