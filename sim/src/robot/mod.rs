//! The differential-drive robot: ideal kinematics, Rapier slip dynamics, motors, wheel-speed
//! PID and encoders (thesis §2.3, §5.1, §5.6).

/// The Ackermann (car-like) vehicle.
pub mod ackermann;
/// Wheel–floor slip model.
pub mod dynamics;
/// Incremental wheel encoder.
pub mod encoder;
/// Exact ideal differential-drive kinematics (thesis §2.3, Eq 2.23–2.30).
pub mod kinematics;
/// First-order DC motor model.
pub mod motor;
/// Wheel-speed PID controller, velocity (incremental) form, run at the encoder rate (10 Hz).
pub mod pid;

pub use kinematics::Pose2;
