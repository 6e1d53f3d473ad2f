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
    /// CSR offsets into `faces` per interval (len = intervals + 1).
    pub face_start: Vec<u32>,
    /// Face candidates, front to back within each interval.
    pub faces: Vec<FaceRel>,
    /// CSR offsets into `rects` per interval.
    pub rect_start: Vec<u32>,
    /// Rectangle candidates per interval.
    pub rects: Vec<RectRel>,
    angles: Vec<f64>,
    all_faces: Vec<FaceRel>,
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
        self.angles.sort_by(f64::total_cmp);
        self.angles.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        self.breaks.clear();
        self.breaks
            .extend(self.angles.iter().map(|a| [a.cos() as f32, a.sin() as f32]));
        self.face_start.clear();
        self.rect_start.clear();
        self.faces.clear();
        self.rects.clear();
        let n = self.angles.len();
        for k in 0..n {
            let a0 = self.angles[k];
            let a1 = if k + 1 < n {
                self.angles[k + 1]
            } else {
                self.angles[0] + 2.0 * PI
            };
            let mid = 0.5 * (a0 + a1);
            let m = [mid.cos(), mid.sin()];
            self.face_start.push(self.faces.len() as u32);
            self.order.clear();
            for (i, f) in self.all_faces.iter().enumerate() {
                let a = [f64::from(f.a[0]), f64::from(f.a[1])];
                let e = [f64::from(f.e[0]), f64::from(f.e[1])];
                if let Some(t) = ray_segment(m, a, e) {
                    self.order.push((t, i as u32));
                }
            }
            self.order.sort_by(|x, y| x.0.total_cmp(&y.0));
            self.faces
                .extend(self.order.iter().map(|&(_, i)| self.all_faces[i as usize]));
            self.rect_start.push(self.rects.len() as u32);
            for (r, c) in &self.all_rects {
                if rect_meets_ray(m, c) {
                    self.rects.push(*r);
                }
            }
        }
        self.face_start.push(self.faces.len() as u32);
        self.rect_start.push(self.rects.len() as u32);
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
    use crate::world::spec::{TextureSpec, WallSpec, WorldSpec};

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
            assert_eq!(g.face_start[k + 1] - g.face_start[k], 1);
        }
        for (i, ang) in [0.1f32, 1.7, 3.1, -2.0, -0.3].iter().enumerate() {
            let d = [ang.cos(), ang.sin()];
            let k = g.locate(d, i * 5);
            let b0 = g.breaks[k];
            let b1 = g.breaks[(k + 1) % g.intervals()];
            assert!(b0[0] * d[1] - b0[1] * d[0] >= 0.0 && d[0] * b1[1] - d[1] * b1[0] > 0.0);
        }
    }
}
