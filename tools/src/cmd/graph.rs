//! `twin graph optimize FILE`: optimize a 2D pose graph (g2o or TORO) with the `slam` crate's
//! Gauss–Newton / Levenberg–Marquardt solver (thesis §3.3, §5.6) and report χ² = Σ eᵀΩe.
//!
//! The dialect is taken from the extension (`.g2o`; `.graph`/`.toro` for TORO) or detected from
//! the tags. `--out` writes the optimized graph as g2o. `--json` prints one JSON object:
//! `{poses, edges, odometry_edges, loop_edges, chi2_initial, chi2_final, iterations, converged,
//! seconds, read_seconds, method, robust, kernel_width, notes}` where `seconds` is the
//! optimization wall time (structure analysis + iterations) and `read_seconds` the parse time.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Subcommand, ValueEnum};
use slam::graph::{optimize, read_graph_file, write_g2o, Method, RobustKernel, SolverOptions};

/// Arguments of `twin graph`.
#[derive(clap::Args, Debug, Clone)]
pub struct GraphArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: GraphCommand,
}

/// `twin graph` subcommands.
#[derive(Subcommand, Debug, Clone)]
pub enum GraphCommand {
    /// Optimize a pose graph read from a g2o / TORO file (pose 0 fixed).
    Optimize(OptimizeArgs),
}

/// Arguments of `twin graph optimize`.
#[derive(clap::Args, Debug, Clone)]
pub struct OptimizeArgs {
    /// Input graph (g2o `VERTEX_SE2`/`EDGE_SE2` or TORO `VERTEX2`/`EDGE2`).
    pub file: PathBuf,
    /// Solver: Gauss–Newton or Levenberg–Marquardt.
    #[arg(long, value_enum, default_value_t = MethodArg::Lm)]
    pub method: MethodArg,
    /// Robust kernel applied to loop edges (IRLS).
    #[arg(long, value_enum, default_value_t = RobustArg::None)]
    pub robust: RobustArg,
    /// Kernel width (Huber/Cauchy: Mahalanobis distance; DCS: Φ in χ² units). Default per kernel.
    #[arg(long)]
    pub kernel_width: Option<f64>,
    /// Maximum number of iterations.
    #[arg(long, default_value_t = 100)]
    pub max_iters: usize,
    /// Write the optimized graph (g2o) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of a readable summary.
    #[arg(long)]
    pub json: bool,
}

/// `--method`.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodArg {
    /// Gauss–Newton.
    Gn,
    /// Levenberg–Marquardt.
    Lm,
}

/// `--robust`.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobustArg {
    /// Plain least squares.
    None,
    /// Huber.
    Huber,
    /// Cauchy.
    Cauchy,
    /// Dynamic covariance scaling.
    Dcs,
}

impl MethodArg {
    fn name(self) -> &'static str {
        match self {
            MethodArg::Gn => "gn",
            MethodArg::Lm => "lm",
        }
    }
}

impl RobustArg {
    fn name(self) -> &'static str {
        match self {
            RobustArg::None => "none",
            RobustArg::Huber => "huber",
            RobustArg::Cauchy => "cauchy",
            RobustArg::Dcs => "dcs",
        }
    }

    fn kernel(self, width: Option<f64>) -> anyhow::Result<RobustKernel> {
        if let Some(w) = width {
            anyhow::ensure!(
                w.is_finite() && w > 0.0,
                "--kernel-width must be > 0, got {w}"
            );
        }
        Ok(match self {
            RobustArg::None => RobustKernel::None,
            RobustArg::Huber => RobustKernel::Huber(width.unwrap_or(RobustKernel::DEFAULT_HUBER)),
            RobustArg::Cauchy => {
                RobustKernel::Cauchy(width.unwrap_or(RobustKernel::DEFAULT_CAUCHY))
            }
            RobustArg::Dcs => RobustKernel::Dcs(width.unwrap_or(RobustKernel::DEFAULT_DCS)),
        })
    }
}

/// Runs `twin graph …`.
pub fn run(args: &GraphArgs) -> anyhow::Result<()> {
    match &args.command {
        GraphCommand::Optimize(a) => {
            let summary = optimize_file(a)?;
            println!("{summary}");
            Ok(())
        }
    }
}

