//! The motion script and the robot-side controller that executes it.
//!
//! Steps: `Drive` and `Wait` end on time; `Straight`, `Turn` (in place, Eq 2.24 with v_L = −v_R;
//! positive degrees = counter-clockwise/left) and `Arc` end when the robot's OWN encoder tick
//! counts reach the target computed from the nominal wheel diameter and track, as a real
//! controller would; `Waypoints` turns toward each point then drives to it using the robot's
//! dead-reckoned pose from ticks (Eq 2.30), never ground truth. `Navigate` plans around the
//! known obstacles to each goal and steers on the pose its `on` names ([`crate::nav`]); on an
//! Ackermann car ([`MotionRunner::with_car`]) it follows by pure pursuit on the bicycle model
//! ([`crate::nav::car`]) and sets the steering as a `Steer` step does.
//! `Kidnap` teleports the robot (the physics moves the body; the wheels turn not at all, so the
//! encoders and the runner's tick odometry see no motion; ground truth jumps). `Blackout` stands
//! the robot still (both wheel set points 0) for its seconds while the camera sees black: the
//! harness renders every frame of it as zeros ([`MotionRunner::in_blackout`]).
//! `Repeat` expands a block.
//! The thesis square is `Repeat(times: 4, steps: [Straight(metres: 1.0, rpm: 20), Turn(degrees:
//! 90, rpm: 20)])`.

use crate::nav::follow::{propagate, KnownMap, NavEvent, NavSpec, Navigator};
pub use crate::nav::steer::Geometry;
use crate::nav::steer::{heading_feedback_rpms, LEG_STEER_PERIOD_S};
use crate::robot::kinematics::{arc_update, wrap_angle, Pose2};
use crate::spec::motion::{MotionStep, PoseSource};
use crate::spec::P2;

/// The slot of a pose source the harness feeds back (`Slam`, `Odometry`), `None` for the
/// sources the robot has itself (`Ticks`, `Truth`).
fn fed_index(on: PoseSource) -> Option<usize> {
    match on {
        PoseSource::Slam => Some(0),
        PoseSource::Odometry => Some(1),
        PoseSource::Ticks | PoseSource::Truth => None,
    }
}

/// Flattens `Repeat` blocks into a plain list.
pub fn flatten(steps: &[MotionStep]) -> Vec<MotionStep> {
    let mut out = Vec::new();
    for s in steps {
        match s {
            MotionStep::Repeat { times, steps } => {
                let inner = flatten(steps);
                for _ in 0..*times {
                    out.extend(inner.iter().cloned());
                }
            }
            other => out.push(other.clone()),
        }
    }
    out
}

/// A primitive the executor runs: set points plus an end condition.
#[derive(Debug, Clone, PartialEq)]
enum Active {
    Timed {
        left_rpm: f64,
        right_rpm: f64,
        end_s: f64,
    },
    /// Ends when wl·ΔL + wr·ΔR ≥ target (ticks since the start).
    Ticks {
        left_rpm: f64,
        right_rpm: f64,
        wl: f64,
        wr: f64,
        target: f64,
        start: (i64, i64),
    },
    Waypoint {
        points: Vec<P2>,
        rpm: f64,
        next: usize,
        turning: bool,
        inner: Box<Active>,
    },
    /// Drive toward `target` steering on the dead-reckoned bearing (updated at 10 Hz); ends when
    /// the odometry passes the target along the leg direction `dir`.
    Leg {
        target: P2,
        dir: P2,
        rpm: f64,
        next_steer_s: f64,
        left_rpm: f64,
        right_rpm: f64,
    },
    Navigate(Box<Navigator>),
}

/// Executes a script from encoder ticks and time; yields wheel set points.
#[derive(Debug, Clone)]
pub struct MotionRunner {
    steps: Vec<MotionStep>,
    next: usize,
    active: Option<Active>,
    geom: Geometry,
    odom: Pose2,
    last_ticks: (i64, i64),
    done: bool,
    /// The known map for `Navigate` steps.
    map: KnownMap,
    /// The true pose, set by the simulation before each command while navigating.
    truth: Pose2,
    /// The last poses fed back by the harness (index [`fed_index`]: `Slam`, `Odometry`), each
    /// with the robot's own tick odometry when it was given.
    fed: [Option<(Pose2, Pose2)>; 2],
    /// Steering set point of the running `Steer` step, or of a car's `Navigate` step (0 for
    /// every other step), radians.
    steer_rad: f64,
    /// An Ackermann car's geometry for its `Navigate` steps (`None`: a differential drive).
    car: Option<crate::nav::car::CarGeometry>,
    nav_events: Vec<NavEvent>,
    /// A `Kidnap` target the simulation has not applied yet.
    teleport: Option<Pose2>,
}

