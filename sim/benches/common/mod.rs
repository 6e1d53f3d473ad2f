//! The benchmark world shared by `render.rs` and `render_cpu.rs`, and its camera.

use sim::spec::camera::CameraSpec;
use sim::spec::texture::TextureSpec;
use sim::spec::world::{WallSpec, WorldSpec};

/// 20 boards (1.2 m × 0.9 m, 8 cm gaps) on the sides of a 5 m square around the origin.
pub fn thesis_world() -> WorldSpec {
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

/// The default (thesis) camera with `supersample`, pixel noise σ = 2 and vignetting 0.2.
#[allow(dead_code)] // shared by the benches; some (capture) do not use it
pub fn bench_camera(supersample: u32) -> CameraSpec {
    let mut cam: CameraSpec = ron::from_str("()").expect("default camera");
    cam.supersample = supersample;
    cam.pixel_noise_sigma = 2.0;
    cam.vignetting = 0.2;
    cam
}
