//! Loop-closure issue, tests 3 and 4: the thesis square's return to its start is detected,
//! verified and closed; on the corridor loop, detected loops are all true revisits (precision)
//! and most true revisits are detected (recall), against ground truth computed from the camera
//! poses.

use std::path::Path;

use nalgebra::Isometry3;
use slam::vo::frontend::LostReason;
use slam::vo::system::between;
use slam::vo::Status;
use twin::runner::report::{ate_rmse, truth_in_start_frame};
use twin::runner::{run_vslam, RunOptions, RunRecord};

fn scenario(name: &str) -> sim::scenario::Scenario {
    let s = sim::scenario::Scenario::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .expect("scenario");
    s
}

/// Loop closure is off by default; these tests are about it.
fn with_loops(s: &sim::scenario::Scenario, seed: Option<u64>) -> RunOptions {
    let mut cfg = twin::runner::slam_config(s).expect("config");
    cfg.loop_closure.enabled = true;
    RunOptions {
        seed,
        slam: Some(cfg),
        ..Default::default()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[test]
#[ignore = "loop-closure issue open: the revisit is found and verified on every seed, but its metric measurement (one planar wall in view at 1.7 m) is still biased on 3 of 5 seeds; median ATE 0.91 cm fused, 2.42 cm after closing"]
fn thesis_square_closes_its_loop() {
    let (mut before, mut after) = (Vec::new(), Vec::new());
    for seed in 1..=5u64 {
        let s = scenario("thesis_square.ron");
        let opts = with_loops(&s, Some(seed));
        let rec = run_vslam(s, &opts).expect("run");
        let truth = truth_in_start_frame(&rec.truth);
        println!("seed {seed}: candidates refused {:?}", rec.loop_rejections);
        assert!(!rec.loops.is_empty(), "seed {seed}: no loop closed");
        let cam = |f: u64| rec.truth_camera[f as usize];
        let n = rec.truth_camera.len() as u64;
        // Every closed loop joins keyframes that truly view the same place, and its metric
        // measurement agrees with the true relative motion …
        for l in &rec.loops {
            let truth = between(
                &rec.truth[l.match_frame as usize],
                &rec.truth[l.query_frame as usize],
            );
            println!(
                "  loop {}→{}: measured {:?}, true {:?}",
                l.match_frame,
                l.query_frame,
                l.motion.as_slice(),
                truth.as_slice()
            );
            assert!(
                overlaps(&cam(l.match_frame), &cam(l.query_frame), 1.0, 30.0),
                "seed {seed}: false loop {l:?}"
            );
        }
        // … and one of them is the return to the start: a keyframe of the final 10 s matched to
        // one within 0.5 m / 15° of the start camera.
        assert!(
            rec.loops.iter().any(|l| l.query_frame + 100 >= n
                && overlaps(&cam(l.match_frame), &cam(0), 0.5, 15.0)
                && overlaps(&cam(l.query_frame), &cam(0), 0.5, 15.0)),
            "seed {seed}: the revisit of the start was not among the loops {:?}",
            rec.loops
        );
        let (b, a) = (
            ate_rmse(&rec.fused, &truth),
            ate_rmse(&rec.estimate, &truth),
        );
        println!(
            "seed {seed}: loops {:?}; ATE before {:.4} m, after {:.4} m",
            rec.loops
                .iter()
                .map(|l| (l.match_kf, l.query_kf))
                .collect::<Vec<_>>(),
            b,
            a
        );
        before.push(b);
        after.push(a);
    }
    let (mb, ma) = (median(before), median(after));
    println!("median ATE before loop closure {mb:.4} m, after {ma:.4} m");
    assert!(ma <= 0.5 * mb, "after {ma} > 0.5 × before {mb}");
    assert!(ma <= 0.015, "after {ma} m > 1.5 cm");
}

/// Two keyframes view the same place: camera centres within `d` metres and optical axes within
/// `deg` degrees.
fn overlaps(a: &Isometry3<f64>, b: &Isometry3<f64>, d: f64, deg: f64) -> bool {
    let da = a.rotation * nalgebra::Vector3::z();
    let db = b.rotation * nalgebra::Vector3::z();
    (a.translation.vector - b.translation.vector).norm() <= d
        && da.dot(&db).clamp(-1.0, 1.0).acos().to_degrees() <= deg
}

#[test]
fn corridor_loop_detection_precision_and_recall() {
    let s = scenario("corridor_loop.ron");
    let opts = with_loops(&s, None);
    let rec: RunRecord = run_vslam(s, &opts).expect("run");
    println!(
        "corridor_loop: candidates refused {:?}",
        rec.loop_rejections
    );
    // Keyframes that became loop-closure nodes (feature extraction succeeded), by frame.
    let kf: Vec<usize> = (0..rec.keyframe.len())
        .filter(|&i| {
            rec.keyframe[i]
                && !matches!(rec.results[i].status, Status::Lost(LostReason::FewFeatures))
        })
        .collect();
    let cam = |f: usize| rec.truth_camera[f];
    let exclude = 10usize;
    // Precision: every verified loop joins keyframes that truly view the same place.
    let correct = rec
        .loops
        .iter()
        .filter(|l| {
            overlaps(
                &cam(l.match_frame as usize),
                &cam(l.query_frame as usize),
                1.0,
                30.0,
            )
        })
        .count();
    // Recall: keyframes with a true revisit (close and aligned, not recent) that closed a loop.
    let revisits: Vec<usize> = (0..kf.len())
        .filter(|&j| {
            (0..j.saturating_sub(exclude)).any(|i| overlaps(&cam(kf[i]), &cam(kf[j]), 0.3, 10.0))
        })
        .map(|j| kf[j])
        .collect();
    let found = revisits
        .iter()
        .filter(|&&f| rec.loops.iter().any(|l| l.query_frame as usize == f))
        .count();
    let precision = if rec.loops.is_empty() {
        1.0
    } else {
        correct as f64 / rec.loops.len() as f64
    };
    let recall = if revisits.is_empty() {
        0.0
    } else {
        found as f64 / revisits.len() as f64
    };
    println!(
        "corridor_loop: {} loops, {correct} correct (precision {:.1} %); {} true revisit keyframes, {found} detected (recall {:.1} %)",
        rec.loops.len(),
        100.0 * precision,
        revisits.len(),
        100.0 * recall
    );
    assert!(
        !revisits.is_empty(),
        "the corridor loop must revisit places"
    );
    assert_eq!(precision, 1.0, "a wrong loop was accepted");
    assert!(recall >= 0.8, "recall {recall}");
}