/// Does the work of `twin graph optimize` and returns the text to print (JSON or summary).
pub fn optimize_file(a: &OptimizeArgs) -> anyhow::Result<String> {
    let kernel = a.robust.kernel(a.kernel_width)?;
    let t_read = Instant::now();
    let parsed = read_graph_file(&a.file)
        .with_context(|| format!("reading pose graph {}", a.file.display()))?;
    let read_seconds = t_read.elapsed().as_secs_f64();
    let mut graph = parsed.graph;
    let opts = SolverOptions {
        method: match a.method {
            MethodArg::Gn => Method::GaussNewton,
            MethodArg::Lm => Method::LevenbergMarquardt,
        },
        max_iterations: a.max_iters,
        robust: kernel,
        ..SolverOptions::default()
    };
    let t = Instant::now();
    let report =
        optimize(&mut graph, &opts).with_context(|| format!("optimizing {}", a.file.display()))?;
    let seconds = t.elapsed().as_secs_f64();
    if let Some(out) = &a.out {
        std::fs::write(out, write_g2o(&graph))
            .with_context(|| format!("writing {}", out.display()))?;
    }
    let counts = graph.edge_counts();
    if a.json {
        let v = serde_json::json!({
            "file": a.file.display().to_string(),
            "poses": graph.poses.len(),
            "edges": graph.edges.len(),
            "odometry_edges": counts.odometry,
            "loop_edges": counts.loops,
            "chi2_initial": report.chi2_initial,
            "chi2_final": report.chi2_final,
            "iterations": report.iterations,
            "converged": report.converged,
            "seconds": seconds,
            "read_seconds": read_seconds,
            "method": a.method.name(),
            "robust": a.robust.name(),
            "kernel_width": kernel.width(),
            "notes": parsed.notes,
        });
        return Ok(v.to_string());
    }
    let mut s = format!(
        "{}: {} poses, {} edges ({} odometry, {} loop)\n\
         method {}, robust {}{}\n\
         chi2 {:.6e} -> {:.6e} in {} iterations ({}), {:.1} ms (read {:.1} ms)",
        a.file.display(),
        graph.poses.len(),
        graph.edges.len(),
        counts.odometry,
        counts.loops,
        a.method.name(),
        a.robust.name(),
        kernel
            .width()
            .map_or(String::new(), |w| format!(" (width {w})")),
        report.chi2_initial,
        report.chi2_final,
        report.iterations,
        if report.converged {
            "converged"
        } else {
            "NOT converged"
        },
        seconds * 1e3,
        read_seconds * 1e3
    );
    for n in &parsed.notes {
        s.push_str(&format!("\nnote: {n}"));
    }
    if let Some(out) = &a.out {
        s.push_str(&format!("\nwrote {}", out.display()));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(subcommand)]
        cmd: Top,
    }

    #[derive(clap::Subcommand)]
    enum Top {
        Graph(GraphArgs),
    }

    fn parse(argv: &[&str]) -> OptimizeArgs {
        let cli = Cli::try_parse_from(argv).expect("valid arguments");
        let Top::Graph(g) = cli.cmd;
        let GraphCommand::Optimize(a) = g.command;
        a
    }

    #[test]
    fn optimizes_a_small_graph_and_writes_json_and_g2o() {
        let dir = std::env::temp_dir().join(format!("twin-graph-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let input = dir.join("square.g2o");
        let output = dir.join("out.g2o");
        // A unit square driven with a bad initial guess and a loop back to the start.
        let text = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1.2 0.1 1.4\nVERTEX_SE2 2 1.1 1.3 3.0\n\
                    VERTEX_SE2 3 -0.2 0.9 -1.7\nFIX 0\n\
                    EDGE_SE2 0 1 1 0 1.5707963267948966 10 0 0 10 0 10\n\
                    EDGE_SE2 1 2 1 0 1.5707963267948966 10 0 0 10 0 10\n\
                    EDGE_SE2 2 3 1 0 1.5707963267948966 10 0 0 10 0 10\n\
                    EDGE_SE2 3 0 1 0 1.5707963267948966 10 0 0 10 0 10\n";
        std::fs::write(&input, text).expect("write input");
        let a = parse(&[
            "twin",
            "graph",
            "optimize",
            input.to_str().expect("utf-8 path"),
            "--method",
            "gn",
            "--out",
            output.to_str().expect("utf-8 path"),
            "--json",
        ]);
        let s = optimize_file(&a).expect("optimizes");
        let v: serde_json::Value = serde_json::from_str(&s).expect("one JSON object");
        assert_eq!(v["poses"], 4);
        assert_eq!(v["edges"], 4);
        assert_eq!(v["loop_edges"], 1);
        assert_eq!(v["method"], "gn");
        assert_eq!(v["robust"], "none");
        assert!(v["chi2_initial"].as_f64().expect("number") > 1.0);
        assert!(v["chi2_final"].as_f64().expect("number") < 1e-12);
        assert!(v["seconds"].as_f64().expect("number") >= 0.0);
        assert_eq!(v["notes"].as_array().expect("notes").len(), 1);
        let back = slam::graph::read_graph_file(&output).expect("output readable");
        let p = back.graph.poses[2];
        assert!(
            (p.x - 1.0).abs() < 1e-9 && (p.y - 1.0).abs() < 1e-9,
            "{p:?}"
        );

        let a = parse(&[
            "twin",
            "graph",
            "optimize",
            input.to_str().expect("utf-8 path"),
            "--robust",
            "dcs",
            "--kernel-width",
            "4",
        ]);
        assert_eq!(a.method, MethodArg::Lm);
        let s = optimize_file(&a).expect("optimizes");
        assert!(
            s.contains("4 poses") && s.contains("robust dcs (width 4)"),
            "{s}"
        );

        let missing = parse(&["twin", "graph", "optimize", "/nonexistent.g2o"]);
        assert!(optimize_file(&missing).is_err());
        let bad_width = parse(&[
            "twin",
            "graph",
            "optimize",
            input.to_str().expect("utf-8 path"),
            "--robust",
            "huber",
            "--kernel-width=-1",
        ]);
        assert!(optimize_file(&bad_width).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
