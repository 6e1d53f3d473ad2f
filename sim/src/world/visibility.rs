//! Per-frame 2-D visibility structure: angular intervals around the camera with front-to-back
//! candidate lists.
//!
//! Seen from the camera's floor position, the azimuths of all face endpoints and rectangle
//! corners (plus 8 fixed directions, so every interval spans less than π) cut the full turn into
//! intervals. Within one interval every horizontal ray crosses the same set of vertical faces in
//! the same order (faces were split at contacts, so none cross inside an interval), found by an
//! exact 2-D ray–segment intersection along the interval's middle direction. A rectangle is a
//! candidate of an interval when its floor projection meets the middle ray (or contains the
//! camera). Pixels then locate their interval by walking from a hint with cross products against
//! the breakpoint directions — no atan2 per pixel.
//!
//! All quantities are camera-relative (world axes, origin at the optical centre) in f32.

use super::scene::Scene;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// A vertical face relative to the camera, ready for the per-pixel test.
#[derive(Debug, Clone, Copy)]
pub struct FaceRel {
    /// Start point minus camera (x, y).
    pub a: [f32; 2],
    /// Direction b − a.
    pub e: [f32; 2],
    /// cross(a, e): the ray parameter is t = k / cross(d, e).
    pub k: f32,
    /// Height of the top edge minus the camera height (z range relative to the camera: [−cz, top]).
    pub top: f32,
    /// Face length, metres.
    pub len: f32,
    /// Texture u at a, metres.
    pub u0: f32,
    /// Top edge height in the world (v = height − z).
    pub height: f32,
    /// Material index.
    pub material: u32,
    /// Unit horizontal normal (for the footprint estimate).
    pub n: [f32; 2],
}

/// A rectangle relative to the camera.
#[derive(Debug, Clone, Copy)]
pub struct RectRel {
    /// Centre minus camera.
    pub p: [f32; 3],
    /// Unit local x.
    pub ex: [f32; 3],
    /// Unit local y.
    pub ey: [f32; 3],
    /// Unit normal.
    pub n: [f32; 3],
    /// n · p: the ray parameter is t = np / (n · d).
    pub np: f32,
    /// Half sizes.
    pub half: [f32; 2],
    /// Material index.
    pub material: u32,
}

