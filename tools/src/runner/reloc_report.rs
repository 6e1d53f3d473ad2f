//! The numbers of relocalization, for runs with `Kidnap` or `Blackout` steps (ground truth
//! decides; the SLAM is never told).
//!
//! An *event* is a frame at which a kidnap moved the robot, or the first dark frame of a
//! blackout. After it, the robot *sees a mapped place* at the first frame f (not dark, before
//! the next event) whose true pose is within the bounds a relocalization loop must meet (the
//! loop closer's revisit bounds, tightened by the relocalization's own `max_distance_m`,
//! `max_angle_deg`) of the true pose of a keyframe taken before the event. The *time to relocalize* is t(first relocalization after the event) − t(f), 0 when
//! the SLAM found itself before the truth calls the place mapped. A relocalization is *false*
//! when the pose it reports at that frame is more than [`FALSE_TRANSLATION_M`] or
//! [`FALSE_ROTATION_DEG`] from the truth at that instant (start-pose frame, as every
//! trajectory metric).

use nalgebra::Vector3;
use serde::Serialize;
use slam::se2::{between, wrap_angle};
use slam::vo::TrackingState;

use super::report::truth_in_start_frame;
use super::RunRecord;

/// A relocalization further than this from the truth is false, metres.
pub const FALSE_TRANSLATION_M: f64 = 0.05;
/// … or turned more than this, degrees.
pub const FALSE_ROTATION_DEG: f64 = 2.0;

/// One kidnap or blackout.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RelocEvent {
    /// "kidnap" or "blackout".
    pub kind: String,
    /// Time of the event, seconds.
    pub t_s: f64,
    /// First view of a mapped place after it, seconds (`None`: none before the next event).
    pub mapped_view_s: Option<f64>,
    /// First relocalization after it, seconds.
    pub relocalized_s: Option<f64>,
    /// Relocalized − mapped view, seconds (≥ 0).
    pub time_to_relocalize_s: Option<f64>,
    /// Position error of the pose at that relocalization, metres.
    pub error_m: Option<f64>,
    /// Heading error of it, degrees.
    pub error_deg: Option<f64>,
}

/// The `reloc_…` fields of the report.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RelocReport {
    /// Kidnaps and blackouts.
    pub reloc_events: usize,
    /// Times the SLAM declared itself lost (a relocalization at the very keyframe that found
    /// it lost counts as one).
    pub reloc_lost_detected: usize,
    /// Frames the SLAM reported itself lost.
    pub reloc_lost_frames: usize,
    /// Relocalizations (re-tracking and database).
    pub relocalizations: usize,
    /// Of those, more than 5 cm / 2° from the truth at that instant.
    pub relocalizations_false: usize,
    /// Largest time to relocalize over the events with a mapped view, seconds (`null` when one
    /// of them was never relocalized, or none had a mapped view).
    pub reloc_time_s: Option<f64>,
    /// Largest position error of the first relocalization after each event, metres.
    pub reloc_error_m: Option<f64>,
    /// Largest heading error of those, degrees.
    pub reloc_error_deg: Option<f64>,
    /// Each event.
    pub reloc_event_list: Vec<RelocEvent>,
}

/// The error (metres, degrees) of `est` against `truth`.
fn pose_error(est: &Vector3<f64>, truth: &Vector3<f64>) -> (f64, f64) {
    let e = between(truth, est);
    (e.xy().norm(), wrap_angle(e.z).abs().to_degrees())
}

