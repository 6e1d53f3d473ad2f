//! The thesis webcam over time: when each frame is triggered and delivered ([`crate::timing`]),
//! how its rows expose along the true motion ([`crate::capture`]), the floor's shake of the
//! camera ([`crate::floor`]) and the sensor that turns radiance into the 8-bit frame
//! ([`crate::sensor`]).
//!
//! Frame n is triggered at c_n = n / rate_hz with the exposure time e_n the sensor's auto
//! exposure chose, read out over `readout_s`, and reaches the SLAM at s_n (timing). The camera
//! pose at any instant t is the body pose of the physics history at t, tilted by the floor under
//! the wheels and caster at that instant, composed with the mount:
//!
//!   w_T_c(t) = [x(t), y(t), Δz(t); Rz(θ(t))·Ry(pitch(t))·Rx(roll(t))] · b_T_c
//!
//! Auto exposure meters every triggered frame, rendered or not and delivered or not: the mean
//! grey level of a sharp 1/8-scale metering view at mid-exposure (an 80×60 render for the
//! thesis camera) times the frame's brightness factor, clamped to 255. So which frames the SLAM
//! asks to have rendered never changes any frame's exposure, and a run that renders only its
//! keyframes gives the same images as one that renders every frame.
//!
//! With every effect off ([`Webcam::is_needed`] false) the harness does not use this module: the
//! frames are the plain renderer's, byte-identical to a twin without it.

use nalgebra::Isometry3;

use crate::camera_model::camera_pose_with_attitude;
use crate::capture::{integrate, CaptureTruth, Exposure};
use crate::floor::{Floor, FloorError};
use crate::history::{PoseHistory, PoseSample};
use crate::render::{RenderError, RenderedFrame, Renderer};
use crate::reproject::Reprojector;
use crate::sensor::{Sensor, SensorError};
use crate::spec::camera::{BlurMethod, CameraSpec};
use crate::spec::scenario::Scenario;
use crate::timing::{FrameClock, FrameTiming, TimingError};

