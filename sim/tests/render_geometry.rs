//! Renderer geometry: checkerboard corners at their analytic projections, exact depth of walls
//! and floor, occlusion by boxes.

use nalgebra::{Isometry3, Point3, Rotation3, Vector3};
use sim::camera_model::{camera_pose_in_world, CameraModel};
use sim::render::Renderer;
use sim::spec::camera::{CameraSpec, MountSpec};
use sim::spec::texture::TextureSpec;
use sim::spec::world::{BoxSpec, QuadSpec, WallSpec, WorldSpec};
use std::path::Path;

fn camera(supersample: u32) -> CameraSpec {
    let mut c: CameraSpec = ron::from_str("()").unwrap();
    c.supersample = supersample;
    c
}

fn empty_world() -> WorldSpec {
    ron::from_str("()").unwrap()
}

fn pose() -> Isometry3<f64> {
    camera_pose_in_world(0.0, 0.0, 0.0, &MountSpec::default())
}

/// cornerSubPix-style refinement: the corner q minimises Σ w (g·(p − q))² over a window, i.e.
/// every gradient is orthogonal to the line from q to its pixel (Förstner).
fn refine_corner(
    img: &[f64],
    w: usize,
    h: usize,
    start: (f64, f64),
    radius: i64,
) -> Option<(f64, f64)> {
    let (mut qx, mut qy) = start;
    for _ in 0..50 {
        let (cx, cy) = (qx.round() as i64, qy.round() as i64);
        let (mut a, mut b, mut c, mut bx, mut by) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let (x, y) = (cx + dx, cy + dy);
                if x < 1 || y < 1 || x >= w as i64 - 1 || y >= h as i64 - 1 {
                    return None;
                }
                let at = |x: i64, y: i64| img[y as usize * w + x as usize];
                let gx = 0.5 * (at(x + 1, y) - at(x - 1, y));
                let gy = 0.5 * (at(x, y + 1) - at(x, y - 1));
                let r2 = ((x as f64 - qx).powi(2) + (y as f64 - qy).powi(2))
                    / (radius as f64 * 0.6).powi(2);
                let wgt = (-0.5 * r2).exp();
                let (gxx, gxy, gyy) = (wgt * gx * gx, wgt * gx * gy, wgt * gy * gy);
                a += gxx;
                b += gxy;
                c += gyy;
                bx += gxx * x as f64 + gxy * y as f64;
                by += gxy * x as f64 + gyy * y as f64;
            }
        }
        let det = a * c - b * b;
        if det.abs() < 1e-9 {
            return None;
        }
        let nx = (c * bx - b * by) / det;
        let ny = (a * by - b * bx) / det;
        let step = (nx - qx).hypot(ny - qy);
        qx = nx;
        qy = ny;
        if step < 1e-6 {
            return Some((qx, qy));
        }
    }
    Some((qx, qy))
}

#[test]
fn checker_corners_project_analytically() {
    let (s, m, nu, nv) = (0.05, 0.03, 8usize, 6usize);
    let size = (nu as f64 * s + 2.0 * m, nv as f64 * s + 2.0 * m);
    let rpy = (90.0f64 + 8.0, 6.0f64, -90.0f64 + 25.0);
    let center = (1.1, 0.12, 0.2);
    let mut world = empty_world();
    world.quads.push(QuadSpec {
        center,
        rpy_deg: rpy,
        size,
        texture: TextureSpec::Checker {
            square_m: s,
            dark: 20,
            light: 230,
            margin_m: m,
        },
    });
    let cam_spec = camera(2);
    let r = Renderer::new(&world, &cam_spec, Path::new("."), 1).unwrap();
    let w_t_c = pose();
    let frame = r.render(&w_t_c, 0);
    let cam = CameraModel::from_spec(&cam_spec).unwrap();
    let (w, h) = (cam.width as usize, cam.height as usize);
    let img: Vec<f64> = frame.gray.iter().map(|&g| f64::from(g)).collect();
    let rot =
        Rotation3::from_euler_angles(rpy.0.to_radians(), rpy.1.to_radians(), rpy.2.to_radians());
    let c_t_w = w_t_c.inverse();
    let mut sq = 0.0;
    let mut n = 0;
    let mut worst: f64 = 0.0;
    for j in 1..nv {
        for i in 1..nu {
            let lx = m + i as f64 * s - size.0 / 2.0;
            let ly = size.1 / 2.0 - (m + j as f64 * s);
            let p_w = Vector3::new(center.0, center.1, center.2) + rot * Vector3::new(lx, ly, 0.0);
            let p_c = c_t_w * Point3::from(p_w);
            let uv = cam.project(&p_c.coords).unwrap();
            let start = (uv.x + 0.8, uv.y - 0.7);
            let q = refine_corner(&img, w, h, start, 6).expect("corner inside the image");
            let e2 = (q.0 - uv.x).powi(2) + (q.1 - uv.y).powi(2);
            worst = worst.max(e2.sqrt());
            sq += e2;
            n += 1;
        }
    }
    let rms = (sq / n as f64).sqrt();
    println!("checker corners: n = {n}, RMS = {rms:.4} px, worst = {worst:.4} px");
    assert_eq!(n, 35);
    assert!(rms < 0.05, "corner RMS {rms} px (worst {worst})");
}

