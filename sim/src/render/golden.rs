//! Golden-hash check of the renderer output: renders 20 frames along a path through every
//! scenario that renders walls (plus a synthetic world with boxes, quads, a ceiling and
//! checkers) at several supersampling factors, with and without noise, vignetting and a pitched
//! mount, on 1 and 2 rayon threads (asserted equal), and compares one FNV-1a hash of every
//! output buffer per case with the stored `sim/tests/golden/render.txt`.
//!
//! Any change to a rendered pixel or depth fails it. A change that is meant to alter the images
//! regenerates the file with `GOLDEN_UPDATE=1 cargo test -p sim --release --lib render::golden`
//! and commits it alone, in a commit that says why.

use super::{RenderedFrame, Renderer};
use crate::camera_model::camera_pose_in_world;
use crate::spec::camera::{CameraSpec, MountSpec};
use crate::spec::scenario::Scenario;
use crate::spec::world::WorldSpec;
use crate::stereo_rig::right_camera_spec;
use std::path::{Path, PathBuf};

fn fnv(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h = (*h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
}

fn hash_frame(h: &mut u64, f: &RenderedFrame) {
    fnv(h, &f.width.to_le_bytes());
    fnv(h, &f.height.to_le_bytes());
    fnv(h, &f.gray);
    for d in &f.depth_m {
        fnv(h, &d.to_bits().to_le_bytes());
    }
}

/// Hash of 20 frames along a path from (x0, y0, th0), rendered on 1 and 2 threads (asserted
/// equal), the 2-thread renders reusing one output buffer.
fn case_hash(world: &WorldSpec, cam: &CameraSpec, base: &Path, seed: u64, start: [f64; 3]) -> u64 {
    let r = Renderer::new(world, cam, base, seed).expect("renderer");
    let pools: Vec<_> = [1, 2]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("pool")
        })
        .collect();
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut reused = RenderedFrame::default();
    for k in 0..20u64 {
        let kf = k as f64;
        let th = start[2] + 0.33 * kf;
        let (x, y) = (
            start[0] + 0.06 * kf * th.cos(),
            start[1] + 0.06 * kf * th.sin(),
        );
        let pose = camera_pose_in_world(x, y, th, &cam.mount);
        let one = pools[0].install(|| r.render(&pose, k));
        pools[1].install(|| r.render_into(&pose, k, &mut reused));
        assert_eq!(one, reused, "thread count changed frame {k}");
        hash_frame(&mut h, &one);
    }
    h
}

fn synthetic() -> WorldSpec {
    ron::from_str(
        "(walls: [(points: [(-2, -2), (3, -2), (3, 2.5), (-2, 2.5)], closed: true, height_m: 1.0,
                   texture: Checker(square_m: 0.1, dark: 20, light: 230, margin_m: 0.05))],
          boxes: [(center: (1.2, 0.3), size: (0.3, 0.4), yaw_deg: 25, height_m: 0.5,
                   texture: Bricks(brick_m: (0.06, 0.03), mortar_m: 0.006, seed: 3, texel_m: 0.002))],
          quads: [(center: (0.8, -0.9, 0.6), rpy_deg: (10, -20, 30), size: (0.5, 0.4),
                   texture: Checker(square_m: 0.05)),
                  (center: (1.5, 1.0, 0.2), rpy_deg: (0, 90, 0), size: (0.6, 0.6),
                   texture: Noise(seed: 2, scale_m: 0.05, texel_m: 0.003))],
          floor: Some(Checker(square_m: 0.25, dark: 60, light: 180)),
          ceiling: Some((height_m: 1.4, texture: Uniform(gray: 200))),
          background: 7)",
    )
    .expect("synthetic world")
}

#[test]
fn golden_hashes() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut cases: Vec<(String, WorldSpec, CameraSpec, PathBuf, u64, [f64; 3])> = Vec::new();
    for name in [
        "thesis_square",
        "corridor_loop",
        "stereo_square",
        "degeneracy_world",
        "textureless",
        "planar_wall",
    ] {
        let s = Scenario::from_path(&root.join(format!("scenarios/{name}.ron"))).expect(name);
        let st = &s.robot.start;
        let start = [st.x_m, st.y_m, st.theta_deg.to_radians()];
        let mut cams = vec![("left".to_string(), s.camera.clone())];
        if let Some(rig) = &s.camera.stereo {
            cams.push(("right".to_string(), right_camera_spec(&s.camera, rig)));
        }
        for (cname, cam) in cams {
            for ss in [1, 2] {
                for noisy in [false, true] {
                    let mut c = cam.clone();
                    c.supersample = ss;
                    if noisy {
                        c.pixel_noise_sigma = 2.0;
                        c.vignetting = 0.2;
                        c.mount = MountSpec {
                            pitch_deg: 12.0,
                            ..c.mount
                        };
                    }
                    cases.push((
                        format!("{name}/{cname} ss{ss} noisy={noisy}"),
                        s.world.clone(),
                        c,
                        s.base_dir.clone(),
                        s.seed,
                        start,
                    ));
                }
            }
        }
    }
    for ss in [1, 2, 3] {
        for pitch in [-25.0, 0.0, 30.0] {
            let mut c: CameraSpec = ron::from_str("()").expect("camera");
            c.supersample = ss;
            c.pixel_noise_sigma = if pitch == 0.0 { 0.0 } else { 1.5 };
            c.vignetting = 0.1;
            c.mount.pitch_deg = pitch;
            cases.push((
                format!("synthetic ss{ss} pitch{pitch}"),
                synthetic(),
                c,
                root.clone(),
                9,
                [0.0, 0.0, 0.4],
            ));
        }
    }
    let mut got = String::new();
    for (name, world, cam, base, seed, start) in &cases {
        got.push_str(&format!(
            "{name}: {:016x}\n",
            case_hash(world, cam, base, *seed, *start)
        ));
    }
    let path = root.join("sim/tests/golden/render.txt");
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        std::fs::create_dir_all(path.parent().expect("parent")).expect("golden dir");
        std::fs::write(&path, &got).expect("writing golden hashes");
        return;
    }
    let want = std::fs::read_to_string(&path).expect("stored golden hashes (GOLDEN_UPDATE=1)");
    let diff: Vec<String> = want
        .lines()
        .zip(got.lines())
        .filter(|(w, g)| w != g)
        .map(|(w, g)| format!("stored {w}\n   got {g}"))
        .collect();
    assert!(
        diff.is_empty() && want.lines().count() == got.lines().count(),
        "rendered frames changed ({} of {} cases):\n{}",
        diff.len(),
        want.lines().count(),
        diff.join("\n")
    );
}