impl MotionRunner {
    /// A runner for `steps`; `start` is the pose the robot believes it starts at.
    pub fn new(steps: &[MotionStep], geom: Geometry, start: Pose2) -> Self {
        MotionRunner {
            steps: flatten(steps),
            next: 0,
            active: None,
            geom,
            odom: start,
            last_ticks: (0, 0),
            done: false,
            map: KnownMap {
                obstacles: Default::default(),
                footprint_m: 0.0,
            },
            truth: start,
            fed: [None; 2],
            steer_rad: 0.0,
            car: None,
            nav_events: Vec::new(),
            teleport: None,
        }
    }

    /// The pose a `Kidnap` step just asked the body to jump to (taken once; the simulation
    /// applies it to the physics).
    pub fn take_teleport(&mut self) -> Option<Pose2> {
        self.teleport.take()
    }

    /// True while a `Blackout` step runs: the camera sees black.
    pub fn in_blackout(&self) -> bool {
        self.active.is_some()
            && matches!(
                self.steps.get(self.next.wrapping_sub(1)),
                Some(MotionStep::Blackout { .. })
            )
    }

    /// The map `Navigate` steps plan on (default: no obstacles, a point robot).
    pub fn with_map(mut self, map: KnownMap) -> Self {
        self.map = map;
        self
    }

    /// An Ackermann car: its `Navigate` steps steer by pure pursuit on the bicycle model
    /// ([`crate::nav::car`]) and set [`Self::steer_target_rad`].
    pub fn with_car(mut self, car: crate::nav::car::CarGeometry) -> Self {
        self.car = Some(car);
        self
    }

    /// True when the script has a `Navigate` step.
    pub fn navigates(&self) -> bool {
        self.steps
            .iter()
            .any(|s| matches!(s, MotionStep::Navigate { .. }))
    }

    /// True when some `Navigate` step steers on `source`.
    pub fn navigates_on(&self, source: PoseSource) -> bool {
        self.steps
            .iter()
            .any(|s| matches!(s, MotionStep::Navigate { on, .. } if *on == source))
    }

    /// Sets the true pose a `Navigate` step on `Truth` steers on (call before [`Self::command`]).
    pub fn observe_truth(&mut self, truth: Pose2) {
        self.truth = truth;
    }

    /// An estimate of the pose now (world frame) from the estimator under test, given the
    /// cumulative ticks now: `Navigate` steps on `on` (`Slam` or `Odometry`) steer on it, moved
    /// on by the robot's tick odometry until the next one. Ignored for `Ticks` and `Truth`.
    pub fn set_fed_pose(&mut self, on: PoseSource, pose: Pose2, ticks: (i64, i64)) {
        self.integrate(ticks);
        if let Some(i) = fed_index(on) {
            self.fed[i] = Some((pose, self.odom));
        }
    }

    /// Steering set point of an Ackermann vehicle now (the running `Steer` step's; 0 otherwise),
    /// radians.
    pub fn steer_target_rad(&self) -> f64 {
        self.steer_rad
    }

    /// Events of `Navigate` steps since the last call.
    pub fn take_nav_events(&mut self) -> Vec<NavEvent> {
        std::mem::take(&mut self.nav_events)
    }

    /// The pose a `Navigate` step steers on.
    fn believed(&self, on: PoseSource) -> Pose2 {
        match fed_index(on).map(|i| self.fed[i]) {
            _ if on == PoseSource::Truth => self.truth,
            Some(Some((fed, then))) => propagate(fed, then, self.odom),
            _ => self.odom,
        }
    }

    /// Index of the step running now (or next), in the flattened script.
    pub fn step_index(&self) -> usize {
        if self.active.is_some() {
            self.next.saturating_sub(1)
        } else {
            self.next
        }
    }

