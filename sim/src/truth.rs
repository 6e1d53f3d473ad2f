//! Ground-truth records of the robot body (never shown to the system under test).
//!
//! World frame: x forward, y left, z up; θ counter-clockwise from world x, wrapped to (−π, π].

/// The true planar state of the robot body (axle midpoint) at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyTruth {
    /// World x, metres.
    pub x_m: f64,
    /// World y, metres.
    pub y_m: f64,
    /// Heading, radians in (−π, π].
    pub theta_rad: f64,
    /// Forward speed (along body x), m/s.
    pub v_mps: f64,
    /// Yaw rate, rad/s.
    pub omega_radps: f64,
}

/// A time-stamped truth sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TruthSample {
    /// Simulation time, seconds.
    pub t_s: f64,
    /// The state.
    pub truth: BodyTruth,
}

/// A trajectory of truth samples in increasing time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TruthTrack {
    samples: Vec<TruthSample>,
}

impl TruthTrack {
    /// An empty track.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a sample; samples not later than the last one are ignored.
    pub fn push(&mut self, t_s: f64, truth: BodyTruth) {
        if self.samples.last().is_none_or(|s| t_s > s.t_s) {
            self.samples.push(TruthSample { t_s, truth });
        }
    }

    /// All samples.
    pub fn samples(&self) -> &[TruthSample] {
        &self.samples
    }

    /// Linearly interpolated pose (x, y, θ) at `t_s` (θ along the shorter way); None outside
    /// the recorded interval.
    pub fn pose_at(&self, t_s: f64) -> Option<(f64, f64, f64)> {
        let i = self.samples.partition_point(|s| s.t_s < t_s);
        let b = self.samples.get(i)?;
        if b.t_s == t_s || i == 0 {
            return (b.t_s == t_s).then_some((b.truth.x_m, b.truth.y_m, b.truth.theta_rad));
        }
        let a = &self.samples[i - 1];
        let u = (t_s - a.t_s) / (b.t_s - a.t_s);
        let dth = crate::robot::kinematics::wrap_angle(b.truth.theta_rad - a.truth.theta_rad);
        Some((
            a.truth.x_m + u * (b.truth.x_m - a.truth.x_m),
            a.truth.y_m + u * (b.truth.y_m - a.truth.y_m),
            crate::robot::kinematics::wrap_angle(a.truth.theta_rad + u * dth),
        ))
    }

    /// Total path length of the track, metres.
    pub fn path_length_m(&self) -> f64 {
        self.samples
            .windows(2)
            .map(|w| (w[1].truth.x_m - w[0].truth.x_m).hypot(w[1].truth.y_m - w[0].truth.y_m))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_across_the_angle_wrap() {
        let mut tr = TruthTrack::new();
        let b = |x: f64, th: f64| BodyTruth {
            x_m: x,
            theta_rad: th,
            ..Default::default()
        };
        tr.push(0.0, b(0.0, 3.0));
        tr.push(1.0, b(1.0, -3.0));
        tr.push(1.0, b(9.0, 0.0)); // ignored: not later
        let (x, _, th) = tr.pose_at(0.5).unwrap_or_default();
        assert!((x - 0.5).abs() < 1e-12);
        assert!((th.abs() - std::f64::consts::PI).abs() < 1e-9);
        assert!(tr.pose_at(1.5).is_none() && tr.pose_at(-0.1).is_none());
        assert!((tr.path_length_m() - 1.0).abs() < 1e-12);
    }
}
