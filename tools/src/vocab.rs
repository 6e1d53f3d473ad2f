//! The place-recognition vocabulary: training from the images of training scenarios (never the
//! test worlds), the versioned file, and the default vocabulary shipped with the project
//! (`scenarios/vocab/default.voc`, trained by `twin vocab train` on `scenarios/training/`).

use std::path::Path;

use anyhow::{Context, Result};
use slam::place::{vocabulary::VocabConfig, Vocabulary};
use slam::Descriptor;

use crate::source::Twin;

/// The shipped default vocabulary (thesis layout: k = 10, L = 2).
pub const DEFAULT_VOCABULARY: &[u8] = include_bytes!("../../scenarios/vocab/default.voc");

/// Loads the shipped default vocabulary.
pub fn default_vocabulary() -> Result<Vocabulary> {
    Vocabulary::load(&mut &DEFAULT_VOCABULARY[..])
        .context("loading the embedded default vocabulary")
}

/// Descriptors of every `stride`-th rendered frame of a scenario, one list per frame.
pub fn scenario_descriptors(
    path: &Path,
    stride: usize,
    features: &slam::features::FeatureConfig,
) -> Result<Vec<Vec<Descriptor>>> {
    let s = sim::spec::scenario::Scenario::from_path(path)?;
    let mut twin = Twin::new(s, true)?;
    let mut out = Vec::new();
    while let Some(f) = twin.next_frame()? {
        if f.tick.index % stride.max(1) as u64 != 0 {
            continue;
        }
        let Some(img) = f.image else { continue };
        let img = crate::bridge::gray(&img)?;
        let (_, d) = slam::features::detect_and_describe(&img, features)?;
        if !d.is_empty() {
            out.push(d);
        }
    }
    Ok(out)
}

/// Trains a vocabulary from training scenarios.
pub fn train(scenarios: &[&Path], stride: usize, cfg: &VocabConfig) -> Result<Vocabulary> {
    let features = slam::features::FeatureConfig::default();
    let mut per_image = Vec::new();
    for p in scenarios {
        per_image.extend(
            scenario_descriptors(p, stride, &features)
                .with_context(|| format!("rendering {}", p.display()))?,
        );
    }
    Ok(Vocabulary::train(&per_image, cfg)?)
}
