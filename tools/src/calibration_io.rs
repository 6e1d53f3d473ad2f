//! Camera calibration files in OpenCV FileStorage YAML form (what `cv2.FileStorage` reads):
//! `image_width`, `image_height`, `camera_matrix` (3×3 `!!opencv-matrix`),
//! `distortion_coefficients` (1×5: k1 k2 p1 p2 k3) and, when known, `rms`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use slam::Calibration;

/// Renders a calibration as OpenCV FileStorage YAML.
pub fn to_opencv_yaml(cal: &Calibration, rms: Option<f64>) -> String {
    let mut s = String::from("%YAML:1.0\n---\n");
    let _ = writeln!(s, "image_width: {}", cal.width);
    let _ = writeln!(s, "image_height: {}", cal.height);
    let k = [cal.fx, 0.0, cal.cx, 0.0, cal.fy, cal.cy, 0.0, 0.0, 1.0];
    let _ = writeln!(
        s,
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]",
        join(&k)
    );
    let _ = writeln!(
        s,
        "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ {} ]",
        join(&cal.dist)
    );
    if let Some(r) = rms {
        let _ = writeln!(s, "rms: {}", fmt_num(r));
    }
    s
}

fn fmt_num(v: f64) -> String {
    // Shortest representation that round-trips exactly.
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.")
    }
}

fn join(v: &[f64]) -> String {
    v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ")
}

/// Writes a calibration YAML file.
pub fn write_calibration(path: &Path, cal: &Calibration, rms: Option<f64>) -> Result<()> {
    std::fs::write(path, to_opencv_yaml(cal, rms))
        .with_context(|| format!("writing {}", path.display()))
}

/// Reads a calibration YAML file (OpenCV FileStorage layout as written by [`to_opencv_yaml`] or OpenCV).
pub fn read_calibration(path: &Path) -> Result<Calibration> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse_opencv_yaml(&text).with_context(|| format!("parsing {}", path.display()))
}

/// Parses the FileStorage YAML subset used for camera calibrations.
pub fn parse_opencv_yaml(text: &str) -> Result<Calibration> {
    let scalar = |key: &str| -> Result<f64> {
        for line in text.lines() {
            if let Some(rest) = line.trim_start().strip_prefix(key) {
                if let Some(v) = rest.trim_start().strip_prefix(':') {
                    return v
                        .trim()
                        .parse::<f64>()
                        .with_context(|| format!("bad value for {key}"));
                }
            }
        }
        bail!("missing field {key}")
    };
    let matrix = |key: &str| -> Result<Vec<f64>> {
        let start = text
            .find(&format!("{key}:"))
            .with_context(|| format!("missing field {key}"))?;
        let rest = &text[start..];
        let open = rest
            .find('[')
            .with_context(|| format!("{key}: missing data ["))?;
        let close = rest[open..]
            .find(']')
            .with_context(|| format!("{key}: missing ]"))?
            + open;
        rest[open + 1..close]
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| {
                t.parse::<f64>()
                    .with_context(|| format!("{key}: bad number {t}"))
            })
            .collect()
    };
    let width = scalar("image_width")?;
    let height = scalar("image_height")?;
    let k = matrix("camera_matrix")?;
    if k.len() != 9 {
        bail!("camera_matrix needs 9 numbers, found {}", k.len());
    }
    let d = matrix("distortion_coefficients")?;
    if d.len() < 4 || d.len() > 5 {
        bail!(
            "distortion_coefficients needs 4 or 5 numbers (k1 k2 p1 p2 [k3]), found {}",
            d.len()
        );
    }
    if width < 1.0 || height < 1.0 || width.fract() != 0.0 || height.fract() != 0.0 {
        bail!("image size must be positive integers, got {width}x{height}");
    }
    let cal = Calibration {
        width: width as usize,
        height: height as usize,
        fx: k[0],
        fy: k[4],
        cx: k[2],
        cy: k[5],
        dist: [d[0], d[1], d[2], d[3], d.get(4).copied().unwrap_or(0.0)],
    };
    cal.validate()?;
    Ok(cal)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_round_trip_is_exact() {
        let cal = Calibration {
            dist: [0.016, 0.4792, 1e-4, -2.5e-4, 0.01],
            ..Calibration::thesis()
        };
        let back = parse_opencv_yaml(&to_opencv_yaml(&cal, Some(0.0312))).unwrap();
        assert_eq!(back, cal);
    }

    #[test]
    fn missing_fields_are_named() {
        let err = parse_opencv_yaml("%YAML:1.0\nimage_width: 640\n").unwrap_err();
        assert!(format!("{err:#}").contains("image_height"));
    }
}
