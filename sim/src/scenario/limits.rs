//! Bounds on what a scenario may ask for, checked up front by [`Scenario::validate`].
//!
//! Every value that sizes an allocation (image and texture dimensions, shape counts, steps) has a
//! count limit, every physical value a plausibility range, and the whole motion script a limit on
//! simulated time ([`Limits::max_sim_seconds`], raised with `--max-sim-seconds`). Each bound is a
//! named constant documenting why it is where it is; an input outside one is refused with an
//! error naming the field and the bound instead of aborting on an allocation, panicking or running
//! forever.

use crate::spec::motion::MotionStep;
use crate::spec::P2;

use crate::spec::scenario::Scenario;

/// Highest physics rate, Hz. Every simulated second costs `physics_hz` steps; 10 kHz is 50× the
/// default 200 Hz and 10× what robotics simulators usually run, so an hour of robot time stays a
/// bounded 36 M steps.
pub const MAX_PHYSICS_HZ: f64 = 10_000.0;

/// Largest image side, pixels (camera width and height). 8192 covers every webcam and machine
/// vision sensor in use (an 8K frame is 7680 wide); per-pixel buffers of that side stay well under
/// a gigabyte.
pub const MAX_IMAGE_SIDE: u32 = 8192;

/// Largest camera image, pixels: 16 Mpx (4096 × 4096). The renderer keeps a gray image, an f32
/// depth map and per-row sample buffers per frame, and the SLAM an image pyramid: about 10 bytes
/// per pixel, so a frame stays under 200 MB (the 640 × 480 thesis camera has 0.3 Mpx).
pub const MAX_IMAGE_PIXELS: u64 = 4096 * 4096;

/// Largest supersampling factor per axis. 8 × 8 = 64 rays per pixel is far beyond what
/// antialiasing needs (the calibration scene uses 4).
pub const MAX_SUPERSAMPLE: u32 = 8;

/// Largest number of rays per frame (pixels × supersample²): 64 M. The ray table stores 12 bytes
/// per ray (768 MB at the limit), under the 2 GiB any single allocation may take.
pub const MAX_RAYS_PER_FRAME: u64 = 64 << 20;

/// Lowest camera rate, Hz: one frame every 10 s. Below that a scenario is not a video sequence,
/// and the frame period sizes the motion history the simulation keeps.
pub const MIN_CAMERA_RATE_HZ: f64 = 0.1;

/// Largest focal length, pixels. 10⁵ px on a sensor of at most [`MAX_IMAGE_SIDE`] pixels is a
/// field of view under 5°, the longest telephoto a ground robot would carry.
pub const MAX_FOCAL_PX: f64 = 1e5;

/// Largest |angle| of a pose or a mount in the file, degrees: ten turns. Angles are wrapped
/// after conversion to radians; beyond 10⁶ degrees sin/cos lose all precision, and no heading is
/// written as more than a few turns.
pub const MAX_ANGLE_DEG: f64 = 3600.0;

/// Largest |distortion coefficient| (k1, k2, k3, p1, p2). Real lenses have |k| < 10 (the thesis
/// camera's k2 is 0.48); 1000 leaves room for fisheye-like fits while keeping the polynomial
/// finite over the image.
pub const MAX_DISTORTION_COEFF: f64 = 1000.0;

/// Largest |coordinate| of anything in the world (walls, boxes, quads, the start pose,
/// waypoints), metres. The renderer works in f32, whose resolution at 1 km is 0.06 mm; beyond
/// that textures and depths lose precision, and no indoor test world is that large.
pub const MAX_COORD_M: f64 = 1000.0;

/// Longest `Blackout` step, seconds (a camera dark for longer is a broken camera, not a test of
/// relocalization).
pub const MAX_BLACKOUT_S: f64 = 600.0;

/// Largest height or size of a wall, box, quad or ceiling, metres.
pub const MAX_SIZE_M: f64 = 100.0;

/// Wheel diameter range, metres: 1 cm (a toy robot) to 2 m (a large agricultural wheel). The
/// thesis robot has 80 mm wheels.
pub const WHEEL_DIAMETER_RANGE_M: (f64, f64) = (0.01, 2.0);

/// Track (distance between the wheel contact points) range, metres: 2 cm to 5 m.
pub const TRACK_RANGE_M: (f64, f64) = (0.02, 5.0);

/// Highest wheel speed at full duty, RPM. 10 000 RPM is a fast gearless motor; a wheel of the
/// largest diameter would then go 1 km/s, and a faster wheel skips encoder ticks between steps.
pub const MAX_RPM: f64 = 10_000.0;

