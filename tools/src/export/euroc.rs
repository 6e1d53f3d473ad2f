//! EuRoC / ASL layout: `mav0/cam0/data/<ns>.png`, `mav0/cam0/data.csv`, `mav0/cam0/sensor.yaml`
//! (intrinsics, radial-tangential distortion, T_BS, rate, resolution),
//! `mav0/state_groundtruth_estimate0/data.csv` (body in the world) and the wheel encoders as
//! `mav0/wheels0/data.csv` with their own `sensor.yaml` (ticks per turn, wheel radius, track, σ).

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use nalgebra::{UnitQuaternion, Vector3};
use sim::camera_model::camera_pose_in_world;
use sim::spec::scenario::Scenario;

use super::{ns, write_gray, ExportFrame, FormatWriter};

/// Writes the EuRoC layout.
pub struct EurocWriter {
    cam_dir: PathBuf,
    cam_csv: BufWriter<File>,
    gt_csv: BufWriter<File>,
    wheels_csv: BufWriter<File>,
}

fn yaml_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl EurocWriter {
    /// Creates the directories, sensor files and index files.
    pub fn new(dir: &Path, s: &Scenario) -> Result<Self> {
        let mav = dir.join("mav0");
        let cam_dir = mav.join("cam0");
        fs::create_dir_all(cam_dir.join("data"))?;
        fs::create_dir_all(mav.join("state_groundtruth_estimate0"))?;
        fs::create_dir_all(mav.join("wheels0"))?;
        let c = &s.camera;
        let b_t_c = camera_pose_in_world(0.0, 0.0, 0.0, &c.mount).to_homogeneous();
        let t_bs: Vec<f64> = (0..4)
            .flat_map(|r| (0..4).map(move |col| b_t_c[(r, col)]))
            .collect();
        fs::write(
            cam_dir.join("sensor.yaml"),
            format!(
                "# General sensor definitions.\nsensor_type: camera\ncomment: vslam-twin simulated webcam\n\n\
                 # Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n  data: [{}]\n\n\
                 # Camera specific definitions.\nrate_hz: {}\nresolution: [{}, {}]\ncamera_model: pinhole\n\
                 intrinsics: [{}] #fu, fv, cu, cv\ndistortion_model: radial-tangential\n\
                 distortion_coefficients: [{}] #k1, k2, p1, p2 (k3 = {:?})\n",
                yaml_list(&t_bs),
                c.rate_hz,
                c.width,
                c.height,
                yaml_list(&[c.fx, c.fy, c.cx, c.cy]),
                yaml_list(&[c.k1, c.k2, c.p1, c.p2]),
                c.k3
            ),
        )?;
        fs::write(
            mav.join("wheels0").join("sensor.yaml"),
            format!(
                "# Wheel encoders of the differential-drive robot.\nsensor_type: wheel_encoders\n\
                 ticks_per_turn: 1788\nwheel_radius_m: {:?}\ntrack_m: {:?}\nwindow_s: 0.1\n\
                 rpm_noise_sigma: {:?}\ncomment: measured RPM per window = ticks in window * 60 / (1788 * dt) + N(0, sigma^2)\n",
                s.robot.wheel_diameter_m / 2.0,
                s.robot.track_m,
                s.noise.encoder_sigma_rpm
            ),
        )?;
        fs::write(
            mav.join("state_groundtruth_estimate0").join("sensor.yaml"),
            "sensor_type: visual-inertial\ncomment: simulation ground truth of the body frame in the world\n",
        )?;
        let open = |p: PathBuf| -> Result<BufWriter<File>> {
            Ok(BufWriter::new(
                File::create(&p).with_context(|| format!("creating {}", p.display()))?,
            ))
        };
        let mut cam_csv = open(cam_dir.join("data.csv"))?;
        let mut gt_csv = open(mav.join("state_groundtruth_estimate0").join("data.csv"))?;
        let mut wheels_csv = open(mav.join("wheels0").join("data.csv"))?;
        writeln!(cam_csv, "#timestamp [ns],filename")?;
        writeln!(
            gt_csv,
            "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], \
             v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], \
             b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]"
        )?;
        writeln!(
            wheels_csv,
            "#timestamp [ns],dt [s],left_ticks,right_ticks,left_rpm,right_rpm"
        )?;
        Ok(EurocWriter {
            cam_dir,
            cam_csv,
            gt_csv,
            wheels_csv,
        })
    }
}

impl FormatWriter for EurocWriter {
    fn frame(&mut self, f: &ExportFrame, img: &sim::render::RenderedFrame) -> Result<()> {
        let t = ns(f.t_s);
        let name = format!("{t}.png");
        write_gray(&self.cam_dir.join("data").join(&name), img)?;
        writeln!(self.cam_csv, "{t},{name}")?;
        let (x, y, th) = f.body;
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), th);
        let (v, _w) = f.v_omega;
        writeln!(
            self.gt_csv,
            "{t},{x:.9},{y:.9},0.000000000,{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},0.000000000,0,0,0,0,0,0",
            q.w,
            q.i,
            q.j,
            q.k,
            v * th.cos(),
            v * th.sin()
        )?;
        for e in &f.encoders {
            writeln!(
                self.wheels_csv,
                "{},{:.6},{},{},{:.6},{:.6}",
                ns(e.t_s),
                e.dt_s,
                e.left_ticks,
                e.right_ticks,
                e.left_rpm,
                e.right_rpm
            )?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        self.cam_csv.flush()?;
        self.gt_csv.flush()?;
        self.wheels_csv.flush()?;
        Ok(())
    }
}

/// Reads `state_groundtruth_estimate0/data.csv`: (ns, x, y, z, qw, qx, qy, qz).
pub fn read_groundtruth(path: &Path) -> Result<Vec<(u64, [f64; 7])>> {
    let text = fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() < 8 {
                anyhow::bail!("bad ground-truth line '{l}'");
            }
            let t: u64 = f[0].trim().parse()?;
            let mut v = [0.0; 7];
            for (k, x) in v.iter_mut().enumerate() {
                *x = f[k + 1].trim().parse()?;
            }
            Ok((t, v))
        })
        .collect()
}
