//! The id of an image in the place-recognition database (thesis §3.5.1): the caller's own number
//! for a frame or keyframe, under which [`super::Database`] stores its bag-of-words vector and
//! [`super::LoopDetector`] reports it as a loop candidate.
//!
//! Typed (like rapier's handles, [`crate::graph::NodeId`], [`crate::vo::loops::KeyframeId`]) so
//! that a stored image cannot be mixed up with a vocabulary word, a database slot or a count. It
//! prints as the bare index.

/// An image stored in (or queried against) the place database.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PlaceId(pub usize);

impl PlaceId {
    /// The caller's number of the image (a frame or keyframe index).
    #[inline]
    pub fn index(self) -> usize {
        self.0
    }
}

impl std::fmt::Display for PlaceId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::PlaceId;

    #[test]
    fn prints_and_orders_as_its_index() {
        assert_eq!(PlaceId(42).to_string(), "42");
        assert_eq!(PlaceId(7).index(), 7);
        assert!(PlaceId(3) < PlaceId(10));
    }
}