/// The relocalization metrics, `None` for a run without kidnaps and blackouts.
pub fn reloc_report(rec: &RunRecord) -> Option<RelocReport> {
    let n = rec.truth.len();
    let starts: Vec<(usize, &str)> = (0..n)
        .filter_map(|i| {
            if rec.kidnapped.get(i) == Some(&true) {
                Some((i, "kidnap"))
            } else if rec.dark.get(i) == Some(&true) && (i == 0 || !rec.dark[i - 1]) {
                Some((i, "blackout"))
            } else {
                None
            }
        })
        .collect();
    if starts.is_empty() {
        return None;
    }
    let truth = truth_in_start_frame(&rec.truth);
    let state = |i: usize| rec.results.get(i).map(|r| r.tracking);
    let reloc_at = |i: usize| matches!(state(i), Some(TrackingState::Relocalized(_)));
    let error_at = |i: usize| pose_error(&rec.results[i].pose, &truth[i]);
    let (dist, angle) = rec.revisit_bounds.unwrap_or((0.0, 0.0));
    let mapped = |f: usize, before: usize| {
        (0..before).filter(|&k| rec.keyframe[k]).any(|k| {
            let (d, a) = pose_error(&rec.truth[f], &rec.truth[k]);
            d <= dist && a <= angle
        })
    };
    let mut events = Vec::new();
    for (e, &(fe, kind)) in starts.iter().enumerate() {
        let end = starts.get(e + 1).map_or(n, |s| s.0);
        let view = (fe..end).find(|&f| !rec.dark[f] && mapped(f, fe));
        let reloc = (fe..end).find(|&f| reloc_at(f));
        let err = reloc.map(error_at);
        events.push(RelocEvent {
            kind: kind.into(),
            t_s: rec.t_s[fe],
            mapped_view_s: view.map(|f| rec.t_s[f]),
            relocalized_s: reloc.map(|f| rec.t_s[f]),
            time_to_relocalize_s: match (view, reloc) {
                (Some(v), Some(r)) => Some((rec.t_s[r] - rec.t_s[v]).max(0.0)),
                _ => None,
            },
            error_m: err.map(|e| e.0),
            error_deg: err.map(|e| e.1),
        });
    }
    let relocs: Vec<usize> = (0..n).filter(|&i| reloc_at(i)).collect();
    let false_count = relocs
        .iter()
        .filter(|&&i| {
            let (d, a) = error_at(i);
            !(d <= FALSE_TRANSLATION_M && a <= FALSE_ROTATION_DEG)
        })
        .count();
    let lost = |i: usize| matches!(state(i), Some(TrackingState::Lost));
    let with_view: Vec<&RelocEvent> = events
        .iter()
        .filter(|e| e.mapped_view_s.is_some())
        .collect();
    let reloc_time_s = if with_view.is_empty() {
        None
    } else {
        with_view
            .iter()
            .map(|e| e.time_to_relocalize_s)
            .try_fold(0.0f64, |m, t| t.map(|t| m.max(t)))
    };
    let max_of = |f: fn(&RelocEvent) -> Option<f64>| {
        events
            .iter()
            .filter_map(f)
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
    };
    Some(RelocReport {
        reloc_events: events.len(),
        // Entering the lost state; lost and found again at one keyframe counts too.
        reloc_lost_detected: (0..n)
            .filter(|&i| (lost(i) || reloc_at(i)) && (i == 0 || !lost(i - 1)))
            .count(),
        reloc_lost_frames: (0..n).filter(|&i| lost(i)).count(),
        relocalizations: relocs.len(),
        relocalizations_false: false_count,
        reloc_time_s,
        reloc_error_m: max_of(|e| e.error_m),
        reloc_error_deg: max_of(|e| e.error_deg),
        reloc_event_list: events,
    })
}

/// The relocalization lines of the readable table.
pub fn reloc_table(r: &RelocReport) -> String {
    let opt = |v: Option<f64>, scale: f64, unit: &str| {
        v.map_or("—".to_string(), |v| format!("{:.2} {unit}", v * scale))
    };
    format!(
        "  relocalization        {} events, lost {} times ({} frames), {} relocalizations ({} false \
         beyond 5 cm / 2°); time after a mapped view {}, error {} / {}\n",
        r.reloc_events,
        r.reloc_lost_detected,
        r.reloc_lost_frames,
        r.relocalizations,
        r.relocalizations_false,
        opt(r.reloc_time_s, 1.0, "s"),
        opt(r.reloc_error_m, 100.0, "cm"),
        opt(r.reloc_error_deg, 1.0, "°"),
    )
}
