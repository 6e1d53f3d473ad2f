//! The `camera: (timing: (...))` section: the mean and spread of the delay from a frame's
//! readout to its timestamp, and the probability that a frame is lost. The model that draws
//! them is [`crate::timing`]. Units: seconds, a probability.

use serde::{Deserialize, Serialize};

/// The `camera: (timing: (...))` section. All zero (the default): frames are stamped at their
/// capture time and none is dropped.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TimingSpec {
    /// Mean transfer delay from the end of the frame's readout to its timestamp, seconds.
    #[serde(default)]
    pub latency_s: f64,
    /// Standard deviation of that delay, seconds (needs `latency_s` > 0).
    #[serde(default)]
    pub jitter_s: f64,
    /// Probability that a frame never reaches the SLAM, in [0, 1).
    #[serde(default)]
    pub drop_rate: f64,
}
