//! Sweep specifications (`scenarios/sweeps/*.ron`): a base scenario, axes and seeds. The runs
//! are the cartesian product of the axis values and the seeds, numbered in row-major order
//! (first axis slowest, seed fastest), which fixes the order of every output file.
//!
//! An axis names a parameter by path:
//! - a scenario field, e.g. `noise.encoder_sigma_rpm`, `camera.pixel_noise_sigma`, `physics_hz`;
//!   the SLAM's robot values follow it as for that scenario run alone (a swept
//!   `noise.encoder_sigma_rpm` is also the σ the filter assumes); to hold the filter's σ fixed
//!   while the world's varies, add a `slam.encoder_sigma_rpm` axis with one value;
//! - a SLAM parameter under `slam.`, e.g. `slam.stride`, `slam.frontend.two_view.solver`;
//! - `estimator`: `odometry`, `fused` or `loop_closed` (which estimate is reported as final);
//! - `calibration_error.fx_rel`, `calibration_error.fy_rel`, `calibration_error.k1`,
//!   `calibration_error.k2`: error of the calibration the SLAM uses, relative (fx, fy) or
//!   absolute (k1, k2), against the true camera;
//! - `world.nonplanar_fraction` ∈ [0, 1]: keeps that fraction of the base world's boxes (the
//!   non-planar structure in front of planar walls), from none (planar boards only) to all.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Deserialize;
use serde_json::Value;

/// Metrics written per run (deterministic ones only); a spec's `metrics` must be among them.
pub const METRICS: [&str; 14] = [
    "frames",
    "keyframes",
    "distance_m",
    "ate_rmse_m",
    "ate_rmse_odometry_m",
    "ate_rmse_vo_m",
    "ate_rmse_se2_aligned_m",
    "rpe_trans_rmse_m",
    "rpe_rot_rmse_deg",
    "corner_rmse_m",
    "corner_rmse_odometry_m",
    "drift_per_m",
    "frames_lost",
    "vo_rot_err_deg",
];

/// Most values one axis may expand to. A sweep's runs take minutes each (a few per minute on
/// two cores, README), so 10 000 values on one axis is already weeks of runs; a `Range` asking for
/// more is a typo, and expanding it would allocate its values up front.
pub const MAX_AXIS_VALUES: usize = 10_000;

/// Most runs (axis values × seeds) in one sweep: 100 000, about a month at the measured few runs
/// per minute. The run list is built before any run starts, so the product is checked first.
pub const MAX_SWEEP_RUNS: usize = 100_000;

/// Largest |value| of a numeric axis value. Every swept quantity (noise, sizes, rates, counts,
/// calibration errors) is a physical or count value far below 10⁹; the scenario and SLAM
/// validation then apply their own ranges.
pub const MAX_AXIS_MAGNITUDE: f64 = 1e9;

/// Values of one axis.
#[derive(Debug, Clone, Deserialize)]
pub enum AxisValues {
    /// Explicit values (numbers, strings or booleans). A non-finite number (`NaN`, `inf`) is
    /// refused while the spec is read: JSON, which the values pass through, has no such number
    /// and would turn it into `null`, i.e. `None` for an optional setting.
    List(#[serde(deserialize_with = "super::value::finite_values")] Vec<Value>),
    /// `steps` evenly spaced numbers from `start` to `end` inclusive.
    Range {
        /// First value.
        start: f64,
        /// Last value.
        end: f64,
        /// Number of values (≥ 1).
        steps: usize,
    },
}

/// One axis of a sweep.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Parameter path (see the module documentation).
    pub path: String,
    /// Its values.
    pub values: AxisValues,
}

impl Axis {
    /// Number of values, checked against [`MAX_AXIS_VALUES`] without expanding them.
    pub fn len(&self) -> Result<usize> {
        let n = match &self.values {
            AxisValues::List(v) => v.len(),
            AxisValues::Range { steps, .. } => *steps,
        };
        if n == 0 {
            bail!("axis {}: no values", self.path);
        }
        if n > MAX_AXIS_VALUES {
            bail!(
                "axis {}: {n} values exceed the limit of {MAX_AXIS_VALUES} per axis",
                self.path
            );
        }
        Ok(n)
    }

    /// True when the axis has no values (never for a loaded spec).
    pub fn is_empty(&self) -> bool {
        self.len().map(|n| n == 0).unwrap_or(true)
    }

