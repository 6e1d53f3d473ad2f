//! The `twin` subcommands, one module each.

/// `twin calibrate`: camera calibration from checkerboard views (thesis §4.2, §5.3).
pub mod calibrate;
/// `twin eval`: an external estimator's trajectory scored against a twin export or run.
pub mod eval;
/// `twin export`: synthetic datasets in the TUM, EuRoC, KITTI and MCAP layouts.
pub mod export;
/// `twin features`: FAST corners and BRIEF descriptors of an image (thesis §4.1).
pub mod features;
/// `twin graph optimize`: a g2o / TORO pose graph solved (thesis §3.3, §5.6).
pub mod graph;
/// `twin match --save-matches`: the same-data fixture of cross-checked matches and calibration.
pub mod match_fixture;
/// `twin match`: BRIEF matches, the F / E / H model chosen by GRIC, R and t (thesis Figure 26).
pub mod matching;
/// `twin reality`: the twin-vs-thesis table over seeds of `thesis_real`, and its ablations.
pub mod reality;
/// `twin render`: camera frames (PNG), depth (16-bit PNG) and each frame's ground truth.
pub mod render;
/// `twin run`: a scenario driven and the SLAM measured against ground truth.
pub mod run;
/// `twin sim`: the simulation without rendering: ground truth and encoder windows as CSV.
pub mod sim;
/// `twin stereo`: rectification, disparity and depth of one stereo frame (thesis §4.3).
pub mod stereo;
/// `twin sweep`: parameter studies, their shards, merge and summary.
pub mod sweep;
/// `twin vocab train`: a bag-of-words vocabulary from scenarios' frames (thesis §5.4).
pub mod vocab;
