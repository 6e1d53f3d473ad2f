//! The simulation loop: fixed physics steps, 0.1 s encoder windows, camera-rate frame ticks.
//!
//! Per physics step (Δt = 1/physics_hz): the motion script reads the robot's encoder ticks and
//! sets the wheel set points; the motors turn the wheels at the PID's duty; encoders count the
//! true wheel rotation; the body moves — exactly by Eq 2.30 in `Kinematic` mode, or in Rapier
//! under bounded wheel impulses in `Dynamic` mode. Every 0.1 s an encoder window closes
//! (measured RPM with noise, thesis §5.6) and the 10 Hz wheel PID updates from those readings.
//! [`Simulation::advance_frame`] runs steps up to the next camera time (frame n at n/rate_hz).

use crate::history::{PoseHistory, PoseSample};
use crate::motion::{Geometry, MotionRunner};
use crate::nav::follow::KnownMap;
use crate::nav::map::ObstacleMap;
use crate::nav::track::NavTrack;
use crate::nav::GoalRecord;
use crate::physics::{ChassisParams, Physics, PhysicsError};
use crate::robot::ackermann::{bicycle_update, rear_wheel_distances, Steering};
use crate::robot::car_dynamics::CarGrip;
use crate::robot::dynamics::SlipModel;
use crate::robot::encoder::Encoder;
use crate::robot::kinematics::{arc_update, body_twist, wrap_angle, Pose2};
use crate::robot::motor::Motor;
use crate::robot::pid::WheelPid;
use crate::scenario::ScenarioError;
use crate::spec::motion::PoseSource;
use crate::spec::robot::RobotMode;
use crate::spec::scenario::Scenario;
use crate::truth::{BodyTruth, TruthTrack};

/// Length of an encoder window (and of the PID period), seconds.
pub const ENCODER_WINDOW_S: f64 = 0.1;

const TIME_EPS_S: f64 = 1e-9;

/// Errors creating a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The physics world could not be built.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
}

/// One encoder window as the robot reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderReading {
    /// End of the window, seconds.
    pub t_s: f64,
    /// Window length, seconds.
    pub dt_s: f64,
    /// Cumulative left ticks at the end of the window.
    pub left_ticks: i64,
    /// Cumulative right ticks at the end of the window.
    pub right_ticks: i64,
    /// Measured left wheel speed, RPM: Δticks·60/(N·Δt) + noise.
    pub left_rpm: f64,
    /// Measured right wheel speed, RPM.
    pub right_rpm: f64,
    /// An Ackermann vehicle's steering encoder over the window, degrees (`None` for a
    /// differential drive).
    pub steer_deg: Option<f64>,
}

/// What happened up to one camera instant.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTick {
    /// Frame number (0 at t = 0).
    pub index: u64,
    /// Frame time, seconds.
    pub t_s: f64,
    /// Ground truth at the frame time.
    pub truth: BodyTruth,
    /// Encoder windows completed since the previous frame.
    pub encoders: Vec<EncoderReading>,
    /// A `Blackout` step runs at the frame time: the camera sees black (ground truth of the
    /// scenario, for the renderer and the metrics; not a sensor reading).
    pub dark: bool,
    /// A `Kidnap` moved the body since the previous frame (ground truth, for the metrics).
    pub kidnapped: bool,
}

enum Body {
    Kinematic {
        pose: Pose2,
        twist: (f64, f64),
    },
    Dynamic {
        physics: Box<Physics>,
        slip: SlipModel,
        /// The tyre grip of an Ackermann car (`None`: the differential drive's `slip`).
        car: Option<CarGrip>,
    },
}

/// A running simulation of one scenario (without rendering).
pub struct Simulation {
    physics_hz: f64,
    dt_s: f64,
    steps: u64,
    body: Body,
    motors: [Motor; 2],
    pids: [WheelPid; 2],
    encoders: [Encoder; 2],
    wheel_radius_m: [f64; 2],
    track_m: f64,
    runner: MotionRunner,
    window_start_step: u64,
    windows_closed: u64,
    pending: Vec<EncoderReading>,
    frame_rate_hz: f64,
    next_frame: u64,
    finished: bool,
    track: TruthTrack,
    history: PoseHistory,
    /// [`crate::spec::scenario::Limits::max_sim_seconds`] of the scenario.
    max_time_s: f64,
    time_limit_hit: bool,
    /// Per-goal truth of `Navigate` steps (`None` without them: nothing else changes).
    nav: Option<NavTrack>,
    /// The steering of an Ackermann vehicle (`None`: differential drive).
    car: Option<Steering>,
    /// A `Kidnap` happened since the last frame.
    kidnapped: bool,
}