    /// True when the whole script has been executed.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The robot's dead-reckoned pose from its encoder ticks (nominal geometry, Eq 2.30).
    pub fn odometry(&self) -> Pose2 {
        self.odom
    }

    fn ticks_prim(
        &self,
        l: f64,
        r: f64,
        wl: f64,
        wr: f64,
        target_m: f64,
        now: (i64, i64),
    ) -> Active {
        Active::Ticks {
            left_rpm: l,
            right_rpm: r,
            wl,
            wr,
            target: self.geom.ticks_for(target_m),
            start: now,
        }
    }

    fn turn_prim(&self, rad: f64, rpm: f64, now: (i64, i64)) -> Active {
        let s = if rad < 0.0 { -1.0 } else { 1.0 };
        self.ticks_prim(
            -s * rpm,
            s * rpm,
            -0.5 * s,
            0.5 * s,
            rad.abs() * 0.5 * self.geom.track_m,
            now,
        )
    }

    fn start_step(&self, step: &MotionStep, t_s: f64, now: (i64, i64)) -> Active {
        match step {
            MotionStep::Drive {
                left_rpm,
                right_rpm,
                seconds,
            } => Active::Timed {
                left_rpm: *left_rpm,
                right_rpm: *right_rpm,
                end_s: t_s + seconds,
            },
            MotionStep::Steer { rpm, seconds, .. } => Active::Timed {
                left_rpm: *rpm,
                right_rpm: *rpm,
                end_s: t_s + seconds,
            },
            MotionStep::Wait { seconds } | MotionStep::Blackout { seconds } => Active::Timed {
                left_rpm: 0.0,
                right_rpm: 0.0,
                end_s: t_s + seconds,
            },
            // Applied by the simulation through `take_teleport`; ends at once.
            MotionStep::Kidnap { .. } => Active::Timed {
                left_rpm: 0.0,
                right_rpm: 0.0,
                end_s: t_s,
            },
            MotionStep::Straight { metres, rpm } => {
                let s = if *metres < 0.0 { -1.0 } else { 1.0 };
                self.ticks_prim(s * rpm, s * rpm, 0.5 * s, 0.5 * s, metres.abs(), now)
            }
            MotionStep::Turn { degrees, rpm } => self.turn_prim(degrees.to_radians(), *rpm, now),
            MotionStep::Arc {
                radius_m,
                degrees,
                rpm,
            } => {
                let s = if *degrees < 0.0 { -1.0 } else { 1.0 };
                let k = 0.5 * self.geom.track_m / radius_m;
                let target = radius_m * degrees.to_radians().abs();
                self.ticks_prim(
                    rpm * (1.0 - s * k),
                    rpm * (1.0 + s * k),
                    0.5,
                    0.5,
                    target,
                    now,
                )
            }
            MotionStep::Waypoints { points, rpm } => Active::Waypoint {
                points: points.clone(),
                rpm: *rpm,
                next: 0,
                turning: false,
                inner: Box::new(Active::Timed {
                    left_rpm: 0.0,
                    right_rpm: 0.0,
                    end_s: t_s,
                }),
            },
            MotionStep::Navigate {
                goals,
                tolerance_m,
                rpm,
                on,
                controller,
                margin_m,
                cell_m,
            } => Active::Navigate(Box::new(
                Navigator::new(NavSpec {
                    goals: goals.clone(),
                    tolerance_m: *tolerance_m,
                    rpm: *rpm,
                    on: *on,
                    controller: *controller,
                    margin_m: *margin_m,
                    cell_m: *cell_m,
                })
                .with_car(self.car),
            )),
            // Flattened away in `new`; an empty block does nothing.
            MotionStep::Repeat { .. } => Active::Timed {
                left_rpm: 0.0,
                right_rpm: 0.0,
                end_s: t_s,
            },
        }
    }

    /// Updates a leg's steering from the odometry (at most every LEG_STEER_PERIOD_S).
    fn steer(&self, a: &mut Active, t_s: f64) {
        if let Active::Leg {
            target,
            rpm,
            next_steer_s,
            left_rpm,
            right_rpm,
            ..
        } = a
        {
            if t_s < *next_steer_s - 1e-9 {
                return;
            }
            *next_steer_s = t_s + LEG_STEER_PERIOD_S;
            let (dx, dy) = (target.0 - self.odom.x_m, target.1 - self.odom.y_m);
            let err = wrap_angle(dy.atan2(dx) - self.odom.theta_rad);
            (*left_rpm, *right_rpm) = heading_feedback_rpms(*rpm, err, &self.geom);
        }
    }

