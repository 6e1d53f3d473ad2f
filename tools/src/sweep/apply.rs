//! Applying a run's axis values to the base scenario and SLAM configuration.

use anyhow::{bail, Context, Result};
use serde_json::Value;
use sim::spec::scenario::Scenario;
use slam::vo::VslamConfig;
use slam::Calibration;

use crate::bridge::{slam_config, true_calibration};

/// Which estimate a run reports as final.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimatorChoice {
    /// Dead reckoning only.
    Odometry,
    /// VO fused with the encoders.
    Fused,
    /// Fused, with loop closure.
    LoopClosed,
    /// The thesis's own pipeline (`VslamConfig::thesis`, loops on): `ate_rmse_vo_m` is its VO
    /// path, `ate_rmse_m` the path after loop closure.
    Thesis,
}

/// Everything one run needs.
#[derive(Debug, Clone)]
pub struct RunSetup {
    /// The scenario (seed set).
    pub scenario: Scenario,
    /// SLAM configuration.
    pub slam: VslamConfig,
    /// Calibration the SLAM uses.
    pub calibration: Calibration,
    /// Reported estimate.
    pub estimator: EstimatorChoice,
}

fn set_path(root: &mut Value, path: &str, v: &Value) -> Result<()> {
    let mut cur = root;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, p) in parts.iter().enumerate() {
        let obj = cur
            .as_object_mut()
            .with_context(|| format!("parameter path {path}: {p} is not inside a struct"))?;
        if i + 1 == parts.len() {
            if !obj.contains_key(*p) {
                bail!(
                    "parameter path {path}: no field {p} (have: {})",
                    obj.keys().cloned().collect::<Vec<_>>().join(", ")
                );
            }
            obj.insert(p.to_string(), v.clone());
            return Ok(());
        }
        cur = obj
            .get_mut(*p)
            .with_context(|| format!("parameter path {path}: no field {p}"))?;
    }
    Ok(())
}

fn num(path: &str, v: &Value) -> Result<f64> {
    v.as_f64()
        .with_context(|| format!("{path} needs a number, got {v}"))
}

