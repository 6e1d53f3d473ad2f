//! Structural checks and a dense reference assembly of the normal equations (for tests of the
//! sparse solver on small graphs).

use nalgebra::{DMatrix, DVector, Matrix3};

use super::graph::PoseGraph;
use super::GraphError;

/// Dense normal equations `(H, b)` over ALL poses (pose 0 included, no gauge), with
/// `H = Σ JᵀΩJ` and `b = Σ JᵀΩe`; the gradient of χ² is `2b`. Meant for checking the sparse
/// assembly on small graphs; the solver never forms this.
pub fn dense_normal_equations(
    graph: &PoseGraph,
) -> Result<(DMatrix<f64>, DVector<f64>), GraphError> {
    graph.validate()?;
    let n = 3 * graph.poses.len();
    let mut h = DMatrix::zeros(n, n);
    let mut b = DVector::zeros(n);
    for e in &graph.edges {
        let (err, a, bj) = e.linearize(&graph.poses[e.from.index()], &graph.poses[e.to.index()]);
        let (i, j) = (3 * e.from.index(), 3 * e.to.index());
        let o = &e.information;
        let blocks = [(i, a), (j, bj)];
        for (r, jr) in &blocks {
            let g = jr.transpose() * o * err;
            for k in 0..3 {
                b[r + k] += g[k];
            }
            for (c, jc) in &blocks {
                let m: Matrix3<f64> = jr.transpose() * o * jc;
                let mut view = h.fixed_view_mut::<3, 3>(*r, *c);
                view += m;
            }
        }
    }
    Ok((h, b))
}

/// Every pose must be connected to the gauge (pose 0) or H is singular.
pub(crate) fn check_connected(graph: &PoseGraph) -> Result<(), GraphError> {
    let n = graph.poses.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for e in &graph.edges {
        let (a, b) = (
            find(&mut parent, e.from.index()),
            find(&mut parent, e.to.index()),
        );
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    let root = find(&mut parent, 0);
    for k in 1..n {
        if find(&mut parent, k) != root {
            return Err(GraphError::Invalid(format!(
                "pose {k} (id {}) is not connected to pose 0",
                graph.ids.get(k).copied().unwrap_or(k as u64)
            )));
        }
    }
    Ok(())
}
