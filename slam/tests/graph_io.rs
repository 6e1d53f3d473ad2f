//! g2o / TORO reading and writing: exact round trips, dialect equivalence, typed errors.

use nalgebra::Matrix3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::graph::{
    optimize, parse_graph, read_graph_file, write_g2o, write_toro, Edge, EdgeKind, Format,
    GraphError, NodeId, PoseGraph, Se2, SolverOptions,
};

/// A random graph with non-contiguous ascending ids, full SPD information matrices and a mix
/// of odometry and loop edges.
fn random_graph(seed: u64, n: usize) -> PoseGraph {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let poses: Vec<Se2> = (0..n)
        .map(|_| {
            Se2::new(
                rng.random_range(-50.0..50.0),
                rng.random_range(-50.0..50.0),
                rng.random_range(-3.1..3.1),
            )
        })
        .collect();
    let random_info = |rng: &mut ChaCha8Rng| {
        let l = Matrix3::new(
            rng.random_range(1.0..30.0),
            0.0,
            0.0,
            rng.random_range(-5.0..5.0),
            rng.random_range(1.0..30.0),
            0.0,
            rng.random_range(-5.0..5.0),
            rng.random_range(-5.0..5.0),
            rng.random_range(1.0..30.0),
        );
        let m = l * l.transpose();
        // Exactly symmetric.
        Matrix3::from_fn(|r, c| if r <= c { m[(r, c)] } else { m[(c, r)] })
    };
    let mut edges = Vec::new();
    for i in 0..n - 1 {
        let z = poses[i].between(&poses[i + 1]);
        edges.push(Edge::new(
            NodeId(i),
            NodeId(i + 1),
            z,
            random_info(&mut rng),
        ));
    }
    for _ in 0..n / 2 {
        let i = rng.random_range(0..n);
        let j = rng.random_range(0..n);
        if i.abs_diff(j) > 1 {
            let z = Se2::new(
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(-3.0..3.0),
            );
            edges.push(Edge::new(NodeId(i), NodeId(j), z, random_info(&mut rng)));
        }
    }
    let mut g = PoseGraph::new(poses, edges);
    let mut id = 7u64;
    for slot in g.ids.iter_mut() {
        *slot = id;
        id += rng.random_range(1..5u64);
    }
    g
}

#[test]
fn g2o_round_trip_is_exact() {
    let g = random_graph(1, 200);
    let text = write_g2o(&g);
    let back = parse_graph(&text, Format::G2o).expect("parses");
    assert!(back.notes.is_empty());
    assert_eq!(back.graph, g);
    // And Auto detects it.
    assert_eq!(parse_graph(&text, Format::Auto).expect("parses").graph, g);
    assert!(g.edge_counts().loops > 50 && g.edge_counts().odometry == 199);
}

#[test]
fn toro_round_trip_and_equivalence_with_g2o() {
    let g = random_graph(2, 150);
    let toro = write_toro(&g);
    assert!(toro.contains("EDGE2 ") && !toro.contains("EDGE_SE2"));
    let back = parse_graph(&toro, Format::Toro).expect("parses");
    assert_eq!(back.graph, g);
    assert_eq!(parse_graph(&toro, Format::Auto).expect("parses").graph, g);
    // In strict g2o mode the TORO tags are skipped with a note, leaving no vertices.
    assert!(matches!(
        parse_graph(&toro, Format::G2o),
        Err(GraphError::Parse { .. })
    ));

    // Hand-written equivalent files: g2o orders Ω as I11 I12 I13 I22 I23 I33, TORO as
    // I11 I12 I22 I33 I13 I23.
    let g2o = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0.5 0.1\nVERTEX_SE2 2 2 1 0.2\n\
               EDGE_SE2 0 1 1 0.5 0.1 100 2 3 200 5 300\n\
               EDGE_SE2 1 2 1 0.4 0.1 50 -1 0.5 60 -2 70\n\
               EDGE_SE2 0 2 2 1 0.2 10 0 1 20 0 30\n";
    let toro = "VERTEX2 0 0 0 0\nVERTEX2 1 1 0.5 0.1\nVERTEX2 2 2 1 0.2\n\
                EDGE2 0 1 1 0.5 0.1 100 2 200 300 3 5\n\
                EDGE2 1 2 1 0.4 0.1 50 -1 60 70 0.5 -2\n\
                EDGE2 0 2 2 1 0.2 10 0 20 30 1 0\n";
    let a = parse_graph(g2o, Format::G2o).expect("g2o").graph;
    let b = parse_graph(toro, Format::Toro).expect("toro").graph;
    assert_eq!(a, b);
    assert_eq!(
        a.edges[0].information,
        Matrix3::new(100.0, 2.0, 3.0, 2.0, 200.0, 5.0, 3.0, 5.0, 300.0)
    );
    assert_eq!(a.edges[2].kind, EdgeKind::Loop);
    assert_eq!(a.edges[1].kind, EdgeKind::Odometry);
}

