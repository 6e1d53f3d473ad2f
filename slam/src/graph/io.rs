//! Reading and writing 2D pose graphs in the g2o and TORO text formats.
//!
//! g2o:  `VERTEX_SE2 id x y θ` and `EDGE_SE2 i j dx dy dθ I11 I12 I13 I22 I23 I33` — the upper
//!       triangle of Ω row by row in x, y, θ order.
//! TORO: `VERTEX2 id x y θ` and `EDGE2 i j dx dy dθ I11 I12 I22 I33 I13 I23` — NOTE the different
//!       order: the translational 2×2 block first (xx, xy, yy), then θθ, then the cross terms
//!       xθ and yθ. (This is the order TORO's own loader uses; g2o's `convert` tool maps it the
//!       same way.)
//!
//! Vertex ids may be any non-negative integers, in any order and non-contiguous: poses are stored
//! sorted by id (so pose 0, the gauge, is the smallest id) and [`PoseGraph::ids`] keeps the ids.
//! Edges may precede the vertices they use. Unknown tags (`FIX`, `VERTEX_XY`, …) are skipped and
//! listed in [`ParsedGraph::notes`]; blank lines and lines starting with `#` are ignored.
//! Everything else that is wrong gives [`GraphError::Parse`] with the 1-based line number.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Matrix3;

use super::edge::Edge;
use super::graph::{check_information, PoseGraph};
use super::node::NodeId;
use super::GraphError;
use crate::se2::Se2;

/// Which text dialect to accept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `VERTEX_SE2` / `EDGE_SE2` only (TORO tags are noted and skipped).
    G2o,
    /// `VERTEX2` / `EDGE2` only (g2o tags are noted and skipped).
    Toro,
    /// Both tag sets (they cannot be confused).
    Auto,
}

/// A parsed graph plus notes about skipped content.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedGraph {
    /// The graph, poses sorted by vertex id.
    pub graph: PoseGraph,
    /// One note per kind of skipped tag, e.g. `"ignored 1 FIX line(s) (first at line 3)"`.
    pub notes: Vec<String>,
}

struct PendingEdge {
    line: usize,
    from: u64,
    to: u64,
    z: Se2,
    info: Matrix3<f64>,
}

fn numbers(
    line: usize,
    tag: &str,
    fields: &[&str],
    expected: usize,
) -> Result<Vec<f64>, GraphError> {
    if fields.len() != expected {
        return Err(GraphError::Parse {
            line,
            msg: format!("{tag} needs {expected} numbers, found {}", fields.len()),
        });
    }
    fields
        .iter()
        .map(|f| match f.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(GraphError::Parse {
                line,
                msg: format!("{tag}: non-finite number '{f}'"),
            }),
            Err(_) => Err(GraphError::Parse {
                line,
                msg: format!("{tag}: '{f}' is not a number"),
            }),
        })
        .collect()
}

fn vertex_id(line: usize, tag: &str, field: &str) -> Result<u64, GraphError> {
    field.parse::<u64>().map_err(|_| GraphError::Parse {
        line,
        msg: format!("{tag}: '{field}' is not a vertex id (non-negative integer)"),
    })
}