impl Simulation {
    /// Builds the simulation (validates the scenario first).
    pub fn new(sc: &Scenario) -> Result<Self, SimError> {
        sc.validate()?;
        let r = &sc.robot;
        let dt_s = 1.0 / sc.physics_hz;
        let theta = r.start.theta_deg.to_radians();
        let start = Pose2 {
            x_m: r.start.x_m,
            y_m: r.start.y_m,
            theta_rad: theta,
        };
        let body = match r.mode {
            RobotMode::Kinematic => Body::Kinematic {
                pose: start,
                twist: (0.0, 0.0),
            },
            RobotMode::Dynamic => {
                let chassis = ChassisParams {
                    mass_kg: r.mass_kg,
                    radius_m: r.footprint_radius_m,
                    x_m: start.x_m,
                    y_m: start.y_m,
                    theta_rad: theta,
                };
                let physics = Physics::new(&sc.world, chassis, dt_s)?;
                let slip = SlipModel::new(
                    physics.mass_kg(),
                    physics.inertia_kgm2(),
                    r.track_m * sc.noise.track_scale,
                    r.friction_mu,
                    r.wheel_load_fraction,
                );
                let car = r.kind.ackermann().map(|a| {
                    CarGrip::new(
                        physics.mass_kg(),
                        physics.inertia_kgm2(),
                        a.wheelbase_m,
                        r.friction_mu,
                        r.wheel_load_fraction,
                    )
                });
                Body::Dynamic {
                    physics: Box::new(physics),
                    slip,
                    car,
                }
            }
        };
        let geom = Geometry {
            wheel_diameter_m: r.wheel_diameter_m,
            track_m: r.track_m,
            ticks_per_rev: f64::from(r.ticks_per_rev),
        };
        let known = KnownMap {
            obstacles: ObstacleMap::of(&sc.world),
            footprint_m: r.footprint_radius_m,
        };
        let mut runner = MotionRunner::new(&sc.motion, geom, start).with_map(known.clone());
        if let Some(a) = r.kind.ackermann() {
            runner = runner.with_car(crate::nav::car::CarGeometry {
                wheelbase_m: a.wheelbase_m,
                max_steer_rad: a.max_steer_deg.to_radians(),
            });
        }
        let nav = runner.navigates().then(|| NavTrack::new(known));
        let sigma = sc.noise.encoder_sigma_rpm;
        let nominal = 0.5 * r.wheel_diameter_m;
        Ok(Simulation {
            physics_hz: sc.physics_hz,
            dt_s,
            steps: 0,
            body,
            motors: [
                Motor::new(r.max_rpm, r.motor_tau_s),
                Motor::new(r.max_rpm, r.motor_tau_s),
            ],
            pids: [
                WheelPid::new(r.pid, r.max_rpm),
                WheelPid::new(r.pid, r.max_rpm),
            ],
            encoders: [
                Encoder::new(
                    r.ticks_per_rev,
                    sigma,
                    crate::rng::stream(sc.seed, "encoder.left"),
                ),
                Encoder::new(
                    r.ticks_per_rev,
                    sigma,
                    crate::rng::stream(sc.seed, "encoder.right"),
                ),
            ],
            wheel_radius_m: [
                nominal * sc.noise.wheel_radius_scale.0,
                nominal * sc.noise.wheel_radius_scale.1,
            ],
            // E_b (UMBmark): the effective track differs from the nominal one the robot assumes.
            track_m: r.track_m * sc.noise.track_scale,
            runner,
            window_start_step: 0,
            windows_closed: 0,
            pending: Vec::new(),
            frame_rate_hz: sc.camera.rate_hz,
            next_frame: 0,
            finished: false,
            track: TruthTrack::new(),
            history: PoseHistory::new(sc.camera.history_horizon_s()),
            max_time_s: sc.limits.max_sim_seconds,
            time_limit_hit: false,
            nav,
            car: r
                .kind
                .ackermann()
                .map(|a| Steering::new(a, crate::rng::stream(sc.seed, "encoder.steering"))),
            kidnapped: false,
        }
        .with_first_sample())
    }

