//! The sparse stereo point of one VO feature (thesis §4.3.3 Eq 4.117, §4.3.1 Eq 4.71): the
//! undistorted normalized left point `n` maps to the rectified pixel `k_new · (r1_rect (n, 1))`
//! (rectified optical frame: x right, y down, z forward); its S×S SAD block is searched along the
//! same rectified row of the right image, right pixel `x − d`, d ∈ [1, max_disp), with the
//! texture, uniqueness, left–right and sub-pixel checks of [`crate::stereo::block_match`], and
//! `Z = f b / d` gives the point, returned in the raw left camera frame.

use nalgebra::{Vector2, Vector3};

use super::{StereoScale, StereoView};
use crate::image::GrayImage;
use crate::stereo::checks::second_best;
use crate::stereo::cost::Blocks;

impl StereoScale {
    /// Best integer disparity of block (x, y) of `a` searched in `b` at `x − sign·d`, with its
    /// cost, the costs at d ± 1 and whether it is unique; `None` if the range leaves the image.
    fn search(
        &self,
        a: &GrayImage,
        b: &GrayImage,
        x: usize,
        y: usize,
        sign: i64,
    ) -> Option<(i32, [u32; 3], bool)> {
        let r = self.cfg.block / 2;
        let w = a.width() as i64;
        let mut costs = Vec::with_capacity(self.cfg.max_disp as usize);
        for d in 0..self.cfg.max_disp as i64 {
            let xb = x as i64 - sign * d;
            if xb < r as i64 || xb + r as i64 >= w {
                break;
            }
            let blocks = Blocks {
                left: a.data(),
                right: b.data(),
                width: a.width(),
                l: (x, y),
                r: (xb as usize, y),
                radius: r,
            };
            // SAD, Eq 4.117.
            costs.push(blocks.cost::<false>());
        }
        if costs.len() < 4 {
            return None;
        }
        let (best, &c) = costs.iter().enumerate().min_by_key(|(_, &c)| c)?;
        if best == 0 || best + 1 >= costs.len() {
            return None;
        }
        let second = second_best(&costs, best);
        let floor = (self.cfg.block * self.cfg.block) as f64;
        let unique = second as f64 > (1.0 + self.cfg.uniqueness) * c as f64 + floor;
        Some((best as i32, [costs[best - 1], c, costs[best + 1]], unique))
    }

    /// The stereo point (raw left camera frame, metres) of the undistorted normalized left point
    /// `n`, or `None` when it cannot be matched reliably.
    pub fn point(&self, view: &StereoView, n: &Vector2<f64>) -> Option<Vector3<f64>> {
        let k = &self.rect.k_new;
        let (f, cx, cy) = (k[(0, 0)], k[(0, 2)], k[(1, 2)]);
        let ray = self.rect.r1_rect * Vector3::new(n.x, n.y, 1.0);
        if ray.z <= 1e-9 {
            return None;
        }
        let (u, v) = (f * ray.x / ray.z + cx, k[(1, 1)] * ray.y / ray.z + cy);
        let r = self.cfg.block / 2;
        let (w, h) = (view.left.width(), view.left.height());
        let (x, y) = (u.round(), v.round());
        if !(x >= r as f64
            && y >= r as f64
            && x + (r as f64) < w as f64
            && y + (r as f64) < h as f64)
        {
            return None;
        }
        let (x, y) = (x as usize, y as usize);
        // Texture: mean |L(x+1) − L(x−1)| over the block.
        let mut grad = 0u32;
        for yy in y - r..=y + r {
            let row = view.left.row(yy);
            for xx in x - r..=x + r {
                if xx > 0 && xx + 1 < w {
                    grad += row[xx + 1].abs_diff(row[xx - 1]) as u32;
                }
            }
        }
        if (grad as f64) < self.cfg.min_texture * (self.cfg.block * self.cfg.block) as f64 {
            return None;
        }
        let (d, [cm, c, cp], unique) = self.search(&view.left, &view.right, x, y, 1)?;
        if !unique {
            return None;
        }
        // Left–right check: the right block searched back into the left image.
        let (d_rl, _, _) = self.search(&view.right, &view.left, x - d as usize, y, -1)?;
        if (d_rl - d).abs() > 1 {
            return None;
        }
        let denom = cm as f64 - 2.0 * c as f64 + cp as f64;
        let off = if denom > 0.0 {
            (0.5 * (cm as f64 - cp as f64) / denom).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let disp = d as f64 + off;
        if disp <= 0.5 {
            return None;
        }
        let z = f * self.rect.baseline_m / disp;
        let p_rect = Vector3::new((u - cx) * z / f, (v - cy) * z / k[(1, 1)], z);
        Some(self.rect.rect_to_left(p_rect))
    }
}
