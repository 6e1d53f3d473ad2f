//! `twin export --format mcap`: the dataset as one `dataset.mcap`, in either profile.
//!
//! Frames: `world` (x forward, y left, z up), `base_link` (the body: x forward, y left, z up at the
//! axle midpoint on the floor) and `camera` (the optical frame: x right, y down, z forward). The
//! images are rendered with the lens distortion that the calibration messages carry.
//!
//! * `foxglove`: `/camera/image` (`foxglove.RawImage` mono8, or `foxglove.CompressedImage` JPEG
//!   when the scenario's sensor has `jpeg_quality`: the delivered frame encoded again at that
//!   quality), `/camera/calibration` (`foxglove.CameraCalibration`), `/tf`
//!   (`foxglove.FrameTransform` world → base_link and base_link → camera), `/truth/pose`
//!   (`foxglove.PoseInFrame`, base_link in world), `/truth/twist` (`vslam_twin.PlanarTwist`),
//!   `/wheels` (`vslam_twin.EncoderReading`, one per 0.1 s window) and `/world`
//!   (`foxglove.SceneUpdate`: the walls and boxes as cubes, at t = 0).
//! * `ros2`: the topics of [`super::ros2`].

use std::f64::consts::TAU;
use std::path::Path;

use anyhow::Result;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde_json::{json, Value};
use sim::spec::scenario::Scenario;
use slam::Calibration;

use super::{foxglove as fx, ros2, McapOut, Profile};
use crate::export::{ns, ExportFrame, FormatWriter};

/// The file name inside the export directory.
pub const FILE_NAME: &str = "dataset.mcap";

/// Writes `dataset.mcap`.
pub struct McapDatasetWriter {
    out: Option<McapOut>,
    profile: Profile,
    cal: Calibration,
    jpeg_quality: Option<u8>,
    ticks_per_rev: f64,
    scene: Option<Value>,
}

impl McapDatasetWriter {
    /// Creates the file and its channels.
    pub fn new(dir: &Path, s: &Scenario, cal: &Calibration, profile: Profile) -> Result<Self> {
        let path = dir.join(FILE_NAME);
        let jpeg_quality = s.camera.sensor.jpeg_quality.map(|q| q.clamp(1, 100) as u8);
        let out = match profile {
            Profile::Foxglove => {
                let mut o = McapOut::create(&path, "")?;
                let image = if jpeg_quality.is_some() {
                    "foxglove.CompressedImage"
                } else {
                    "foxglove.RawImage"
                };
                for (topic, schema) in [
                    ("/world", "foxglove.SceneUpdate"),
                    ("/camera/image", image),
                    ("/camera/calibration", "foxglove.CameraCalibration"),
                    ("/tf", "foxglove.FrameTransform"),
                    ("/truth/pose", "foxglove.PoseInFrame"),
                    ("/truth/twist", "vslam_twin.PlanarTwist"),
                    ("/wheels", "vslam_twin.EncoderReading"),
                ] {
                    o.json_channel(topic, schema)?;
                }
                o
            }
            Profile::Ros2 => {
                let mut o = McapOut::create(&path, "ros2")?;
                let schemas = ros2::schemas();
                for (topic, ty) in [
                    ("/camera/image_raw", ros2::IMAGE_TYPE),
                    ("/camera/camera_info", ros2::CAMERA_INFO_TYPE),
                    ("/tf", ros2::TF_TYPE),
                    ("/ground_truth/odom", ros2::ODOMETRY_TYPE),
                    ("/wheels/joint_states", ros2::JOINT_STATE_TYPE),
                ] {
                    let text = schemas
                        .iter()
                        .find(|(n, _)| *n == ty)
                        .map(|(_, t)| t.as_str())
                        .unwrap_or_default();
                    o.ros2_channel(topic, ty, text)?;
                }
                o
            }
        };
        Ok(McapDatasetWriter {
            out: Some(out),
            profile,
            cal: *cal,
            jpeg_quality,
            ticks_per_rev: f64::from(s.robot.ticks_per_rev),
            scene: Some(scene_update(s)),
        })
    }
}

