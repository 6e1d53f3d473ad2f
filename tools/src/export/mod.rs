//! Synthetic dataset export: `twin export [SCENARIO] --format tum|euroc|kitti|mcap --out DIR`.
//!
//! Everything is written into a temporary sibling directory and renamed onto `DIR` only when
//! complete, so an interrupted export leaves nothing at the target path. Always included:
//! `calibration.yaml` (OpenCV FileStorage), the scenario file itself, and `README.txt` (frames,
//! units, conventions, seed).
//!
//! Conventions: world x forward, y left, z up (metres); camera optical frame x right, y down,
//! z forward; timestamps in seconds (TUM, KITTI) or integer nanoseconds (EuRoC).

/// EuRoC / ASL layout.
pub mod euroc;
/// KITTI odometry layout.
pub mod kitti;
/// The SLAM's map as files.
pub mod map;
/// MCAP output through the `mcap` crate (uncompressed chunks, with the summary and indexes).
pub mod mcap;
/// TUM RGB-D layout.
pub mod tum;

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use nalgebra::Isometry3;

use crate::source::Twin;

/// One exported frame, in memory until written.
pub struct ExportFrame {
    /// Frame index.
    pub index: u64,
    /// Timestamp, seconds.
    pub t_s: f64,
    /// Camera optical frame in the world.
    pub w_t_c: Isometry3<f64>,
    /// Body pose (x, y, θ) in the world.
    pub body: (f64, f64, f64),
    /// Body velocity, m/s, and turn rate, rad/s.
    pub v_omega: (f64, f64),
    /// Encoder windows completed since the previous frame.
    pub encoders: Vec<sim::simulation::EncoderReading>,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// TUM RGB-D layout.
    Tum,
    /// EuRoC / ASL layout.
    Euroc,
    /// KITTI odometry layout.
    Kitti,
    /// One MCAP file, `dataset.mcap`, in the profile chosen by `--profile` ([`mcap::dataset`]).
    Mcap,
}

/// Timestamp in integer nanoseconds (EuRoC file names).
pub fn ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

/// Writes a rendered frame's gray image as an 8-bit PNG at `path` (every format's camera images).
pub(crate) fn write_gray(path: &Path, img: &sim::render::RenderedFrame) -> Result<()> {
    sim::image_io::write_gray_png(path, img.width, img.height, &img.gray)?;
    Ok(())
}