/// Longest motor time constant, seconds. A motor that needs more than 10 s to reach its speed
/// never reaches it within a motion step.
pub const MAX_MOTOR_TAU_S: f64 = 10.0;

/// Most encoder ticks per wheel turn: 2²⁰ (about a million; real encoders have 12–4096 lines ×
/// 4 edges, the thesis robot 1788).
pub const MAX_TICKS_PER_REV: u32 = 1 << 20;

/// Robot mass range, kg: 10 g to 1 t.
pub const MASS_RANGE_KG: (f64, f64) = (0.01, 1000.0);

/// Largest wheel–floor friction coefficient μ. Rubber on dry concrete is about 1, but a huge μ
/// is the legitimate way to ask the Dynamic model for no slip (`sim/tests/kinematics.rs` uses
/// 50); 1000 keeps the grip impulses finite.
pub const MAX_FRICTION_MU: f64 = 1000.0;

/// Largest footprint radius, metres.
pub const MAX_FOOTPRINT_RADIUS_M: f64 = 5.0;

/// Lowest `pid.max_duty_pct`: with less than 1 % of the supply the motors barely turn and a
/// distance-based step would never end.
pub const MIN_MAX_DUTY_PCT: f64 = 1.0;

/// Largest |PID gain| (% duty per RPM, per RPM·s, per RPM/s); the thesis gains are below 1.
pub const MAX_PID_GAIN: f64 = 1000.0;

/// Largest encoder noise σ as a fraction of `robot.max_rpm`: noise larger than the full-scale
/// wheel speed is not a speed measurement.
pub const MAX_ENCODER_SIGMA_FRACTION_OF_MAX_RPM: f64 = 1.0;

/// Most shapes in one `Poster` texture. Each shape is rasterised on the poster's pixmap; the
/// standard scenarios use 20–350, and 10 000 takes about a second to draw.
pub const MAX_POSTER_SHAPES: u32 = 10_000;

/// Nominal speed of the axle midpoint with both wheels at `rpm`, m/s.
fn speed_mps(rpm: f64, wheel_diameter_m: f64) -> f64 {
    rpm.abs() / 60.0 * std::f64::consts::PI * wheel_diameter_m
}

impl Scenario {
    /// The time the motion script takes if every wheel turns exactly at its set point from the
    /// start (no motor lag, no slip, no noise), seconds: a lower bound on the simulated time.
    /// Returns the total and, for each top-level step, the cumulative time at its end.
    pub fn nominal_duration_s(&self) -> (f64, Vec<f64>) {
        let d = self.robot.wheel_diameter_m;
        let track = self.robot.track_m;
        let start = (self.robot.start.x_m, self.robot.start.y_m);
        let mut pos = start;
        let mut total = 0.0;
        let mut ends = Vec::with_capacity(self.motion.len());
        for s in &self.motion {
            total += step_duration_s(s, d, track, &mut pos);
            ends.push(total);
        }
        (total, ends)
    }
}

/// Nominal duration of one step, seconds; `pos` tracks the waypoint legs' start points.
fn step_duration_s(s: &MotionStep, d: f64, track: f64, pos: &mut P2) -> f64 {
    match s {
        MotionStep::Drive { seconds, .. }
        | MotionStep::Steer { seconds, .. }
        | MotionStep::Wait { seconds }
        | MotionStep::Blackout { seconds } => *seconds,
        MotionStep::Kidnap { .. } => 0.0,
        MotionStep::Straight { metres, rpm } => metres.abs() / speed_mps(*rpm, d),
        MotionStep::Turn { degrees, rpm } => {
            degrees.to_radians().abs() * 0.5 * track / speed_mps(*rpm, d)
        }
        MotionStep::Arc {
            radius_m,
            degrees,
            rpm,
        } => radius_m * degrees.to_radians().abs() / speed_mps(*rpm, d),
        MotionStep::Waypoints { points, rpm } => {
            let v = speed_mps(*rpm, d);
            let mut t = 0.0;
            for p in points {
                t += (p.0 - pos.0).hypot(p.1 - pos.1) / v;
                *pos = *p;
            }
            t
        }
        MotionStep::Navigate { goals, rpm, .. } => {
            let v = speed_mps(*rpm, d);
            let mut t = 0.0;
            for p in goals {
                t += (p.0 - pos.0).hypot(p.1 - pos.1) / v;
                *pos = *p;
            }
            t
        }
        MotionStep::Repeat { times, steps } => {
            let mut once = 0.0;
            for st in steps {
                once += step_duration_s(st, d, track, pos);
            }
            once * f64::from(*times)
        }
    }
}