/// The walls (one cube per segment, 2 cm thick) and boxes of a world as a `foxglove.SceneUpdate`.
pub fn scene_update(s: &Scenario) -> Value {
    let cube = |cx: f64, cy: f64, yaw: f64, sx: f64, sy: f64, h: f64| {
        let p = Isometry3::from_parts(
            Translation3::new(cx, cy, h / 2.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        );
        json!({"pose": fx::pose_value(&p), "size": {"x": sx, "y": sy, "z": h},
            "color": {"r": 0.6, "g": 0.6, "b": 0.6, "a": 1.0}})
    };
    let mut cubes = Vec::new();
    for w in &s.world.walls {
        let mut segs: Vec<_> = w.points.windows(2).map(|p| (p[0], p[1])).collect();
        if let (true, Some(&a), Some(&b)) = (
            w.closed && w.points.len() > 2,
            w.points.last(),
            w.points.first(),
        ) {
            segs.push((a, b));
        }
        for ((ax, ay), (bx, by)) in segs {
            let (dx, dy) = (bx - ax, by - ay);
            let yaw = dy.atan2(dx);
            cubes.push(cube(
                (ax + bx) / 2.0,
                (ay + by) / 2.0,
                yaw,
                dx.hypot(dy),
                0.02,
                w.height_m,
            ));
        }
    }
    for b in &s.world.boxes {
        let yaw = b.yaw_deg.to_radians();
        cubes.push(cube(
            b.center.0, b.center.1, yaw, b.size.0, b.size.1, b.height_m,
        ));
    }
    let empty: Vec<Value> = Vec::new();
    json!({"deletions": empty, "entities": [{
        "timestamp": fx::stamp(0), "frame_id": "world", "id": "world",
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": true, "metadata": empty,
        "arrows": empty, "cubes": cubes, "spheres": empty, "cylinders": empty, "lines": empty,
        "triangles": empty, "texts": empty, "models": empty}]})
}

impl FormatWriter for McapDatasetWriter {
    fn frame(&mut self, f: &ExportFrame, img: &sim::render::RenderedFrame) -> Result<()> {
        let Some(out) = self.out.as_mut() else {
            anyhow::bail!("MCAP writer already finished");
        };
        let t = ns(f.t_s);
        let (x, y, theta) = f.body;
        let w_t_b = Isometry3::new(Vector3::new(x, y, 0.0), Vector3::z() * theta);
        let b_t_c = w_t_b.inverse() * f.w_t_c;
        match self.profile {
            Profile::Foxglove => {
                if let Some(scene) = self.scene.take() {
                    out.write_json("/world", 0, &scene)?;
                }
                let image = match self.jpeg_quality {
                    Some(q) => {
                        let (w, h) = (img.width as usize, img.height as usize);
                        let jpeg = sim::sensor::jpeg::encode_gray(&img.gray, w, h, q)?;
                        fx::compressed_image_json(t, "camera", "jpeg", &jpeg)
                    }
                    None => fx::raw_image_json(t, "camera", img.width, img.height, &img.gray),
                };
                out.write("/camera/image", t, image.as_bytes())?;
                out.write_json(
                    "/camera/calibration",
                    t,
                    &fx::camera_calibration(t, "camera", &self.cal),
                )?;
                out.write_json(
                    "/tf",
                    t,
                    &fx::frame_transform(t, "world", "base_link", &w_t_b),
                )?;
                out.write_json(
                    "/tf",
                    t,
                    &fx::frame_transform(t, "base_link", "camera", &b_t_c),
                )?;
                out.write_json("/truth/pose", t, &fx::pose_in_frame(t, "world", &w_t_b))?;
                let twist = json!({"timestamp": fx::stamp(t), "frame_id": "base_link",
                    "v_mps": f.v_omega.0, "omega_radps": f.v_omega.1});
                out.write_json("/truth/twist", t, &twist)?;
                for e in &f.encoders {
                    let te = ns(e.t_s);
                    let v = json!({"timestamp": fx::stamp(te), "dt_s": e.dt_s,
                        "left_ticks": e.left_ticks, "right_ticks": e.right_ticks,
                        "left_rpm": e.left_rpm, "right_rpm": e.right_rpm});
                    out.write_json("/wheels", te, &v)?;
                }
            }
            Profile::Ros2 => {
                out.write(
                    "/camera/image_raw",
                    t,
                    &ros2::image(t, "camera", img.width, img.height, &img.gray),
                )?;
                out.write(
                    "/camera/camera_info",
                    t,
                    &ros2::camera_info(t, "camera", &self.cal),
                )?;
                let tf = ros2::tf_message(
                    t,
                    &[
                        ("world", "base_link", w_t_b),
                        ("base_link", "camera", b_t_c),
                    ],
                );
                out.write("/tf", t, &tf)?;
                let odom = ros2::odometry(t, "world", "base_link", &w_t_b, f.v_omega, &[0.0; 36]);
                out.write("/ground_truth/odom", t, &odom)?;
                for e in &f.encoders {
                    let te = ns(e.t_s);
                    let rad = |ticks: i64| ticks as f64 * TAU / self.ticks_per_rev;
                    let msg = ros2::joint_state(
                        te,
                        &["left_wheel", "right_wheel"],
                        &[rad(e.left_ticks), rad(e.right_ticks)],
                        &[e.left_rpm * TAU / 60.0, e.right_rpm * TAU / 60.0],
                    );
                    out.write("/wheels/joint_states", te, &msg)?;
                }
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        match self.out.take() {
            Some(out) => out.finish(),
            None => Ok(()),
        }
    }
}
