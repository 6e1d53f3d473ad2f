//! Ground truth in the left rectified frame: the renderer's depth (z along the raw left optical
//! axis) warped through the rectification's remap table, `z / (r1_rectᵀ r)_z` for a rectified
//! pixel with ray `r = k_new⁻¹ (u, v, 1)`, and which pixels see a wall.

use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use sim::camera_model::CameraModel;
use sim::render::RenderedFrame;
use slam::stereo::RectifiedRig;

use super::rig::StereoFrame;

/// Minimum world height of a ground-truth point to count as a wall (not the floor), metres.
const WALL_MIN_Z_M: f64 = 0.02;
/// Relative depth jump between 4-neighbours that marks a discontinuity.
pub(crate) const EDGE_JUMP: f32 = 0.05;

/// Pixel of world point `p_w` in a simulated camera at pose `w_t_c` (distortion applied).
pub fn project_world(
    cam: &sim::spec::camera::CameraSpec,
    w_t_c: &Isometry3<f64>,
    p_w: &Point3<f64>,
) -> Option<Vector2<f64>> {
    let model = CameraModel::from_spec(cam).ok()?;
    model.project(&(w_t_c.inverse() * p_w).coords)
}

/// Ground truth resampled into the left rectified frame.
#[derive(Debug, Clone)]
pub struct RectifiedTruth {
    /// Rectified depth per pixel, metres (0 = no ground truth).
    pub depth_m: Vec<f32>,
    /// Whether the pixel sees a wall (world height above the floor) rather than the floor.
    pub wall: Vec<bool>,
}

fn sample_depth(frame: &RenderedFrame, x: f32, y: f32) -> f32 {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let (xn, yn) = (x.round(), y.round());
    if xn < 0.0 || yn < 0.0 || xn as usize >= w || yn as usize >= h {
        return 0.0;
    }
    let nearest = frame.depth_m[yn as usize * w + xn as usize];
    let (x0, y0) = (x.floor(), y.floor());
    if x0 < 0.0 || y0 < 0.0 || x0 as usize + 1 >= w || y0 as usize + 1 >= h {
        return nearest;
    }
    let (i, j) = (x0 as usize, y0 as usize);
    let q = [
        frame.depth_m[j * w + i],
        frame.depth_m[j * w + i + 1],
        frame.depth_m[(j + 1) * w + i],
        frame.depth_m[(j + 1) * w + i + 1],
    ];
    let (lo, hi) = q
        .iter()
        .fold((f32::MAX, 0f32), |(a, b), &v| (a.min(v), b.max(v)));
    if lo <= 0.0 || hi > lo * (1.0 + EDGE_JUMP) {
        return nearest; // a discontinuity: do not blend two surfaces
    }
    let (fx, fy) = (x - x0, y - y0);
    (q[0] * (1.0 - fx) + q[1] * fx) * (1.0 - fy) + (q[2] * (1.0 - fx) + q[3] * fx) * fy
}

/// Warps the left ground-truth depth into the rectified left frame (see the module docs).
pub fn rectified_truth(rect: &RectifiedRig, frame: &StereoFrame) -> RectifiedTruth {
    let (w, h) = (rect.width, rect.height);
    let (f, cx, cy) = (rect.k_new[(0, 0)], rect.k_new[(0, 2)], rect.k_new[(1, 2)]);
    let fy = rect.k_new[(1, 1)];
    let back = rect.r1_rect.inverse();
    let mut depth_m = vec![0f32; w * h];
    let mut wall = vec![false; w * h];
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            if !rect.map_left.valid[i] {
                continue;
            }
            let [x, y] = rect.map_left.src[i];
            let z_raw = sample_depth(&frame.left, x, y);
            if z_raw <= 0.0 {
                continue;
            }
            let ray_rect = Vector3::new((u as f64 - cx) / f, (v as f64 - cy) / fy, 1.0);
            let ray_raw = back * ray_rect;
            let p_raw = ray_raw * (z_raw as f64 / ray_raw.z);
            depth_m[i] = (z_raw as f64 / ray_raw.z) as f32;
            let p_w = frame.w_t_cl * Point3::from(p_raw);
            wall[i] = p_w.z > WALL_MIN_Z_M;
        }
    }
    RectifiedTruth { depth_m, wall }
}

/// The disparity range a frame needs: `ceil(f·b / Z_near) + 1` disparities for the nearest wall
/// depth `Z_near` (the 1st percentile of the true wall depths, so that a few stray pixels do not
/// decide), with that depth; `None` when the frame sees no wall.
pub fn disparities_needed(rect: &RectifiedRig, truth: &RectifiedTruth) -> Option<(i32, f64)> {
    let mut z: Vec<f32> = truth
        .depth_m
        .iter()
        .zip(&truth.wall)
        .filter(|(d, w)| **w && **d > 0.0)
        .map(|(d, _)| *d)
        .collect();
    if z.is_empty() {
        return None;
    }
    let k = z.len() / 100;
    let (_, near, _) = z.select_nth_unstable_by(k, f32::total_cmp);
    let near = f64::from(*near);
    let d = (rect.focal_px() * rect.baseline_m / near).ceil() + 1.0;
    Some((d.min(f64::from(i32::MAX)) as i32, near))
}
