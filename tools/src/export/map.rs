//! The SLAM's map as files: `map.csv` and `map.ply` (ASCII PLY, readable by MeshLab, CloudCompare
//! and Open3D).
//!
//! Points are in the map frame, the true start pose (x forward, y left, z up, metres), like
//! `estimate.txt`. Each point carries the keyframe that holds it, its depth σ along that
//! keyframe's ray, and its distance to the nearest true surface (`crate::metrics::map`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::{ensure, Context, Result};

use crate::runner::RunRecord;

/// Writes `map.csv` and `map.ply` into `dir` when the run has a map; returns whether it did.
pub fn write_map(dir: &Path, rec: &RunRecord) -> Result<bool> {
    if rec.map.is_empty() {
        return Ok(false);
    }
    let dist = crate::runner::report::map_world_distances(rec);
    ensure!(
        dist.len() == rec.map.len(),
        "map distances do not match the map"
    );
    let csv_path = dir.join("map.csv");
    let mut w = csv::Writer::from_path(&csv_path)
        .with_context(|| format!("creating {}", csv_path.display()))?;
    w.write_record([
        "x_m",
        "y_m",
        "z_m",
        "keyframe",
        "sigma_depth_m",
        "distance_to_surface_m",
    ])?;
    for (m, d) in rec.map.iter().zip(&dist) {
        w.write_record([
            format!("{:.6}", m.p_m.x),
            format!("{:.6}", m.p_m.y),
            format!("{:.6}", m.p_m.z),
            m.keyframe.to_string(),
            format!("{:.6}", m.sigma_depth_m),
            format!("{d:.6}"),
        ])?;
    }
    w.flush()?;
    let ply_path = dir.join("map.ply");
    let mut f = BufWriter::new(
        File::create(&ply_path).with_context(|| format!("creating {}", ply_path.display()))?,
    );
    writeln!(
        f,
        "ply\nformat ascii 1.0\ncomment vslam-twin map, map frame = true start pose, metres\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         property int keyframe\nproperty float sigma_depth\nproperty float distance\nend_header",
        rec.map.len()
    )?;
    for (m, d) in rec.map.iter().zip(&dist) {
        writeln!(
            f,
            "{:.6} {:.6} {:.6} {} {:.6} {d:.6}",
            m.p_m.x, m.p_m.y, m.p_m.z, m.keyframe, m.sigma_depth_m
        )?;
    }
    f.flush()?;
    Ok(true)
}
