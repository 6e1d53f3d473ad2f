//! Bag-of-words vectors and the image similarity of Eq 3.47 (thesis §3.5.1).
//!
//! An image's descriptors are quantized to word ids; its vector holds, per word, the term
//! frequency (count / total, [`Weighting::Tf`] — the thesis histogram) or term frequency × IDF
//! ([`Weighting::TfIdf`]), stored sparse as `(word, weight)` sorted by word, zero weights
//! dropped, and L1-normalized (Σ weight = 1).
//!
//! Eq 3.47: s(a, b) = 1 − ½ ‖a/|a| − b/|b|‖₁ ∈ [0, 1], 1 for identical histograms, 0 for
//! disjoint ones. For non-negative L1-normalized a, b, |a_w − b_w| = a_w + b_w − 2 min(a_w, b_w),
//! so ‖a − b‖₁ = 2 − 2 Σ_w min(a_w, b_w) and s = Σ_w min(a_w, b_w), a sum over the words in
//! common only. An empty (all-zero) vector has similarity 0 to everything (no evidence).

use super::PlaceError;

/// How word occurrences are weighted before L1 normalization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weighting {
    /// Term frequency: the plain histogram of the thesis.
    #[default]
    Tf,
    /// Term frequency × inverse document frequency of the vocabulary.
    TfIdf,
}

/// A sparse, L1-normalized bag-of-words vector.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BowVector {
    entries: Vec<(u32, f64)>,
}

impl BowVector {
    /// Build from the word ids of one image's descriptors. With [`Weighting::TfIdf`], `idf`
    /// gives the weight of each word id (ids beyond it get weight 0); it is ignored for TF.
    pub fn from_words(words: &[u32], weighting: Weighting, idf: &[f64]) -> Self {
        let mut sorted = words.to_vec();
        sorted.sort_unstable();
        let mut entries: Vec<(u32, f64)> = Vec::new();
        for w in sorted {
            match entries.last_mut() {
                Some(last) if last.0 == w => last.1 += 1.0,
                _ => entries.push((w, 1.0)),
            }
        }
        if weighting == Weighting::TfIdf {
            for e in &mut entries {
                let f = idf.get(e.0 as usize).copied().unwrap_or(0.0);
                e.1 *= if f.is_finite() && f > 0.0 { f } else { 0.0 };
            }
        }
        Self::normalized(entries)
    }

    /// Build from arbitrary non-negative weights (any order; repeated words are summed), then
    /// L1-normalize. Errors on a negative or non-finite weight.
    pub fn from_weights(mut weights: Vec<(u32, f64)>) -> Result<Self, PlaceError> {
        if weights.iter().any(|&(_, v)| !v.is_finite() || v < 0.0) {
            return Err(PlaceError::InvalidBow("weight negative or non-finite"));
        }
        weights.sort_by_key(|e| e.0);
        let mut entries: Vec<(u32, f64)> = Vec::with_capacity(weights.len());
        for (w, v) in weights {
            match entries.last_mut() {
                Some(last) if last.0 == w => last.1 += v,
                _ => entries.push((w, v)),
            }
        }
        Ok(Self::normalized(entries))
    }

    fn normalized(mut entries: Vec<(u32, f64)>) -> Self {
        entries.retain(|e| e.1 > 0.0);
        let total: f64 = entries.iter().map(|e| e.1).sum();
        if !(total.is_finite() && total > 0.0) {
            return Self::default();
        }
        for e in &mut entries {
            e.1 /= total;
        }
        Self { entries }
    }

    /// The `(word, weight)` entries, sorted by word, all weights > 0, summing to 1 (or empty).
    pub fn entries(&self) -> &[(u32, f64)] {
        &self.entries
    }

    /// Number of distinct words.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the image produced no (weighted) word.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Eq 3.47 by the sparse formula s = Σ_common min(a_w, b_w), clamped to [0, 1].
    pub fn similarity(&self, other: &BowVector) -> f64 {
        let (a, b) = (&self.entries, &other.entries);
        let (mut i, mut j) = (0, 0);
        let mut s = 0.0;
        while i < a.len() && j < b.len() {
            match a[i].0.cmp(&b[j].0) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    s += a[i].1.min(b[j].1);
                    i += 1;
                    j += 1;
                }
            }
        }
        s.clamp(0.0, 1.0)
    }
}

/// Eq 3.47 literally on dense, not necessarily normalized, non-negative histograms:
/// 1 − ½ Σ |a_i/|a| − b_i/|b||, where |·| is the L1 norm; shorter input is zero-padded.
/// Returns 0 if either histogram is all zero (or has a negative / non-finite entry).
pub fn similarity_dense(a: &[f64], b: &[f64]) -> f64 {
    let bad = |v: &[f64]| v.iter().any(|x| !x.is_finite() || *x < 0.0);
    if bad(a) || bad(b) {
        return 0.0;
    }
    let (na, nb): (f64, f64) = (a.iter().sum(), b.iter().sum());
    if na <= 0.0 || nb <= 0.0 {
        return 0.0;
    }
    let n = a.len().max(b.len());
    let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
    let l1: f64 = (0..n).map(|i| (at(a, i) / na - at(b, i) / nb).abs()).sum();
    (1.0 - 0.5 * l1).clamp(0.0, 1.0)
}