/// Angular intervals with their candidates, rebuilt each frame (buffers are reused).
#[derive(Debug, Clone, Default)]
pub struct FrameGeometry {
    /// Camera position in the world (f64).
    pub cam: Vector3<f64>,
    /// Unit breakpoint directions sorted by azimuth; interval k spans [breaks[k], breaks[k+1]).
    pub breaks: Vec<[f32; 2]>,
    /// Face candidates of the built intervals, each interval's front to back.
    pub faces: Vec<FaceRel>,
    /// Rectangle candidates of the built intervals.
    pub rects: Vec<RectRel>,
    /// Range of `faces` per interval.
    face_range: Vec<[u32; 2]>,
    /// Range of `rects` per interval.
    rect_range: Vec<[u32; 2]>,
    /// Whether an interval's lists are built.
    built: Vec<bool>,
    angles: Vec<f64>,
    all_faces: Vec<FaceRel>,
    /// a, e (as f64) and cross(a, e) of every face of `all_faces`.
    faces_f64: Vec<([f64; 2], [f64; 2], f64)>,
    all_rects: Vec<(RectRel, [[f64; 2]; 4])>,
    order: Vec<(f64, u32)>,
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Exact 2-D intersection of the ray from the origin along `m` with segment a→a+e:
/// the ray parameter t > 0 if they meet.
fn ray_segment(m: [f64; 2], a: [f64; 2], e: [f64; 2]) -> Option<f64> {
    let den = cross(m, e);
    if den.abs() < 1e-15 {
        return None;
    }
    let t = cross(a, e) / den;
    let s = cross(a, m) / den;
    (t > 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
}

fn f32x3(v: Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl FrameGeometry {
    /// Number of angular intervals.
    pub fn intervals(&self) -> usize {
        self.breaks.len()
    }

    /// Rebuilds the structure for a camera at `cam` (world metres).
    pub fn prepare(&mut self, scene: &Scene, cam: Vector3<f64>) {
        self.prepare_breaks(scene, cam);
        for k in 0..self.intervals() {
            self.build(k);
        }
    }

    /// The first part of [`Self::prepare`]: the breakpoints (enough for [`Self::locate`]), the
    /// candidate lists of no interval yet; [`Self::build`] adds those of the intervals a caller
    /// needs (exactly the lists of [`Self::prepare`], which builds every interval).
    pub fn prepare_breaks(&mut self, scene: &Scene, cam: Vector3<f64>) {
        self.cam = cam;
        let (cx, cy) = (cam.x, cam.y);
        self.angles.clear();
        self.all_faces.clear();
        self.all_rects.clear();
        for k in 0..8 {
            self.angles.push(-PI + k as f64 * PI / 4.0);
        }
        for f in &scene.faces {
            let a = [f.a[0] - cx, f.a[1] - cy];
            let e = [f.b[0] - f.a[0], f.b[1] - f.a[1]];
            let len = e[0].hypot(e[1]);
            self.angles.push(a[1].atan2(a[0]));
            self.angles.push((a[1] + e[1]).atan2(a[0] + e[0]));
            self.all_faces.push(FaceRel {
                a: [a[0] as f32, a[1] as f32],
                e: [e[0] as f32, e[1] as f32],
                k: cross(a, e) as f32,
                top: (f.height_m - cam.z) as f32,
                len: len as f32,
                u0: f.u0_m as f32,
                height: f.height_m as f32,
                material: f.material as u32,
                n: [(-e[1] / len) as f32, (e[0] / len) as f32],
            });
        }
        for r in &scene.rects {
            let p = r.center - cam;
            let (hx, hy) = r.half_m;
            let mut corners = [[0.0; 2]; 4];
            for (c, (sx, sy)) in
                corners
                    .iter_mut()
                    .zip([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)])
            {
                let q = p + r.ex * (sx * hx) + r.ey * (sy * hy);
                *c = [q.x, q.y];
                self.angles.push(q.y.atan2(q.x));
            }
            self.all_rects.push((
                RectRel {
                    p: f32x3(p),
                    ex: f32x3(r.ex),
                    ey: f32x3(r.ey),
                    n: f32x3(r.normal),
                    np: r.normal.dot(&p) as f32,
                    half: [hx as f32, hy as f32],
                    material: r.material as u32,
                },
                corners,
            ));
        }
        self.faces_f64.clear();
        self.faces_f64.extend(self.all_faces.iter().map(|f| {
            let a = [f64::from(f.a[0]), f64::from(f.a[1])];
            let e = [f64::from(f.e[0]), f64::from(f.e[1])];
            (a, e, cross(a, e))
        }));
        self.angles.sort_by(f64::total_cmp);
        self.angles.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        self.breaks.clear();
        self.breaks
            .extend(self.angles.iter().map(|a| [a.cos() as f32, a.sin() as f32]));
        self.faces.clear();
        self.rects.clear();
        let n = self.angles.len();
        self.face_range.clear();
        self.face_range.resize(n, [0, 0]);
        self.rect_range.clear();
        self.rect_range.resize(n, [0, 0]);
        self.built.clear();
        self.built.resize(n, false);
    }

    /// Builds the candidate lists of interval `k` after [`Self::prepare_breaks`] (nothing if
    /// they are built already).
    pub fn build(&mut self, k: usize) {
        if self.built[k] {
            return;
        }
        self.built[k] = true;
        let n = self.angles.len();
        let a0 = self.angles[k];
        let a1 = if k + 1 < n {
            self.angles[k + 1]
        } else {
            self.angles[0] + 2.0 * PI
        };
        let mid = 0.5 * (a0 + a1);
        let m = [mid.cos(), mid.sin()];
        self.order.clear();
        for (i, &(a, e, ka)) in self.faces_f64.iter().enumerate() {
            // Cheap exact rejections before the two divisions of `ray_segment`: its
            // t = ka / den is not > 0 unless ka and den are non-zero with one sign, and
            // s = sa / den is < 0 where sa and den have opposite signs and |sa| ≥ 1e-200
            // (with |den| ≤ |e| ≤ 1e3·√2, s cannot underflow to −0 then).
            let den = cross(m, e);
            if !((ka > 0.0 && den > 0.0) || (ka < 0.0 && den < 0.0)) {
                continue;
            }
            let sa = cross(a, m);
            let short = e[0].abs().max(e[1].abs()) <= 1e3;
            if short && sa.abs() >= 1e-200 && (sa > 0.0) != (den > 0.0) {
                continue;
            }
            if let Some(t) = ray_segment(m, a, e) {
                self.order.push((t, i as u32));
            }
        }
        self.order.sort_by(|x, y| x.0.total_cmp(&y.0));
        let f0 = self.faces.len() as u32;
        self.faces
            .extend(self.order.iter().map(|&(_, i)| self.all_faces[i as usize]));
        self.face_range[k] = [f0, self.faces.len() as u32];
        let r0 = self.rects.len() as u32;
        for (r, c) in &self.all_rects {
            if rect_meets_ray(m, c) {
                self.rects.push(*r);
            }
        }
        self.rect_range[k] = [r0, self.rects.len() as u32];
    }

    /// Whether the lists of interval `k` are built.
    #[inline(always)]
    pub fn is_built(&self, k: usize) -> bool {
        self.built[k]
    }

    /// Face candidates of interval `k`, front to back (built: [`Self::build`]).
    #[inline(always)]
    pub fn faces_of(&self, k: usize) -> &[FaceRel] {
        debug_assert!(self.built[k], "interval {k} not built");
        let [a, b] = self.face_range[k];
        &self.faces[a as usize..b as usize]
    }

    /// Rectangle candidates of interval `k` (built: [`Self::build`]).
    #[inline(always)]
    pub fn rects_of(&self, k: usize) -> &[RectRel] {
        debug_assert!(self.built[k], "interval {k} not built");
        let [a, b] = self.rect_range[k];
        &self.rects[a as usize..b as usize]
    }

    /// Interval containing horizontal direction `d` (need not be unit), walking from `hint`.
    #[inline(always)]
    pub fn locate(&self, d: [f32; 2], hint: usize) -> usize {
        let n = self.breaks.len();
        let mut k = hint.min(n - 1);
        for _ in 0..2 * n + 2 {
            let b0 = self.breaks[k];
            let b1 = self.breaks[if k + 1 == n { 0 } else { k + 1 }];
            if b0[0] * d[1] - b0[1] * d[0] < 0.0 {
                k = if k == 0 { n - 1 } else { k - 1 };
            } else if d[0] * b1[1] - d[1] * b1[0] <= 0.0 {
                k = if k + 1 == n { 0 } else { k + 1 };
            } else {
                return k;
            }
        }
        k
    }
}

/// Does the ray from the origin along `m` meet the floor projection (a parallelogram, possibly
/// degenerate) of a rectangle with corners `c`, or does the projection contain the origin?
fn rect_meets_ray(m: [f64; 2], c: &[[f64; 2]; 4]) -> bool {
    let mut sign = 0i32;
    let mut inside = true;
    for k in 0..4 {
        let (p, q) = (c[k], c[(k + 1) % 4]);
        let e = [q[0] - p[0], q[1] - p[1]];
        if ray_segment(m, p, e).is_some() {
            return true;
        }
        let s = cross(e, [-p[0], -p[1]]);
        let sg = if s > 1e-12 {
            1
        } else if s < -1e-12 {
            -1
        } else {
            0
        };
        if sg == 0 || (sign != 0 && sg != sign) {
            inside = false;
        }
        sign = if sg != 0 { sg } else { sign };
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::texture::TextureSpec;
    use crate::spec::world::{WallSpec, WorldSpec};

    fn room() -> Scene {
        let spec = WorldSpec {
            walls: vec![WallSpec {
                points: vec![(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)],
                closed: true,
                height_m: 1.0,
                texture: TextureSpec::Uniform { gray: 100 },
            }],
            boxes: vec![],
            quads: vec![],
            floor: None,
            ceiling: None,
            background: 0,
        };
        Scene::build(&spec, Path::new(".")).unwrap()
    }
    use std::path::Path;

    #[test]
    fn intervals_see_walls_and_locate_walks() {
        let scene = room();
        let mut g = FrameGeometry::default();
        g.prepare(&scene, Vector3::new(0.5, 0.0, 0.2));
        // 8 fixed + 4 corners (all distinct).
        assert_eq!(g.intervals(), 12);
        for k in 0..g.intervals() {
            // Inside a closed room every direction sees exactly one wall.
            assert_eq!(g.faces_of(k).len(), 1);
        }
        for (i, ang) in [0.1f32, 1.7, 3.1, -2.0, -0.3].iter().enumerate() {
            let d = [ang.cos(), ang.sin()];
            let k = g.locate(d, i * 5);
            let b0 = g.breaks[k];
            let b1 = g.breaks[(k + 1) % g.intervals()];
            assert!(b0[0] * d[1] - b0[1] * d[0] >= 0.0 && d[0] * b1[1] - d[1] * b1[0] > 0.0);
        }
    }

    #[test]
    fn lazily_built_intervals_equal_the_eager_ones() {
        let spec = WorldSpec {
            walls: vec![
                WallSpec {
                    points: vec![(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)],
                    closed: true,
                    height_m: 1.0,
                    texture: TextureSpec::Uniform { gray: 100 },
                },
                WallSpec {
                    points: vec![(0.3, -1.0), (0.9, 0.4), (1.5, -0.2)],
                    closed: false,
                    height_m: 0.5,
                    texture: TextureSpec::Uniform { gray: 10 },
                },
            ],
            boxes: vec![],
            quads: vec![],
            floor: None,
            ceiling: None,
            background: 0,
        };
        let scene = Scene::build(&spec, Path::new(".")).unwrap();
        let cam = Vector3::new(-0.4, 0.1, 0.2);
        let (mut eager, mut lazy) = (FrameGeometry::default(), FrameGeometry::default());
        eager.prepare(&scene, cam);
        // A used structure, rebuilt lazily in a scrambled order with repeats.
        lazy.prepare(&scene, Vector3::new(1.0, 1.0, 0.2));
        lazy.prepare_breaks(&scene, cam);
        let n = eager.intervals();
        assert_eq!(lazy.breaks, eager.breaks);
        for k in (0..3 * n).map(|i| (i * 7) % n) {
            lazy.build(k);
        }
        for k in 0..n {
            assert!(lazy.is_built(k));
            let bits = |f: &[FaceRel]| -> Vec<[u32; 3]> {
                f.iter()
                    .map(|f| [f.k.to_bits(), f.a[0].to_bits(), f.material])
                    .collect()
            };
            assert_eq!(
                bits(lazy.faces_of(k)),
                bits(eager.faces_of(k)),
                "interval {k}"
            );
            assert_eq!(lazy.rects_of(k).len(), eager.rects_of(k).len());
        }
    }
}
