//! The twin-vs-thesis comparison (#14): the thesis's three real-robot figures (§5.6: encoders
//! 3.14 cm corner RMSE by Eq 5.3, VO 10.33 cm, 4.80 cm after loop closure) beside the 10 / 50 /
//! 90 % values the twin gives for them over many seeds of `thesis_real`, with the project's own
//! estimators measured on the same simulations, and an ablation that switches each realism effect
//! off alone.
//!
//! One simulation per (variant, seed) feeds three estimators ([`crate::runner::run_vslam_shared`]):
//! the thesis's pipeline (`VslamConfig::thesis`: 8-point F, encoder scale, no fusion, VO graph with
//! identity loop covariance and Gauss–Newton), the project's fused estimator and the same with
//! loop closure. The thesis measured its ground truth at the square's corners only (Fig 30), so
//! its figures are corner RMSEs; the table gives the twin's corner RMSE and its ATE over the
//! whole path.

use anyhow::Result;
use serde::Serialize;
use sim::spec::scenario::Scenario;
use slam::vo::VslamConfig;

use crate::bridge::{slam_config, thesis_config, true_calibration};
use crate::runner::report::report;
use crate::runner::{run_vslam_shared, RunRecord};

/// The thesis's figures, metres: encoder corner RMSE, VO, after loop closure (§5.6).
pub const THESIS_M: [f64; 3] = [0.031433, 0.103323, 0.048011];

/// The figures of one run, metres.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct RealityRow {
    /// Seed.
    pub seed: u64,
    /// Encoders, corner RMSE (Eq 5.3).
    pub encoder_corner_m: f64,
    /// Thesis pipeline, VO path before loop closure: corner RMSE.
    pub thesis_vo_corner_m: f64,
    /// … its ATE.
    pub thesis_vo_ate_m: f64,
    /// Thesis pipeline after loop closure: corner RMSE.
    pub thesis_loop_corner_m: f64,
    /// … its ATE.
    pub thesis_loop_ate_m: f64,
    /// Loops the thesis pipeline closed.
    pub thesis_loops: usize,
    /// The project's fused estimate: corner RMSE.
    pub fused_corner_m: f64,
    /// … its ATE.
    pub fused_ate_m: f64,
    /// The project's loop-closed estimate: corner RMSE.
    pub loop_corner_m: f64,
    /// … its ATE.
    pub loop_ate_m: f64,
    /// Loops it closed.
    pub loops: usize,
    /// Keyframes the fused estimator lost.
    pub fused_lost: usize,
}

/// The thesis pipeline with the robot design values (wheel radius, track, mount, encoder σ) of
/// `base`, a configuration already filled in for a scenario (used by sweeps, whose axes may have
/// changed those values; `twin run` uses [`crate::bridge::thesis_config`]).
pub fn thesis_preset_for(base: &VslamConfig) -> VslamConfig {
    VslamConfig {
        wheel_radius_m: base.wheel_radius_m,
        track_m: base.track_m,
        encoder_sigma_rpm: base.encoder_sigma_rpm,
        mount: base.mount,
        ..VslamConfig::thesis()
    }
}

fn corner_of(rec: &RunRecord, path: &[nalgebra::Vector3<f64>]) -> f64 {
    let mut r = rec.clone();
    r.estimate = path.to_vec();
    report(&r, 10).corner_rmse_m
}

/// Runs `scenario` at `seed` with the three estimators.
pub fn run_row(scenario: &Scenario, seed: u64) -> Result<RealityRow> {
    let mut s = scenario.clone();
    s.seed = seed;
    let cal = true_calibration(&s);
    let fused = slam_config(&s)?;
    let mut looped = fused.clone();
    looped.loop_closure.enabled = true;
    let setups = [(cal, thesis_config(&s)?), (cal, fused), (cal, looped)];
    let mut recs = run_vslam_shared(s, &setups, false)?;
    // The thesis's VO path is the one before loop closing (as `twin run --estimator thesis`).
    recs[0].vo = recs[0].results.iter().map(|r| r.vo_open_loop).collect();
    let [t, f, l] = [&recs[0], &recs[1], &recs[2]];
    let (rt, rf, rl) = (report(t, 10), report(f, 10), report(l, 10));
    Ok(RealityRow {
        seed,
        encoder_corner_m: rf.corner_rmse_odometry_m,
        thesis_vo_corner_m: corner_of(t, &t.vo),
        thesis_vo_ate_m: rt.ate_rmse_vo_m,
        thesis_loop_corner_m: rt.corner_rmse_m,
        thesis_loop_ate_m: rt.ate_rmse_m,
        thesis_loops: t.loops.len(),
        fused_corner_m: rf.corner_rmse_m,
        fused_ate_m: rf.ate_rmse_m,
        loop_corner_m: rl.corner_rmse_m,
        loop_ate_m: rl.ate_rmse_m,
        loops: l.loops.len(),
        fused_lost: rf.frames_lost,
    })
}