    /// Advances the waypoint state machine; returns the next inner primitive or None at the end.
    fn next_waypoint_leg(
        &self,
        points: &[P2],
        rpm: f64,
        next: &mut usize,
        turning: &mut bool,
        now: (i64, i64),
    ) -> Option<Active> {
        while *next < points.len() {
            let p = points[*next];
            let (dx, dy) = (p.0 - self.odom.x_m, p.1 - self.odom.y_m);
            let dist = dx.hypot(dy);
            if !*turning {
                *turning = true;
                let err = wrap_angle(dy.atan2(dx) - self.odom.theta_rad);
                if dist > 1e-3 && err.abs() > 0.5f64.to_radians() {
                    return Some(self.turn_prim(err, rpm, now));
                }
            }
            *turning = false;
            *next += 1;
            if dist > 1e-3 {
                return Some(Active::Leg {
                    target: p,
                    dir: (dx / dist, dy / dist),
                    rpm,
                    next_steer_s: f64::NEG_INFINITY,
                    left_rpm: rpm,
                    right_rpm: rpm,
                });
            }
        }
        None
    }

    fn finished(a: &Active, t_s: f64, now: (i64, i64)) -> bool {
        match a {
            Active::Timed { end_s, .. } => t_s >= end_s - 1e-9,
            Active::Ticks {
                wl,
                wr,
                target,
                start,
                ..
            } => wl * (now.0 - start.0) as f64 + wr * (now.1 - start.1) as f64 >= *target,
            Active::Waypoint { .. } | Active::Leg { .. } | Active::Navigate(_) => false,
        }
    }

    fn rpms(a: &Active) -> (f64, f64) {
        match a {
            Active::Timed {
                left_rpm,
                right_rpm,
                ..
            }
            | Active::Ticks {
                left_rpm,
                right_rpm,
                ..
            } => (*left_rpm, *right_rpm),
            Active::Waypoint { inner, .. } => Self::rpms(inner),
            Active::Leg {
                left_rpm,
                right_rpm,
                ..
            } => (*left_rpm, *right_rpm),
            Active::Navigate(_) => (0.0, 0.0),
        }
    }

    /// Dead reckoning up to the cumulative `ticks` (Eq 2.30, nominal geometry).
    fn integrate(&mut self, ticks: (i64, i64)) {
        let (dl, dr) = (ticks.0 - self.last_ticks.0, ticks.1 - self.last_ticks.1);
        if dl != 0 || dr != 0 {
            self.odom = arc_update(
                self.odom,
                self.geom.metres_for(dl as f64),
                self.geom.metres_for(dr as f64),
                self.geom.track_m,
            );
            self.last_ticks = ticks;
        }
    }