/// Ray parameter of the first hit of ray c + t·d with an oriented box (yaw about z), if any.
fn ray_box(c: Vector3<f64>, d: Vector3<f64>, b: &BoxSpec) -> Option<f64> {
    let yaw = b.yaw_deg.to_radians();
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw);
    let lc = rot * (c - Vector3::new(b.center.0, b.center.1, 0.0));
    let ld = rot * d;
    let lo = [-b.size.0 / 2.0, -b.size.1 / 2.0, 0.0];
    let hi = [b.size.0 / 2.0, b.size.1 / 2.0, b.height_m];
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if ld[k].abs() < 1e-300 {
            if lc[k] < lo[k] || lc[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (a, b2) = ((lo[k] - lc[k]) / ld[k], (hi[k] - lc[k]) / ld[k]);
        t0 = t0.max(a.min(b2));
        t1 = t1.min(a.max(b2));
    }
    (t0 <= t1 && t0 > 0.0).then_some(t0)
}

/// Ray parameter of the hit with the (bounded) vertical wall from a to b of height h.
fn ray_wall(c: Vector3<f64>, d: Vector3<f64>, a: (f64, f64), b: (f64, f64), h: f64) -> Option<f64> {
    let e = (b.0 - a.0, b.1 - a.1);
    let n = Vector3::new(-e.1, e.0, 0.0);
    let nd = n.dot(&d);
    if nd.abs() < 1e-15 {
        return None;
    }
    let t = n.dot(&(Vector3::new(a.0, a.1, 0.0) - c)) / nd;
    let p = c + t * d;
    let s = ((p.x - a.0) * e.0 + (p.y - a.1) * e.1) / (e.0 * e.0 + e.1 * e.1);
    (t > 0.0 && (0.0..=1.0).contains(&s) && p.z >= 0.0 && p.z <= h).then_some(t)
}

/// Compares the rendered depth with the analytic first hit (walls, boxes, floor) per pixel;
/// returns the worst absolute error over wall and box pixels (floor pixels are checked inside).
fn check_depth(world: &WorldSpec, w_t_c: &Isometry3<f64>) -> (f64, usize, Vec<u8>) {
    let cam_spec = camera(1);
    let r = Renderer::new(world, &cam_spec, Path::new("."), 3).unwrap();
    let frame = r.render(w_t_c, 0);
    let cam = CameraModel::from_spec(&cam_spec).unwrap();
    let c = w_t_c.translation.vector;
    let mut worst: f64 = 0.0;
    let mut which = vec![0u8; frame.depth_m.len()];
    let mut hits = 0;
    for j in 0..cam.height as usize {
        for i in 0..cam.width as usize {
            let ray_c = cam.unproject(i as f64, j as f64).unwrap();
            let d = w_t_c.rotation * ray_c;
            let mut best = (f64::INFINITY, 0u8);
            if d.z < 0.0 {
                best = (-c.z / d.z, 1);
            }
            for wall in &world.walls {
                for seg in wall.points.windows(2) {
                    if let Some(t) = ray_wall(c, d, seg[0], seg[1], wall.height_m) {
                        if t < best.0 {
                            best = (t, 2);
                        }
                    }
                }
            }
            for (bi, b) in world.boxes.iter().enumerate() {
                if let Some(t) = ray_box(c, d, b) {
                    if t < best.0 {
                        best = (t, 3 + bi as u8);
                    }
                }
            }
            let expect = if best.0.is_finite() {
                best.0 * ray_c.z
            } else {
                0.0
            };
            let got = f64::from(frame.depth_m[j * cam.width as usize + i]);
            if best.1 == 1 {
                // Floor: f32 rays make grazing floor depth ill-conditioned (δz/z ≈ 1e-7/|d_z|);
                // compare relative depth where the ray descends by more than ~1°.
                if d.z < -0.02 {
                    assert!(
                        (got - expect).abs() < 1e-5 * expect,
                        "floor {got} vs {expect}"
                    );
                }
            } else {
                worst = worst.max((got - expect).abs());
            }
            which[j * cam.width as usize + i] = best.1;
            hits += usize::from(best.1 >= 2);
        }
    }
    (worst, hits, which)
}

fn wall(points: Vec<(f64, f64)>, height_m: f64) -> WallSpec {
    WallSpec {
        points,
        closed: false,
        height_m,
        texture: TextureSpec::Uniform { gray: 200 },
    }
}

