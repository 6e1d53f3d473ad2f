//! The frame source: the simulation side of the loop, physics, encoders and rendering advanced
//! one camera frame at a time. Every command that simulates (`run`, `export`, `vocab`, `stereo`,
//! `render`, `sim`) takes its frames from [`Twin`], so they all see the same frames: the same
//! ticks, camera poses, images (left and, with [`Twin::with_right_camera`], right) and capture
//! timing. Everything here is ground truth or what the robot's sensors produce from it.

use anyhow::{Context, Result};
use nalgebra::Isometry3;
use sim::camera_model::camera_pose_in_world;
use sim::render::{RenderedFrame, Renderer};
use sim::simulation::{FrameTick, Simulation};
use sim::spec::scenario::Scenario;
use sim::stereo_rig::StereoRig;
use sim::webcam::{CapturedFrame, Webcam};

/// One camera frame of the twin: the physics tick (truth + encoder windows), the camera pose and,
/// when rendering is on, the image and depth.
pub struct TwinFrame {
    /// Truth and encoder readings since the previous frame.
    pub tick: FrameTick,
    /// Pose of the camera optical frame in the world (ground truth).
    pub w_t_c: Isometry3<f64>,
    /// The rendered image and depth, if rendering is enabled.
    pub image: Option<RenderedFrame>,
    /// The right camera's image and depth, rendered with `image` when the source has a right
    /// camera ([`Twin::with_right_camera`]): the rig's right pose from `w_t_c`, same frame index.
    pub right: Option<RenderedFrame>,
    /// With the time-resolved webcam ([`Webcam`]): when the frame was triggered, exposed and
    /// delivered, and the camera poses at its first row and mid-exposure. `tick.t_s` is then the
    /// delivery time the SLAM sees, and `w_t_c` the mid-exposure pose.
    pub capture: Option<CapturedFrame>,
}

/// The frame a camera gives during a `Blackout`: every pixel 0, nothing hit (depth 0).
fn black(f: &RenderedFrame) -> RenderedFrame {
    RenderedFrame {
        width: f.width,
        height: f.height,
        gray: vec![0; f.gray.len()],
        depth_m: vec![0.0; f.depth_m.len()],
    }
}

/// Physics + renderer for one scenario.
pub struct Twin {
    /// The scenario being simulated.
    pub scenario: Scenario,
    sim: Simulation,
    renderer: Option<Renderer>,
    webcam: Option<Webcam>,
    right: Option<(StereoRig, Renderer)>,
}

impl Twin {
    /// Builds the simulation and, if `render`, the renderer (textures baked once).
    pub fn new(scenario: Scenario, render: bool) -> Result<Self> {
        let sim = Simulation::new(&scenario).context("building the simulation")?;
        if Webcam::is_needed(&scenario) {
            let webcam = Webcam::new(&scenario).context("building the webcam")?;
            return Ok(Twin {
                scenario,
                sim,
                renderer: None,
                webcam: Some(webcam),
                right: None,
            });
        }
        let renderer = if render {
            Some(
                Renderer::new(
                    &scenario.world,
                    &scenario.camera,
                    &scenario.base_dir,
                    scenario.seed,
                )
                .context("building the renderer")?,
            )
        } else {
            None
        };
        Ok(Twin {
            scenario,
            sim,
            renderer,
            webcam: None,
            right: None,
        })
    }

    /// Adds the right camera of the scenario's stereo rig (independent noise seed): every frame
    /// with a left image then has its right image. No change when the scenario has no rig.
    pub fn with_right_camera(mut self) -> Result<Self> {
        if let Some(rig) = StereoRig::of(&self.scenario.camera) {
            let s = &self.scenario;
            let r = rig
                .renderer(&s.world, &s.base_dir, s.seed)
                .context("building the right camera's renderer")?;
            self.right = Some((rig, r));
        }
        Ok(self)
    }

    /// The right image of the frame at `w_t_c`, when there is a left one and a right camera.
    fn right_image(
        &self,
        left: &Option<RenderedFrame>,
        w_t_c: &Isometry3<f64>,
        index: u64,
    ) -> Option<RenderedFrame> {
        match (&self.right, left) {
            (Some((rig, r)), Some(_)) => Some(r.render(&rig.right_pose(w_t_c), index)),
            _ => None,
        }
    }

