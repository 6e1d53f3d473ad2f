//! The scenario runner: drives the simulation and an estimator frame by frame (online), records
//! ground truth and estimates, and computes the metrics of `twin run`.

/// The one small trait through which the runner drives any estimator, so a user can put their own
/// SLAM under test.
pub mod estimator;
/// The numbers of navigation.
pub mod nav_report;
/// The numbers of relocalization, for runs with `Kidnap` or `Blackout` steps (ground truth decides;
/// the SLAM is never told).
pub mod reloc_report;
/// The numbers of a run.
pub mod report;

use std::time::Instant;

use anyhow::{bail, Context, Result};
use nalgebra::{Isometry3, Matrix3, Vector3};
use sim::spec::scenario::Scenario;
use slam::vo::{Frame, FrameResult, VslamConfig, WheelReading};
use slam::{Calibration, GrayImage};

use crate::bridge::{slam_config, thesis_config, true_calibration};
use crate::progress;
use crate::source::Twin;
use estimator::{Estimate, Estimator, VslamEstimator};

/// Everything recorded during one run.
#[derive(Debug, Clone, Default)]
pub struct RunRecord {
    /// Scenario name.
    pub scenario: String,
    /// Seed used.
    pub seed: u64,
    /// Frame timestamps, seconds.
    pub t_s: Vec<f64>,
    /// Ground-truth body pose (x, y, θ) in the world.
    pub truth: Vec<Vector3<f64>>,
    /// Ground-truth body speed, m/s, and turn rate, rad/s (for corner detection).
    pub truth_v_omega: Vec<(f64, f64)>,
    /// Ground-truth camera pose in the world.
    pub truth_camera: Vec<Isometry3<f64>>,
    /// Final estimate per frame (map frame = the start pose).
    pub estimate: Vec<Vector3<f64>>,
    /// Its covariance per frame.
    pub estimate_cov: Vec<Matrix3<f64>>,
    /// Dead-reckoning estimate per frame.
    pub odometry: Vec<Vector3<f64>>,
    /// Dead-reckoning covariance per frame.
    pub odometry_cov: Vec<Matrix3<f64>>,
    /// Thesis-style VO estimate per frame.
    pub vo: Vec<Vector3<f64>>,
    /// Per-frame tracking flag of the estimator.
    pub tracking: Vec<bool>,
    /// Per-frame keyframe flag.
    pub keyframe: Vec<bool>,
    /// Per-frame VSLAM results (when the project's VSLAM ran).
    pub results: Vec<FrameResult>,
    /// Loops the VSLAM closed.
    pub loops: Vec<slam::vo::loops::LoopEvent>,
    /// Loop candidates it refused, by reason.
    pub loop_rejections: slam::vo::loops::Rejections,
    /// Whether the VSLAM had loop closure enabled.
    pub loop_closure: bool,
    /// The estimate without loop closure (fused VO + encoders) per frame.
    pub fused: Vec<Vector3<f64>>,
    /// Wall and box outline segments in the world, for plots.
    pub walls: Vec<((f64, f64), (f64, f64))>,
    /// The true surfaces of the world, for measuring the map.
    pub surfaces: crate::metrics::map::Surfaces,
    /// The estimator's map at the end of the run (map frame = the start pose); empty when it
    /// keeps none.
    pub map: Vec<slam::vo::loops::MapPoint>,
    /// What happened at each goal of the scenario's `Navigate` steps (empty without them).
    pub navigation: Vec<sim::nav::GoalRecord>,
    /// Per frame: a `Blackout` step ran (ground truth of the scenario).
    pub dark: Vec<bool>,
    /// Per frame: a `Kidnap` moved the robot since the previous frame (ground truth).
    pub kidnapped: Vec<bool>,
    /// The loop closer's revisit bounds (metres, degrees) when loop closure was on, the tighter
    /// relocalization bounds with relocalization on: the relocalization metrics call a place
    /// mapped when the true pose is within them of a keyframe's true pose.
    pub revisit_bounds: Option<(f64, f64)>,
    /// Wall-clock time in the simulation (physics + rendering), seconds.
    pub sim_seconds: f64,
    /// Wall-clock time in the estimator, seconds.
    pub slam_seconds: f64,
}

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Override the scenario seed.
    pub seed: Option<u64>,
    /// Calibration the SLAM uses (default: the scenario's true camera).
    pub calibration: Option<Calibration>,
    /// SLAM configuration (default: from the scenario's `slam` section, else defaults).
    pub slam: Option<VslamConfig>,
    /// Show a progress bar.
    pub progress: bool,
}

