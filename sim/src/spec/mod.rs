//! Every serde schema type of a scenario file, one module per section.
//!
//! These are the values the RON file deserialises into, with their defaults; nothing here runs a
//! model. Runtime modules depend on specs and specs on nothing outside `spec`: the range checks
//! (`validate`) and every model that consumes a spec live beside the model ([`crate::scenario`]
//! loads and validates, [`crate::sensor`], [`crate::timing`], [`crate::floor`] check their own
//! sections).
//!
//! Frames and units: world x forward, y left, z up; camera optical frame x right, y down,
//! z forward; metres and seconds; degrees in the file, radians inside the simulator.

/// A point in the floor plane (world x forward, y left), metres.
pub type P2 = (f64, f64);

/// The `camera:` section: intrinsics, distortion, mount, stereo partner, image formation (§4.2).
pub mod camera;
/// The `motion:` section: the motion script (§5.6 runs) and the `Navigate` step's vocabulary.
pub mod motion;
/// The `noise:` section: encoder noise, calibration errors (§2.3, UMBmark) and floor roughness.
pub mod noise;
/// The `robot:` section: wheels, motors, encoders, PID, body model and vehicle kind (§2.1–2.3, §5.1).
pub mod robot;
/// The whole scenario file and the limits it is checked against.
pub mod scenario;
/// The `camera: (sensor: …)` section: exposure, vignetting, photon noise, defocus, MJPEG.
pub mod sensor;
/// A surface texture: uniform, checker, noise, poster, bricks or PNG.
pub mod texture;
/// The `camera: (timing: …)` section: delivery delay, jitter and frame drops.
pub mod timing;
/// The `world:` section: walls, boxes, quads, floor and ceiling.
pub mod world;
