//! The robot: the differential drive's ideal kinematics, Rapier slip dynamics, motors,
//! wheel-speed PID and encoders (thesis §2.3, §5.1, §5.6), and the Ackermann car's kinematics
//! and tyre grip (§2.2).

/// The Ackermann (car-like) vehicle.
pub mod ackermann;
/// The Ackermann car's Rapier dynamics: driven rear axle and steered front wheel under friction circles (§2.2).
pub mod car_dynamics;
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