/// Runs a scenario with the project's VSLAM. A scenario whose `slam` section names the thesis
/// preset (and no `opts.slam`) runs as [`run_thesis`].
pub fn run_vslam(mut scenario: Scenario, opts: &RunOptions) -> Result<RunRecord> {
    if opts.slam.is_none()
        && crate::scenario::slam_preset(&scenario)? == Some(crate::scenario::SlamPreset::Thesis)
    {
        return run_thesis(scenario, opts);
    }
    if let Some(seed) = opts.seed {
        scenario.seed = seed;
    }
    let cfg = match &opts.slam {
        Some(c) => c.clone(),
        None => slam_config(&scenario)?,
    };
    run_one(scenario, cfg, opts)
}

fn run_one(scenario: Scenario, cfg: VslamConfig, opts: &RunOptions) -> Result<RunRecord> {
    let cal = opts
        .calibration
        .unwrap_or_else(|| true_calibration(&scenario));
    let mut recs = run_vslam_shared(scenario, &[(cal, cfg)], opts.progress)?;
    recs.pop().context("no run record")
}

/// Runs a scenario with the thesis's own pipeline ([`thesis_config`] unless `opts.slam` gives a
/// configuration; `twin run --estimator thesis`): its record's VO path is the open-loop one (the thesis's path before loop
/// closing, [`slam::vo::FrameResult::vo_open_loop`]) and its estimate the loop-closed graph, so
/// that `ate_rmse_vo_m` and `ate_rmse_m` are the thesis's two path RMSEs and
/// `corner_rmse_odometry_m` its encoder figure (Eq 5.3).
pub fn run_thesis(mut scenario: Scenario, opts: &RunOptions) -> Result<RunRecord> {
    if let Some(seed) = opts.seed {
        scenario.seed = seed;
    }
    let cfg = match &opts.slam {
        Some(c) => c.clone(),
        None => thesis_config(&scenario)?,
    };
    let mut rec = run_one(scenario, cfg, opts)?;
    rec.vo = rec.results.iter().map(|r| r.vo_open_loop).collect();
    Ok(rec)
}

/// Runs one simulation (physics + rendering) and feeds every frame to several VSLAM
/// configurations, one record per configuration. Each record equals what [`run_vslam`] gives
/// for that configuration alone (the estimators are independent and see the same frames), except
/// for the wall-clock fields; the simulation time is charged to every record. Estimators run in
/// parallel on the current rayon pool.
pub fn run_vslam_shared(
    scenario: Scenario,
    setups: &[(Calibration, VslamConfig)],
    show_progress: bool,
) -> Result<Vec<RunRecord>> {
    let mut vocabulary = None;
    let mut ests = Vec::with_capacity(setups.len());
    for (cal, cfg) in setups {
        let v = if cfg.loop_closure.enabled {
            if vocabulary.is_none() {
                vocabulary = Some(crate::vocab::default_vocabulary()?);
            }
            vocabulary.clone()
        } else {
            None
        };
        let mut est = VslamEstimator::new(cfg.clone(), *cal, v)?;
        if cfg.scale == slam::vo::stereo_scale::ScaleSource::Stereo {
            est = est.with_stereo(crate::bridge::vo_stereo_scale(&scenario)?);
        }
        ests.push(est);
    }
    let wants_right = ests.iter().any(|e| e.wants_right_image());
    let (mut recs, last_image) = drive(
        scenario,
        ests.len(),
        wants_right,
        show_progress,
        &mut Many(&mut ests),
    )?;
    for ((rec, est), (_, cfg)) in recs.iter_mut().zip(ests.iter_mut()).zip(setups) {
        rec.loop_closure = cfg.loop_closure.enabled;
        let (lc, rl) = (&cfg.loop_closure, &cfg.relocalization);
        rec.revisit_bounds = lc.enabled.then_some(if rl.enabled {
            (
                lc.max_distance_m.min(rl.max_distance_m),
                lc.max_angle_deg.min(rl.max_angle_deg),
            )
        } else {
            (lc.max_distance_m, lc.max_angle_deg)
        });
        est.end_of_sequence(last_image.as_ref());
        finish(rec, est);
        rec.odometry = est.results.iter().map(|r| r.odometry).collect();
        rec.odometry_cov = est.results.iter().map(|r| r.odometry_cov).collect();
        rec.vo = est.results.iter().map(|r| r.vo).collect();
        rec.fused = est.results.iter().map(|r| r.pose).collect();
        rec.results = std::mem::take(&mut est.results);
        rec.loops = est.loops().to_vec();
        rec.loop_rejections = est.loop_rejections();
    }
    Ok(recs)
}