    fn with_first_sample(mut self) -> Self {
        self.record_sample();
        self
    }

    fn record_sample(&mut self) {
        let t = self.truth();
        let (al, ar) = self.wheel_angles_rad();
        self.history.push(PoseSample {
            t_s: self.time_s(),
            x_m: t.x_m,
            y_m: t.y_m,
            theta_rad: t.theta_rad,
            wheel_travel_m: [al * self.wheel_radius_m[0], ar * self.wheel_radius_m[1]],
        });
    }

    /// Frames returned so far (the index of the next one).
    pub fn frames_returned(&self) -> u64 {
        self.next_frame
    }

    /// The recent motion of the body, one sample per physics step.
    pub fn history(&self) -> &PoseHistory {
        &self.history
    }

    /// The body at `t_s` within the recent past (the camera's exposure, readout and delivery
    /// delay; see [`crate::history`]); `None` outside it.
    pub fn pose_at(&self, t_s: f64) -> Option<PoseSample> {
        self.history.at(t_s)
    }

    /// Simulation time, seconds.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 / self.physics_hz
    }

    /// Fixed physics step, seconds.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// True once the motion script has finished.
    pub fn is_done(&self) -> bool {
        self.runner.is_done()
    }

    /// True when the simulation stopped because it reached the scenario's limit on simulated
    /// time ([`crate::spec::scenario::Limits::max_sim_seconds`]) before the motion script ended; the
    /// frame calls then return `None`.
    pub fn time_limit_hit(&self) -> bool {
        self.time_limit_hit
    }

    /// The limit on simulated time, seconds.
    pub fn max_time_s(&self) -> f64 {
        self.max_time_s
    }

    /// Index of the motion step running now (in the script with `Repeat` blocks expanded).
    pub fn motion_step(&self) -> usize {
        self.runner.step_index()
    }

    /// True pose of the robot body.
    pub fn pose(&self) -> Pose2 {
        let t = self.truth();
        Pose2 {
            x_m: t.x_m,
            y_m: t.y_m,
            theta_rad: t.theta_rad,
        }
    }

    /// Full ground truth of the body now.
    pub fn truth(&self) -> BodyTruth {
        match &self.body {
            Body::Kinematic { pose, twist } => BodyTruth {
                x_m: pose.x_m,
                y_m: pose.y_m,
                theta_rad: wrap_angle(pose.theta_rad),
                v_mps: twist.0,
                omega_radps: twist.1,
            },
            Body::Dynamic { physics, .. } => {
                let s = physics.state();
                let (sn, cs) = s.theta_rad.sin_cos();
                BodyTruth {
                    x_m: s.x_m,
                    y_m: s.y_m,
                    theta_rad: s.theta_rad,
                    v_mps: cs * s.vx_mps + sn * s.vy_mps,
                    omega_radps: s.omega_radps,
                }
            }
        }
    }

    /// Ground truth recorded at every frame returned so far.
    pub fn truth_track(&self) -> &TruthTrack {
        &self.track
    }

    /// The true steering angle of an Ackermann vehicle, radians (`None`: differential drive).
    pub fn steer_angle_rad(&self) -> Option<f64> {
        self.car.as_ref().map(Steering::angle_rad)
    }

    /// Cumulative encoder ticks (left, right), as the robot reads them.
    pub fn encoder_ticks(&self) -> (i64, i64) {
        (self.encoders[0].ticks(), self.encoders[1].ticks())
    }

    /// True cumulative wheel angles (left, right), radians.
    pub fn wheel_angles_rad(&self) -> (f64, f64) {
        (
            self.encoders[0].true_angle_rad(),
            self.encoders[1].true_angle_rad(),
        )
    }

    /// The robot's own dead-reckoned pose (from ticks, nominal geometry).
    pub fn odometry(&self) -> Pose2 {
        self.runner.odometry()
    }

    /// True when the chassis touches a wall or box (always false in `Kinematic` mode).
    pub fn in_contact(&self) -> bool {
        matches!(&self.body, Body::Dynamic { physics, .. } if physics.in_contact())
    }

    /// Chassis collisions so far (contacts with walls or boxes that began; 0 in `Kinematic`
    /// mode, which has no contacts).
    pub fn collisions(&self) -> u64 {
        match &self.body {
            Body::Dynamic { physics, .. } => physics.contacts_begun(),
            Body::Kinematic { .. } => 0,
        }
    }

    /// True when a `Navigate` step of the script steers on `on`; for `Slam` and `Odometry` the
    /// harness should then hand that pose over with [`Self::set_believed_pose`].
    pub fn navigates_on(&self, on: PoseSource) -> bool {
        self.runner.navigates_on(on)
    }

    /// The pose (world frame) the estimator under test believes the robot is at now: its
    /// estimate (`on: Slam`) or its dead reckoning (`on: Odometry`). `Navigate` steps on `on`
    /// steer on the last such pose moved on by the robot's own tick odometry increments since;
    /// without one, on the tick odometry. Ignored by every other step (and for `Ticks`, `Truth`).
    pub fn set_believed_pose(&mut self, on: PoseSource, pose: Pose2) {
        let ticks = self.encoder_ticks();
        self.runner.set_fed_pose(on, pose, ticks);
    }

    /// What happened at each goal of the `Navigate` steps so far.
    pub fn goal_records(&self) -> &[GoalRecord] {
        self.nav.as_ref().map_or(&[], |n| n.records())
    }

    /// One fixed physics step.
    pub fn step(&mut self) {
        let t = self.time_s();
        let truth_before = self.nav.is_some().then(|| self.pose());
        if let Some(p) = truth_before {
            self.runner.observe_truth(p);
        }
        let cmd = self.runner.command(t, self.encoder_ticks());
        if let Some(to) = self.runner.take_teleport() {
            self.teleport(to);
        }
        if let Some(p) = truth_before {
            let (step, contacts) = (self.runner.step_index(), self.collisions());
            let events = self.runner.take_nav_events();
            if let Some(nav) = &mut self.nav {
                for ev in events {
                    nav.event(ev, step, t, p, contacts);
                }
            }
        }
        if self.car.is_some() {
            self.step_ackermann(cmd.0);
        } else {
            self.step_diff_drive(cmd);
        }
        self.steps += 1;
        self.record_sample();
        if self.nav.is_some() {
            let (p, c) = (self.pose(), self.collisions());
            if let Some(nav) = &mut self.nav {
                nav.step(p, c);
            }
        }
        let window_end = (self.windows_closed + 1) as f64 * ENCODER_WINDOW_S;
        if self.time_s() >= window_end - TIME_EPS_S {
            self.close_window();
        }
    }

    /// A `Kidnap`: the body jumps to `to` at rest; wheels, motors and encoders are untouched.
    fn teleport(&mut self, to: Pose2) {
        self.kidnapped = true;
        match &mut self.body {
            Body::Kinematic { pose, twist } => {
                *pose = to;
                *twist = (0.0, 0.0);
            }
            Body::Dynamic { physics, .. } => physics.teleport(to.x_m, to.y_m, to.theta_rad),
        }
    }

    /// True while a `Blackout` step runs: every camera frame is black.
    pub fn camera_dark(&self) -> bool {
        self.runner.in_blackout()
    }

    /// An Ackermann vehicle's step: one drive motor through the open differential (its PID on
    /// the rear wheels' mean reading), the steering servo toward the `Steer` set point, the
    /// rear wheels turning as the axle's arc at the steering's curvature splits the motor's
    /// rotation (the encoders count that rotation, slip or not), and the body: the exact bicycle
    /// arc (`Kinematic`) or the Rapier chassis under the tyre impulses of
    /// [`crate::robot::car_dynamics`] (`Dynamic`).
    fn step_ackermann(&mut self, rpm: f64) {
        let target = self.runner.steer_target_rad();
        let Some(car) = &mut self.car else {
            return;
        };
        self.pids[0].set_target(rpm);
        let dangle = self.motors[0].step(self.pids[0].duty_pct(), self.dt_s);
        let r_mean = 0.5 * (self.wheel_radius_m[0] + self.wheel_radius_m[1]);
        let ds = dangle * r_mean;
        let delta = car.step(target, self.dt_s);
        let l = car.spec().wheelbase_m;
        let (dl, dr) = rear_wheel_distances(ds, delta, l, self.track_m);
        self.encoders[0].advance(dl / self.wheel_radius_m[0]);
        self.encoders[1].advance(dr / self.wheel_radius_m[1]);
        match &mut self.body {
            Body::Kinematic { pose, twist } => {
                *pose = bicycle_update(*pose, ds, delta, l);
                *twist = (ds / self.dt_s, ds * delta.tan() / l / self.dt_s);
            }
            Body::Dynamic {
                physics,
                car: Some(grip),
                ..
            } => {
                let s = physics.state();
                let imp = grip.impulses(
                    (s.x_m, s.y_m, s.theta_rad),
                    (s.vx_mps, s.vy_mps, s.omega_radps),
                    ds / self.dt_s,
                    delta,
                    self.dt_s,
                );
                for w in &imp {
                    physics.apply_impulse_at_point(w.impulse, w.point);
                }
                physics.step();
            }
            // Not built: a car in Dynamic mode always has its grip.
            Body::Dynamic { car: None, .. } => {}
        }
    }

    fn step_diff_drive(&mut self, cmd: (f64, f64)) {
        self.pids[0].set_target(cmd.0);
        self.pids[1].set_target(cmd.1);
        let mut dist = [0.0; 2];
        for (i, d) in dist.iter_mut().enumerate() {
            let dangle = self.motors[i].step(self.pids[i].duty_pct(), self.dt_s);
            self.encoders[i].advance(dangle);
            *d = dangle * self.wheel_radius_m[i];
        }
        let surface = (dist[0] / self.dt_s, dist[1] / self.dt_s);
        match &mut self.body {
            Body::Kinematic { pose, twist } => {
                *pose = arc_update(*pose, dist[0], dist[1], self.track_m);
                *twist = body_twist(surface.0, surface.1, self.track_m);
            }
            Body::Dynamic { physics, slip, .. } => {
                let s = physics.state();
                let imp = slip.impulses(
                    (s.x_m, s.y_m, s.theta_rad),
                    (s.vx_mps, s.vy_mps, s.omega_radps),
                    surface,
                    self.dt_s,
                );
                for w in &imp {
                    physics.apply_impulse_at_point(w.impulse, w.point);
                }
                physics.step();
            }
        }
    }

    fn close_window(&mut self) {
        let dt = (self.steps - self.window_start_step) as f64 / self.physics_hz;
        let (lt, lr) = self.encoders[0].close_window(dt);
        let (rt, rr) = self.encoders[1].close_window(dt);
        let steer_deg = self.car.as_mut().map(Steering::close_window);
        if steer_deg.is_some() {
            // One drive motor behind the open differential: its PID reads the mean.
            self.pids[0].update(0.5 * (lr + rr), dt);
        } else {
            self.pids[0].update(lr, dt);
            self.pids[1].update(rr, dt);
        }
        self.pending.push(EncoderReading {
            t_s: self.time_s(),
            dt_s: dt,
            left_ticks: lt,
            right_ticks: rt,
            left_rpm: lr,
            right_rpm: rr,
            steer_deg,
        });
        self.window_start_step = self.steps;
        self.windows_closed += 1;
    }

    /// Runs physics to the next camera time and reports it; `None` after the frame that follows
    /// the end of the motion script.
    pub fn advance_frame(&mut self) -> Option<FrameTick> {
        let t_frame = self.next_frame as f64 / self.frame_rate_hz;
        self.advance_frame_until(t_frame)
    }

    /// Like [`Self::advance_frame`], but the next frame is delivered at `t_frame` (its arrival
    /// time, [`crate::timing`]) rather than at its capture time; the tick's encoder windows are
    /// those closed by then. `t_frame` must not decrease from call to call.
    pub fn advance_frame_until(&mut self, t_frame: f64) -> Option<FrameTick> {
        if self.finished {
            return None;
        }
        let index = self.next_frame;
        while self.time_s() < t_frame - TIME_EPS_S {
            if self.time_s() > self.max_time_s {
                self.time_limit_hit = true;
                self.finished = true;
                return None;
            }
            self.step();
        }
        if self.runner.is_done() {
            self.finished = true;
        }
        self.next_frame += 1;
        self.track.push(self.time_s(), self.truth());
        Some(FrameTick {
            index,
            t_s: self.time_s(),
            truth: self.truth(),
            encoders: std::mem::take(&mut self.pending),
            dark: self.camera_dark(),
            kidnapped: std::mem::take(&mut self.kidnapped),
        })
    }
}
