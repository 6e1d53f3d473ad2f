//! Semantic checks after parsing: finite numbers, positive sizes, usable walls, a robot that
//! does not start inside a wall or a box, existing PNG files, a sane camera and physics rate.
//! The first problem found is returned as a one-line [`ScenarioError::Invalid`].

use crate::spec::motion::MotionStep;
use crate::spec::texture::TextureSpec;
use crate::spec::P2;

use super::limits::*;
use super::ScenarioError;
use crate::spec::scenario::Scenario;

/// Minimum physics rate, Hz.
pub const MIN_PHYSICS_HZ: f64 = 100.0;

/// Maximum number of steps after expanding `Repeat` blocks.
pub const MAX_STEPS: u64 = 1_000_000;

fn flat_len(steps: &[MotionStep]) -> u64 {
    steps
        .iter()
        .map(|s| match s {
            MotionStep::Repeat { times, steps } => {
                u64::from(*times).saturating_mul(flat_len(steps))
            }
            _ => 1,
        })
        .fold(0u64, |a, b| a.saturating_add(b))
}

/// A number for a message: plain when moderate, in exponent form when huge or tiny (so that
/// 1e308 does not print as 309 digits).
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

struct Ctx<'a> {
    origin: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }
    fn finite(&self, field: &str, v: f64) -> Result<(), ScenarioError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.err(field, format!("must be a finite number, got {}", num(v))))
        }
    }
    fn positive(&self, field: &str, v: f64) -> Result<(), ScenarioError> {
        self.finite(field, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(self.err(field, format!("must be > 0, got {}", num(v))))
        }
    }
    fn non_negative(&self, field: &str, v: f64) -> Result<(), ScenarioError> {
        self.finite(field, v)?;
        if v >= 0.0 {
            Ok(())
        } else {
            Err(self.err(field, format!("must be >= 0, got {}", num(v))))
        }
    }
    fn point(&self, field: &str, p: P2) -> Result<(), ScenarioError> {
        self.coord(&format!("{field}.0"), p.0)?;
        self.coord(&format!("{field}.1"), p.1)
    }
    /// A world coordinate: finite and within ±[`MAX_COORD_M`].
    fn coord(&self, field: &str, v: f64) -> Result<(), ScenarioError> {
        self.finite(field, v)?;
        if v.abs() > MAX_COORD_M {
            return Err(self.err(
                field,
                format!(
                    "|{}| m is beyond the world limit of {MAX_COORD_M} m",
                    num(v)
                ),
            ));
        }
        Ok(())
    }
    /// A size: finite, > 0 and at most [`MAX_SIZE_M`].
    fn size(&self, field: &str, v: f64) -> Result<(), ScenarioError> {
        self.positive(field, v)?;
        self.at_most(field, v, MAX_SIZE_M, "m")
    }
    /// An angle in degrees within ±[`MAX_ANGLE_DEG`].
    fn angle(&self, field: &str, v: f64) -> Result<(), ScenarioError> {
        self.range(field, v, -MAX_ANGLE_DEG, MAX_ANGLE_DEG, "degrees")
    }
    fn at_most(&self, field: &str, v: f64, max: f64, unit: &str) -> Result<(), ScenarioError> {
        if v > max {
            return Err(self.err(
                field,
                format!("{} {unit} exceeds the limit of {max} {unit}", num(v)),
            ));
        }
        Ok(())
    }
    /// Finite and within `[lo, hi]` (the message names the range and its unit).
    fn range(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<(), ScenarioError> {
        self.finite(field, v)?;
        if !(lo..=hi).contains(&v) {
            return Err(self.err(
                field,
                format!("must be within [{lo}, {hi}] {unit}, got {}", num(v)),
            ));
        }
        Ok(())
    }
}

pub use crate::world::distance::{point_box_distance, point_segment_distance};