/// A temporary directory next to `target`, renamed onto it by [`Staging::commit`].
pub struct Staging {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Staging {
    /// Creates the staging directory; fails if `target` already exists.
    pub fn new(target: &Path) -> Result<Self> {
        if target.exists() {
            bail!(
                "{} already exists; remove it or choose another --out",
                target.display()
            );
        }
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
        let name = target
            .file_name()
            .context("--out needs a directory name")?
            .to_string_lossy()
            .to_string();
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            fs::remove_dir_all(&tmp).ok();
        }
        fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        Ok(Staging {
            tmp,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// The directory to write into.
    pub fn dir(&self) -> &Path {
        &self.tmp
    }

    /// Atomically moves the finished export onto the target path.
    pub fn commit(mut self) -> Result<()> {
        fs::rename(&self.tmp, &self.target).with_context(|| {
            format!(
                "renaming {} to {}",
                self.tmp.display(),
                self.target.display()
            )
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Exports a scenario in the given formats into `out` (one subdirectory per format when several);
/// MCAP in the Foxglove profile.
/// Called after every frame is written, with the number of frames written so far and the staging
/// directory; an error aborts the export (which then leaves nothing at the target). A failure
/// point for fault tests: it lets a test stop an export midway at a chosen frame, deterministically.
pub type FrameHook<'a> = &'a mut dyn FnMut(u64, &Path) -> Result<()>;

/// How an export runs.
pub struct ExportOptions<'a> {
    /// Override the scenario seed.
    pub seed: Option<u64>,
    /// Show a spinner.
    pub progress: bool,
    /// Most robot time the scenario may simulate, seconds.
    pub max_sim_seconds: f64,
    /// Called after each frame ([`FrameHook`]).
    pub after_frame: Option<FrameHook<'a>>,
    /// MCAP profile (with `Format::Mcap`).
    pub profile: mcap::Profile,
}

impl Default for ExportOptions<'_> {
    fn default() -> Self {
        ExportOptions {
            seed: None,
            progress: false,
            max_sim_seconds: sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS,
            after_frame: None,
            profile: mcap::Profile::Foxglove,
        }
    }
}

/// Exports a scenario in the given formats into `out` (one subdirectory per format when several).
pub fn export(
    scenario_path: Option<&Path>,
    formats: &[Format],
    out: &Path,
    seed: Option<u64>,
    progress: bool,
) -> Result<()> {
    export_with(
        scenario_path,
        formats,
        out,
        ExportOptions {
            seed,
            progress,
            ..ExportOptions::default()
        },
    )
}

/// [`export`] with every option.
pub fn export_with(
    scenario_path: Option<&Path>,
    formats: &[Format],
    out: &Path,
    mut opts: ExportOptions<'_>,
) -> Result<()> {
    let (seed, progress, profile) = (opts.seed, opts.progress, opts.profile);
    if formats.is_empty() {
        bail!("no --format given (tum, euroc, kitti, mcap)");
    }
    let mut scenario = crate::scenario::load_with(scenario_path, opts.max_sim_seconds)?;
    if let Some(s) = seed {
        scenario.seed = s;
    }
    let scenario_text = match scenario_path {
        Some(p) => fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
        None => crate::scenario::DEFAULT_SCENARIO.to_string(),
    };
    let stage = Staging::new(out)?;
    let dir_of = |f: Format| -> PathBuf {
        if formats.len() == 1 {
            stage.dir().to_path_buf()
        } else {
            stage.dir().join(format!("{f:?}").to_lowercase())
        }
    };
    let cal = crate::bridge::true_calibration(&scenario);
    let mut writers: Vec<Box<dyn FormatWriter>> = Vec::new();
    for &f in formats {
        let d = dir_of(f);
        fs::create_dir_all(&d)?;
        crate::calibration_io::write_calibration(&d.join("calibration.yaml"), &cal, None)?;
        fs::write(d.join("scenario.ron"), &scenario_text)?;
        fs::write(d.join("README.txt"), readme(&scenario, f))?;
        writers.push(match f {
            Format::Tum => Box::new(tum::TumWriter::new(&d)?),
            Format::Euroc => Box::new(euroc::EurocWriter::new(&d, &scenario)?),
            Format::Kitti => Box::new(kitti::KittiWriter::new(&d, &cal)?),
            Format::Mcap => Box::new(mcap::dataset::McapDatasetWriter::new(
                &d, &scenario, &cal, profile,
            )?),
        });
    }
    let mut twin = Twin::new(scenario, true)?;
    let mut written = 0u64;
    let bar = if progress {
        Some(crate::progress::spinner("exporting"))
    } else {
        None
    };
    while let Some(f) = twin.next_frame()? {
        let img = f.image.as_ref().context("renderer missing")?;
        let t = &f.tick.truth;
        let frame = ExportFrame {
            index: f.tick.index,
            t_s: f.tick.t_s,
            w_t_c: f.w_t_c,
            body: (t.x_m, t.y_m, t.theta_rad),
            v_omega: (t.v_mps, t.omega_radps),
            encoders: f.tick.encoders.clone(),
        };
        for w in writers.iter_mut() {
            w.frame(&frame, img)?;
        }
        written += 1;
        if let Some(hook) = opts.after_frame.as_mut() {
            hook(written, stage.dir())?;
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    for w in writers.iter_mut() {
        w.finish()?;
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    stage.commit()
}

/// One output format.
pub trait FormatWriter {
    /// Writes one frame.
    fn frame(&mut self, f: &ExportFrame, img: &sim::render::RenderedFrame) -> Result<()>;
    /// Flushes the index files.
    fn finish(&mut self) -> Result<()>;
}

fn readme(s: &sim::spec::scenario::Scenario, f: Format) -> String {
    let c = &s.camera;
    format!(
        "vslam-twin synthetic dataset ({f:?} layout)\n\
         scenario: {}\nseed: {}\ncamera: {}x{} at {} Hz, fx {} fy {} cx {} cy {}, distortion (k1 k2 p1 p2 k3) {} {} {} {} {}\n\
         images: 8-bit grayscale PNG, rendered WITH the lens distortion above (calibration.yaml holds it)\n\
         units: metres, radians; timestamps in seconds from the start of the run (EuRoC: integer nanoseconds)\n\
         frames: world x forward, y left, z up; camera optical frame x right, y down, z forward;\n\
         body frame x forward, y left, z up at the axle midpoint on the floor\n\
         ground truth: TUM groundtruth.txt = camera optical frame in the world (tx ty tz qx qy qz qw),\n\
         TUM groundtruth_body.txt = body frame in the world (the frame of `twin run`'s estimate.txt);\n\
         EuRoC state_groundtruth_estimate0 = body in the world; KITTI poses.txt = camera in the first camera frame\n\
         depth (TUM): 16-bit PNG, 5000 units per metre along the optical axis, 0 = no surface\n\
         encoders: 1788 ticks per wheel turn, measured RPM per 0.1 s window with Gaussian noise sigma {} RPM\n",
        s.name, s.seed, c.width, c.height, c.rate_hz, c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3, s.noise.encoder_sigma_rpm
    )
}