/// Parses a pose graph from text in the given dialect.
pub fn parse_graph(text: &str, format: Format) -> Result<ParsedGraph, GraphError> {
    let g2o = matches!(format, Format::G2o | Format::Auto);
    let toro = matches!(format, Format::Toro | Format::Auto);
    let mut vertices: HashMap<u64, (Se2, usize)> = HashMap::new();
    let mut pending: Vec<PendingEdge> = Vec::new();
    let mut skipped: Vec<(String, usize, usize)> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let mut it = raw.split_whitespace();
        let Some(tag) = it.next() else { continue };
        if tag.starts_with('#') {
            continue;
        }
        let rest: Vec<&str> = it.collect();
        let is_vertex = (g2o && tag == "VERTEX_SE2") || (toro && tag == "VERTEX2");
        let is_edge = (g2o && tag == "EDGE_SE2") || (toro && tag == "EDGE2");
        if is_vertex {
            if rest.is_empty() {
                return Err(GraphError::Parse {
                    line,
                    msg: format!("{tag} without a vertex id"),
                });
            }
            let id = vertex_id(line, tag, rest[0])?;
            let v = numbers(line, tag, &rest[1..], 3)?;
            if let Some((_, first)) = vertices.insert(id, (Se2::new(v[0], v[1], v[2]), line)) {
                return Err(GraphError::Parse {
                    line,
                    msg: format!("vertex {id} already defined at line {first}"),
                });
            }
        } else if is_edge {
            if rest.len() < 2 {
                return Err(GraphError::Parse {
                    line,
                    msg: format!("{tag} needs two vertex ids"),
                });
            }
            let from = vertex_id(line, tag, rest[0])?;
            let to = vertex_id(line, tag, rest[1])?;
            if from == to {
                return Err(GraphError::Parse {
                    line,
                    msg: format!("{tag} connects vertex {from} to itself"),
                });
            }
            let v = numbers(line, tag, &rest[2..], 9)?;
            let (i11, i12, i13, i22, i23, i33) = if tag == "EDGE_SE2" {
                (v[3], v[4], v[5], v[6], v[7], v[8])
            } else {
                // TORO: I11 I12 I22 I33 I13 I23
                (v[3], v[4], v[7], v[5], v[8], v[6])
            };
            let info = Matrix3::new(i11, i12, i13, i12, i22, i23, i13, i23, i33);
            check_information(&info).map_err(|msg| GraphError::Parse { line, msg })?;
            pending.push(PendingEdge {
                line,
                from,
                to,
                z: Se2::new(v[0], v[1], v[2]),
                info,
            });
        } else {
            match skipped.iter_mut().find(|(t, _, _)| t == tag) {
                Some(entry) => entry.2 += 1,
                None => skipped.push((tag.to_string(), line, 1)),
            }
        }
    }
    if vertices.is_empty() {
        return Err(GraphError::Parse {
            line: text.lines().count(),
            msg: "no vertices found".into(),
        });
    }
    let mut ids: Vec<u64> = vertices.keys().copied().collect();
    ids.sort_unstable();
    let index: HashMap<u64, usize> = ids.iter().enumerate().map(|(k, id)| (*id, k)).collect();
    let poses: Vec<Se2> = ids.iter().map(|id| vertices[id].0).collect();
    let mut edges = Vec::with_capacity(pending.len());
    for p in &pending {
        let lookup = |id: u64| {
            index
                .get(&id)
                .copied()
                .map(NodeId)
                .ok_or_else(|| GraphError::Parse {
                    line: p.line,
                    msg: format!("edge references unknown vertex {id}"),
                })
        };
        edges.push(Edge::new(lookup(p.from)?, lookup(p.to)?, p.z, p.info));
    }
    let notes = skipped
        .into_iter()
        .map(|(tag, first, count)| {
            let why = if tag == "FIX" {
                " (the solver always fixes pose 0, the smallest id)"
            } else {
                ""
            };
            format!("ignored {count} {tag} line(s) (first at line {first}){why}")
        })
        .collect();
    Ok(ParsedGraph {
        graph: PoseGraph { poses, edges, ids },
        notes,
    })
}

/// Reads a graph file. The dialect is chosen from the extension (`.g2o`, `.graph`/`.toro`)
/// or else from the content ([`Format::Auto`]).
pub fn read_graph_file(path: &Path) -> Result<ParsedGraph, GraphError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| GraphError::Io(format!("{}: {e}", path.display())))?;
    let format = match path.extension().and_then(|e| e.to_str()) {
        Some("g2o") => Format::G2o,
        Some("graph") | Some("toro") => Format::Toro,
        _ => Format::Auto,
    };
    parse_graph(&text, format)
}

/// Upper-triangle order of the information matrix in g2o: I11 I12 I13 I22 I23 I33.
const G2O_INFO: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
/// TORO's order: I11 I12 I22 I33 I13 I23.
const TORO_INFO: [(usize, usize); 6] = [(0, 0), (0, 1), (1, 1), (2, 2), (0, 2), (1, 2)];

/// One writer for both formats: vertex and edge tags and the information order differ.
fn write_with(graph: &PoseGraph, vertex: &str, edge: &str, order: &[(usize, usize); 6]) -> String {
    let mut s = String::with_capacity(64 * (graph.poses.len() + 2 * graph.edges.len()));
    let id = |k: usize| graph.ids.get(k).copied().unwrap_or(k as u64);
    for (k, p) in graph.poses.iter().enumerate() {
        let _ = writeln!(s, "{vertex} {} {} {} {}", id(k), p.x, p.y, p.theta);
    }
    for e in &graph.edges {
        let z = &e.measurement;
        let _ = write!(
            s,
            "{edge} {} {} {} {} {}",
            id(e.from.index()),
            id(e.to.index()),
            z.x,
            z.y,
            z.theta
        );
        for &(r, c) in order {
            let _ = write!(s, " {}", e.information[(r, c)]);
        }
        s.push('\n');
    }
    s
}

/// Writes the graph in g2o format (shortest round-trip decimal representation of every number,
/// so reading it back gives the identical graph).
pub fn write_g2o(graph: &PoseGraph) -> String {
    write_with(graph, "VERTEX_SE2", "EDGE_SE2", &G2O_INFO)
}

/// Writes the graph in TORO format (information in TORO's `I11 I12 I22 I33 I13 I23` order).
pub fn write_toro(graph: &PoseGraph) -> String {
    write_with(graph, "VERTEX2", "EDGE2", &TORO_INFO)
}
