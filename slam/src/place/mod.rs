//! Place recognition and loop-closure candidates (thesis §3.5, §5.4).
//!
//! Pipeline: BRIEF descriptors ([`crate::Descriptor`], Hamming distance) are quantized by a
//! hierarchical vocabulary ([`vocabulary`]) built by recursive k-medoids ([`mod@kmedoids`], §3.5.2);
//! an image becomes a sparse, L1-normalized bag-of-words vector ([`bow`], §3.5.1) compared with
//! the similarity of Eq 3.47; an inverted index ([`database`]) answers queries in time
//! proportional to the postings of the words in common; [`loop_detect`] turns the query results
//! into loop-closure candidates for geometric verification.

/// Bag-of-words vectors and the similarity of Eq 3.47 (§3.5.1).
pub mod bow;
/// The inverted-index image database (§3.5.1).
pub mod database;
/// The error type of place recognition (§3.5).
pub mod error;
/// The id of an image in the place database (§3.5.1).
pub mod id;
/// k-medoids clustering of binary descriptors (§3.5.2).
pub mod kmedoids;
/// Loop-closure candidates from bag-of-words similarity (§3.5).
pub mod loop_detect;
/// The vocabulary tree, built by recursive k-medoids (§5.4).
pub mod vocabulary;

pub use bow::{BowVector, Weighting};
pub use database::Database;
pub use error::PlaceError;
pub use id::PlaceId;
pub use kmedoids::{kmedoids, KMedoidsConfig, KMedoidsResult};
pub use loop_detect::{LoopCandidate, LoopConfig, LoopDetector};
pub use vocabulary::{VocabConfig, Vocabulary};