/// The p-quantile (0–1) of `v` by linear interpolation between order statistics (NaNs last).
pub fn quantile(v: &[f64], p: f64) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let x = p.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (i, u) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(s.len() - 1);
    s[i] + u * (s[j] - s[i])
}

/// (10 %, 50 %, 90 %) of a column.
pub fn band(rows: &[RealityRow], f: impl Fn(&RealityRow) -> f64) -> [f64; 3] {
    let v: Vec<f64> = rows.iter().map(f).collect();
    [quantile(&v, 0.1), quantile(&v, 0.5), quantile(&v, 0.9)]
}

/// The columns of the table: name, accessor, the thesis's figure if it has one.
#[allow(clippy::type_complexity)]
pub fn columns() -> Vec<(&'static str, fn(&RealityRow) -> f64, Option<f64>)> {
    vec![
        (
            "encoders, corner RMSE (Eq 5.3)",
            |r| r.encoder_corner_m,
            Some(THESIS_M[0]),
        ),
        (
            "thesis pipeline VO, corner RMSE",
            |r| r.thesis_vo_corner_m,
            Some(THESIS_M[1]),
        ),
        ("thesis pipeline VO, ATE", |r| r.thesis_vo_ate_m, None),
        (
            "thesis pipeline + loops, corner RMSE",
            |r| r.thesis_loop_corner_m,
            Some(THESIS_M[2]),
        ),
        (
            "thesis pipeline + loops, ATE",
            |r| r.thesis_loop_ate_m,
            None,
        ),
        ("project fused, corner RMSE", |r| r.fused_corner_m, None),
        ("project fused, ATE", |r| r.fused_ate_m, None),
        ("project + loops, corner RMSE", |r| r.loop_corner_m, None),
        ("project + loops, ATE", |r| r.loop_ate_m, None),
    ]
}

/// The twin-vs-thesis table in Markdown (centimetres).
pub fn table(rows: &[RealityRow]) -> String {
    let mut out = format!(
        "| figure ({} seeds) | twin 10 % | twin 50 % | twin 90 % | thesis | thesis in band |\n|---|---|---|---|---|---|\n",
        rows.len()
    );
    for (name, f, thesis) in columns() {
        let b = band(rows, f);
        let (th, inside) = match thesis {
            Some(t) => (
                format!("{:.2} cm", t * 100.0),
                if (b[0]..=b[2]).contains(&t) {
                    "yes"
                } else {
                    "no"
                }
                .to_string(),
            ),
            None => ("—".into(), "".into()),
        };
        out.push_str(&format!(
            "| {name} | {:.2} cm | {:.2} cm | {:.2} cm | {th} | {inside} |\n",
            b[0] * 100.0,
            b[1] * 100.0,
            b[2] * 100.0
        ));
    }
    out
}

/// The realism effects of `thesis_real`, each with the change that switches it off.
#[allow(clippy::type_complexity)]
pub fn ablations() -> Vec<(&'static str, fn(&mut Scenario))> {
    vec![
        ("rolling shutter", |s| s.camera.readout_s = 0.0),
        ("motion blur", |s| s.camera.motion_blur = false),
        ("timing (latency, jitter)", |s| {
            s.camera.timing = Default::default()
        }),
        ("MJPEG", |s| s.camera.sensor.jpeg_quality = None),
        ("shot + read noise", |s| s.camera.sensor.noise = None),
        ("vignetting", |s| s.camera.sensor.vignetting = None),
        ("floor bumps", |s| s.noise.floor_bumps = None),
    ]
}

/// The ablation table: medians of each variant (all effects on first), centimetres.
pub fn ablation_table(variants: &[(String, Vec<RealityRow>)]) -> String {
    let mut out = String::from(
        "| variant | encoders corner | thesis VO corner | thesis + loops corner | fused ATE | + loops ATE | fused lost keyframes |\n|---|---|---|---|---|---|---|\n",
    );
    for (name, rows) in variants {
        let m = |f: fn(&RealityRow) -> f64| band(rows, f)[1] * 100.0;
        out.push_str(&format!(
            "| {name} | {:.2} cm | {:.2} cm | {:.2} cm | {:.2} cm | {:.2} cm | {:.1} |\n",
            m(|r| r.encoder_corner_m),
            m(|r| r.thesis_vo_corner_m),
            m(|r| r.thesis_loop_corner_m),
            m(|r| r.fused_ate_m),
            m(|r| r.loop_ate_m),
            band(rows, |r| r.fused_lost as f64)[1],
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_order_statistics() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert!((quantile(&v, 0.1) - 1.4).abs() < 1e-12);
        assert!((quantile(&v, 0.9) - 4.6).abs() < 1e-12);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn the_thesis_preset_keeps_the_robot_values() {
        let base = VslamConfig {
            track_m: 0.31,
            wheel_radius_m: 0.05,
            ..Default::default()
        };
        let t = thesis_preset_for(&base);
        assert_eq!((t.track_m, t.wheel_radius_m), (0.31, 0.05));
        assert!(!t.fuse && t.loop_closure.enabled && t.stride == 10);
    }
}
