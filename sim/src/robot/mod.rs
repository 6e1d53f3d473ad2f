//! The differential-drive robot: ideal kinematics, Rapier slip dynamics, motors, wheel-speed
//! PID and encoders (thesis §2.3, §5.1, §5.6).

pub mod ackermann;
pub mod dynamics;
pub mod encoder;
pub mod kinematics;
pub mod motor;
pub mod pid;

pub use kinematics::Pose2;