/// Runs a scenario with any estimator, online: simulate a frame, render it, hand it over.
pub fn run_with(
    scenario: Scenario,
    est: &mut dyn Estimator,
    show_progress: bool,
) -> Result<RunRecord> {
    let wants_right = est.wants_right_image();
    let (mut recs, last_image) = drive(scenario, 1, wants_right, show_progress, &mut One(est))?;
    let mut rec = recs.pop().context("no run record")?;
    est.end_of_sequence(last_image.as_ref());
    finish(&mut rec, est);
    Ok(rec)
}

/// Takes the estimator's revised trajectory, and fills the odometry / VO fields of estimators
/// that have none with the estimate.
fn finish(rec: &mut RunRecord, est: &mut dyn Estimator) {
    rec.map = est.map();
    if let Some(traj) = est.final_trajectory() {
        if traj.len() == rec.estimate.len() {
            rec.estimate = traj;
        }
    }
    if rec.odometry.is_empty() {
        rec.odometry = rec.estimate.clone();
        rec.odometry_cov = rec.estimate_cov.clone();
        rec.vo = rec.estimate.clone();
    }
}

/// What the online loop feeds: one or several estimators.
trait Sink {
    /// Whether some estimator will use the image of the frame bringing `wheels`.
    fn wants_image(&self, wheels: &[WheelReading]) -> bool;
    /// Hands a frame to every estimator: one (estimate, estimator seconds) each, in order.
    fn process(&mut self, frame: &Frame<'_>, out: &mut Vec<(Estimate, f64)>);
}

/// The project's VSLAM in several configurations, run in parallel on the rayon pool.
struct Many<'a>(&'a mut Vec<VslamEstimator>);

impl Sink for Many<'_> {
    fn wants_image(&self, wheels: &[WheelReading]) -> bool {
        self.0.iter().any(|e| e.wants_image(wheels))
    }

    fn process(&mut self, frame: &Frame<'_>, out: &mut Vec<(Estimate, f64)>) {
        let timed = |e: &mut VslamEstimator| {
            let t1 = Instant::now();
            let r = e.process(frame);
            (r, t1.elapsed().as_secs_f64())
        };
        if self.0.len() == 1 {
            out.clear();
            out.push(timed(&mut self.0[0]));
        } else {
            use rayon::prelude::*;
            self.0.par_iter_mut().map(timed).collect_into_vec(out);
        }
    }
}

/// Any one estimator.
struct One<'a>(&'a mut dyn Estimator);

impl Sink for One<'_> {
    fn wants_image(&self, wheels: &[WheelReading]) -> bool {
        self.0.wants_image(wheels)
    }

    fn process(&mut self, frame: &Frame<'_>, out: &mut Vec<(Estimate, f64)>) {
        let t1 = Instant::now();
        let e = self.0.process(frame);
        out.clear();
        out.push((e, t1.elapsed().as_secs_f64()));
    }
}

