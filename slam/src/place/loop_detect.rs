//! Loop-closure candidates from bag-of-words similarity (thesis §3.5).
//!
//! Each processed frame is quantized with the vocabulary, compared (Eq 3.47) against the
//! database of earlier frames, and then stored. A stored frame becomes a candidate when
//! * its id is older than the query by more than `exclude_recent` (frames whose id satisfies
//!   `query − id ≤ exclude_recent` are skipped: they look alike merely because the robot has
//!   barely moved), and
//! * its score is at least `min_score` (thesis: 0.85).
//!
//! Optional normalization (`normalize_by_previous`, as in DBoW2): the score becomes
//! s(q, c) / s(q, q_prev), the raw similarity divided by the similarity of the query to the
//! previously processed frame — the best score one can expect for this kind of scene. It can
//! exceed 1; the threshold then applies to the ratio, and no candidate is reported when
//! s(q, q_prev) < `min_previous_similarity` (the ratio would be meaningless), nor for the first
//! frame. Candidates are returned by decreasing score for geometric verification (two-view
//! RANSAC by the caller).

use super::bow::{BowVector, Weighting};
use super::database::Database;
use super::vocabulary::Vocabulary;
use super::{PlaceError, PlaceId};
use crate::Descriptor;

/// Loop-detection settings.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConfig {
    /// Minimum score of a candidate (raw Eq 3.47 similarity, or the ratio when normalizing).
    pub min_score: f64,
    /// Frames with `query_id − id ≤ exclude_recent` are never candidates.
    pub exclude_recent: usize,
    /// At most this many candidates per frame (best first).
    pub max_candidates: usize,
    /// Word weighting of the bag-of-words vectors.
    pub weighting: Weighting,
    /// Divide scores by the similarity to the previous frame (see module docs).
    pub normalize_by_previous: bool,
    /// With normalization, skip frames whose similarity to the previous frame is below this.
    pub min_previous_similarity: f64,
}

impl Default for LoopConfig {
    /// Thesis threshold 0.85, 20 recent frames excluded, 5 candidates, TF weighting, no
    /// normalization (minimum previous similarity 0.05 if it is enabled).
    fn default() -> Self {
        Self {
            min_score: 0.85,
            exclude_recent: 20,
            max_candidates: 5,
            weighting: Weighting::Tf,
            normalize_by_previous: false,
            min_previous_similarity: 0.05,
        }
    }
}

/// A frame pair proposed for geometric verification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopCandidate {
    /// Id of the frame being processed.
    pub query: PlaceId,
    /// Id of the earlier frame it resembles.
    pub match_id: PlaceId,
    /// Its score (raw similarity, or the normalized ratio when enabled).
    pub score: f64,
}

/// Vocabulary + database + settings: feed frames in id order, get loop candidates.
#[derive(Debug, Clone)]
pub struct LoopDetector {
    vocabulary: Vocabulary,
    database: Database,
    config: LoopConfig,
    previous: Option<(PlaceId, BowVector)>,
}

impl LoopDetector {
    /// A detector with an empty database. Errors on a non-finite or negative threshold or
    /// minimum previous similarity.
    pub fn new(vocabulary: Vocabulary, config: LoopConfig) -> Result<Self, PlaceError> {
        if !(config.min_score.is_finite() && config.min_score >= 0.0) {
            return Err(PlaceError::InvalidConfig(
                "min_score must be finite and ≥ 0",
            ));
        }
        let p = config.min_previous_similarity;
        if !(p.is_finite() && p >= 0.0) {
            return Err(PlaceError::InvalidConfig(
                "min_previous_similarity must be finite and ≥ 0",
            ));
        }
        Ok(Self {
            vocabulary,
            database: Database::new(),
            config,
            previous: None,
        })
    }

    /// Query the database with this frame, then store it. Frame ids must strictly increase.
    pub fn process(
        &mut self,
        frame_id: PlaceId,
        descriptors: &[Descriptor],
    ) -> Result<Vec<LoopCandidate>, PlaceError> {
        if let Some((previous, _)) = &self.previous {
            if frame_id <= *previous {
                return Err(PlaceError::NonIncreasingFrame {
                    id: frame_id,
                    previous: *previous,
                });
            }
        }
        let bow = self
            .vocabulary
            .transform(descriptors, self.config.weighting);
        let norm = if self.config.normalize_by_previous {
            match &self.previous {
                Some((_, prev)) => {
                    let s = bow.similarity(prev);
                    (s >= self.config.min_previous_similarity && s > 0.0).then_some(s)
                }
                None => None,
            }
        } else {
            Some(1.0)
        };
        let gap = self.config.exclude_recent.saturating_add(1);
        let candidates = match norm {
            Some(norm) => self
                .database
                .query_older(&bow, self.config.max_candidates, frame_id, gap)
                .into_iter()
                .map(|(id, s)| LoopCandidate {
                    query: frame_id,
                    match_id: id,
                    score: s / norm,
                })
                .filter(|c| c.score >= self.config.min_score)
                .collect(),
            None => Vec::new(),
        };
        self.database.add(frame_id, &bow)?;
        self.previous = Some((frame_id, bow));
        Ok(candidates)
    }

    /// The best stored matches of a frame (by raw similarity) without thresholding or storing
    /// it, honoring `exclude_recent` relative to `frame_id`.
    pub fn scores(
        &self,
        frame_id: PlaceId,
        descriptors: &[Descriptor],
        n: usize,
    ) -> Vec<(PlaceId, f64)> {
        let bow = self
            .vocabulary
            .transform(descriptors, self.config.weighting);
        let gap = self.config.exclude_recent.saturating_add(1);
        self.database.query_older(&bow, n, frame_id, gap)
    }

    /// The vocabulary.
    pub fn vocabulary(&self) -> &Vocabulary {
        &self.vocabulary
    }

    /// The database of processed frames.
    pub fn database(&self) -> &Database {
        &self.database
    }

    /// The settings.
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }
}