/// Builds the run from the base scenario and the axis values. The SLAM configuration is the
/// swept scenario's (see [`slam_config`]): the robot's design values and the encoder σ the
/// filter assumes follow a swept `robot.*` or `noise.encoder_sigma_rpm`, as they would for that
/// scenario run alone, unless the base's `slam` section or a `slam.*` axis sets them.
pub fn apply(base: &Scenario, paths: &[String], values: &[Value], seed: u64) -> Result<RunSetup> {
    let mut scen_json = serde_json::to_value(base).context("serializing the base scenario")?;
    let mut slam_axes: Vec<(&str, &Value)> = Vec::new();
    let mut estimator = EstimatorChoice::Fused;
    let mut cal_err = (0.0, 0.0, 0.0, 0.0);
    let mut nonplanar: Option<f64> = None;
    for (path, v) in paths.iter().zip(values) {
        match path.as_str() {
            "estimator" => {
                estimator = match v.as_str() {
                    Some("odometry") => EstimatorChoice::Odometry,
                    Some("fused") => EstimatorChoice::Fused,
                    Some("loop_closed") => EstimatorChoice::LoopClosed,
                    Some("thesis") => EstimatorChoice::Thesis,
                    _ => bail!("estimator must be odometry, fused, loop_closed or thesis, got {v}"),
                }
            }
            // UMBmark's E_d = D_right / D_left at the nominal mean diameter.
            "noise.e_d" => {
                let e = num(path, v)?;
                if !(0.5..=2.0).contains(&e) {
                    bail!("noise.e_d must be in [0.5, 2], got {e}");
                }
                set_path(
                    &mut scen_json,
                    "noise.wheel_radius_scale",
                    &serde_json::json!([2.0 / (1.0 + e), 2.0 * e / (1.0 + e)]),
                )?;
            }
            "calibration_error.fx_rel" => cal_err.0 = num(path, v)?,
            "calibration_error.fy_rel" => cal_err.1 = num(path, v)?,
            "calibration_error.k1" => cal_err.2 = num(path, v)?,
            "calibration_error.k2" => cal_err.3 = num(path, v)?,
            "world.nonplanar_fraction" => {
                let f = num(path, v)?;
                if !(0.0..=1.0).contains(&f) {
                    bail!("world.nonplanar_fraction must be in [0, 1], got {f}");
                }
                nonplanar = Some(f);
            }
            p if p.starts_with("slam.") => slam_axes.push((&p["slam.".len()..], v)),
            p => set_path(&mut scen_json, p, v)?,
        }
    }
    let mut scenario: Scenario =
        serde_json::from_value(scen_json).context("applying the scenario parameters")?;
    scenario.base_dir = base.base_dir.clone();
    scenario.origin = base.origin.clone();
    scenario.slam = base.slam.clone();
    scenario.limits = base.limits;
    scenario.seed = seed;
    if let Some(f) = nonplanar {
        let keep = (f * scenario.world.boxes.len() as f64).round() as usize;
        scenario.world.boxes.truncate(keep);
    }
    scenario
        .validate()
        .context("the swept scenario is invalid")?;
    let mut slam_json = serde_json::to_value(slam_config(&scenario)?)
        .context("serializing the SLAM configuration")?;
    for (path, v) in slam_axes {
        set_path(&mut slam_json, path, v)?;
    }
    let mut slam: VslamConfig =
        serde_json::from_value(slam_json).context("applying the SLAM parameters")?;
    // A `slam.loop_closure.*` axis out of range fails here, before any run starts, as it would
    // in `Vslam::new` for the scenario run alone; checked before the estimator choice, since
    // `thesis` replaces the swept settings by the preset's (which would hide the bad value).
    slam.loop_closure
        .validate()
        .context("the swept SLAM configuration is invalid")?;
    match estimator {
        EstimatorChoice::Odometry => slam.fuse = false,
        EstimatorChoice::LoopClosed => slam.loop_closure.enabled = true,
        EstimatorChoice::Thesis => slam = crate::reality::thesis_preset_for(&slam),
        EstimatorChoice::Fused => {}
    }
    let t = true_calibration(&scenario);
    let calibration = Calibration {
        fx: t.fx * (1.0 + cal_err.0),
        fy: t.fy * (1.0 + cal_err.1),
        dist: [
            t.dist[0] + cal_err.2,
            t.dist[1] + cal_err.3,
            t.dist[2],
            t.dist[3],
            t.dist[4],
        ],
        ..t
    };
    Ok(RunSetup {
        scenario,
        slam,
        calibration,
        estimator,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use std::path::Path;

    fn base() -> Scenario {
        Scenario::from_path(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron"),
        )
        .expect("thesis_square")
    }

    fn run(paths: &[&str], values: &[Value]) -> RunSetup {
        let paths: Vec<String> = paths.iter().map(|p| p.to_string()).collect();
        apply(&base(), &paths, values, 1).expect("apply")
    }

    #[test]
    fn the_filter_follows_the_swept_robot_unless_a_slam_axis_sets_it() {
        let b = base();
        assert!((b.noise.encoder_sigma_rpm - 1.144).abs() < 1e-12);
        let r = run(&["noise.encoder_sigma_rpm"], &[json!(2.5)]);
        assert_eq!(r.scenario.noise.encoder_sigma_rpm, 2.5);
        assert_eq!(r.slam.encoder_sigma_rpm, 2.5);
        let r = run(
            &["noise.encoder_sigma_rpm", "slam.encoder_sigma_rpm"],
            &[json!(2.5), json!(1.144)],
        );
        assert_eq!(r.scenario.noise.encoder_sigma_rpm, 2.5);
        assert_eq!(r.slam.encoder_sigma_rpm, 1.144);
        let r = run(&["robot.track_m"], &[json!(0.2)]);
        assert_eq!(r.slam.track_m, 0.2);
    }

    #[test]
    fn e_d_sets_the_wheel_ratio_at_the_nominal_mean_and_thesis_selects_the_preset() {
        let r = run(&["noise.e_d", "estimator"], &[json!(1.01), json!("thesis")]);
        let (l, rr) = r.scenario.noise.wheel_radius_scale;
        assert!((rr / l - 1.01).abs() < 1e-12 && ((l + rr) / 2.0 - 1.0).abs() < 1e-12);
        assert_eq!(r.estimator, EstimatorChoice::Thesis);
        assert!(!r.slam.fuse && r.slam.loop_closure.enabled && r.slam.stride == 10);
        let e = apply(&base(), &["noise.e_d".to_string()], &[json!(3.0)], 1);
        assert!(e.expect_err("bad").to_string().contains("noise.e_d"));
    }

    #[test]
    fn loop_closure_axes_out_of_range_are_refused_by_name() {
        let paths = ["slam.loop_closure.residual_chi2".to_string()];
        let e = apply(&base(), &paths, &[json!(-1.0)], 1).expect_err("bad");
        assert_eq!(
            format!("{e:#}"),
            "the swept SLAM configuration is invalid: invalid parameter \
             loop_closure.residual_chi2: must be finite and > 0, got -1"
        );
        let r = apply(&base(), &paths, &[json!(16.27)], 1).expect("in range");
        assert_eq!(r.slam.loop_closure.residual_chi2, Some(16.27));
        // Whatever the estimator (loop closure on, off, or the thesis preset in its place).
        let paths = [
            "slam.loop_closure.min_score".to_string(),
            "estimator".into(),
        ];
        for est in ["odometry", "fused", "loop_closed", "thesis"] {
            let e = apply(&base(), &paths, &[json!(1.5), json!(est)], 1).expect_err("bad");
            assert!(format!("{e:#}").contains("loop_closure.min_score"), "{e:#}");
        }
    }
}