    /// Wheel set points (left, right) in RPM for time `t_s` given the robot's cumulative encoder
    /// ticks; (0, 0) once the script is done.
    pub fn command(&mut self, t_s: f64, ticks: (i64, i64)) -> (f64, f64) {
        self.integrate(ticks);
        loop {
            if self.done {
                return (0.0, 0.0);
            }
            let active = match self.active.take() {
                Some(a) => a,
                None => {
                    if self.next >= self.steps.len() {
                        self.done = true;
                        continue;
                    }
                    let a = self.start_step(&self.steps[self.next], t_s, ticks);
                    self.steer_rad = match self.steps[self.next] {
                        MotionStep::Steer { steer_deg, .. } => steer_deg.to_radians(),
                        _ => 0.0,
                    };
                    if let MotionStep::Kidnap { to } = self.steps[self.next] {
                        self.teleport = Some(Pose2 {
                            x_m: to.0,
                            y_m: to.1,
                            theta_rad: wrap_angle(to.2.to_radians()),
                        });
                    }
                    self.next += 1;
                    a
                }
            };
            match active {
                Active::Navigate(mut nav) => {
                    let pose = self.believed(nav.on());
                    if let Some(cmd) =
                        nav.command(t_s, pose, &self.geom, &self.map, &mut self.nav_events)
                    {
                        if self.car.is_some() {
                            self.steer_rad = nav.steer_rad();
                        }
                        self.active = Some(Active::Navigate(nav));
                        return cmd;
                    }
                }
                Active::Waypoint {
                    points,
                    rpm,
                    mut next,
                    mut turning,
                    mut inner,
                } => {
                    let leg_done = match inner.as_ref() {
                        Active::Leg { target, dir, .. } => {
                            (target.0 - self.odom.x_m) * dir.0 + (target.1 - self.odom.y_m) * dir.1
                                <= 0.0
                        }
                        other => Self::finished(other, t_s, ticks),
                    };
                    if !leg_done {
                        self.steer(&mut inner, t_s);
                        let cmd = Self::rpms(&inner);
                        self.active = Some(Active::Waypoint {
                            points,
                            rpm,
                            next,
                            turning,
                            inner,
                        });
                        return cmd;
                    }
                    if let Some(leg) =
                        self.next_waypoint_leg(&points, rpm, &mut next, &mut turning, ticks)
                    {
                        self.active = Some(Active::Waypoint {
                            points,
                            rpm,
                            next,
                            turning,
                            inner: Box::new(leg),
                        });
                    }
                }
                a => {
                    if !Self::finished(&a, t_s, ticks) {
                        let cmd = Self::rpms(&a);
                        self.active = Some(a);
                        return cmd;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> Geometry {
        Geometry {
            wheel_diameter_m: 0.08,
            track_m: 0.2,
            ticks_per_rev: 1788.0,
        }
    }

    #[test]
    fn repeat_flattens() {
        let sq = [MotionStep::Repeat {
            times: 4,
            steps: vec![
                MotionStep::Straight {
                    metres: 1.0,
                    rpm: 20.0,
                },
                MotionStep::Turn {
                    degrees: 90.0,
                    rpm: 20.0,
                },
            ],
        }];
        assert_eq!(flatten(&sq).len(), 8);
    }

    #[test]
    fn straight_ends_on_ticks_turn_sign() {
        let mut r = MotionRunner::new(
            &[
                MotionStep::Straight {
                    metres: 1.0,
                    rpm: 20.0,
                },
                MotionStep::Turn {
                    degrees: -90.0,
                    rpm: 10.0,
                },
            ],
            geom(),
            Pose2::default(),
        );
        let target = geom().ticks_for(1.0).ceil() as i64; // 7114.6 → 7115
        assert_eq!(r.command(0.0, (0, 0)), (20.0, 20.0));
        assert_eq!(r.command(1.0, (target - 1, target - 1)), (20.0, 20.0));
        // Reaching the target switches to the clockwise turn: left forward, right backward.
        assert_eq!(r.command(2.0, (target, target)), (10.0, -10.0));
        let odo = r.odometry();
        assert!(
            (odo.x_m - geom().metres_for(target as f64)).abs() < 1e-12 && odo.y_m.abs() < 1e-12
        );
        let turn = geom().ticks_for(std::f64::consts::FRAC_PI_2 * 0.1).ceil() as i64;
        assert_eq!(r.command(3.0, (target + turn, target - turn)), (0.0, 0.0));
        assert!(r.is_done());
        assert!((r.odometry().theta_rad + std::f64::consts::FRAC_PI_2).abs() < 2e-3);
    }

    #[test]
    fn kidnap_asks_for_one_teleport_and_blackout_stands_still_in_the_dark() {
        let mut r = MotionRunner::new(
            &[
                MotionStep::Kidnap {
                    to: (1.0, -0.5, 90.0),
                },
                MotionStep::Blackout { seconds: 2.0 },
            ],
            geom(),
            Pose2::default(),
        );
        assert_eq!(r.command(0.0, (0, 0)), (0.0, 0.0));
        let to = r.take_teleport().expect("teleport");
        assert_eq!((to.x_m, to.y_m), (1.0, -0.5));
        assert!((to.theta_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(r.take_teleport(), None);
        // The kidnap ended at once; the blackout runs with both wheels stopped.
        assert!(r.in_blackout());
        assert_eq!(r.command(1.0, (0, 0)), (0.0, 0.0));
        assert!(r.in_blackout());
        // The tick odometry never saw the jump.
        assert_eq!(r.odometry(), Pose2::default());
        r.command(2.0, (0, 0));
        assert!(!r.in_blackout() && r.is_done());
    }
}
