//! The renderer: grayscale frames and depth of the prepared scene through the distorted camera.
//!
//! Image formation per pixel (thesis §4.2 camera, §5.6 environment):
//! 1. every supersample ray of the precomputed [`RayTable`] (optical frame) is rotated into the
//!    world by w_R_c and traced exactly ([`trace`]); its material is box-filtered over the
//!    sample's (isotropic) footprint t / (fx·S·max(|cos θ|, 0.01));
//! 2. the S×S samples are averaged (box filter);
//! 3. vignetting gain 1 − v·(r / r_corner)², r the distance of the pixel centre from the
//!    principal point, r_corner that of the farthest image corner (−½ or W−½, H−½);
//! 4. Gaussian noise of σ = `pixel_noise_sigma` gray levels, then round and clamp to u8.
//!
//! Depth is z along the optical axis of the pixel-centre ray, `0.0` where the ray hits nothing
//! (or the distortion cannot be inverted) — the TUM convention for "no measurement".
//!
//! Noise is counter-based ([`noise`]): one stream per row seeded from (seed, "pixel", frame, row)
//! with a portable FNV-1a hash, each pixel an independent SplitMix64 draw mapped through a
//! Gaussian quantile table, so rows render in parallel (rayon) yet the image is identical for
//! any thread count.
//!
//! Speed: each row is rendered as passes over structure-of-arrays ray batches (module `row`):
//! world directions, angular intervals (sequential, carrying the hint as the single-ray
//! [`trace`] does), walls and rectangles per run of rays in one interval, floor and ceiling,
//! footprints, materials per run (rasters batched, `MipTexture::sample_batch`), then the
//! pixel pass — branch-free loops that compile to SIMD (AVX2 where the CPU has it), the wall faces
//! and the floor/ceiling pass as AVX2 intrinsics (module `simd`), likewise noise, box filter and
//! quantisation (module `pixels`); the ray table is kept as a structure of arrays (`rays`). Every
//! value is the same IEEE expression as in the single-ray trace, so the pixels are identical
//! to it (`batch` and `golden` tests).

mod batch;
#[cfg(test)]
mod golden;
/// Fast, portable, counter-based Gaussian pixel noise.
pub mod noise;
#[cfg(target_arch = "x86_64")]
mod pixels;
mod rays;
mod row;
#[cfg(target_arch = "x86_64")]
mod simd;
/// Tracing one viewing ray through the prepared scene.
pub mod trace;
mod walls;

use crate::camera_model::{CameraModel, CameraModelError};
use crate::spec::camera::CameraSpec;
use crate::spec::world::WorldSpec;
use crate::world::scene::{Scene, WorldError};
use crate::world::visibility::FrameGeometry;
use nalgebra::Isometry3;
use noise::GaussTable;
use rayon::prelude::*;
use rays::SoaRays;
use row::{RowContext, RowScratch};
use std::path::Path;
use std::sync::Mutex;
use trace::FramePlanes;

/// Why a renderer could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Invalid camera.
    #[error("camera: {0}")]
    Camera(#[from] CameraModelError),
    /// Invalid world or texture.
    #[error("world: {0}")]
    World(#[from] WorldError),
    /// Invalid image formation setting.
    #[error("invalid {name} = {value}")]
    BadSetting {
        /// Setting name.
        name: &'static str,
        /// Value.
        value: f64,
    },
}

/// One rendered frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RenderedFrame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major gray levels.
    pub gray: Vec<u8>,
    /// Row-major depth (z along the optical axis, metres); 0.0 where nothing was hit.
    pub depth_m: Vec<f32>,
}

/// Renders the world through the camera; textures are baked once in [`Renderer::new`].
#[derive(Debug)]
pub struct Renderer {
    scene: Scene,
    camera: CameraModel,
    /// Supersamples per axis.
    supersample: u32,
    /// Rays of the supersamples (the ray table's order).
    samples: SoaRays,
    /// Rays of the pixel centres.
    centres: SoaRays,
    /// Quantile table of the pixel noise (σ already applied); `None` when σ = 0.
    noise: Option<GaussTable>,
    /// Vignetting strength divided by the squared principal-point-to-corner distance.
    vig_per_px2: f32,
    /// (i − cx)² of every pixel column i (the column part of the vignetting radius).
    col_dx2: Vec<f32>,
    seed: u64,
    scratch: Mutex<FrameGeometry>,
}

/// FNV-1a 64-bit hash of a byte string.
fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes.into_iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Seed of the pixel-noise stream of one image row.
pub fn row_noise_seed(seed: u64, frame_index: u64, row: u32) -> u64 {
    let bytes = seed
        .to_le_bytes()
        .into_iter()
        .chain(*b"pixel")
        .chain(frame_index.to_le_bytes())
        .chain(row.to_le_bytes());
    fnv1a(bytes)
}

/// v / r_corner²: r_corner the distance from the principal point to the farthest image corner
/// (corners at −½ and W − ½, H − ½).
fn vignetting_per_px2(m: &CameraModel, v: f64) -> f32 {
    let (w, h) = (f64::from(m.width), f64::from(m.height));
    let rc2 = [
        (-0.5, -0.5),
        (w - 0.5, -0.5),
        (-0.5, h - 0.5),
        (w - 0.5, h - 0.5),
    ]
    .iter()
    .map(|&(x, y): &(f64, f64)| (x - m.cx).powi(2) + (y - m.cy).powi(2))
    .fold(0.0f64, f64::max)
    .max(1e-6);
    (v / rc2) as f32
}

