//! Calibration scenarios (`scenarios/calibration.ron`): the scenario's camera looking at a planar
//! checkerboard shown in several 3D poses, one rendered view per pose.
//!
//! Each view places the board relative to the camera: its centre at `distance_m` along the optical
//! axis shifted by `offset_m` (x right, y down in the camera), and tilted by `tilt_deg` = (about the
//! camera x axis, about the camera y axis, about the optical axis). The world holds only the board
//! (a `Quad` with a `Checker` texture) in front of a uniform background.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use sim::render::Renderer;
use sim::spec::camera::CameraSpec;
use sim::spec::texture::TextureSpec;
use sim::spec::world::{QuadSpec, WorldSpec};
use slam::calib::Pattern;
use slam::{Calibration, GrayImage};

/// The embedded default calibration scenario.
pub const DEFAULT_CALIBRATION: &str = include_str!("../../scenarios/calibration.ron");

/// One board pose relative to the camera.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardView {
    /// Distance of the board centre along the optical axis, metres.
    pub distance_m: f64,
    /// Offset of the board centre (x right, y down), metres.
    #[serde(default)]
    pub offset_m: (f64, f64),
    /// Tilts about the camera x, y and z axes, degrees.
    pub tilt_deg: (f64, f64, f64),
}

/// The checkerboard.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardSpec {
    /// Inner corners per row.
    pub cols: usize,
    /// Inner corners per column.
    pub rows: usize,
    /// Square size, metres.
    pub square_m: f64,
    /// White margin around the squares, metres.
    #[serde(default = "margin")]
    pub margin_m: f64,
}

fn margin() -> f64 {
    0.02
}

/// A calibration scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationScene {
    /// Name.
    pub name: String,
    /// Seed of the pixel noise.
    pub seed: u64,
    /// The true camera (its mount is ignored: views are given relative to the camera).
    pub camera: CameraSpec,
    /// The board.
    pub board: BoardSpec,
    /// The views.
    pub views: Vec<BoardView>,
    /// Background gray level.
    #[serde(default = "bg")]
    pub background: u8,
    #[serde(skip)]
    base_dir: PathBuf,
}

fn bg() -> u8 {
    128
}

impl CalibrationScene {
    /// Loads a file, or the embedded default.
    pub fn load(path: Option<&Path>) -> Result<Self> {
        let (text, name, base) = match path {
            Some(p) => (
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
                p.display().to_string(),
                p.parent().map(Path::to_path_buf).unwrap_or_default(),
            ),
            None => (
                DEFAULT_CALIBRATION.to_string(),
                "scenarios/calibration.ron (embedded)".into(),
                PathBuf::from("scenarios"),
            ),
        };
        let mut scene: CalibrationScene = ron::from_str(&text).map_err(|e| {
            anyhow::anyhow!(
                "{name}:{}:{}: {}",
                e.span.start.line,
                e.span.start.col,
                e.code
            )
        })?;
        if scene.views.is_empty()
            || scene.board.cols < 2
            || scene.board.rows < 2
            || !(scene.board.square_m > 0.0)
        {
            anyhow::bail!("{name}: a calibration scenario needs views and a board of at least 2×2 inner corners with a positive square size");
        }
        scene.base_dir = base;
        Ok(scene)
    }

    /// The board pattern.
    pub fn pattern(&self) -> Pattern {
        Pattern {
            cols: self.board.cols,
            rows: self.board.rows,
            square_m: self.board.square_m,
        }
    }

    /// The true camera.
    pub fn true_calibration(&self) -> Calibration {
        crate::bridge::calibration_of(&self.camera)
    }

    /// The board frame of a view in the camera's optical frame (c_T_b, maps board points to
    /// camera points): origin at the board centre, x along the columns (right), y along the
    /// rows (down), z away from the camera.
    pub fn board_in_camera(view: &BoardView) -> Isometry3<f64> {
        let r_cb = Rotation3::from_axis_angle(&Vector3::x_axis(), view.tilt_deg.0.to_radians())
            * Rotation3::from_axis_angle(&Vector3::y_axis(), view.tilt_deg.1.to_radians())
            * Rotation3::from_axis_angle(&Vector3::z_axis(), view.tilt_deg.2.to_radians());
        Isometry3::from_parts(
            Translation3::new(view.offset_m.0, view.offset_m.1, view.distance_m),
            UnitQuaternion::from_rotation_matrix(&r_cb),
        )
    }

