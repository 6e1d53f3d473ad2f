//! Tracing one viewing ray through the prepared scene: exact ray–plane intersections with the
//! candidate vertical faces of the ray's angular interval (front to back, first valid hit wins),
//! the interval's rectangles, the floor z = 0 and the ceiling.
//!
//! Camera-relative world coordinates, f32. For a unit world direction d from the optical centre a
//! surface point is at t·d; the face test solves a + s·e = t·d_xy in 2-D (t = k / cross(d, e)) and
//! accepts the hit when the height t·d_z lies on the face.

use crate::world::visibility::FrameGeometry;

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the unit ray, metres.
    pub t: f32,
    /// Material index.
    pub material: u32,
    /// Texture u, metres.
    pub u: f32,
    /// Texture v, metres.
    pub v: f32,
    /// |cos| of the incidence angle (normal · ray).
    pub cos_incidence: f32,
}

/// Per-frame constants besides the interval structure.
#[derive(Debug, Clone, Copy)]
pub struct FramePlanes {
    /// Camera height above the floor, metres.
    pub cz: f32,
    /// Camera x, y in the world (floor and ceiling texture coordinates).
    pub cxy: [f32; 2],
    /// Floor material.
    pub floor_material: u32,
    /// Ceiling height above the camera and material.
    pub ceiling: Option<(f32, u32)>,
}

impl Hit {
    /// The "nothing hit" value: infinite distance, material `u32::MAX`.
    pub const MISS: Hit = Hit {
        t: f32::INFINITY,
        material: u32::MAX,
        u: 0.0,
        v: 0.0,
        cos_incidence: 1.0,
    };

    /// Whether the ray hit a surface.
    #[inline(always)]
    pub fn is_hit(&self) -> bool {
        self.material != u32::MAX
    }
}

/// Traces unit world direction `d`; `hint` carries the angular interval between calls.
/// Returns [`Hit::MISS`] when nothing is hit.
#[inline(always)]
pub fn trace(g: &FrameGeometry, planes: &FramePlanes, d: [f32; 3], hint: &mut usize) -> Hit {
    let hit = trace_walls(g, planes, d, hint);
    floor_or_ceiling(planes, d, hit)
}

/// The faces and rectangles part of [`trace`]: the nearest wall or rectangle hit of `d`, before
/// the floor and ceiling planes are considered ([`floor_or_ceiling`]).
#[inline(always)]
pub fn trace_walls(g: &FrameGeometry, planes: &FramePlanes, d: [f32; 3], hint: &mut usize) -> Hit {
    let mut hit = Hit::MISS;
    let k = if d[0] * d[0] + d[1] * d[1] > 1e-14 {
        let k = g.locate([d[0], d[1]], *hint);
        *hint = k;
        for f in g.faces_of(k) {
            let den = d[0] * f.e[1] - d[1] * f.e[0];
            let inv = 1.0 / den;
            let t = f.k * inv;
            // Same as `!(t > 0.0) || t.is_infinite()` (NaN included), in two comparisons.
            if !(t > 0.0 && t < f32::INFINITY) {
                continue;
            }
            let z = t * d[2];
            if z < -planes.cz {
                if d[2] < 0.0 {
                    break; // below the floor: every farther face is lower still
                }
                continue;
            }
            if z > f.top {
                continue;
            }
            let s = (f.a[0] * d[1] - f.a[1] * d[0]) * inv;
            hit = Hit {
                t,
                material: f.material,
                u: f.u0 + s * f.len,
                v: f.height - (planes.cz + z),
                cos_incidence: (f.n[0] * d[0] + f.n[1] * d[1]).abs(),
            };
            break;
        }
        k
    } else {
        *hint
    };
    for r in g.rects_of(k) {
        let nd = r.n[0] * d[0] + r.n[1] * d[1] + r.n[2] * d[2];
        let t = r.np / nd;
        if !(t > 0.0 && t < hit.t) {
            continue;
        }
        let q = [t * d[0] - r.p[0], t * d[1] - r.p[1], t * d[2] - r.p[2]];
        let lx = q[0] * r.ex[0] + q[1] * r.ex[1] + q[2] * r.ex[2];
        let ly = q[0] * r.ey[0] + q[1] * r.ey[1] + q[2] * r.ey[2];
        if lx.abs() <= r.half[0] && ly.abs() <= r.half[1] {
            hit = Hit {
                t,
                material: r.material,
                u: lx + r.half[0],
                v: r.half[1] - ly,
                cos_incidence: nd.abs(),
            };
        }
    }
    hit
}

/// The floor (d_z < 0) or ceiling (d_z > 0) hit of `d` when it is nearer than `hit`, else `hit`.
#[inline(always)]
pub fn floor_or_ceiling(planes: &FramePlanes, d: [f32; 3], hit: Hit) -> Hit {
    if d[2] < 0.0 {
        let t = -planes.cz / d[2];
        if t < hit.t {
            return Hit {
                t,
                material: planes.floor_material,
                u: planes.cxy[0] + t * d[0],
                v: -(planes.cxy[1] + t * d[1]),
                cos_incidence: -d[2],
            };
        }
    } else if let Some((h, m)) = planes.ceiling {
        if d[2] > 0.0 {
            let t = h / d[2];
            if t < hit.t {
                return Hit {
                    t,
                    material: m,
                    u: planes.cxy[0] + t * d[0],
                    v: planes.cxy[1] + t * d[1],
                    cos_incidence: d[2],
                };
            }
        }
    }
    hit
}
