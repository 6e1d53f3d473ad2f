//! Inverted-index image database for bag-of-words queries (thesis §3.5.1).
//!
//! For every word the index keeps the posting list of (image, weight) of the stored images that
//! contain it. A query accumulates Eq 3.47 in its sparse form, s = Σ_common min(q_w, d_w), by
//! walking only the posting lists of the query's words, so it costs the number of postings in
//! common rather than one comparison per stored image. Scores are summed in increasing word
//! order, exactly as [`BowVector::similarity`] does, so they are bit-identical to brute force.

use std::collections::HashMap;

use super::bow::BowVector;
use super::{PlaceError, PlaceId};

/// An inverted index of bag-of-words vectors keyed by image id.
#[derive(Debug, Clone, Default)]
pub struct Database {
    /// word → postings (internal slot, weight), slots increasing.
    postings: Vec<Vec<(u32, f64)>>,
    /// slot → image id.
    ids: Vec<PlaceId>,
    /// image id → slot.
    slots: HashMap<PlaceId, u32>,
}

impl Database {
    /// An empty database.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of stored images.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// True when no image is stored.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Store an image's vector under `image_id`. Errors on a repeated id or more than u32::MAX
    /// images.
    pub fn add(&mut self, image_id: PlaceId, bow: &BowVector) -> Result<(), PlaceError> {
        if self.slots.contains_key(&image_id) {
            return Err(PlaceError::DuplicateId(image_id));
        }
        let slot = u32::try_from(self.ids.len())
            .map_err(|_| PlaceError::InvalidConfig("database full (u32::MAX images)"))?;
        self.ids.push(image_id);
        self.slots.insert(image_id, slot);
        for &(w, v) in bow.entries() {
            let w = w as usize;
            if w >= self.postings.len() {
                self.postings.resize_with(w + 1, Vec::new);
            }
            self.postings[w].push((slot, v));
        }
        Ok(())
    }

    /// The `max_results` stored images most similar to `query` (Eq 3.47), skipping ids for which
    /// `exclude(id)` is true and images sharing no word with the query (score 0). Sorted by
    /// decreasing score, ties by increasing id.
    pub fn query(
        &self,
        query: &BowVector,
        max_results: usize,
        exclude: impl Fn(PlaceId) -> bool,
    ) -> Vec<(PlaceId, f64)> {
        if max_results == 0 || self.ids.is_empty() {
            return Vec::new();
        }
        let mut score = vec![0.0f64; self.ids.len()];
        let mut touched: Vec<u32> = Vec::new();
        for &(w, q) in query.entries() {
            let Some(list) = self.postings.get(w as usize) else {
                continue;
            };
            for &(slot, v) in list {
                let s = &mut score[slot as usize];
                if *s == 0.0 {
                    touched.push(slot);
                }
                *s += q.min(v);
            }
        }
        let mut out: Vec<(PlaceId, f64)> = touched
            .into_iter()
            .map(|slot| {
                (
                    self.ids[slot as usize],
                    score[slot as usize].clamp(0.0, 1.0),
                )
            })
            .filter(|&(id, _)| !exclude(id))
            .collect();
        let by_rank = |a: &(PlaceId, f64), b: &(PlaceId, f64)| {
            b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0))
        };
        if out.len() > max_results {
            out.select_nth_unstable_by(max_results - 1, by_rank);
            out.truncate(max_results);
        }
        out.sort_unstable_by(by_rank);
        out
    }

    /// [`Database::query`] excluding the ids within `min_gap` of `current_id`
    /// (keeps ids with `id + min_gap <= current_id`, i.e. older frames only).
    pub fn query_older(
        &self,
        query: &BowVector,
        max_results: usize,
        current_id: PlaceId,
        min_gap: usize,
    ) -> Vec<(PlaceId, f64)> {
        self.query(query, max_results, |id| {
            id.0.checked_add(min_gap).is_none_or(|v| v > current_id.0)
        })
    }
}
