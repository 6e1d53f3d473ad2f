//! The robot: the differential drive's ideal kinematics, Rapier slip dynamics, motors,
//! wheel-speed PID and encoders (thesis §2.3, §5.1, §5.6), and the Ackermann car's kinematics
//! and tyre grip (§2.2).

pub mod ackermann;
pub mod car_dynamics;
pub mod dynamics;
pub mod encoder;
pub mod kinematics;
pub mod motor;
pub mod pid;

pub use kinematics::Pose2;