#[test]
fn ids_are_mapped_and_unknown_tags_noted() {
    let text = "# comment\n\
                EDGE_SE2 30 10 1 0 0 1 0 0 1 0 1\n\
                VERTEX_SE2 30 1 0 0\n\
                FIX 10\n\
                VERTEX_SE2 10 0 0 0\n\
                \n\
                VERTEX_SE2 20 2 0 0\n\
                EDGE_SE2 10 20 2 0 0 1 0 0 1 0 1\n\
                VERTEX_XY 99 1 2\n\
                FIX 20\n";
    let p = parse_graph(text, Format::G2o).expect("parses");
    assert_eq!(p.graph.ids, vec![10, 20, 30]);
    assert_eq!(p.graph.poses[2], Se2::new(1.0, 0.0, 0.0));
    assert_eq!(
        (p.graph.edges[0].from, p.graph.edges[0].to),
        (NodeId(2), NodeId(0))
    );
    assert_eq!(
        (p.graph.edges[1].from, p.graph.edges[1].to),
        (NodeId(0), NodeId(1))
    );
    assert_eq!(p.graph.edges[1].kind, EdgeKind::Odometry);
    assert_eq!(p.notes.len(), 2, "{:?}", p.notes);
    assert!(
        p.notes[0].starts_with("ignored 2 FIX line(s) (first at line 4)"),
        "{}",
        p.notes[0]
    );
    assert!(p.notes[1].contains("VERTEX_XY"));
    // The written file keeps the original ids.
    let out = write_g2o(&p.graph);
    assert!(out.starts_with("VERTEX_SE2 10 0 0 0\nVERTEX_SE2 20 2 0 0\nVERTEX_SE2 30 1 0 0\n"));
    assert!(out.contains("EDGE_SE2 30 10 1 0 0 1 0 0 1 0 1\n"));
}

fn parse_error(text: &str) -> (usize, String) {
    match parse_graph(text, Format::Auto) {
        Err(GraphError::Parse { line, msg }) => (line, msg),
        other => panic!("expected a parse error for {text:?}, got {other:?}"),
    }
}

#[test]
fn malformed_inputs_give_typed_errors_with_line_numbers() {
    let v = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n";
    let cases: &[(&str, usize, &str)] = &[
        ("VERTEX_SE2 0 0 0\n", 1, "needs 3 numbers"),
        ("VERTEX_SE2 0 0 0 0 9\n", 1, "needs 3 numbers"),
        ("VERTEX_SE2 0 0 x 0\n", 1, "not a number"),
        ("VERTEX_SE2 0 NaN 0 0\n", 1, "non-finite"),
        ("VERTEX_SE2 0 inf 0 0\n", 1, "non-finite"),
        ("VERTEX_SE2 -1 0 0 0\n", 1, "not a vertex id"),
        ("VERTEX_SE2\n", 1, "without a vertex id"),
        (
            "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 1 1\n",
            2,
            "already defined at line 1",
        ),
        ("", 0, "no vertices"),
        ("FIX 0\n", 1, "no vertices"),
    ];
    for (text, line, msg) in cases {
        let (l, m) = parse_error(text);
        assert_eq!(l, *line, "{text:?}: {m}");
        assert!(m.contains(msg), "{text:?}: {m}");
    }
    let edge_cases: &[(&str, &str)] = &[
        ("EDGE_SE2 0 1 1 0 0 1 0 0 1 0\n", "needs 9 numbers"),
        ("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 nan\n", "non-finite"),
        ("EDGE_SE2 0 7 1 0 0 1 0 0 1 0 1\n", "unknown vertex 7"),
        ("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 -1\n", "not positive definite"),
        ("EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n", "not positive definite"),
        ("EDGE_SE2 0 1 1 0 0 0 0 0 0 0 0\n", "not positive definite"),
        ("EDGE_SE2 1 1 1 0 0 1 0 0 1 0 1\n", "itself"),
        ("EDGE_SE2 0\n", "two vertex ids"),
        ("EDGE2 0 1 1 0 0 1 0 1 -1 0 0\n", "not positive definite"),
    ];
    for (edge, msg) in edge_cases {
        let text = format!("{v}{edge}");
        let (l, m) = parse_error(&text);
        assert_eq!(l, 3, "{edge:?}: {m}");
        assert!(m.contains(msg), "{edge:?}: {m}");
    }
    assert!(matches!(
        read_graph_file(std::path::Path::new("/nonexistent/graph.g2o")),
        Err(GraphError::Io(_))
    ));
}

#[test]
fn invalid_graphs_are_rejected_by_the_solver() {
    // Pose 2 is not connected to pose 0.
    let text = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 2 0 0\n\
                EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n";
    let mut g = parse_graph(text, Format::G2o).expect("parses").graph;
    assert!(matches!(
        optimize(&mut g, &SolverOptions::default()),
        Err(GraphError::Invalid(m)) if m.contains("not connected")
    ));
    // Hand-built graphs are validated too.
    let mut bad = PoseGraph::new(
        vec![Se2::identity(), Se2::new(f64::NAN, 0.0, 0.0)],
        vec![Edge::new(
            NodeId(0),
            NodeId(1),
            Se2::identity(),
            Matrix3::identity(),
        )],
    );
    assert!(matches!(
        optimize(&mut bad, &SolverOptions::default()),
        Err(GraphError::Invalid(_))
    ));
    let mut bad = PoseGraph::new(
        vec![Se2::identity(), Se2::identity()],
        vec![Edge::new(
            NodeId(0),
            NodeId(5),
            Se2::identity(),
            Matrix3::identity(),
        )],
    );
    assert!(matches!(
        optimize(&mut bad, &SolverOptions::default()),
        Err(GraphError::Invalid(_))
    ));
    let mut bad = PoseGraph::new(
        vec![Se2::identity(), Se2::identity()],
        vec![Edge::new(
            NodeId(0),
            NodeId(1),
            Se2::identity(),
            Matrix3::identity(),
        )],
    );
    let o = SolverOptions {
        robust: slam::graph::RobustKernel::Cauchy(-1.0),
        ..SolverOptions::default()
    };
    assert!(matches!(
        optimize(&mut bad, &o),
        Err(GraphError::Invalid(_))
    ));
    // A single pose is trivially optimal.
    let mut one = PoseGraph::new(vec![Se2::new(1.0, 2.0, 0.3)], vec![]);
    let r = optimize(&mut one, &SolverOptions::default()).expect("trivial");
    assert!(r.converged && r.iterations == 0 && r.chi2_final == 0.0);
}