/// The online loop: simulate a frame, render it (and the stereo rig's right image) only when an
/// estimator will use it, and hand it to the sink; one record per estimator, and the last
/// frame's image (rendered at the end if it was skipped) for [`Estimator::end_of_sequence`].
fn drive(
    scenario: Scenario,
    n: usize,
    wants_right: bool,
    show_progress: bool,
    sink: &mut dyn Sink,
) -> Result<(Vec<RunRecord>, Option<GrayImage>)> {
    let mut base = RunRecord {
        scenario: scenario.name.clone(),
        seed: scenario.seed,
        walls: crate::scenario::outline_segments(&scenario),
        surfaces: crate::metrics::map::Surfaces::from_world(&scenario.world),
        ..Default::default()
    };
    let mut recs: Vec<RunRecord> = vec![RunRecord::default(); n];
    let start = scenario.robot.start;
    let mut twin = Twin::new(scenario, true)?;
    use sim::spec::motion::PoseSource;
    let feed_slam = twin.navigates_on(PoseSource::Slam);
    let feed_odometry = twin.navigates_on(PoseSource::Odometry);
    if wants_right {
        twin = twin.with_right_camera()?;
    }
    let bar = if show_progress {
        Some(progress::spinner("running"))
    } else {
        None
    };
    let mut wheels: Vec<WheelReading> = Vec::new();
    let mut estimates: Vec<(Estimate, f64)> = Vec::with_capacity(n);
    let mut last_image = None;
    let mut last_view = None;
    let to_wheels = |tick: &sim::simulation::FrameTick, wheels: &mut Vec<WheelReading>| {
        crate::bridge::wheel_readings(tick, wheels)
    };
    loop {
        let t0 = Instant::now();
        let Some(f) = twin.next_frame_if(|tick| {
            to_wheels(tick, &mut wheels);
            sink.wants_image(&wheels)
        })?
        else {
            break;
        };
        base.sim_seconds += t0.elapsed().as_secs_f64();
        to_wheels(&f.tick, &mut wheels);
        let image = f.image.as_ref().map(crate::bridge::gray).transpose()?;
        // The right image of a stereo rig, rendered with the left one.
        let right = f.right.as_ref().map(crate::bridge::gray).transpose()?;
        let frame = Frame {
            t_s: f.tick.t_s,
            image: image.as_ref(),
            wheels: &wheels,
            right: right.as_ref(),
        };
        sink.process(&frame, &mut estimates);
        // Navigation on the estimator under test: the (first) estimator's pose, or its dead
        // reckoning from the encoder readings it was given, steers the robot.
        if let Some((e, _)) = estimates.first() {
            let world = |p: &Vector3<f64>| crate::bridge::believed_pose_in_world(&start, p);
            if feed_slam {
                twin.set_believed_pose(PoseSource::Slam, world(&e.pose));
            }
            if feed_odometry {
                let odo = e.odometry.as_ref().context(
                    "a Navigate step on Odometry needs an estimator that reports its dead reckoning",
                )?;
                twin.set_believed_pose(PoseSource::Odometry, world(odo));
            }
        }
        last_image = image;
        last_view = Some((f.w_t_c, f.tick.index));
        if estimates.len() != n {
            bail!(
                "estimators returned {} estimates for {n} estimators",
                estimates.len()
            );
        }
        let t = &f.tick.truth;
        base.t_s.push(f.tick.t_s);
        base.truth.push(Vector3::new(t.x_m, t.y_m, t.theta_rad));
        base.truth_v_omega.push((t.v_mps, t.omega_radps));
        base.truth_camera.push(f.w_t_c);
        base.dark.push(f.tick.dark);
        base.kidnapped.push(f.tick.kidnapped);
        for (rec, (e, secs)) in recs.iter_mut().zip(&estimates) {
            rec.slam_seconds += secs;
            rec.estimate.push(e.pose);
            rec.estimate_cov.push(e.cov);
            rec.tracking.push(e.tracking);
            rec.keyframe.push(e.keyframe);
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let (None, Some((w_t_c, index))) = (&last_image, last_view) {
        if let Some(img) = twin.render(&w_t_c, index) {
            last_image = Some(crate::bridge::gray(&img)?);
        }
    }
    base.navigation = twin.goal_records().to_vec();
    for rec in recs.iter_mut() {
        rec.navigation = base.navigation.clone();
        rec.scenario = base.scenario.clone();
        rec.seed = base.seed;
        rec.t_s = base.t_s.clone();
        rec.truth = base.truth.clone();
        rec.truth_v_omega = base.truth_v_omega.clone();
        rec.truth_camera = base.truth_camera.clone();
        rec.dark = base.dark.clone();
        rec.kidnapped = base.kidnapped.clone();
        rec.walls = base.walls.clone();
        rec.surfaces = base.surfaces.clone();
        rec.sim_seconds = base.sim_seconds;
    }
    Ok((recs, last_image))
}