/// Why the webcam could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WebcamError {
    /// The renderer.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The sensor section.
    #[error("camera.{0}")]
    Sensor(#[from] SensorError),
    /// The timing section.
    #[error(transparent)]
    Timing(#[from] TimingError),
    /// The floor section.
    #[error(transparent)]
    Floor(#[from] FloorError),
    /// Legacy image-formation settings combined with the time-resolved camera.
    #[error("camera.{0}: use camera.sensor's noise and vignetting together with motion effects")]
    Legacy(&'static str),
}

/// One frame as captured.
#[derive(Debug, Clone)]
pub struct CapturedFrame {
    /// The 8-bit image and the depth map (`None` when not rendered or dropped).
    pub image: Option<RenderedFrame>,
    /// Capture instants and camera poses.
    pub truth: CaptureTruth,
    /// When it was triggered and delivered.
    pub timing: FrameTiming,
    /// Exposure time, seconds.
    pub exposure_s: f64,
}

/// Fewest sub-exposures for which `blur: Reprojected` reprojects instead of rendering each one:
/// a reprojected frame costs about 7 sharp frames, an exact rolling-shutter sub-exposure about
/// 1.5 (`cargo bench -p sim --bench capture`), so reprojection is cheaper from K = 5.
const REPROJECT_MIN_K: usize = 5;

/// Scale of the auto-exposure metering view.
const METER_SCALE: u32 = 8;

/// The webcam of a scenario.
pub struct Webcam {
    renderer: Renderer,
    reprojector: Option<Reprojector>,
    meter: Renderer,
    sensor: Sensor,
    clock: FrameClock,
    floor: Option<Floor>,
    spec: CameraSpec,
    track_m: f64,
}

fn scaled(c: &CameraSpec, s: u32) -> CameraSpec {
    let mut m = c.clone();
    let f = 1.0 / f64::from(s);
    m.width = (c.width / s).max(1);
    m.height = (c.height / s).max(1);
    m.fx *= f;
    m.fy *= f;
    m.cx = (c.cx + 0.5) * f - 0.5;
    m.cy = (c.cy + 0.5) * f - 0.5;
    m.supersample = 1;
    m
}

impl Webcam {
    /// True when the scenario asks for any time-resolved camera effect (rolling shutter,
    /// exposure, sensor model, timing, floor bumps).
    pub fn is_needed(sc: &Scenario) -> bool {
        let c = &sc.camera;
        c.readout_s > 0.0
            || !c.timing.is_off()
            || c.sensor != crate::spec::sensor::SensorSpec::default()
            || sc.noise.floor_bumps.is_some()
    }

    /// Builds the renderers (noise and vignetting off: the sensor applies them), the sensor,
    /// the frame clock and the floor of scenario `sc`.
    pub fn new(sc: &Scenario) -> Result<Self, WebcamError> {
        let c = &sc.camera;
        if c.pixel_noise_sigma != 0.0 {
            return Err(WebcamError::Legacy("pixel_noise_sigma"));
        }
        if c.vignetting != 0.0 {
            return Err(WebcamError::Legacy("vignetting"));
        }
        let period = 1.0 / c.rate_hz;
        let sensor = Sensor::new(
            &c.sensor, c.width, c.height, c.fx, c.cx, c.cy, period, sc.seed,
        )?;
        Ok(Webcam {
            renderer: Renderer::new(&sc.world, c, &sc.base_dir, sc.seed)?,
            reprojector: (c.motion_blur && c.blur == BlurMethod::Reprojected)
                .then(|| Reprojector::new(&sc.world, c, &sc.base_dir, sc.seed))
                .transpose()?,
            meter: Renderer::new(&sc.world, &scaled(c, METER_SCALE), &sc.base_dir, sc.seed)?,
            sensor,
            clock: FrameClock::new(c.timing, sc.seed)?,
            floor: sc
                .noise
                .floor_bumps
                .map(|f| Floor::new(f, sc.seed))
                .transpose()?,
            spec: c.clone(),
            track_m: sc.robot.track_m * sc.noise.track_scale,
        })
    }

    /// The camera pose for a body sample.
    pub fn camera_pose(&self, s: &PoseSample) -> Isometry3<f64> {
        let attitude = match &self.floor {
            Some(f) => {
                let dtheta = (s.wheel_travel_m[1] - s.wheel_travel_m[0]) / self.track_m;
                f.attitude(s.wheel_travel_m, dtheta, self.track_m)
            }
            None => (0.0, 0.0, 0.0),
        };
        camera_pose_with_attitude(s.x_m, s.y_m, s.theta_rad, attitude, &self.spec.mount)
    }

    /// Draws when frame `index` is triggered and delivered (call once per frame, in order,
    /// before simulating up to its delivery).
    pub fn schedule(&mut self, index: u64) -> (FrameTiming, f64) {
        let capture_s = index as f64 / self.spec.rate_hz;
        let (exposure_s, _) = self.sensor.exposure_at(index);
        (
            self.clock.next(capture_s, self.spec.readout_s, exposure_s),
            exposure_s,
        )
    }

    /// Captures frame `index` scheduled as `timing` from the motion `history` (which must cover
    /// the capture window): meters it for the auto exposure and, when `render` and the frame was
    /// not dropped, renders and develops it.
    pub fn capture(
        &mut self,
        history: &PoseHistory,
        index: u64,
        timing: FrameTiming,
        exposure_s: f64,
        render: bool,
    ) -> CapturedFrame {
        let exp = Exposure {
            start_s: timing.capture_s,
            readout_s: self.spec.readout_s,
            exposure_s,
            height: self.spec.height as usize,
        };
        let latest = history.latest().copied();
        let pose_at = |t: f64| {
            let s = history.at(t).or(latest).unwrap_or(PoseSample {
                t_s: t,
                x_m: 0.0,
                y_m: 0.0,
                theta_rad: 0.0,
                wheel_travel_m: [0.0; 2],
            });
            self.camera_pose(&s)
        };
        let mid = pose_at(exp.mid_s());
        let metered = self.meter.render(&mid, index);
        let b = self.sensor.brightness_at(index) as f32;
        let mean = metered
            .gray
            .iter()
            .map(|&g| f64::from((f32::from(g) * b).min(255.0)))
            .sum::<f64>()
            / metered.gray.len().max(1) as f64;
        let (image, truth) = if render && !timing.dropped {
            let k = if self.spec.motion_blur {
                let j = exp.row_start_s(exp.height / 2);
                self.sub_exposures(&metered, &mid, &pose_at(j), &pose_at(j + exposure_s))
            } else {
                1
            };
            let reprojected = match &self.reprojector {
                Some(rp) if k >= REPROJECT_MIN_K => rp.integrate(&pose_at, &exp, index, k),
                _ => None,
            };
            let (rad, truth) = reprojected
                .unwrap_or_else(|| integrate(&self.renderer, &pose_at, &exp, index, Some(k)));
            let gray = self.sensor.develop(&rad.radiance, &rad.depth_m, index);
            (
                Some(RenderedFrame {
                    width: rad.width,
                    height: rad.height,
                    gray,
                    depth_m: rad.depth_m,
                }),
                truth,
            )
        } else {
            let truth = CaptureTruth {
                first_row_s: exp.start_s,
                mid_s: exp.mid_s(),
                w_t_c_first_row: pose_at(exp.start_s),
                w_t_c_mid: mid,
                sub_exposures: 0,
            };
            (None, truth)
        };
        self.sensor.meter(index, mean);
        CapturedFrame {
            image,
            truth,
            timing,
            exposure_s,
        }
    }

    /// Sub-exposures for an exposure from camera pose `a` to `b`: the largest image motion of the
    /// metered scene points (the metering view `metered`, rendered at `mid`, back-projected with
    /// its depth; points that hit nothing are taken 100 m away) divided by
    /// [`crate::capture::MAX_STEP_PX`], at least 1 and at most
    /// [`crate::capture::MAX_SUB_EXPOSURES`]. Tighter than [`crate::capture::sub_exposures`],
    /// which must assume the nearest floor everywhere.
    fn sub_exposures(
        &self,
        metered: &RenderedFrame,
        mid: &Isometry3<f64>,
        a: &Isometry3<f64>,
        b: &Isometry3<f64>,
    ) -> usize {
        let (mm, full) = (self.meter.camera(), self.renderer.camera());
        let (ia, ib) = (a.inverse(), b.inverse());
        let mut worst = 0.0f64;
        let w = metered.width as usize;
        for (n, &d) in metered.depth_m.iter().enumerate() {
            let (i, j) = ((n % w) as f64, (n / w) as f64);
            let Some(ray) = mm.unproject(i, j) else {
                continue;
            };
            let z = if d > 0.0 { f64::from(d) } else { 100.0 };
            let p_w = mid * nalgebra::Point3::from(ray * (z / ray.z));
            if let (Some(ua), Some(ub)) = (
                full.project(&(ia * p_w).coords),
                full.project(&(ib * p_w).coords),
            ) {
                worst = worst.max((ua - ub).norm());
            }
        }
        ((worst / crate::capture::MAX_STEP_PX).ceil() as usize)
            .clamp(1, crate::capture::MAX_SUB_EXPOSURES)
    }

    /// A sharp, developed render at `w_t_c` (for a last frame that was skipped).
    pub fn render_sharp(&mut self, w_t_c: &Isometry3<f64>, index: u64) -> RenderedFrame {
        let f = self.renderer.render(w_t_c, index);
        let rad: Vec<f32> = f.gray.iter().map(|&g| f32::from(g)).collect();
        let gray = self.sensor.develop(&rad, &f.depth_m, index);
        RenderedFrame { gray, ..f }
    }
}
