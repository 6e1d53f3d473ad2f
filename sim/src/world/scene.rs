//! The render-ready scene prepared from a [`crate::spec::world::WorldSpec`]: vertical faces (wall segments and box
//! sides), planar rectangles (box tops and free 3-D quads), the floor plane z = 0 and an optional
//! ceiling plane, each with a baked [`Material`].
//!
//! Frames: world x forward, y left, z up, metres. Texture coordinates (metres):
//! - vertical face from a to b: u = u0 + s·|b − a| (s ∈ [0, 1] along a→b, u0 = arc length of the
//!   polyline or box perimeter before the face), v = height − z (downwards from the top edge);
//! - rectangle: u = local x + w/2, v = h/2 − local y (upright when local y points up);
//! - floor: u = x, v = −y; ceiling: u = x, v = y.
//!
//! Faces that cross or touch in their interiors are split at the contact points so that, within
//! any angular interval between face endpoints seen from a viewpoint, no two faces cross and their
//! front-to-back order is constant (used by [`super::visibility`]).

use crate::spec::texture::TextureSpec;
use crate::spec::world::{BoxSpec, QuadSpec, WorldSpec};
use crate::texture::{Material, TextureError};
use nalgebra::{Rotation3, Vector3};
use std::path::Path;

/// Invalid world geometry or texture.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A geometric parameter is invalid (non-finite, non-positive size, degenerate polyline).
    #[error("invalid geometry: {0}")]
    Geometry(String),
    /// A texture could not be baked.
    #[error("texture of {surface}: {source}")]
    Texture {
        /// Which surface.
        surface: String,
        /// The texture error.
        #[source]
        source: TextureError,
    },
}

/// A vertical textured rectangle standing on the floor between 2-D points a and b.
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalFace {
    /// Start point (x, y), metres.
    pub a: [f64; 2],
    /// End point (x, y), metres.
    pub b: [f64; 2],
    /// Top edge height, metres.
    pub height_m: f64,
    /// Texture u at a, metres.
    pub u0_m: f64,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A planar textured rectangle in 3-D.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneRect {
    /// Centre, world metres.
    pub center: Vector3<f64>,
    /// Unit local x axis (texture u direction).
    pub ex: Vector3<f64>,
    /// Unit local y axis (texture −v direction).
    pub ey: Vector3<f64>,
    /// Unit normal ex × ey.
    pub normal: Vector3<f64>,
    /// Half width and half height, metres.
    pub half_m: (f64, f64),
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// The prepared scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Vertical faces (walls and box sides), split at mutual contacts.
    pub faces: Vec<VerticalFace>,
    /// Box tops and quads.
    pub rects: Vec<PlaneRect>,
    /// Material of the floor plane z = 0.
    pub floor_material: usize,
    /// Ceiling height and material.
    pub ceiling: Option<(f64, usize)>,
    /// Baked materials.
    pub materials: Vec<Material>,
    /// Gray level of rays that hit nothing.
    pub background: u8,
}

fn finite_pos(what: &str, v: f64) -> Result<f64, WorldError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(WorldError::Geometry(format!(
            "{what} must be finite and > 0, got {v}"
        )))
    }
}

fn finite(what: &str, vals: &[f64]) -> Result<(), WorldError> {
    if vals.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(WorldError::Geometry(format!("{what} must be finite")))
    }
}