    /// The inner corners in the board frame, row by row (row 0 at the top, −y), z = 0: the
    /// squares are centred on the board, so corner (i, j) is at ((i − (cols−1)/2)·s,
    /// (j − (rows−1)/2)·s).
    pub fn board_corners(&self) -> Vec<nalgebra::Point3<f64>> {
        let b = &self.board;
        let (hx, hy) = ((b.cols - 1) as f64 / 2.0, (b.rows - 1) as f64 / 2.0);
        (0..b.rows)
            .flat_map(|j| {
                (0..b.cols).map(move |i| {
                    nalgebra::Point3::new(
                        (i as f64 - hx) * b.square_m,
                        (j as f64 - hy) * b.square_m,
                        0.0,
                    )
                })
            })
            .collect()
    }

    /// The truth of the rendered views as JSON: the camera (K, distortion k1 k2 p1 p2 k3), the
    /// board corners in the board frame, and per view the file name `view{k:02}.png` and c_T_b
    /// (rotation matrix, translation in metres), so a client can `projectPoints` the corners.
    pub fn views_truth_json(&self) -> serde_json::Value {
        let c = self.true_calibration();
        let corners: Vec<[f64; 3]> = self
            .board_corners()
            .iter()
            .map(|p| [p.x, p.y, p.z])
            .collect();
        let views: Vec<serde_json::Value> = self
            .views
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let t = Self::board_in_camera(v);
                let r = t.rotation.to_rotation_matrix();
                let rows: Vec<[f64; 3]> =
                    (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect();
                let tr = t.translation.vector;
                serde_json::json!({
                    "file": format!("view{k:02}.png"),
                    "R_cam_board": rows,
                    "t_cam_board_m": [tr.x, tr.y, tr.z],
                })
            })
            .collect();
        serde_json::json!({
            "scene": self.name,
            "width": self.camera.width, "height": self.camera.height,
            "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy, "dist": c.dist,
            "pixel_noise_sigma": self.camera.pixel_noise_sigma,
            "supersample": self.camera.supersample,
            "cols": self.board.cols, "rows": self.board.rows, "square_m": self.board.square_m,
            "corners_board_m": corners,
            "views": views,
        })
    }
}

/// Renders every view: the camera sits 1 m above the world origin looking along world x (optical frame
/// x right = world −y, y down = world −z), and the board quad is placed in front of it.
pub fn render_views(scene: &CalibrationScene) -> Result<Vec<(String, GrayImage)>> {
    let r_wc = Rotation3::from_matrix_unchecked(slam::vo::extrinsics::r_body_optical());
    // One metre above the floor plane, which the renderer always draws at z = 0.
    let w_t_c = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 1.0),
        UnitQuaternion::from_rotation_matrix(&r_wc),
    );
    let b = &scene.board;
    let (w, h) = (
        (b.cols + 1) as f64 * b.square_m + 2.0 * b.margin_m,
        (b.rows + 1) as f64 * b.square_m + 2.0 * b.margin_m,
    );
    let mut out = Vec::new();
    for (k, v) in scene.views.iter().enumerate() {
        // Board frame in the camera: x right, y down, normal towards the camera (−z).
        let c_t_b = CalibrationScene::board_in_camera(v);
        let r_cb = c_t_b.rotation.to_rotation_matrix();
        // Quad frame: local x along the board columns, local y up (texture v down), normal local z.
        // In the camera: local x = board x, local y = −board y, local z = −board z (towards camera).
        let r_cq = r_cb
            * Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
                1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0,
            ));
        let r_wq = r_wc * r_cq;
        let centre_w = w_t_c * nalgebra::Point3::from(c_t_b.translation.vector);
        let (roll, pitch, yaw) = r_wq.euler_angles();
        let world = WorldSpec {
            walls: Vec::new(),
            boxes: Vec::new(),
            quads: vec![QuadSpec {
                center: (centre_w.x, centre_w.y, centre_w.z),
                rpy_deg: (roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()),
                size: (w, h),
                texture: TextureSpec::Checker {
                    square_m: b.square_m,
                    dark: 0,
                    light: 255,
                    margin_m: b.margin_m,
                },
            }],
            floor: None,
            ceiling: None,
            background: scene.background,
        };
        let renderer = Renderer::new(&world, &scene.camera, &scene.base_dir, scene.seed)
            .with_context(|| format!("renderer for view {k}"))?;
        let frame = renderer.render(&w_t_c, k as u64);
        out.push((format!("view {k}"), crate::bridge::gray(&frame)?));
    }
    Ok(out)
}
