//! KITTI odometry layout: `poses.txt` (12 numbers per line: the 3×4 row-major pose of camera 0 in
//! the frame of its first pose), `times.txt` (seconds), `calib.txt` (`P0: …` projection matrix of
//! the pinhole part; the lens distortion is in calibration.yaml) and `image_0/<6 digits>.png`.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use nalgebra::{Isometry3, Matrix3x4};
use slam::Calibration;

use super::{write_gray, ExportFrame, FormatWriter};

/// Writes the KITTI layout.
pub struct KittiWriter {
    img_dir: PathBuf,
    poses: BufWriter<File>,
    times: BufWriter<File>,
    first: Option<Isometry3<f64>>,
    count: u64,
}

impl KittiWriter {
    /// Creates the directories and files.
    pub fn new(dir: &Path, cal: &Calibration) -> Result<Self> {
        let img_dir = dir.join("image_0");
        fs::create_dir_all(&img_dir)?;
        let p0 = [
            cal.fx, 0.0, cal.cx, 0.0, 0.0, cal.fy, cal.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ];
        let line = |n: &str| {
            format!(
                "{n}: {}",
                p0.iter()
                    .map(|v| format!("{v:e}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )
        };
        fs::write(
            dir.join("calib.txt"),
            format!("{}\n{}\n", line("P0"), line("P1")),
        )?;
        let open = |n: &str| -> Result<BufWriter<File>> {
            Ok(BufWriter::new(
                File::create(dir.join(n)).with_context(|| format!("creating {n}"))?,
            ))
        };
        Ok(KittiWriter {
            img_dir,
            poses: open("poses.txt")?,
            times: open("times.txt")?,
            first: None,
            count: 0,
        })
    }
}

/// The 12 numbers of a KITTI pose line.
pub fn pose_line(p: &Isometry3<f64>) -> String {
    let m = p.to_homogeneous();
    (0..3)
        .flat_map(|r| (0..4).map(move |c| m[(r, c)]))
        .map(|v| format!("{v:e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

impl FormatWriter for KittiWriter {
    fn frame(&mut self, f: &ExportFrame, img: &sim::render::RenderedFrame) -> Result<()> {
        let first = *self.first.get_or_insert(f.w_t_c);
        let rel = first.inverse() * f.w_t_c;
        writeln!(self.poses, "{}", pose_line(&rel))?;
        writeln!(self.times, "{:e}", f.t_s)?;
        let name = format!("{:06}.png", self.count);
        write_gray(&self.img_dir.join(name), img)?;
        self.count += 1;
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        self.poses.flush()?;
        self.times.flush()?;
        Ok(())
    }
}

/// Reads `poses.txt` into 3×4 matrices.
pub fn read_poses(path: &Path) -> Result<Vec<Matrix3x4<f64>>> {
    let text = fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .map(str::parse)
                .collect::<Result<_, _>>()?;
            if v.len() != 12 {
                anyhow::bail!("poses.txt line with {} numbers", v.len());
            }
            Ok(Matrix3x4::from_row_slice(&v))
        })
        .collect()
}
