//! The text fixture `twin match --save-matches FILE` writes: the cross-checked matches of two
//! images and the calibration they were normalized with, so that a bench and an outside tool
//! (OpenCV, `tools/scripts/opencv_same_data.py`) run on bit-identical inputs.
//!
//! Format (whitespace separated, `#` starts a comment line):
//! - `calibration fx fy cx cy k1 k2 p1 p2 k3` — once;
//! - `match x1 y1 x2 y2 xn1 yn1 xn2 yn2` — one per match: the detected (distorted) pixel
//!   coordinates in image 1 and 2, then their undistorted normalized coordinates
//!   (`Calibration::pixel_to_normalized`).
//!
//! Numbers are written in Rust's shortest round-trip form, so every reader parses the exact
//! `f64` that was written.

use std::fmt::Write;
use std::path::Path;

use nalgebra::Vector2;
use slam::Calibration;

/// The fixture text for the matches `p1[i] ↔ p2[i]` (pixels) under `cal`.
pub fn format(
    cal: &Calibration,
    p1: &[Vector2<f64>],
    p2: &[Vector2<f64>],
    image1: &Path,
    image2: &Path,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# cross-checked matches written by `twin match {} {} --save-matches FILE`",
        image1.display(),
        image2.display()
    );
    let _ = writeln!(
        s,
        "# {} matches; format: tools/src/cmd/match_fixture.rs",
        p1.len()
    );
    let d = cal.dist;
    let _ = writeln!(
        s,
        "calibration {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
        cal.fx, cal.fy, cal.cx, cal.cy, d[0], d[1], d[2], d[3], d[4]
    );
    for (a, b) in p1.iter().zip(p2) {
        let (na, nb) = (cal.pixel_to_normalized(*a), cal.pixel_to_normalized(*b));
        let _ = writeln!(
            s,
            "match {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
            a.x, a.y, b.x, b.y, na.x, na.y, nb.x, nb.y
        );
    }
    s
}
