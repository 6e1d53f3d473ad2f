//! `summary.csv` (median and interquartile range of every metric per cell) and the charts
//! (metric against each axis: median line with IQR band, one series per value of a second axis).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;

use super::chart::{Chart, Series};
use super::exec::METRICS;
use super::spec::{cell, SweepSpec};

/// Quantile with linear interpolation between order statistics (type 7).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (h - lo as f64)
}

fn stats(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.retain(|x| x.is_finite());
    v.sort_by(|a, b| a.total_cmp(b));
    (quantile(&v, 0.5), quantile(&v, 0.25), quantile(&v, 0.75))
}

struct Parsed {
    axes: Vec<String>,
    metrics: Vec<f64>,
}

fn parse(spec: &SweepSpec, rows: &BTreeMap<usize, String>) -> Vec<Parsed> {
    let na = spec.axes.len();
    rows.values()
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let axes = f[1..1 + na].iter().map(|s| s.to_string()).collect();
            let metrics = f[2 + na..]
                .iter()
                .map(|s| s.parse::<f64>().unwrap_or(f64::NAN))
                .collect();
            Parsed { axes, metrics }
        })
        .collect()
}

/// Writes summary.csv and the charts.
pub fn write_summary_and_charts(
    spec: &SweepSpec,
    out: &Path,
    rows: &BTreeMap<usize, String>,
) -> Result<()> {
    let parsed = parse(spec, rows);
    // Cells in first-seen (row-major) order.
    let mut cells: Vec<Vec<String>> = Vec::new();
    for p in &parsed {
        if !cells.contains(&p.axes) {
            cells.push(p.axes.clone());
        }
    }
    let mut s = String::new();
    let mut head: Vec<String> = spec.axes.iter().map(|a| a.path.clone()).collect();
    head.push("runs".into());
    for m in METRICS {
        head.extend([
            format!("{m}_median"),
            format!("{m}_q25"),
            format!("{m}_q75"),
        ]);
    }
    s += &head.join(",");
    s.push('\n');
    for c in &cells {
        let members: Vec<&Parsed> = parsed.iter().filter(|p| &p.axes == c).collect();
        let mut r: Vec<String> = c.clone();
        r.push(members.len().to_string());
        for k in 0..METRICS.len() {
            let (m, q1, q3) = stats(members.iter().map(|p| p.metrics[k]).collect());
            r.extend([format!("{m:.9}"), format!("{q1:.9}"), format!("{q3:.9}")]);
        }
        s += &r.join(",");
        s.push('\n');
    }
    std::fs::write(out.join("summary.csv"), s)?;
    // Charts: for each charted metric and each axis, series = values of the next axis.
    for metric in &spec.metrics {
        let Some(mk) = METRICS.iter().position(|m| m == metric) else {
            continue;
        };
        for (ax, axis) in spec.axes.iter().enumerate() {
            let xs: Vec<String> = axis.expanded()?.iter().map(cell).collect();
            let second = (0..spec.axes.len()).find(|&b| b != ax);
            let series_values: Vec<Option<String>> = match second {
                Some(b) => spec.axes[b]
                    .expanded()?
                    .iter()
                    .map(|v| Some(cell(v)))
                    .collect(),
                None => vec![None],
            };
            let numeric = xs.iter().all(|x| x.parse::<f64>().is_ok());
            let mut series = Vec::new();
            for sv in &series_values {
                let mut pts = Vec::new();
                for (xi, x) in xs.iter().enumerate() {
                    let vals: Vec<f64> = parsed
                        .iter()
                        .filter(|p| {
                            &p.axes[ax] == x
                                && sv
                                    .as_ref()
                                    .is_none_or(|s| second.is_some_and(|b| &p.axes[b] == s))
                        })
                        .map(|p| p.metrics[mk])
                        .collect();
                    if vals.is_empty() {
                        continue;
                    }
                    let (m, q1, q3) = stats(vals);
                    let xv = if numeric {
                        x.parse::<f64>().unwrap_or(xi as f64)
                    } else {
                        xi as f64
                    };
                    pts.push((xv, m, q1, q3));
                }
                let name = match (second, sv) {
                    // The last path segment keeps the legend inside its column.
                    (Some(b), Some(v)) => {
                        let p = &spec.axes[b].path;
                        format!("{} = {v}", p.rsplit('.').next().unwrap_or(p))
                    }
                    _ => metric.clone(),
                };
                series.push(Series { name, points: pts });
            }
            let chart = Chart {
                title: format!("{}: {metric} vs {}", spec.name, axis.path),
                x_label: axis.path.clone(),
                y_label: metric.clone(),
                x_categories: if numeric { None } else { Some(xs.clone()) },
                series,
            };
            let stem = format!("{metric}_vs_{}", axis.path.replace('.', "_"));
            std::fs::write(out.join(format!("{stem}.svg")), chart.svg())?;
            chart.png(&out.join(format!("{stem}.png")))?;
        }
    }
    Ok(())
}
