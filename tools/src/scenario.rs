//! Scenario loading for the harness: a path, or the embedded thesis twin by default.

use std::path::{Path, PathBuf};

use anyhow::Result;
use sim::scenario::Scenario;

/// The thesis twin, embedded in the binary so that `twin run` works from any directory.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/thesis_square.ron");

/// Name under which the embedded scenario reports errors.
pub const DEFAULT_NAME: &str = "scenarios/thesis_square.ron (embedded)";

/// Loads `path`, or the embedded default when `None`.
pub fn load(path: Option<&Path>) -> Result<Scenario> {
    match path {
        Some(p) => Ok(Scenario::from_path(p)?),
        None => Ok(Scenario::from_str(
            DEFAULT_SCENARIO,
            DEFAULT_NAME,
            &PathBuf::from("scenarios"),
        )?),
    }
}

/// True when the scenario's `slam` section sets `key` explicitly.
pub fn slam_section_sets(s: &Scenario, key: &str) -> bool {
    match &s.slam {
        Some(ron::Value::Map(m)) => m
            .iter()
            .any(|(k, _)| matches!(k, ron::Value::String(name) if name == key)),
        _ => false,
    }
}

/// Wall polylines and box footprints as 2D segments in the world (for plots).
pub fn outline_segments(s: &Scenario) -> Vec<((f64, f64), (f64, f64))> {
    let mut out = Vec::new();
    for w in &s.world.walls {
        for pair in w.points.windows(2) {
            out.push((pair[0], pair[1]));
        }
        if w.closed && w.points.len() > 2 {
            if let (Some(&a), Some(&b)) = (w.points.last(), w.points.first()) {
                out.push((a, b));
            }
        }
    }
    for b in &s.world.boxes {
        let (c, sn) = b.yaw_deg.to_radians().sin_cos();
        let (hx, hy) = (b.size.0 / 2.0, b.size.1 / 2.0);
        let corner = |sx: f64, sy: f64| {
            (
                b.center.0 + sn * sx * hx - c * sy * hy,
                b.center.1 + c * sx * hx + sn * sy * hy,
            )
        };
        let k = [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ];
        for i in 0..4 {
            out.push((k[i], k[(i + 1) % 4]));
        }
    }
    out
}

/// A copy of a scenario text with its `motion: [ … ]` list replaced by `motion` (for quick tests
/// and previews on a shorter path).
pub fn replace_motion(text: &str, motion: &str) -> anyhow::Result<String> {
    let start = text
        .find("motion:")
        .ok_or_else(|| anyhow::anyhow!("no motion: section"))?;
    let open = text[start..]
        .find('[')
        .ok_or_else(|| anyhow::anyhow!("motion: is not a list"))?
        + start;
    let mut depth = 0i32;
    for (i, ch) in text[open..].char_indices() {
        match ch {
            '[' | '(' | '{' => depth += 1,
            ']' | ')' | '}' => {
                depth -= 1;
                if depth == 0 {
                    return Ok(format!(
                        "{}{motion}{}",
                        &text[..open],
                        &text[open + i + 1..]
                    ));
                }
            }
            _ => {}
        }
    }
    anyhow::bail!("unterminated motion list")
}