impl Scene {
    /// Validates `spec`, builds the geometry and bakes every texture (PNG paths relative to
    /// `base_dir`).
    pub fn build(spec: &WorldSpec, base_dir: &Path) -> Result<Scene, WorldError> {
        let mut materials = Vec::new();
        let mut bake = |tex: &TextureSpec, extent: (f64, f64), surface: String| {
            let m = Material::bake(tex, extent, base_dir)
                .map_err(|source| WorldError::Texture { surface, source })?;
            materials.push(m);
            Ok::<usize, WorldError>(materials.len() - 1)
        };
        let mut faces = Vec::new();
        let mut rects = Vec::new();
        for (wi, wall) in spec.walls.iter().enumerate() {
            let h = finite_pos(&format!("wall {wi} height_m"), wall.height_m)?;
            let mut pts = wall.points.clone();
            if pts.len() < 2 {
                return Err(WorldError::Geometry(format!(
                    "wall {wi} needs at least two points"
                )));
            }
            for p in &pts {
                finite(&format!("wall {wi} points"), &[p.0, p.1])?;
            }
            if wall.closed {
                pts.push(pts[0]);
            }
            let total: f64 = pts
                .windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum();
            let mat = bake(&wall.texture, (total, h), format!("wall {wi}"))?;
            let mut u0 = 0.0;
            for (si, w) in pts.windows(2).enumerate() {
                let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
                if len < 1e-9 {
                    return Err(WorldError::Geometry(format!(
                        "wall {wi} segment {si} has zero length"
                    )));
                }
                faces.push(VerticalFace {
                    a: [w[0].0, w[0].1],
                    b: [w[1].0, w[1].1],
                    height_m: h,
                    u0_m: u0,
                    material: mat,
                });
                u0 += len;
            }
        }
        for (bi, b) in spec.boxes.iter().enumerate() {
            add_box(bi, b, &mut faces, &mut rects, &mut bake)?;
        }
        for (qi, q) in spec.quads.iter().enumerate() {
            add_quad(qi, q, &mut rects, &mut bake)?;
        }
        let floor_material = match &spec.floor {
            Some(t) => bake(t, (f64::INFINITY, f64::INFINITY), "floor".into())?,
            None => bake(
                &TextureSpec::Uniform { gray: 128 },
                (1.0, 1.0),
                "floor".into(),
            )?,
        };
        let ceiling = match &spec.ceiling {
            Some(c) => {
                let h = finite_pos("ceiling height_m", c.height_m)?;
                Some((
                    h,
                    bake(&c.texture, (f64::INFINITY, f64::INFINITY), "ceiling".into())?,
                ))
            }
            None => None,
        };
        Ok(Scene {
            faces: split_at_contacts(faces),
            rects,
            floor_material,
            ceiling,
            materials,
            background: spec.background,
        })
    }
}

fn add_box(
    bi: usize,
    b: &BoxSpec,
    faces: &mut Vec<VerticalFace>,
    rects: &mut Vec<PlaneRect>,
    bake: &mut impl FnMut(&TextureSpec, (f64, f64), String) -> Result<usize, WorldError>,
) -> Result<(), WorldError> {
    let what = format!("box {bi}");
    finite(&what, &[b.center.0, b.center.1, b.yaw_deg])?;
    let (sx, sy) = (finite_pos(&what, b.size.0)?, finite_pos(&what, b.size.1)?);
    let h = finite_pos(&what, b.height_m)?;
    let perimeter = 2.0 * (sx + sy);
    let mat = bake(&b.texture, (perimeter, h), what)?;
    let (s, c) = b.yaw_deg.to_radians().sin_cos();
    let corner = |lx: f64, ly: f64| [b.center.0 + c * lx - s * ly, b.center.1 + s * lx + c * ly];
    // Counter-clockwise seen from above: the outside is to the right of each side.
    let cs = [
        corner(-sx / 2.0, -sy / 2.0),
        corner(sx / 2.0, -sy / 2.0),
        corner(sx / 2.0, sy / 2.0),
        corner(-sx / 2.0, sy / 2.0),
    ];
    let lens = [sx, sy, sx, sy];
    let mut u0 = 0.0;
    for k in 0..4 {
        faces.push(VerticalFace {
            a: cs[k],
            b: cs[(k + 1) % 4],
            height_m: h,
            u0_m: u0,
            material: mat,
        });
        u0 += lens[k];
    }
    rects.push(PlaneRect {
        center: Vector3::new(b.center.0, b.center.1, h),
        ex: Vector3::new(c, s, 0.0),
        ey: Vector3::new(-s, c, 0.0),
        normal: Vector3::z(),
        half_m: (sx / 2.0, sy / 2.0),
        material: mat,
    });
    Ok(())
}

