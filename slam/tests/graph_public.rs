//! The four public 2D pose graphs (Intel Research Lab, MIT Killian Court, MIT CSAIL, Olson's
//! Manhattan M3500; `tests/data/pose_graphs/README.md`), each solved from the file's initial
//! values with the default solver (`SolverOptions::default()`: Levenberg–Marquardt, ≤ 100
//! iterations, relative tolerance 1e-9, pose 0 fixed as the gauge), as `benches/graph.rs` does.
//!
//! Two checks per graph:
//! - **against GTSAM 4.3** (LM from the same start, pose 0 anchored, relative tolerance 1e-9):
//!   the final χ² within a bound set at about 1.1× the measured relative difference (never
//!   tighter than the rounding of GTSAM's 6-digit figure). The minima differ slightly because
//!   the two costs differ: Eq 5.2 rotates the translation error into the measurement frame and
//!   takes the plain angle difference, GTSAM's `BetweenFactor<Pose2>` uses `Logmap(z⁻¹ xᵢ⁻¹ xⱼ)`;
//!   each cost is minimised and then evaluated with its own error.
//! - **bit-stable**: the χ² (to 1e-12 relative) and the iteration count this code produced when
//!   the test was written, so that a refactor that changes the solver's arithmetic is seen.

use std::path::PathBuf;

use slam::graph::{optimize, read_graph_file, SolverOptions};

/// One graph's expected figures.
struct Expected {
    /// File stem in `tests/data/pose_graphs/`.
    name: &'static str,
    /// Poses and edges in the file.
    poses: usize,
    edges: usize,
    /// GTSAM 4.3's final χ² (= 2 × its reported error), from SE-Sync's data README.
    gtsam_chi2: f64,
    /// Bound on |χ² − GTSAM| / GTSAM; the measured value is in the comment.
    gtsam_rel_bound: f64,
    /// χ² and iterations of this solver when the test was written (commit after 08dbd90).
    recorded_chi2: f64,
    recorded_iterations: usize,
}

const GRAPHS: [Expected; 4] = [
    // Measured +1.102e-5.
    Expected {
        name: "intel",
        poses: 1728,
        edges: 2512,
        gtsam_chi2: 45.0042,
        gtsam_rel_bound: 1.2e-5,
        recorded_chi2: 45.004_695_810_607_096,
        recorded_iterations: 4,
    },
    // Measured +5.524e-4 (the ≤ 0.06 % of benches/graph.rs).
    Expected {
        name: "MIT",
        poses: 808,
        edges: 827,
        gtsam_chi2: 770.238,
        gtsam_rel_bound: 6.1e-4,
        recorded_chi2: 770.663_502_185_749_5,
        recorded_iterations: 28,
    },
    // Measured +1.0675e-4.
    Expected {
        name: "CSAIL",
        poses: 1045,
        edges: 1172,
        gtsam_chi2: 40.5508,
        gtsam_rel_bound: 1.2e-4,
        recorded_chi2: 40.555_128_847_824_89,
        recorded_iterations: 5,
    },
    // Measured −9.03e-7, inside the ±1.41e-6 rounding of the reference's last digit (3549.04).
    Expected {
        name: "manhattan",
        poses: 3500,
        edges: 5453,
        gtsam_chi2: 3549.04,
        gtsam_rel_bound: 1.5e-6,
        recorded_chi2: 3_549.036_796_334_256,
        recorded_iterations: 6,
    },
];

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pose_graphs")
        .join(format!("{name}.g2o"))
}

#[test]
fn public_graphs_reach_gtsams_chi2_and_stay_bit_stable() {
    for e in &GRAPHS {
        let parsed = read_graph_file(&path(e.name)).expect("committed graph file");
        let mut graph = parsed.graph;
        assert_eq!(
            (graph.poses.len(), graph.edges.len()),
            (e.poses, e.edges),
            "{}",
            e.name
        );
        let r = optimize(&mut graph, &SolverOptions::default()).expect("solve");
        let rel_gtsam = (r.chi2_final - e.gtsam_chi2) / e.gtsam_chi2;
        let rel_recorded = (r.chi2_final - e.recorded_chi2) / e.recorded_chi2;
        println!(
            "{:<9} χ² {:.15e} ({} iterations), vs GTSAM {:+.3e}, vs recorded {:+.1e}",
            e.name, r.chi2_final, r.iterations, rel_gtsam, rel_recorded
        );
        assert!(r.converged, "{}: not converged", e.name);
        assert!(
            rel_gtsam.abs() <= e.gtsam_rel_bound,
            "{}: χ² {} vs GTSAM {}: relative {rel_gtsam:e} > {:e}",
            e.name,
            r.chi2_final,
            e.gtsam_chi2,
            e.gtsam_rel_bound
        );
        assert!(
            rel_recorded.abs() <= 1e-12,
            "{}: χ² {:.17e} moved from the recorded {:.17e} (relative {rel_recorded:e})",
            e.name,
            r.chi2_final,
            e.recorded_chi2
        );
        assert_eq!(r.iterations, e.recorded_iterations, "{}", e.name);
    }
}