impl Renderer {
    /// Prepares the scene, bakes the textures and precomputes the ray table.
    pub fn new(
        world: &WorldSpec,
        camera: &CameraSpec,
        base_dir: &Path,
        seed: u64,
    ) -> Result<Renderer, RenderError> {
        let model = CameraModel::from_spec(camera)?;
        if !camera.pixel_noise_sigma.is_finite() || camera.pixel_noise_sigma < 0.0 {
            return Err(RenderError::BadSetting {
                name: "pixel_noise_sigma",
                value: camera.pixel_noise_sigma,
            });
        }
        if !camera.vignetting.is_finite() || !(0.0..=1.0).contains(&camera.vignetting) {
            return Err(RenderError::BadSetting {
                name: "vignetting",
                value: camera.vignetting,
            });
        }
        let rays = model.ray_table(camera.supersample)?;
        let scene = Scene::build(world, base_dir)?;
        let vig_per_px2 = vignetting_per_px2(&model, camera.vignetting);
        let col_dx2 = (0..model.width)
            .map(|i| (i as f32 - model.cx as f32).powi(2))
            .collect();
        Ok(Renderer {
            scene,
            camera: model,
            supersample: rays.supersample,
            samples: SoaRays::new(&rays.samples),
            centres: SoaRays::new(&rays.centres),
            noise: (camera.pixel_noise_sigma > 0.0)
                .then(|| GaussTable::new(camera.pixel_noise_sigma)),
            vig_per_px2,
            col_dx2,
            seed,
            scratch: Mutex::new(FrameGeometry::default()),
        })
    }

    /// The camera model used.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The prepared scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Renders the frame seen from camera pose `w_t_c` (optical frame → world).
    pub fn render(&self, w_t_c: &Isometry3<f64>, frame_index: u64) -> RenderedFrame {
        let mut out = RenderedFrame::default();
        self.render_into(w_t_c, frame_index, &mut out);
        out
    }

    /// Like [`Self::render`], reusing the buffers of `out`.
    pub fn render_into(&self, w_t_c: &Isometry3<f64>, frame_index: u64, out: &mut RenderedFrame) {
        let mut fresh = None;
        let mut guard = self.scratch.try_lock().ok();
        let geom: &mut FrameGeometry = match guard.as_deref_mut() {
            Some(g) => g,
            None => fresh.insert(FrameGeometry::default()),
        };
        geom.prepare(&self.scene, w_t_c.translation.vector);
        let geom: &FrameGeometry = geom;
        let ctx = self.row_context(w_t_c, geom, frame_index);
        self.size_output(out);
        let w = self.camera.width as usize;
        out.gray
            .par_chunks_mut(w)
            .zip(out.depth_m.par_chunks_mut(w))
            .enumerate()
            .for_each_init(RowScratch::default, |scratch, (j, (g, d))| {
                ctx.row(j, g, d, scratch)
            });
    }

    /// Renders every image row `j` from its own camera pose `row_pose(j)` (a rolling shutter, or
    /// one instant of a moving exposure): row j is exactly row j of [`Self::render`] at that pose.
    /// The visibility structure is rebuilt per row (its breakpoints, and the candidate lists of
    /// the intervals the row's rays fall in), so this costs more than a single-pose frame.
    pub fn render_rows_into(
        &self,
        row_pose: &(dyn Fn(usize) -> Isometry3<f64> + Sync),
        frame_index: u64,
        out: &mut RenderedFrame,
    ) {
        self.size_output(out);
        let w = self.camera.width as usize;
        out.gray
            .par_chunks_mut(w)
            .zip(out.depth_m.par_chunks_mut(w))
            .enumerate()
            .for_each_init(
                || (RowScratch::default(), FrameGeometry::default()),
                |(scratch, geom), (j, (g, d))| {
                    let w_t_c = row_pose(j);
                    // Only the intervals this row's rays fall in get candidate lists.
                    geom.prepare_breaks(&self.scene, w_t_c.translation.vector);
                    self.row_context(&w_t_c, geom, frame_index)
                        .locate(j, g.len(), scratch);
                    scratch.intervals(|k| geom.build(k));
                    self.row_context(&w_t_c, geom, frame_index)
                        .finish(j, g, d, scratch)
                },
            );
    }

    fn size_output(&self, out: &mut RenderedFrame) {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        out.width = self.camera.width;
        out.height = self.camera.height;
        out.gray.resize(w * h, 0);
        out.depth_m.resize(w * h, 0.0);
    }

    fn row_context<'a>(
        &'a self,
        w_t_c: &Isometry3<f64>,
        geom: &'a FrameGeometry,
        frame_index: u64,
    ) -> RowContext<'a> {
        let cam = w_t_c.translation.vector;
        let m = w_t_c.rotation.to_rotation_matrix();
        let r = m.matrix();
        let rot: [[f32; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)] as f32));
        let planes = FramePlanes {
            cz: cam.z as f32,
            cxy: [cam.x as f32, cam.y as f32],
            floor_material: self.scene.floor_material as u32,
            ceiling: self
                .scene
                .ceiling
                .map(|(h, mat)| ((h - cam.z) as f32, mat as u32)),
        };
        RowContext {
            r: self,
            geom,
            planes,
            rot,
            frame_index,
        }
    }
}
