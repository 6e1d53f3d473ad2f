//! Node ids of the pose graph (§3.3, §5.6): the index of a pose in [`super::PoseGraph::poses`],
//! typed (like rapier's handles) so that it cannot be mixed up with an edge index, a frame
//! index, a file's vertex id ([`super::PoseGraph::ids`]) or a count. Node 0 is the gauge.

/// A node of the pose graph: the index of its pose in [`super::PoseGraph::poses`]. It prints
/// as the bare index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(pub usize);

impl NodeId {
    /// The index into [`super::PoseGraph::poses`].
    #[inline]
    pub fn index(self) -> usize {
        self.0
    }
}

impl std::fmt::Display for NodeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::NodeId;

    #[test]
    fn prints_and_orders_as_its_index() {
        assert_eq!(NodeId(17).to_string(), "17");
        assert_eq!(format!("{:>4}", NodeId(17).index()), "  17");
        assert_eq!(NodeId(17).index(), 17);
        assert!(NodeId(3) < NodeId(10));
    }
}