#[test]
fn depth_of_fronto_parallel_and_oblique_walls_is_exact() {
    // Fronto-parallel wall 2 m ahead of the optical centre (camera at x = 0.05 looking +x).
    let mut world = empty_world();
    world.walls.push(wall(vec![(2.05, 5.0), (2.05, -5.0)], 3.0));
    let (worst, hits, which) = check_depth(&world, &pose());
    let r = Renderer::new(&world, &camera(1), Path::new("."), 3).unwrap();
    let frame = r.render(&pose(), 0);
    let wall_px: Vec<f32> = frame
        .depth_m
        .iter()
        .zip(&which)
        .filter(|(_, &k)| k == 2)
        .map(|(&d, _)| d)
        .collect();
    let wall_err = wall_px
        .iter()
        .map(|&d| (f64::from(d) - 2.0).abs())
        .fold(0.0, f64::max);
    println!("fronto-parallel: {} wall px, worst |z − 2| = {wall_err:e} m; worst vs analytic {worst:e} m", wall_px.len());
    assert!(wall_px.len() > 150_000 && hits > 150_000);
    assert!(wall_err < 1e-5 && worst < 1e-5);

    // Oblique wall (about 35° to the optical axis) seen from a rotated, pitched camera.
    let mut world = empty_world();
    world.walls.push(wall(vec![(1.0, 3.0), (3.5, -0.5)], 2.0));
    let mount = MountSpec {
        pitch_deg: 5.0,
        yaw_deg: -10.0,
        ..MountSpec::default()
    };
    let w_t_c = camera_pose_in_world(0.3, -0.2, 0.4, &mount);
    let (worst, hits, _) = check_depth(&world, &w_t_c);
    println!("oblique: {hits} wall px, worst depth error {worst:e} m");
    assert!(hits > 100_000);
    assert!(worst < 1e-5, "oblique worst depth error {worst}");
}

#[test]
fn boxes_occlude_the_wall_behind() {
    let mut world = empty_world();
    world.walls.push(wall(vec![(2.5, 4.0), (2.5, -4.0)], 1.5));
    let tex = TextureSpec::Uniform { gray: 90 };
    // A low box (below the camera: its top is visible) and a tall rotated one.
    world.boxes.push(BoxSpec {
        center: (1.0, 0.1),
        size: (0.3, 0.4),
        yaw_deg: 0.0,
        height_m: 0.1,
        texture: tex.clone(),
    });
    world.boxes.push(BoxSpec {
        center: (1.6, -0.45),
        size: (0.25, 0.25),
        yaw_deg: 30.0,
        height_m: 0.6,
        texture: tex,
    });
    let (worst, _, which) = check_depth(&world, &pose());
    let count = |k: u8| which.iter().filter(|&&w| w == k).count();
    println!(
        "occlusion: wall {} px, low box {} px, tall box {} px, floor {} px; worst depth error {worst:e} m",
        count(2),
        count(3),
        count(4),
        count(1)
    );
    assert!(count(3) > 2000 && count(4) > 2000 && count(2) > 50_000);
    assert!(worst < 1e-5, "worst depth error {worst}");
    // Rays just above the low box's far top edge pass over it to the wall behind: along the image
    // column through the box centre the depth jumps from the box top (< 1.1 m) to the wall (2.45 m).
    let r = Renderer::new(&world, &camera(1), Path::new("."), 3).unwrap();
    let frame = r.render(&pose(), 0);
    let cam = CameraModel::from_spec(&camera(1)).unwrap();
    let c_t_w = pose().inverse();
    let top_c = c_t_w * Point3::new(1.15, 0.1, 0.1);
    let uv = cam.project(&top_c.coords).unwrap();
    let (col, row) = (uv.x.round() as usize, uv.y.round() as usize);
    let above = frame.depth_m[(row - 3) * 640 + col];
    let below = frame.depth_m[(row + 3) * 640 + col];
    assert!(
        (f64::from(above) - 2.45).abs() < 0.01,
        "above the box: {above}"
    );
    assert!(
        f64::from(below) > 0.8 && f64::from(below) < 1.1,
        "on the box top: {below}"
    );
}

#[test]
fn crossing_walls_of_different_heights_are_resolved_exactly() {
    // An X of two walls (a low one and a tall one) plus a wall ending on the tall one (T).
    let mut world = empty_world();
    world.walls.push(wall(vec![(1.0, 1.2), (2.2, -1.0)], 0.25));
    world.walls.push(wall(vec![(1.0, -1.2), (2.6, 1.4)], 0.7));
    world.walls.push(wall(vec![(3.5, 0.3), (1.8, 0.0)], 1.2));
    world.walls.push(wall(vec![(4.0, 3.0), (4.0, -3.0)], 2.0));
    let (worst, hits, which) = check_depth(&world, &pose());
    println!("crossing walls: {hits} wall px, worst depth error {worst:e} m");
    assert!(which.iter().filter(|&&k| k == 2).count() > 100_000);
    assert!(worst < 1e-5, "worst depth error {worst}");
}
