use sim::camera::{CameraSpec, MountSpec};
use sim::camera_model::camera_pose_in_world;
use sim::render::{RenderedFrame, Renderer};
use sim::world::{TextureSpec, WallSpec, WorldSpec};
use std::path::Path;
fn thesis_world() -> WorldSpec {
    let mut walls = Vec::new();
    let half = 2.5;
    let mut seed = 0;
    for side in 0..4 {
        for k in 0..5 {
            let s0 = -half + 0.04 + k as f64 * 1.0;
            let s1 = s0 + 0.92;
            let (a, b) = match side {
                0 => ((half, s0), (half, s1)),
                1 => ((s1, half), (s0, half)),
                2 => ((-half, s1), (-half, s0)),
                _ => ((s0, -half), (s1, -half)),
            };
            seed += 1;
            walls.push(WallSpec {
                points: vec![a, b],
                closed: false,
                height_m: 0.9,
                texture: TextureSpec::Poster {
                    seed,
                    shapes: 80,
                    texel_m: 0.0015,
                    tile_m: (0.92, 0.9),
                },
            });
        }
    }
    WorldSpec {
        walls,
        boxes: vec![],
        quads: vec![],
        floor: Some(TextureSpec::Noise {
            seed: 3,
            scale_m: 0.25,
            octaves: 5,
            texel_m: 0.004,
        }),
        ceiling: None,
        background: 20,
    }
}
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
    let f: Vec<&str> = s.rsplit(')').next().unwrap().split_whitespace().collect();
    (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
}
#[test]
fn speed() {
    for (ss, sigma, uni) in [
        (1u32, 2.0, false),
        (1, 0.0, false),
        (1, 0.0, true),
        (1, 2.0, true),
    ] {
        let mut cam: CameraSpec = ron::from_str("()").unwrap();
        cam.supersample = ss;
        cam.pixel_noise_sigma = sigma;
        cam.vignetting = 0.2;
        let mut w = thesis_world();
        if uni {
            for x in &mut w.walls {
                x.texture = TextureSpec::Uniform { gray: 100 };
            }
            w.floor = None;
        }
        let r = Renderer::new(&w, &cam, Path::new("."), 1).unwrap();
        let pose = camera_pose_in_world(-1.0, -1.5, 0.3, &MountSpec::default());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut out = RenderedFrame::default();
        pool.install(|| {
            let n = 40;
            let c0 = cpu_s();
            let t0 = std::time::Instant::now();
            for k in 0..n {
                r.render_into(&pose, k, &mut out);
            }
            println!(
                "ss {ss} sigma {sigma} uniform {uni}: wall {:.2} ms/frame, cpu {:.2} ms/frame",
                t0.elapsed().as_secs_f64() * 1e3 / n as f64,
                (cpu_s() - c0) * 1e3 / n as f64
            );
        });
    }
}
