//! Motion blur by reprojection: the exposure integral of [`crate::capture`] evaluated from one
//! sharp reference render instead of K full renders.
//!
//! [`crate::capture::integrate`] renders K sub-exposures (K ≈ 25–35 for the thesis robot's 48°/s
//! turn at 33 ms), so a blurred frame costs K sharp frames. Here a single reference frame is
//! rendered at the frame's mid-exposure pose `w_T_ref` with the same lens and a margin of
//! [`MARGIN_PX`] pixels on every side (principal point shifted by the margin), with its depth
//! map. Row j's sub-exposure k sees, through output pixel (i, j) with normalized ray r = (x, y, 1)
//! (optical frame: x right, y down, z forward), the world point X = w_T_c(t) · (s·r) at the
//! unknown depth s. In the reference camera,
//!
//!   X_ref = R·(s·r) + T,   (R, T) = w_T_ref⁻¹ · w_T_c(t),
//!
//! and s is fixed by the reference depth map: the ray at infinity, q = R·r, is projected and
//! the depth d read there (nearest pixel), s = (d − T_z)/q_z. A ray that hits nothing is taken at
//! infinity (pure rotation). Along a row, R·r and the parallax are reprojected exactly at every
//! 8th pixel and interpolated linearly in between ([`lens`]).
//!
//! Each pixel's path over its row's exposure [t_j, t_j + e] is the polyline through its
//! reprojections at the start, middle and end, each half traversed at constant speed in half the
//! time. The mean radiance along a segment is the exact line integral of the bilinear reference
//! image, from running integrals along rows (or columns, for mostly vertical motion) taken in
//! pieces that each span ≤ ½ px of the other axis ([`integrals`]):
//!
//!   L_j(i) = ½·mean(ref, p_start → p_mid) + ½·mean(ref, p_mid → p_end).
//!
//! What it leaves out, against the exact integral: parallax seen from the row's pose that the
//! reference does not show (disocclusions at depth edges), the path's curvature within each half,
//! and the reference's own u8 quantisation and bilinear smoothing. `sim/tests/reproject.rs`
//! measures it against the exact integral of a 48°/s turn: 0.22 grey levels mean, 1.9 at the
//! 99th percentile. When a path leaves the reference's margin, [`Reprojector::integrate`]
//! returns `None` and the caller renders exactly. The AVX2 row and the generic one give the same
//! bits.

mod integrals;
mod lens;
mod row;

use nalgebra::Isometry3;
use rayon::prelude::*;

use crate::camera_model::CameraModel;
use crate::capture::{CaptureTruth, Exposure, RadianceFrame};
use crate::render::{RenderError, Renderer};
use crate::spec::camera::CameraSpec;
use crate::spec::world::WorldSpec;
use integrals::Integrals;
use lens::{relative, Lens, Relative};
use row::Reference;

/// Reference margin on each side, pixels: the thesis camera's image moves ≈ 30 px between
/// mid-exposure and the extreme rows of a 48°/s turn with a 30.5 ms readout and a 33 ms exposure
/// (816 px · 0.84 rad/s · 31.9 ms, × 1.15 lens magnification at the edges).
pub const MARGIN_PX: u32 = 40;

/// A wider twin of the output camera and the normalized rays of the output pixels.
pub struct Reprojector {
    reference: Renderer,
    output: CameraModel,
    /// (x, y) with ray (x, y, 1) through each output pixel centre; NaN where undefined.
    rays: Vec<[f32; 2]>,
}

impl Reprojector {
    /// Builds the wider reference renderer (output camera grown by [`MARGIN_PX`] on each side,
    /// supersampling, noise and vignetting as the output camera's) and the output rays.
    pub fn new(
        world: &WorldSpec,
        camera: &CameraSpec,
        base_dir: &std::path::Path,
        seed: u64,
    ) -> Result<Self, RenderError> {
        let mut wide = camera.clone();
        wide.width = camera.width + 2 * MARGIN_PX;
        wide.height = camera.height + 2 * MARGIN_PX;
        wide.cx = camera.cx + f64::from(MARGIN_PX);
        wide.cy = camera.cy + f64::from(MARGIN_PX);
        let reference = Renderer::new(world, &wide, base_dir, seed)?;
        let output = CameraModel::from_spec(camera)?;
        let (w, h) = (output.width as usize, output.height as usize);
        let rays = (0..w * h)
            .map(|n| {
                let (u, v) = ((n % w) as f64, (n / w) as f64);
                let (xd, yd) = output.pixel_to_distorted(u, v);
                match output.undistort_normalized(xd, yd) {
                    Some((x, y)) => [x as f32, y as f32],
                    None => [f32::NAN; 2],
                }
            })
            .collect();
        Ok(Reprojector {
            reference,
            output,
            rays,
        })
    }

    fn lens(&self) -> Lens {
        let m = self.reference.camera();
        Lens {
            fx: m.fx as f32,
            fy: m.fy as f32,
            cx: m.cx as f32,
            cy: m.cy as f32,
            d: m.dist.map(|d| d as f32),
            width: m.width as usize,
            height: m.height as usize,
        }
    }