impl Scenario {
    /// Checks the parsed scenario; the first problem is returned.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let origin = if self.origin.is_empty() {
            "<scenario>"
        } else {
            self.origin.as_str()
        };
        let cx = Ctx { origin };
        cx.finite("physics_hz", self.physics_hz)?;
        if self.physics_hz < MIN_PHYSICS_HZ {
            return Err(cx.err(
                "physics_hz",
                format!("must be >= {MIN_PHYSICS_HZ} Hz, got {}", self.physics_hz),
            ));
        }
        cx.at_most("physics_hz", self.physics_hz, MAX_PHYSICS_HZ, "Hz")?;
        self.validate_world(&cx)?;
        self.validate_robot(&cx)?;
        self.validate_camera(&cx)?;
        self.validate_noise(&cx)?;
        if self.motion.is_empty() {
            return Err(cx.err(
                "motion",
                "the motion script is empty (use Wait(seconds: ...) for a static robot)",
            ));
        }
        for (i, s) in self.motion.iter().enumerate() {
            self.validate_step(&cx, &format!("motion[{i}]"), s)?;
        }
        let n = flat_len(&self.motion);
        if n > MAX_STEPS {
            return Err(cx.err(
                "motion",
                format!("the script expands to {n} steps (> {MAX_STEPS})"),
            ));
        }
        self.validate_duration(&cx)
    }

    /// The script's nominal duration against [`Limits::max_sim_seconds`]; names the first
    /// top-level step at which the limit is crossed.
    fn validate_duration(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        let max = self.limits.max_sim_seconds;
        if !(max > 0.0 && max.is_finite()) {
            return Err(cx.err(
                "--max-sim-seconds",
                format!(
                    "the limit must be a finite number of seconds > 0, got {}",
                    num(max)
                ),
            ));
        }
        let (total, ends) = self.nominal_duration_s();
        if total <= max {
            return Ok(());
        }
        let i = ends.iter().position(|&t| !(t <= max)).unwrap_or(0);
        Err(cx.err(
            format!("motion[{i}]"),
            format!(
                "the script takes at least {total:.6e} s of robot time, more than the limit of \
                 {max} s of simulated time (raise it with --max-sim-seconds)"
            ),
        ))
    }

    fn validate_texture(&self, cx: &Ctx, f: &str, t: &TextureSpec) -> Result<(), ScenarioError> {
        match t {
            TextureSpec::Uniform { .. } => Ok(()),
            TextureSpec::Checker {
                square_m, margin_m, ..
            } => {
                cx.positive(&format!("{f}.square_m"), *square_m)?;
                cx.non_negative(&format!("{f}.margin_m"), *margin_m)
            }
            TextureSpec::Noise {
                scale_m,
                octaves,
                texel_m,
                ..
            } => {
                cx.positive(&format!("{f}.scale_m"), *scale_m)?;
                cx.positive(&format!("{f}.texel_m"), *texel_m)?;
                if !(1..=8).contains(octaves) {
                    return Err(cx.err(
                        format!("{f}.octaves"),
                        format!("must be 1..=8, got {octaves}"),
                    ));
                }
                Ok(())
            }
            TextureSpec::Poster {
                texel_m,
                tile_m,
                shapes,
                ..
            } => {
                if *shapes > MAX_POSTER_SHAPES {
                    return Err(cx.err(
                        format!("{f}.shapes"),
                        format!("{shapes} shapes exceed the limit of {MAX_POSTER_SHAPES}"),
                    ));
                }
                cx.positive(&format!("{f}.texel_m"), *texel_m)?;
                cx.positive(&format!("{f}.tile_m.0"), tile_m.0)?;
                cx.positive(&format!("{f}.tile_m.1"), tile_m.1)
            }
            TextureSpec::Bricks {
                brick_m,
                mortar_m,
                texel_m,
                ..
            } => {
                cx.positive(&format!("{f}.brick_m.0"), brick_m.0)?;
                cx.positive(&format!("{f}.brick_m.1"), brick_m.1)?;
                cx.non_negative(&format!("{f}.mortar_m"), *mortar_m)?;
                cx.positive(&format!("{f}.texel_m"), *texel_m)
            }
            TextureSpec::Png { path, texel_m } => {
                cx.positive(&format!("{f}.texel_m"), *texel_m)?;
                let full = self.base_dir.join(path);
                if !full.is_file() {
                    return Err(cx.err(
                        format!("{f}.path"),
                        format!("PNG file not found: {}", full.display()),
                    ));
                }
                // The header's size, before anything is allocated for the pixels.
                crate::image_io::png_dimensions(&full, crate::texture::MAX_TEXTURE_SIDE as u32)
                    .map_err(|e| cx.err(format!("{f}.path"), format!("{}: {e}", full.display())))?;
                Ok(())
            }
        }
    }

    fn validate_world(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        let w = &self.world;
        let start = (self.robot.start.x_m, self.robot.start.y_m);
        let radius = self.robot.footprint_radius_m;
        for (i, wall) in w.walls.iter().enumerate() {
            let f = format!("world.walls[{i}]");
            if wall.points.len() < 2 {
                return Err(cx.err(
                    format!("{f}.points"),
                    format!("a wall needs at least 2 points, got {}", wall.points.len()),
                ));
            }
            for (k, p) in wall.points.iter().enumerate() {
                cx.point(&format!("{f}.points[{k}]"), *p)?;
            }
            cx.size(&format!("{f}.height_m"), wall.height_m)?;
            self.validate_texture(cx, &format!("{f}.texture"), &wall.texture)?;
            let n = wall.points.len();
            let segs = if wall.closed && n > 2 { n } else { n - 1 };
            for k in 0..segs {
                let (a, b) = (wall.points[k], wall.points[(k + 1) % n]);
                if (b.0 - a.0).hypot(b.1 - a.1) < 1e-9 {
                    return Err(cx.err(
                        format!("{f}.points"),
                        format!("segment {k} ({:?} -> {:?}) has zero length", a, b),
                    ));
                }
                let d = point_segment_distance(start, a, b);
                if d < radius {
                    return Err(cx.err(
                        "robot.start",
                        format!("robot spawned inside/overlapping {f} segment {k}: distance {d:.3} m < footprint radius {radius} m"),
                    ));
                }
            }
        }
        for (i, b) in w.boxes.iter().enumerate() {
            let f = format!("world.boxes[{i}]");
            cx.point(&format!("{f}.center"), b.center)?;
            cx.size(&format!("{f}.size.0"), b.size.0)?;
            cx.size(&format!("{f}.size.1"), b.size.1)?;
            cx.angle(&format!("{f}.yaw_deg"), b.yaw_deg)?;
            cx.size(&format!("{f}.height_m"), b.height_m)?;
            self.validate_texture(cx, &format!("{f}.texture"), &b.texture)?;
            let d = point_box_distance(start, b.center, b.size, b.yaw_deg);
            if d < radius {
                return Err(cx.err("robot.start", format!("robot spawned inside/overlapping {f}: distance {d:.3} m < footprint radius {radius} m")));
            }
        }
        for (i, q) in w.quads.iter().enumerate() {
            let f = format!("world.quads[{i}]");
            for (k, v) in [
                q.center.0,
                q.center.1,
                q.center.2,
                q.rpy_deg.0,
                q.rpy_deg.1,
                q.rpy_deg.2,
            ]
            .into_iter()
            .enumerate()
            {
                if k < 3 {
                    cx.coord(&format!("{f}.center.{k}"), v)?;
                } else {
                    cx.angle(&format!("{f}.rpy_deg.{}", k - 3), v)?;
                }
            }
            cx.size(&format!("{f}.size.0"), q.size.0)?;
            cx.size(&format!("{f}.size.1"), q.size.1)?;
            self.validate_texture(cx, &format!("{f}.texture"), &q.texture)?;
        }
        if let Some(t) = &w.floor {
            self.validate_texture(cx, "world.floor", t)?;
        }
        if let Some(c) = &w.ceiling {
            cx.size("world.ceiling.height_m", c.height_m)?;
            self.validate_texture(cx, "world.ceiling.texture", &c.texture)?;
        }
        Ok(())
    }

    fn validate_robot(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        let r = &self.robot;
        let (lo, hi) = WHEEL_DIAMETER_RANGE_M;
        cx.range("robot.wheel_diameter_m", r.wheel_diameter_m, lo, hi, "m")?;
        let (lo, hi) = TRACK_RANGE_M;
        cx.range("robot.track_m", r.track_m, lo, hi, "m")?;
        cx.positive("robot.max_rpm", r.max_rpm)?;
        cx.at_most("robot.max_rpm", r.max_rpm, MAX_RPM, "RPM")?;
        cx.range(
            "robot.motor_tau_s",
            r.motor_tau_s,
            0.0,
            MAX_MOTOR_TAU_S,
            "s",
        )?;
        if r.ticks_per_rev == 0 || r.ticks_per_rev > MAX_TICKS_PER_REV {
            return Err(cx.err(
                "robot.ticks_per_rev",
                format!(
                    "must be within [1, {MAX_TICKS_PER_REV}], got {}",
                    r.ticks_per_rev
                ),
            ));
        }
        cx.coord("robot.start.x_m", r.start.x_m)?;
        cx.coord("robot.start.y_m", r.start.y_m)?;
        cx.angle("robot.start.theta_deg", r.start.theta_deg)?;
        cx.range("robot.friction_mu", r.friction_mu, 0.0, MAX_FRICTION_MU, "")?;
        let (lo, hi) = MASS_RANGE_KG;
        cx.range("robot.mass_kg", r.mass_kg, lo, hi, "kg")?;
        cx.positive("robot.wheel_load_fraction", r.wheel_load_fraction)?;
        if r.wheel_load_fraction > 1.0 {
            return Err(cx.err(
                "robot.wheel_load_fraction",
                format!("must be <= 1, got {}", r.wheel_load_fraction),
            ));
        }
        cx.positive("robot.footprint_radius_m", r.footprint_radius_m)?;
        cx.at_most(
            "robot.footprint_radius_m",
            r.footprint_radius_m,
            MAX_FOOTPRINT_RADIUS_M,
            "m",
        )?;
        let p = &r.pid;
        for (n, v) in [("kp", p.kp), ("ki", p.ki), ("kd", p.kd)] {
            cx.range(
                &format!("robot.pid.{n}"),
                v,
                -MAX_PID_GAIN,
                MAX_PID_GAIN,
                "",
            )?;
        }
        cx.non_negative("robot.pid.min_duty_pct", p.min_duty_pct)?;
        cx.range(
            "robot.pid.max_duty_pct",
            p.max_duty_pct,
            MIN_MAX_DUTY_PCT,
            100.0,
            "%",
        )?;
        if p.min_duty_pct > p.max_duty_pct || p.max_duty_pct > 100.0 {
            return Err(cx.err(
                "robot.pid",
                format!(
                    "need 0 <= min_duty_pct <= max_duty_pct <= 100, got {} and {}",
                    p.min_duty_pct, p.max_duty_pct
                ),
            ));
        }
        self.validate_ackermann(cx)
    }

    /// An Ackermann vehicle: geometry and steering limits (either mode), and a script of
    /// `Steer`, `Navigate` (pure pursuit), `Wait`, `Blackout`, `Kidnap` and `Repeat` steps only.
    fn validate_ackermann(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        let Some(a) = self.robot.kind.ackermann() else {
            return Ok(());
        };
        let f = "robot.kind.Ackermann";
        cx.positive(&format!("{f}.wheelbase_m"), a.wheelbase_m)?;
        cx.at_most(&format!("{f}.wheelbase_m"), a.wheelbase_m, 10.0, "m")?;
        cx.positive(&format!("{f}.max_steer_deg"), a.max_steer_deg)?;
        cx.at_most(&format!("{f}.max_steer_deg"), a.max_steer_deg, 60.0, "°")?;
        cx.positive(&format!("{f}.steer_rate_deg_s"), a.steer_rate_deg_s)?;
        cx.at_most(
            &format!("{f}.steer_rate_deg_s"),
            a.steer_rate_deg_s,
            3600.0,
            "°/s",
        )?;
        cx.non_negative(&format!("{f}.steer_resolution_deg"), a.steer_resolution_deg)?;
        cx.at_most(
            &format!("{f}.steer_resolution_deg"),
            a.steer_resolution_deg,
            10.0,
            "°",
        )?;
        cx.non_negative(&format!("{f}.steer_sigma_deg"), a.steer_sigma_deg)?;
        cx.at_most(
            &format!("{f}.steer_sigma_deg"),
            a.steer_sigma_deg,
            10.0,
            "°",
        )?;
        const STEPS: &str = "an Ackermann vehicle drives Steer(steer_deg, rpm, seconds), \
                             Navigate(…, controller: PurePursuit(lookahead_m: …)), Wait, \
                             Blackout, Kidnap and Repeat only";
        const TURN: &str = "an Ackermann vehicle cannot turn in place: Navigate on a car needs \
                            controller: PurePursuit(lookahead_m: …) (pure pursuit on the bicycle \
                            model)";
        fn first_bad(steps: &[MotionStep], f: &str) -> Option<(String, &'static str)> {
            use crate::spec::motion::Controller;
            steps.iter().enumerate().find_map(|(i, s)| match s {
                MotionStep::Steer { .. }
                | MotionStep::Wait { .. }
                | MotionStep::Blackout { .. }
                | MotionStep::Kidnap { .. }
                | MotionStep::Navigate {
                    controller: Controller::PurePursuit { .. },
                    ..
                } => None,
                MotionStep::Navigate { .. } => Some((format!("{f}[{i}].controller"), TURN)),
                MotionStep::Repeat { steps, .. } => first_bad(steps, &format!("{f}[{i}].steps")),
                _ => Some((format!("{f}[{i}]"), STEPS)),
            })
        }
        if let Some((at, why)) = first_bad(&self.motion, "motion") {
            return Err(cx.err(at, why));
        }
        Ok(())
    }

    fn validate_camera(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        let c = &self.camera;
        if c.width == 0 || c.height == 0 {
            return Err(cx.err(
                "camera",
                format!("image size must be non-zero, got {}x{}", c.width, c.height),
            ));
        }
        for (n, v) in [("width", c.width), ("height", c.height)] {
            if v > MAX_IMAGE_SIDE {
                return Err(cx.err(
                    format!("camera.{n}"),
                    format!("{v} pixels exceed the limit of {MAX_IMAGE_SIDE}"),
                ));
            }
        }
        let pixels = u64::from(c.width) * u64::from(c.height);
        if pixels > MAX_IMAGE_PIXELS {
            return Err(cx.err(
                "camera",
                format!(
                    "{}x{} = {pixels} pixels exceed the limit of {MAX_IMAGE_PIXELS}",
                    c.width, c.height
                ),
            ));
        }
        cx.positive("camera.fx", c.fx)?;
        cx.positive("camera.fy", c.fy)?;
        cx.at_most("camera.fx", c.fx, MAX_FOCAL_PX, "px")?;
        cx.at_most("camera.fy", c.fy, MAX_FOCAL_PX, "px")?;
        let (w, h) = (f64::from(c.width), f64::from(c.height));
        cx.range("camera.cx", c.cx, -w, 2.0 * w, "px (-width, 2·width)")?;
        cx.range("camera.cy", c.cy, -h, 2.0 * h, "px (-height, 2·height)")?;
        for (n, v) in [
            ("k1", c.k1),
            ("k2", c.k2),
            ("p1", c.p1),
            ("p2", c.p2),
            ("k3", c.k3),
        ] {
            cx.range(
                &format!("camera.{n}"),
                v,
                -MAX_DISTORTION_COEFF,
                MAX_DISTORTION_COEFF,
                "",
            )?;
        }
        cx.positive("camera.rate_hz", c.rate_hz)?;
        if c.rate_hz < MIN_CAMERA_RATE_HZ {
            return Err(cx.err(
                "camera.rate_hz",
                format!(
                    "{} Hz is below the limit of {MIN_CAMERA_RATE_HZ} Hz",
                    num(c.rate_hz)
                ),
            ));
        }
        if c.rate_hz > self.physics_hz {
            return Err(cx.err(
                "camera.rate_hz",
                format!("{} Hz exceeds physics_hz {}", c.rate_hz, self.physics_hz),
            ));
        }
        if c.supersample == 0 || c.supersample > MAX_SUPERSAMPLE {
            return Err(cx.err(
                "camera.supersample",
                format!(
                    "must be within [1, {MAX_SUPERSAMPLE}], got {}",
                    c.supersample
                ),
            ));
        }
        let rays = pixels * u64::from(c.supersample).pow(2);
        if rays > MAX_RAYS_PER_FRAME {
            return Err(cx.err(
                "camera.supersample",
                format!(
                    "{}x{} pixels × {}² samples = {rays} rays exceed the limit of {MAX_RAYS_PER_FRAME}",
                    c.width, c.height, c.supersample
                ),
            ));
        }
        cx.non_negative("camera.pixel_noise_sigma", c.pixel_noise_sigma)?;
        cx.non_negative("camera.vignetting", c.vignetting)?;
        let m = &c.mount;
        for (n, v) in [("x_m", m.x_m), ("y_m", m.y_m)] {
            cx.range(
                &format!("camera.mount.{n}"),
                v,
                -MAX_SIZE_M,
                MAX_SIZE_M,
                "m",
            )?;
        }
        for (n, v) in [("yaw_deg", m.yaw_deg), ("pitch_deg", m.pitch_deg)] {
            cx.angle(&format!("camera.mount.{n}"), v)?;
        }
        cx.size("camera.mount.z_m", m.z_m)?;
        cx.non_negative("camera.readout_s", c.readout_s)?;
        if c.readout_s > 1.0 / c.rate_hz {
            return Err(cx.err(
                "camera.readout_s",
                format!(
                    "{} s is longer than the frame period 1/rate_hz = {} s",
                    c.readout_s,
                    1.0 / c.rate_hz
                ),
            ));
        }
        c.timing
            .validate()
            .map_err(|e| cx.err("camera.timing", e.to_string()))?;
        // The sensor section, checked against this camera (frame period, corners, focal length).
        crate::sensor::Sensor::new(
            &c.sensor,
            c.width,
            c.height,
            c.fx,
            c.cx,
            c.cy,
            1.0 / c.rate_hz,
            0,
        )
        .map_err(|e| cx.err(format!("camera.sensor.{}", e.field()), e.message()))?;
        match &c.stereo {
            Some(st) => Self::validate_stereo(cx, c, st),
            None => Ok(()),
        }
    }

    fn validate_stereo(
        cx: &Ctx,
        c: &crate::spec::camera::CameraSpec,
        st: &crate::spec::camera::StereoRigSpec,
    ) -> Result<(), ScenarioError> {
        cx.positive("camera.stereo.baseline_m", st.baseline_m)?;
        for (n, v) in [
            ("dx_m", st.dx_m),
            ("dy_m", st.dy_m),
            ("dz_m", st.dz_m),
            ("roll_deg", st.roll_deg),
            ("pitch_deg", st.pitch_deg),
            ("yaw_deg", st.yaw_deg),
        ] {
            cx.finite(&format!("camera.stereo.{n}"), v)?;
        }
        for (n, v) in [
            ("roll_deg", st.roll_deg),
            ("pitch_deg", st.pitch_deg),
            ("yaw_deg", st.yaw_deg),
        ] {
            if v.abs() > 30.0 {
                return Err(cx.err(
                    format!("camera.stereo.{n}"),
                    format!("misalignment must be within ±30°, got {v}"),
                ));
            }
        }
        if st.baseline_m + st.dx_m <= 0.0 {
            return Err(cx.err(
                "camera.stereo.dx_m",
                "the right camera must stay to the right of the left one (baseline_m + dx_m > 0)",
            ));
        }
        let r = crate::stereo_rig::right_camera_spec(c, st);
        cx.positive("camera.stereo.fx", r.fx)?;
        cx.positive("camera.stereo.fy", r.fy)?;
        for (n, v) in [
            ("cx", r.cx),
            ("cy", r.cy),
            ("k1", r.k1),
            ("k2", r.k2),
            ("p1", r.p1),
            ("p2", r.p2),
            ("k3", r.k3),
        ] {
            cx.finite(&format!("camera.stereo.{n}"), v)?;
        }
        Ok(())
    }

    fn validate_noise(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        cx.non_negative("noise.encoder_sigma_rpm", self.noise.encoder_sigma_rpm)?;
        let max_sigma = MAX_ENCODER_SIGMA_FRACTION_OF_MAX_RPM * self.robot.max_rpm;
        if self.noise.encoder_sigma_rpm > max_sigma {
            return Err(cx.err(
                "noise.encoder_sigma_rpm",
                format!(
                    "{} RPM exceeds the limit of {max_sigma} RPM (robot.max_rpm: noise above the \
                     full-scale wheel speed)",
                    num(self.noise.encoder_sigma_rpm)
                ),
            ));
        }
        cx.positive(
            "noise.wheel_radius_scale.0",
            self.noise.wheel_radius_scale.0,
        )?;
        cx.positive(
            "noise.wheel_radius_scale.1",
            self.noise.wheel_radius_scale.1,
        )?;
        for (n, v) in [
            ("wheel_radius_scale.0", self.noise.wheel_radius_scale.0),
            ("wheel_radius_scale.1", self.noise.wheel_radius_scale.1),
            ("track_scale", self.noise.track_scale),
        ] {
            if !(0.5..=2.0).contains(&v) {
                return Err(cx.err(
                    format!("noise.{n}"),
                    format!("a calibration error must be within [0.5, 2], got {v}"),
                ));
            }
        }
        if let Some(f) = &self.noise.floor_bumps {
            f.validate()
                .map_err(|e| cx.err("noise.floor_bumps", e.to_string()))?;
        }
        Ok(())
    }

    fn rpm_ok(&self, cx: &Ctx, f: &str, rpm: f64) -> Result<(), ScenarioError> {
        cx.positive(f, rpm)?;
        if rpm > self.robot.max_rpm {
            return Err(cx.err(
                f,
                format!(
                    "{} RPM exceeds robot.max_rpm {}",
                    num(rpm),
                    self.robot.max_rpm
                ),
            ));
        }
        Ok(())
    }

    /// A `Kidnap` target: finite coordinates within the world limit, a finite heading, and a
    /// place the robot can stand (clear of every wall and box by its footprint radius).
    fn validate_kidnap(&self, cx: &Ctx, f: &str, to: (f64, f64, f64)) -> Result<(), ScenarioError> {
        cx.coord(&format!("{f}.0"), to.0)?;
        cx.coord(&format!("{f}.1"), to.1)?;
        cx.angle(&format!("{f}.2"), to.2)?;
        let d = crate::nav::map::ObstacleMap::of(&self.world).distance((to.0, to.1));
        let r = self.robot.footprint_radius_m;
        if d <= r {
            return Err(cx.err(
                f,
                format!(
                    "({}, {}) is {d:.3} m from a wall or box, within the footprint radius {r} m: \
                     the robot cannot be put there",
                    to.0, to.1
                ),
            ));
        }
        Ok(())
    }

    /// A `Navigate` step: bounded goal count, goals inside the world's extent and clear of its
    /// inflated obstacles, positive tolerance, look-ahead and cell, a grid of bounded size.
    #[allow(clippy::too_many_arguments)]
    fn validate_navigate(
        &self,
        cx: &Ctx,
        f: &str,
        goals: &[P2],
        tolerance_m: f64,
        controller: &crate::spec::motion::Controller,
        margin_m: f64,
        cell_m: f64,
    ) -> Result<(), ScenarioError> {
        use crate::nav::follow::{plan_bounds, KnownMap, NavSpec};
        use crate::nav::map::{ObstacleMap, MAX_GRID_CELLS};
        use crate::nav::MAX_GOALS;
        use crate::spec::motion::{Controller, PoseSource};
        if goals.is_empty() {
            return Err(cx.err(format!("{f}.goals"), "no goals"));
        }
        if goals.len() > MAX_GOALS {
            return Err(cx.err(
                format!("{f}.goals"),
                format!("{} goals (> {MAX_GOALS})", goals.len()),
            ));
        }
        cx.positive(&format!("{f}.tolerance_m"), tolerance_m)?;
        cx.at_most(&format!("{f}.tolerance_m"), tolerance_m, MAX_SIZE_M, "m")?;
        if let Controller::PurePursuit { lookahead_m } = controller {
            cx.size(&format!("{f}.controller.lookahead_m"), *lookahead_m)?;
        }
        cx.non_negative(&format!("{f}.margin_m"), margin_m)?;
        cx.at_most(&format!("{f}.margin_m"), margin_m, MAX_SIZE_M, "m")?;
        cx.range(&format!("{f}.cell_m"), cell_m, 0.001, 1.0, "m")?;
        let obstacles = ObstacleMap::of(&self.world);
        let extent = obstacles.bounds();
        let inflate = self.robot.footprint_radius_m + margin_m;
        for (k, &g) in goals.iter().enumerate() {
            let gf = format!("{f}.goals[{k}]");
            cx.point(&gf, g)?;
            if let Some(((lx, ly), (hx, hy))) = extent {
                if !(lx..=hx).contains(&g.0) || !(ly..=hy).contains(&g.1) {
                    return Err(cx.err(
                        gf,
                        format!(
                            "({}, {}) is outside the world (walls and boxes span x {lx}..{hx},                              y {ly}..{hy})",
                            g.0, g.1
                        ),
                    ));
                }
            }
            let d = obstacles.distance(g);
            if d <= inflate {
                return Err(cx.err(
                    gf,
                    format!(
                        "({}, {}) is {d:.3} m from a wall or box, within the footprint radius +                          margin_m = {inflate} m: the robot cannot stand there",
                        g.0, g.1
                    ),
                ));
            }
        }
        let spec = NavSpec {
            goals: goals.to_vec(),
            tolerance_m,
            rpm: 1.0,
            on: PoseSource::Ticks,
            controller: *controller,
            margin_m,
            cell_m,
        };
        let map = KnownMap {
            obstacles,
            footprint_m: self.robot.footprint_radius_m,
        };
        let start = (self.robot.start.x_m, self.robot.start.y_m);
        let ((lx, ly), (hx, hy)) = plan_bounds(&map, &spec, start);
        let cells = ((hx - lx) / cell_m).ceil() * ((hy - ly) / cell_m).ceil();
        if !(cells <= MAX_GRID_CELLS as f64) {
            return Err(cx.err(
                format!("{f}.cell_m"),
                format!(
                    "the planning grid over {:.1} m × {:.1} m would have {cells:.3e} cells                      (> {MAX_GRID_CELLS}); use larger cells",
                    hx - lx,
                    hy - ly
                ),
            ));
        }
        Ok(())
    }

    fn validate_step(&self, cx: &Ctx, f: &str, s: &MotionStep) -> Result<(), ScenarioError> {
        let max = self.robot.max_rpm;
        match s {
            MotionStep::Drive {
                left_rpm,
                right_rpm,
                seconds,
            } => {
                for (n, v) in [("left_rpm", *left_rpm), ("right_rpm", *right_rpm)] {
                    cx.finite(&format!("{f}.{n}"), v)?;
                    if v.abs() > max {
                        return Err(cx.err(
                            format!("{f}.{n}"),
                            format!("|{}| RPM exceeds robot.max_rpm {max}", num(v)),
                        ));
                    }
                }
                cx.non_negative(&format!("{f}.seconds"), *seconds)
            }
            MotionStep::Straight { metres, rpm } => {
                cx.finite(&format!("{f}.metres"), *metres)?;
                self.rpm_ok(cx, &format!("{f}.rpm"), *rpm)
            }
            MotionStep::Turn { degrees, rpm } => {
                cx.finite(&format!("{f}.degrees"), *degrees)?;
                self.rpm_ok(cx, &format!("{f}.rpm"), *rpm)
            }
            MotionStep::Arc {
                radius_m,
                degrees,
                rpm,
            } => {
                cx.positive(&format!("{f}.radius_m"), *radius_m)?;
                cx.at_most(&format!("{f}.radius_m"), *radius_m, MAX_COORD_M, "m")?;
                cx.finite(&format!("{f}.degrees"), *degrees)?;
                self.rpm_ok(cx, &format!("{f}.rpm"), *rpm)?;
                let outer = rpm * (1.0 + 0.5 * self.robot.track_m / radius_m);
                if outer > max {
                    return Err(cx.err(
                        f,
                        format!("outer wheel needs {outer:.1} RPM > robot.max_rpm {max}"),
                    ));
                }
                Ok(())
            }
            MotionStep::Waypoints { points, rpm } => {
                if points.is_empty() {
                    return Err(cx.err(format!("{f}.points"), "no waypoints"));
                }
                for (k, p) in points.iter().enumerate() {
                    cx.point(&format!("{f}.points[{k}]"), *p)?;
                }
                self.rpm_ok(cx, &format!("{f}.rpm"), *rpm)
            }
            MotionStep::Navigate {
                goals,
                tolerance_m,
                rpm,
                controller,
                margin_m,
                cell_m,
                ..
            } => {
                self.validate_navigate(cx, f, goals, *tolerance_m, controller, *margin_m, *cell_m)?;
                self.rpm_ok(cx, &format!("{f}.rpm"), *rpm)
            }
            MotionStep::Steer {
                steer_deg,
                rpm,
                seconds,
            } => {
                let Some(a) = self.robot.kind.ackermann() else {
                    return Err(cx.err(f, "Steer needs robot.kind: Ackermann(...)"));
                };
                cx.finite(&format!("{f}.steer_deg"), *steer_deg)?;
                if steer_deg.abs() > a.max_steer_deg {
                    return Err(cx.err(
                        format!("{f}.steer_deg"),
                        format!(
                            "|{}|° exceeds robot.kind.Ackermann.max_steer_deg {}",
                            num(*steer_deg),
                            a.max_steer_deg
                        ),
                    ));
                }
                cx.finite(&format!("{f}.rpm"), *rpm)?;
                let h = 0.5 * self.robot.track_m * steer_deg.to_radians().tan() / a.wheelbase_m;
                if rpm.abs() * (1.0 + h.abs()) > max {
                    return Err(cx.err(
                        format!("{f}.rpm"),
                        format!("the outer rear wheel needs more than robot.max_rpm {max}"),
                    ));
                }
                cx.non_negative(&format!("{f}.seconds"), *seconds)
            }
            MotionStep::Wait { seconds } => cx.non_negative(&format!("{f}.seconds"), *seconds),
            MotionStep::Blackout { seconds } => {
                cx.positive(&format!("{f}.seconds"), *seconds)?;
                cx.at_most(&format!("{f}.seconds"), *seconds, MAX_BLACKOUT_S, "s")
            }
            MotionStep::Kidnap { to } => self.validate_kidnap(cx, &format!("{f}.to"), *to),
            MotionStep::Repeat { steps, .. } => {
                for (k, st) in steps.iter().enumerate() {
                    self.validate_step(cx, &format!("{f}.steps[{k}]"), st)?;
                }
                Ok(())
            }
        }
    }
}
