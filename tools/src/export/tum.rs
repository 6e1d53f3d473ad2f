//! TUM RGB-D layout: `rgb/<t>.png`, `depth/<t>.png` (16-bit, 5000 per metre), `rgb.txt`,
//! `depth.txt` (`timestamp filename`), `groundtruth.txt` (`timestamp tx ty tz qx qy qz qw`, the
//! camera optical frame in the world, single spaces, seconds) and `groundtruth_body.txt` (the
//! robot body frame — x forward, y left, z up at the axle midpoint — in the world, the frame of
//! `twin run`'s `estimate.txt`, so that a TUM tool compares like with like). RGB and depth share
//! timestamps, so their association is exact.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result};
use nalgebra::{Isometry3, Vector3};

use super::{write_gray, ExportFrame, FormatWriter};
use crate::tum::read_tum;

/// Depth scale of TUM depth PNGs, units per metre.
pub const DEPTH_SCALE: f64 = 5000.0;

/// Writes the TUM layout.
pub struct TumWriter {
    dir: std::path::PathBuf,
    rgb: BufWriter<File>,
    depth: BufWriter<File>,
    gt: BufWriter<File>,
    gt_body: BufWriter<File>,
}

impl TumWriter {
    /// Creates the directories and index files.
    pub fn new(dir: &Path) -> Result<Self> {
        fs::create_dir_all(dir.join("rgb"))?;
        fs::create_dir_all(dir.join("depth"))?;
        let open = |n: &str| -> Result<BufWriter<File>> {
            Ok(BufWriter::new(
                File::create(dir.join(n)).with_context(|| format!("creating {n}"))?,
            ))
        };
        let mut rgb = open("rgb.txt")?;
        let mut depth = open("depth.txt")?;
        let mut gt = open("groundtruth.txt")?;
        writeln!(rgb, "# color images\n# timestamp filename")?;
        writeln!(depth, "# depth maps\n# timestamp filename")?;
        let mut gt_body = open("groundtruth_body.txt")?;
        writeln!(gt, "# ground truth trajectory (camera optical frame in the world)\n# timestamp tx ty tz qx qy qz qw")?;
        writeln!(gt_body, "# ground truth trajectory (robot body frame in the world)\n# timestamp tx ty tz qx qy qz qw")?;
        Ok(TumWriter {
            dir: dir.to_path_buf(),
            rgb,
            depth,
            gt,
            gt_body,
        })
    }
}

/// Formats a pose as `tx ty tz qx qy qz qw`.
pub fn pose_fields(p: &Isometry3<f64>) -> String {
    let t = p.translation.vector;
    let q = p.rotation;
    format!(
        "{:.9} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9}",
        t.x, t.y, t.z, q.i, q.j, q.k, q.w
    )
}

impl FormatWriter for TumWriter {
    fn frame(&mut self, f: &ExportFrame, img: &sim::render::RenderedFrame) -> Result<()> {
        let stamp = format!("{:.6}", f.t_s);
        let name = format!("{stamp}.png");
        write_gray(&self.dir.join("rgb").join(&name), img)?;
        sim::image_io::write_depth_png(
            &self.dir.join("depth").join(&name),
            img.width,
            img.height,
            &img.depth_m,
            DEPTH_SCALE,
        )?;
        writeln!(self.rgb, "{stamp} rgb/{name}")?;
        writeln!(self.depth, "{stamp} depth/{name}")?;
        writeln!(self.gt, "{stamp} {}", pose_fields(&f.w_t_c))?;
        let (x, y, theta) = f.body;
        let w_t_b = Isometry3::new(Vector3::new(x, y, 0.0), Vector3::z() * theta);
        writeln!(self.gt_body, "{stamp} {}", pose_fields(&w_t_b))?;
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        self.rgb.flush()?;
        self.depth.flush()?;
        self.gt.flush()?;
        self.gt_body.flush()?;
        Ok(())
    }
}

/// Reads a TUM trajectory file: (timestamp, pose) per line, comments skipped; the lines are
/// parsed by the project's one TUM reader, [`crate::tum::read_tum`] (8 finite numbers a line).
pub fn read_trajectory(path: &Path) -> Result<Vec<(f64, Isometry3<f64>)>> {
    let context = || format!("reading {}", path.display());
    let poses =
        read_tum(BufReader::new(File::open(path).with_context(context)?)).with_context(context)?;
    poses
        .iter()
        .map(|p| Ok((p.t_s, p.isometry().with_context(context)?)))
        .collect()
}

/// Reads `rgb.txt` / `depth.txt`: (timestamp, relative file name).
pub fn read_index(path: &Path) -> Result<Vec<(f64, String)>> {
    let text = fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (t, f) = l
                .split_once(' ')
                .with_context(|| format!("bad index line '{l}'"))?;
            Ok((
                t.parse::<f64>()
                    .with_context(|| format!("bad timestamp '{t}'"))?,
                f.to_string(),
            ))
        })
        .collect()
}