    /// Advances to the next camera frame; `None` when the motion script is finished, an error
    /// when the simulation reached the scenario's limit on simulated time first.
    pub fn next_frame(&mut self) -> Result<Option<TwinFrame>> {
        self.next_frame_if(|_| true)
    }

    /// `None` from the simulation: the end of the script, or the time limit.
    fn ended(&self) -> Result<Option<TwinFrame>> {
        if self.sim.time_limit_hit() {
            anyhow::bail!(
                "{}: the simulation reached the limit of {} s of simulated time with motion step \
                 {} (of the script with Repeat blocks expanded) still running; raise the limit \
                 with --max-sim-seconds",
                self.scenario.origin,
                self.sim.max_time_s(),
                self.sim.motion_step()
            );
        }
        Ok(None)
    }

    /// Advances to the next camera frame, rendering it only when `render` says so for its tick
    /// (the image is `None` otherwise). An image depends only on the pose and the frame index,
    /// so skipping frames changes none of the others.
    pub fn next_frame_if(
        &mut self,
        render: impl FnOnce(&FrameTick) -> bool,
    ) -> Result<Option<TwinFrame>> {
        if let Some(cam) = &mut self.webcam {
            let index = self.sim.frames_returned();
            let (timing, exposure_s) = cam.schedule(index);
            let Some(tick) = self.sim.advance_frame_until(timing.stamp_s) else {
                return self.ended();
            };
            let wants = render(&tick);
            let mut captured = cam.capture(self.sim.history(), index, timing, exposure_s, wants);
            if tick.dark {
                captured.image = captured.image.as_ref().map(black);
            }
            let w_t_c = captured.truth.w_t_c_mid;
            let image = captured.image.clone();
            let right = self.right_image(&image, &w_t_c, tick.index);
            return Ok(Some(TwinFrame {
                tick,
                w_t_c,
                image,
                right,
                capture: Some(captured),
            }));
        }
        let Some(tick) = self.sim.advance_frame() else {
            return self.ended();
        };
        let w_t_c = camera_pose_in_world(
            tick.truth.x_m,
            tick.truth.y_m,
            tick.truth.theta_rad,
            &self.scenario.camera.mount,
        );
        let image = match &self.renderer {
            Some(r) if render(&tick) => Some(r.render(&w_t_c, tick.index)),
            _ => None,
        };
        let mut right = self.right_image(&image, &w_t_c, tick.index);
        let image = if tick.dark {
            right = right.as_ref().map(black);
            image.as_ref().map(black)
        } else {
            image
        };
        Ok(Some(TwinFrame {
            tick,
            w_t_c,
            image,
            right,
            capture: None,
        }))
    }

    /// Renders the camera at `w_t_c` as frame `index` (the same image [`Self::next_frame`] gives
    /// for that frame); `None` without a renderer.
    pub fn render(&mut self, w_t_c: &Isometry3<f64>, index: u64) -> Option<RenderedFrame> {
        if let Some(cam) = &mut self.webcam {
            return Some(cam.render_sharp(w_t_c, index));
        }
        self.renderer.as_ref().map(|r| r.render(w_t_c, index))
    }

    /// True when a `Navigate` step steers on `on` (for `Slam`, `Odometry`: fed back with
    /// [`Self::set_believed_pose`]).
    pub fn navigates_on(&self, on: sim::spec::motion::PoseSource) -> bool {
        self.sim.navigates_on(on)
    }

    /// Hands the estimator's pose (`on: Slam`) or its dead reckoning (`on: Odometry`), world
    /// frame, to the robot's controller: the one way an estimate flows back into the simulation.
    pub fn set_believed_pose(
        &mut self,
        on: sim::spec::motion::PoseSource,
        pose: sim::robot::kinematics::Pose2,
    ) {
        self.sim.set_believed_pose(on, pose);
    }

    /// What happened at each navigation goal so far (ground truth).
    pub fn goal_records(&self) -> &[sim::nav::GoalRecord] {
        self.sim.goal_records()
    }

    /// The simulated time so far, seconds.
    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
    }
}
