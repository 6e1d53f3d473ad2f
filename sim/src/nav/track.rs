//! The ground-truth side of navigation: per goal, the true path length, the least clearance of
//! the true robot centre to the obstacles (distance − footprint radius), the chassis contacts
//! that began, and the true pose when the robot believed it had arrived. Fed by the simulation
//! once per physics step; the controller never sees any of it. Frames: world x forward, y left.

use crate::robot::kinematics::Pose2;
use crate::spec::P2;

use super::follow::{KnownMap, NavEvent};
use super::planner::polyline_length;
use super::GoalRecord;

/// Per-goal records of the `Navigate` steps of one run.
#[derive(Debug, Clone)]
pub struct NavTrack {
    map: KnownMap,
    records: Vec<GoalRecord>,
    open: Option<usize>,
    last_xy: P2,
    contacts_at_start: u64,
}

impl NavTrack {
    /// A track measuring clearance against `map`.
    pub fn new(map: KnownMap) -> Self {
        NavTrack {
            map,
            records: Vec::new(),
            open: None,
            last_xy: (0.0, 0.0),
            contacts_at_start: 0,
        }
    }

    /// The goals so far (the last one may still be running).
    pub fn records(&self) -> &[GoalRecord] {
        &self.records
    }

    fn clearance(&self, p: Pose2) -> f64 {
        self.map.obstacles.distance((p.x_m, p.y_m)) - self.map.footprint_m
    }

    /// An event of the controller in flattened step `step` at `t_s`, with the true pose and the
    /// cumulative chassis contact count at that instant.
    pub fn event(&mut self, ev: NavEvent, step: usize, t_s: f64, truth: Pose2, contacts: u64) {
        match ev {
            NavEvent::Started {
                index,
                goal,
                tolerance_m,
                on,
                planned,
            } => {
                self.open = Some(self.records.len());
                self.last_xy = (truth.x_m, truth.y_m);
                self.contacts_at_start = contacts;
                self.records.push(GoalRecord {
                    step,
                    index,
                    goal,
                    tolerance_m,
                    on,
                    start_s: t_s,
                    end_s: t_s,
                    arrived: false,
                    failure: None,
                    believed: truth,
                    truth,
                    planned_length_m: polyline_length(&planned),
                    planned,
                    driven_length_m: 0.0,
                    collisions: 0,
                    min_clearance_m: self.clearance(truth),
                });
            }
            NavEvent::Ended {
                failure, believed, ..
            } => {
                if let Some(r) = self.open.take().and_then(|k| self.records.get_mut(k)) {
                    r.end_s = t_s;
                    r.arrived = failure.is_none();
                    r.failure = failure;
                    r.believed = believed;
                    r.truth = truth;
                }
            }
        }
    }

    /// One physics step ended with the body at `truth` and `contacts` contacts begun in all.
    pub fn step(&mut self, truth: Pose2, contacts: u64) {
        let Some(k) = self.open else { return };
        let c = self.clearance(truth);
        let xy = (truth.x_m, truth.y_m);
        let d = (xy.0 - self.last_xy.0).hypot(xy.1 - self.last_xy.1);
        self.last_xy = xy;
        if let Some(r) = self.records.get_mut(k) {
            r.driven_length_m += d;
            r.min_clearance_m = r.min_clearance_m.min(c);
            r.collisions = contacts - self.contacts_at_start;
        }
    }
}