fn add_quad(
    qi: usize,
    q: &QuadSpec,
    rects: &mut Vec<PlaneRect>,
    bake: &mut impl FnMut(&TextureSpec, (f64, f64), String) -> Result<usize, WorldError>,
) -> Result<(), WorldError> {
    let what = format!("quad {qi}");
    finite(
        &what,
        &[
            q.center.0,
            q.center.1,
            q.center.2,
            q.rpy_deg.0,
            q.rpy_deg.1,
            q.rpy_deg.2,
        ],
    )?;
    let (w, h) = (finite_pos(&what, q.size.0)?, finite_pos(&what, q.size.1)?);
    let mat = bake(&q.texture, (w, h), what)?;
    let r = Rotation3::from_euler_angles(
        q.rpy_deg.0.to_radians(),
        q.rpy_deg.1.to_radians(),
        q.rpy_deg.2.to_radians(),
    );
    let m = r.matrix();
    rects.push(PlaneRect {
        center: Vector3::new(q.center.0, q.center.1, q.center.2),
        ex: m.column(0).into_owned(),
        ey: m.column(1).into_owned(),
        normal: m.column(2).into_owned(),
        half_m: (w / 2.0, h / 2.0),
        material: mat,
    });
    Ok(())
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Splits every face at interior points where another face crosses or touches it.
fn split_at_contacts(faces: Vec<VerticalFace>) -> Vec<VerticalFace> {
    const EPS: f64 = 1e-9;
    let mut cuts: Vec<Vec<f64>> = vec![Vec::new(); faces.len()];
    for i in 0..faces.len() {
        for j in i + 1..faces.len() {
            let (p, q) = (&faces[i], &faces[j]);
            let e = [p.b[0] - p.a[0], p.b[1] - p.a[1]];
            let f = [q.b[0] - q.a[0], q.b[1] - q.a[1]];
            let den = cross(e, f);
            if den.abs() < 1e-12 * (e[0].hypot(e[1]) * f[0].hypot(f[1])) {
                continue; // parallel or collinear: no single contact point
            }
            let w = [q.a[0] - p.a[0], q.a[1] - p.a[1]];
            let s = cross(w, f) / den;
            let t = cross(w, e) / den;
            if (-EPS..=1.0 + EPS).contains(&s) && (-EPS..=1.0 + EPS).contains(&t) {
                if s > EPS && s < 1.0 - EPS {
                    cuts[i].push(s);
                }
                if t > EPS && t < 1.0 - EPS {
                    cuts[j].push(t);
                }
            }
        }
    }
    let mut out = Vec::with_capacity(faces.len());
    for (face, mut c) in faces.into_iter().zip(cuts) {
        if c.is_empty() {
            out.push(face);
            continue;
        }
        c.sort_by(f64::total_cmp);
        c.dedup_by(|a, b| (*a - *b).abs() < EPS);
        let len = (face.b[0] - face.a[0]).hypot(face.b[1] - face.a[1]);
        let at = |s: f64| {
            [
                face.a[0] + s * (face.b[0] - face.a[0]),
                face.a[1] + s * (face.b[1] - face.a[1]),
            ]
        };
        let mut prev = 0.0;
        for s in c.into_iter().chain(std::iter::once(1.0)) {
            out.push(VerticalFace {
                a: at(prev),
                b: if s == 1.0 { face.b } else { at(s) },
                u0_m: face.u0_m + prev * len,
                ..face.clone()
            });
            prev = s;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face(a: [f64; 2], b: [f64; 2]) -> VerticalFace {
        VerticalFace {
            a,
            b,
            height_m: 1.0,
            u0_m: 0.0,
            material: 0,
        }
    }

    #[test]
    fn crossing_faces_are_split_with_continuous_u() {
        let out = split_at_contacts(vec![
            face([0.0, 0.0], [2.0, 0.0]),
            face([1.0, -1.0], [1.0, 1.0]),
            face([2.0, 0.0], [2.0, 1.0]), // shares an endpoint only: not split
        ]);
        assert_eq!(out.len(), 5);
        assert_eq!(out[0].b, [1.0, 0.0]);
        assert_eq!(out[1].a, [1.0, 0.0]);
        assert!((out[1].u0_m - 1.0).abs() < 1e-12);
        assert_eq!(out[4], face([2.0, 0.0], [2.0, 1.0]));
    }
}
