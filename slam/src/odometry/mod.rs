//! # Wheel odometry (thesis §2.1, §2.3, §5.6)
//!
//! What the robot's SLAM sees from its wheels: per-window encoder readings ([`encoder`]), the
//! exact differential-drive arc update with its first-order covariance propagation
//! ([`model`], [`dead_reckoning`]), the Ackermann (bicycle) odometry of a car-like vehicle
//! ([`ackermann`]) and covariance ellipses for plotting ([`ellipse`]).
//!
//! Frames: world x forward, y left, z up; the robot body frame has x forward, y left, and the
//! heading θ is measured counter-clockwise from world x. Poses are SE(2) ([`crate::se2::Se2`], metres and radians).

pub mod ackermann;
pub mod dead_reckoning;
pub mod ellipse;
pub mod encoder;
pub mod model;

pub use ackermann::{AckermannModel, AckermannReading};
pub use dead_reckoning::DeadReckoning;
pub use ellipse::{covariance_ellipse, Ellipse, CHI2_2DOF_95};
pub use encoder::{rpm_to_rad_s, RobotGeometry, WheelReading};
pub use model::{BodyIncrement, DiffDriveModel};
