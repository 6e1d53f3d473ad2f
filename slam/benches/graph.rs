//! Pose-graph optimization benchmarks on public g2o graphs.
//!
//! The graph files come from the environment: `GRAPH_FILES=/path/intel.g2o:/path/MIT.g2o:…`
//! (colon-separated). Without it the benchmark prints a note and exits. Before timing, each
//! graph is solved once and its χ² compared with GTSAM 4.3's reference result (LM, pose 0
//! anchored, relative tolerance 1e-9, ≤ 100 iterations).
//!
//! χ² here is Eq 5.2's (translation error rotated into the measurement frame, plain angle
//! difference). GTSAM's `BetweenFactor<Pose2>` uses `Logmap(z⁻¹ · x_i⁻¹ x_j)` instead, which is
//! why the *initial* χ² differ (ours 551.7 / 4.41e9 / 2.22e6 / 2.33e10 against GTSAM's
//! 554.0 / 7.10e9 / 2.14e6 / 2.70e10; evaluating the Logmap error at the file's values
//! reproduces GTSAM's numbers). The minima agree to ≤ 0.06 %.
//!
//! Run: `GRAPH_FILES=… cargo bench -p slam --bench graph`

use std::path::PathBuf;
use std::time::Instant;

use slam::graph::{optimize, read_graph_file, Method, PoseGraph, SolverOptions};

/// GTSAM reference: (file stem, final χ², seconds).
const GTSAM: [(&str, f64, f64); 4] = [
    ("intel", 45.0042, 0.037),
    ("MIT", 770.238, 0.090),
    ("CSAIL", 40.5508, 0.023),
    ("manhattan", 3549.04, 0.141),
];

fn files() -> Vec<PathBuf> {
    std::env::var("GRAPH_FILES")
        .map(|v| {
            v.split(':')
                .filter(|s| !s.is_empty())
                .map(PathBuf::from)
                .collect()
        })
        .unwrap_or_default()
}

fn stem(p: &std::path::Path) -> String {
    p.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("?")
        .to_string()
}

fn load(name: &str) -> Option<PoseGraph> {
    let path = files().into_iter().find(|p| stem(p) == name)?;
    read_graph_file(&path).ok().map(|p| p.graph)
}

fn lm() -> SolverOptions {
    SolverOptions {
        method: Method::LevenbergMarquardt,
        ..SolverOptions::default()
    }
}

fn main() {
    let files = files();
    if files.is_empty() {
        println!("graph bench: GRAPH_FILES not set, skipping");
        return;
    }
    println!(
        "{:<10} {:>6} {:>6} {:>14} {:>12} {:>12} {:>9} {:>5} {:>9} {:>9}",
        "graph",
        "poses",
        "edges",
        "chi2_initial",
        "chi2_final",
        "gtsam",
        "rel_diff",
        "iters",
        "min_ms",
        "gtsam_ms"
    );
    for path in &files {
        let name = stem(path);
        let parsed = match read_graph_file(path) {
            Ok(p) => p,
            Err(e) => {
                println!("{name}: {e}");
                continue;
            }
        };
        // Best of 10 runs (the machine is shared; the minimum is the least disturbed).
        let mut ms = f64::INFINITY;
        let mut g = parsed.graph.clone();
        let mut r = optimize(&mut g, &lm());
        for _ in 0..10 {
            g = parsed.graph.clone();
            let t = Instant::now();
            r = optimize(&mut g, &lm());
            ms = ms.min(t.elapsed().as_secs_f64() * 1e3);
        }
        match r {
            Ok(r) => {
                let reference = GTSAM.iter().find(|(n, _, _)| *n == name);
                let (gchi, gms) = reference.map_or((f64::NAN, f64::NAN), |r| (r.1, r.2 * 1e3));
                println!(
                    "{:<10} {:>6} {:>6} {:>14.6e} {:>12.4} {:>12.4} {:>9.2e} {:>5} {:>9.2} {:>9.1}",
                    name,
                    g.poses.len(),
                    g.edges.len(),
                    r.chi2_initial,
                    r.chi2_final,
                    gchi,
                    (r.chi2_final - gchi) / gchi,
                    r.iterations,
                    ms,
                    gms
                );
            }
            Err(e) => println!("{name}: {e}"),
        }
    }
    divan::main();
}

fn bench_lm(bencher: divan::Bencher, name: &str) {
    let Some(graph) = load(name) else { return };
    bencher
        .with_inputs(|| graph.clone())
        .bench_local_refs(|g| optimize(g, &lm()).map(|r| r.chi2_final));
}

/// LM from the file's initial values (GTSAM settings).
#[divan::bench(args = ["intel", "MIT", "CSAIL", "manhattan"], sample_count = 20)]
fn levenberg_marquardt(bencher: divan::Bencher, name: &str) {
    bench_lm(bencher, name);
}

/// Gauss–Newton (skips MIT, where GN is indeterminate).
#[divan::bench(args = ["intel", "CSAIL", "manhattan"], sample_count = 20)]
fn gauss_newton(bencher: divan::Bencher, name: &str) {
    let Some(graph) = load(name) else { return };
    let opts = SolverOptions {
        method: Method::GaussNewton,
        ..SolverOptions::default()
    };
    bencher
        .with_inputs(|| graph.clone())
        .bench_local_refs(|g| optimize(g, &opts).map(|r| r.chi2_final));
}

/// Reading the g2o text.
#[divan::bench(args = ["intel", "manhattan"], sample_count = 20)]
fn parse(bencher: divan::Bencher, name: &str) {
    let Some(path) = files().into_iter().find(|p| stem(p) == name) else {
        return;
    };
    let Ok(text) = std::fs::read_to_string(&path) else {
        return;
    };
    bencher.bench(|| {
        slam::graph::parse_graph(&text, slam::graph::Format::G2o).map(|p| p.graph.poses.len())
    });
}
