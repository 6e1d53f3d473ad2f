//! # Wheel odometry (thesis §2.1, §2.3, §5.6)
//!
//! What the robot's SLAM sees from its wheels: per-window encoder readings ([`encoder`]), the
//! exact differential-drive arc update with its first-order covariance propagation
//! ([`model`], [`dead_reckoning`]), the Ackermann (bicycle) odometry of a car-like vehicle
//! ([`ackermann`]) and covariance ellipses for plotting ([`ellipse`]).
//!
//! Frames: world x forward, y left, z up; the robot body frame has x forward, y left, and the
//! heading θ is measured counter-clockwise from world x. Poses are SE(2) ([`crate::se2::Se2`], metres and radians).

/// Ackermann (car-like) odometry (§2.2, Eq 2.2, 2.26, 5.4–5.6).
pub mod ackermann;
/// Encoder dead reckoning with covariance propagation (§2.1, §5.6, Eq 2.30, 5.4–5.6).
pub mod dead_reckoning;
/// Covariance ellipses of the position (Eq 5.7).
pub mod ellipse;
/// Encoder readings and robot geometry (§5.6).
pub mod encoder;
/// The exact differential-drive arc update and its Jacobians (Eq 2.2, 2.23–2.30, 5.4–5.6).
pub mod model;

pub use ackermann::{AckermannConfig, AckermannModel, AckermannReading};
pub use dead_reckoning::DeadReckoning;
pub use ellipse::{covariance_ellipse, Ellipse, CHI2_2DOF_95};
pub use encoder::{rpm_to_rad_s, RobotGeometry, WheelReading};
pub use model::{BodyIncrement, DiffDriveModel};