    /// The expanded values.
    pub fn expanded(&self) -> Result<Vec<Value>> {
        self.len()?;
        let big = |v: f64| !(v.abs() <= MAX_AXIS_MAGNITUDE);
        match &self.values {
            AxisValues::List(v) => {
                for x in v {
                    if let Some(f) = x.as_f64() {
                        if big(f) {
                            bail!(
                                "axis {}: value {f:e} exceeds the limit of ±{MAX_AXIS_MAGNITUDE:e}",
                                self.path
                            );
                        }
                    }
                }
                Ok(v.clone())
            }
            AxisValues::Range { start, end, steps } => {
                if *steps == 0 || !start.is_finite() || !end.is_finite() {
                    bail!(
                        "axis {}: a range needs finite ends and at least one step",
                        self.path
                    );
                }
                if big(*start) || big(*end) {
                    bail!(
                        "axis {}: Range({start:e} .. {end:e}) exceeds the limit of ±{MAX_AXIS_MAGNITUDE:e}",
                        self.path
                    );
                }
                Ok((0..*steps)
                    .map(|i| {
                        let t = if *steps == 1 {
                            0.0
                        } else {
                            i as f64 / (*steps - 1) as f64
                        };
                        let v = start + (end - start) * t;
                        // Round away representation noise so CSV cells read cleanly.
                        let v = (v * 1e12).round() / 1e12;
                        serde_json::Number::from_f64(v)
                            .map(Value::Number)
                            .unwrap_or(Value::Null)
                    })
                    .collect())
            }
        }
    }
}

/// A sweep specification.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name (used in chart titles).
    pub name: String,
    /// Base scenario, relative to the spec file.
    pub base: String,
    /// Axes of the cartesian product.
    pub axes: Vec<Axis>,
    /// Seeds run for every cell.
    pub seeds: Vec<u64>,
    /// Metrics to chart (default: `ate_rmse_m`).
    #[serde(default)]
    pub metrics: Vec<String>,
    /// Directory of the spec file (set by the loader).
    #[serde(skip)]
    pub dir: PathBuf,
}

/// One run of the product.
#[derive(Debug, Clone, PartialEq)]
pub struct RunKey {
    /// Row-major index in the product.
    pub index: usize,
    /// One value per axis.
    pub values: Vec<Value>,
    /// Seed.
    pub seed: u64,
}

/// A cell value as it appears in CSV files.
pub fn cell(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl SweepSpec {
    /// Loads a spec, with file:line:column on parse errors.
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut spec: SweepSpec = ron::from_str(&text).map_err(|e| {
            anyhow::anyhow!(
                "{}:{}:{}: {}",
                path.display(),
                e.span.start.line,
                e.span.start.col,
                e.code
            )
        })?;
        spec.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if spec.seeds.is_empty() {
            bail!("{}: `seeds` is empty", path.display());
        }
        if spec.metrics.is_empty() {
            spec.metrics.push("ate_rmse_m".into());
        }
        if let Some(m) = spec.metrics.iter().find(|m| !METRICS.contains(&m.as_str())) {
            bail!(
                "{}: `metrics`: {m:?} is not a per-run metric; the metrics are {}",
                path.display(),
                METRICS.join(", ")
            );
        }
        spec.run_count()
            .with_context(|| format!("{}", path.display()))?;
        for a in &spec.axes {
            a.expanded()
                .with_context(|| format!("{}", path.display()))?;
        }
        Ok(spec)
    }

    /// Number of runs (product of the axis lengths × seeds), checked against
    /// [`MAX_SWEEP_RUNS`] before anything is expanded.
    pub fn run_count(&self) -> Result<usize> {
        let mut n = self.seeds.len();
        for a in &self.axes {
            n = n.saturating_mul(a.len()?);
        }
        if n > MAX_SWEEP_RUNS {
            bail!("the sweep has {n} runs, more than the limit of {MAX_SWEEP_RUNS}");
        }
        Ok(n)
    }

    /// Path of the base scenario.
    pub fn base_path(&self) -> PathBuf {
        self.dir.join(&self.base)
    }

    /// All runs, in row-major order.
    pub fn runs(&self) -> Result<Vec<RunKey>> {
        self.run_count()?;
        let axes: Vec<Vec<Value>> = self
            .axes
            .iter()
            .map(Axis::expanded)
            .collect::<Result<_>>()?;
        let mut out = Vec::new();
        let mut idx = vec![0usize; axes.len()];
        loop {
            for &seed in &self.seeds {
                let values = idx.iter().zip(&axes).map(|(&i, a)| a[i].clone()).collect();
                out.push(RunKey {
                    index: out.len(),
                    values,
                    seed,
                });
            }
            // Odometer increment, last axis fastest.
            let mut k = axes.len();
            loop {
                if k == 0 {
                    return Ok(out);
                }
                k -= 1;
                idx[k] += 1;
                if idx[k] < axes[k].len() {
                    break;
                }
                idx[k] = 0;
            }
        }
    }
}