    /// Whether every path of the frame stays inside the reference: the rays of the image border
    /// (every 8th pixel) at infinity and at 0.5 m, at the first and last sub-exposure instants of
    /// their rows, must land at least one pixel inside it.
    fn fits(&self, lens: &Lens, rel: &dyn Fn(usize, usize) -> Relative) -> bool {
        let (w, h) = (self.output.width as usize, self.output.height as usize);
        let border = (0..w)
            .step_by(8)
            .chain([w - 1])
            .flat_map(|i| [(i, 0), (i, h - 1)])
            .chain(
                (0..h)
                    .step_by(8)
                    .chain([h - 1])
                    .flat_map(|j| [(0, j), (w - 1, j)]),
            );
        for (i, j) in border {
            let ray = self.rays[j * w + i];
            if ray[0].is_nan() {
                continue;
            }
            for end in [0, 2] {
                let a = rel(j, end);
                for s in [0.0f32, 0.5] {
                    let q = |c: usize| a.r[c][0] * ray[0] + a.r[c][1] * ray[1] + a.r[c][2];
                    let p = if s == 0.0 {
                        [q(0), q(1), q(2)]
                    } else {
                        [s * q(0) + a.t[0], s * q(1) + a.t[1], s * q(2) + a.t[2]]
                    };
                    match lens.project(p) {
                        Some((u, v)) if u >= 1.0 && v >= 1.0 => {
                            if u > (lens.width - 2) as f32 || v > (lens.height - 2) as f32 {
                                return false;
                            }
                        }
                        _ => return false,
                    }
                }
            }
        }
        true
    }

    /// The frame exposed as `exp` from one reference render at mid-exposure (`k`, the
    /// sub-exposure count the exact integral would use, is reported in the truth); `None` when a
    /// path leaves the reference (render exactly then).
    pub fn integrate(
        &self,
        pose_at: &(dyn Fn(f64) -> Isometry3<f64> + Sync),
        exp: &Exposure,
        frame_index: u64,
        k: usize,
    ) -> Option<(RadianceFrame, CaptureTruth)> {
        self.integrate_with(pose_at, exp, frame_index, k, true)
    }

    fn integrate_with(
        &self,
        pose_at: &(dyn Fn(f64) -> Isometry3<f64> + Sync),
        exp: &Exposure,
        frame_index: u64,
        k: usize,
        simd: bool,
    ) -> Option<(RadianceFrame, CaptureTruth)> {
        let h = exp.height.max(1);
        let w_t_ref = pose_at(exp.mid_s());
        let inv = w_t_ref.inverse();
        // Instant `end` (0 start, 1 middle, 2 end) of row j's exposure.
        let rel = |j: usize, end: usize| {
            let t = exp.row_start_s(j) + 0.5 * end as f64 * exp.exposure_s;
            relative(&inv, &pose_at(t))
        };
        let lens = self.lens();
        if self.output.height as usize != h || !self.fits(&lens, &rel) {
            return None;
        }
        let reference = self.reference.render(&w_t_ref, frame_index);
        let sums = Integrals::new(&reference.gray, lens.width, lens.height);
        let w = self.output.width as usize;
        let mut radiance = vec![0f32; w * h];
        let mut depth_m = vec![0f32; w * h];
        let background = f32::from(self.reference.scene().background);
        radiance
            .par_chunks_mut(w)
            .zip(depth_m.par_chunks_mut(w))
            .enumerate()
            .for_each(|(j, (out, dep))| {
                let a = [rel(j, 0), rel(j, 1), rel(j, 2)];
                let rays = &self.rays[j * w..(j + 1) * w];
                let frame = Reference {
                    lens: &lens,
                    depth: &reference.depth_m,
                    sums: &sums,
                    background,
                    simd,
                };
                frame.row(&a, rays, out, dep);
            });
        let truth = CaptureTruth {
            first_row_s: exp.start_s,
            mid_s: exp.mid_s(),
            w_t_c_first_row: pose_at(exp.start_s),
            w_t_c_mid: w_t_ref,
            sub_exposures: k.max(1),
        };
        let frame = RadianceFrame {
            width: self.output.width,
            height: self.output.height,
            radiance,
            depth_m,
        };
        Some((frame, truth))
    }

    /// The wider reference renderer.
    pub fn reference(&self) -> &Renderer {
        &self.reference
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera_model::camera_pose_in_world;

    /// The AVX2 row and the generic row give the same bits (one f32 expression per value, in
    /// the same order, no FMA), so a frame does not depend on the CPU it was made on.
    #[test]
    fn simd_and_generic_rows_are_bit_identical() {
        let world: WorldSpec = ron::from_str(
            "(walls: [(points: [(-2, -2), (3, -2), (3, 2.5), (-2, 2.5)], closed: true,
               height_m: 1.0, texture: Poster(seed: 3, shapes: 200, texel_m: 0.003,
               tile_m: (1.0, 1.0)))],
              floor: Some(Noise(seed: 5, scale_m: 0.2, octaves: 4, texel_m: 0.005)),
              background: 40)",
        )
        .expect("world");
        let cam: CameraSpec =
            ron::from_str("(width: 320, height: 240, fx: 408.1, fy: 404.9, cx: 150.7, cy: 121.3)")
                .expect("camera");
        let rp = Reprojector::new(&world, &cam, std::path::Path::new("."), 1).expect("reprojector");
        // Turning at 48°/s and driving at 0.1 m/s: rows of straight and curved paths, and
        // pieces along both axes.
        let pose = |t: f64| camera_pose_in_world(0.1 * t, 0.0, 0.4 + 0.84 * t, &cam.mount);
        let exp = Exposure {
            start_s: 0.2,
            readout_s: 0.03,
            exposure_s: 0.033,
            height: 240,
        };
        let (a, _) = rp.integrate_with(&pose, &exp, 0, 20, true).expect("fits");
        let (b, _) = rp.integrate_with(&pose, &exp, 0, 20, false).expect("fits");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.radiance), bits(&b.radiance));
        assert_eq!(bits(&a.depth_m), bits(&b.depth_m));
        assert!(a
            .radiance
            .iter()
            .all(|v| v.is_finite() && (0.0..=255.0).contains(v)));
    }
}
