//! Renderer determinism (seeds, frames, thread counts), PNG textures, and typed errors.

use nalgebra::Isometry3;
use sim::camera_model::camera_pose_in_world;
use sim::render::{RenderError, Renderer};
use sim::spec::camera::{CameraSpec, MountSpec};
use sim::spec::texture::TextureSpec;
use sim::spec::world::{QuadSpec, WallSpec, WorldSpec};
use sim::texture::TextureError;
use sim::world::scene::WorldError;
use std::path::{Path, PathBuf};

fn world() -> WorldSpec {
    let tex = |seed| TextureSpec::Poster {
        seed,
        shapes: 60,
        texel_m: 0.002,
        tile_m: (0.6, 0.45),
    };
    WorldSpec {
        walls: vec![
            WallSpec {
                points: vec![(2.0, 2.0), (2.0, -2.0), (-2.0, -2.0)],
                closed: false,
                height_m: 0.8,
                texture: tex(1),
            },
            WallSpec {
                points: vec![(-2.0, -2.0), (-2.0, 2.0), (2.0, 2.0)],
                closed: false,
                height_m: 0.8,
                texture: tex(2),
            },
        ],
        boxes: vec![],
        quads: vec![],
        floor: Some(TextureSpec::Noise {
            seed: 9,
            scale_m: 0.2,
            octaves: 4,
            texel_m: 0.01,
        }),
        ceiling: None,
        background: 10,
    }
}

fn camera() -> CameraSpec {
    let mut c: CameraSpec = ron::from_str("()").unwrap();
    c.supersample = 2;
    c.pixel_noise_sigma = 2.0;
    c.vignetting = 0.3;
    c
}

fn pose() -> Isometry3<f64> {
    camera_pose_in_world(0.3, -0.4, 0.7, &MountSpec::default())
}

#[test]
fn renders_are_deterministic_and_seeded() {
    let r1 = Renderer::new(&world(), &camera(), Path::new("."), 5).unwrap();
    let r2 = Renderer::new(&world(), &camera(), Path::new("."), 5).unwrap();
    let r3 = Renderer::new(&world(), &camera(), Path::new("."), 6).unwrap();
    let a = r1.render(&pose(), 3);
    let b = r2.render(&pose(), 3);
    assert_eq!(a, b);
    let mut reused = r1.render(&pose(), 0);
    r1.render_into(&pose(), 3, &mut reused);
    assert_eq!(a, reused);
    let c = r3.render(&pose(), 3);
    let d = r1.render(&pose(), 4);
    let diff = |x: &[u8], y: &[u8]| x.iter().zip(y).filter(|(p, q)| p != q).count();
    // Noise σ = 2: most pixels change with another seed or frame; depth does not.
    assert!(
        diff(&a.gray, &c.gray) > 100_000,
        "{}",
        diff(&a.gray, &c.gray)
    );
    assert!(diff(&a.gray, &d.gray) > 100_000);
    assert_eq!(a.depth_m, c.depth_m);
    // The noise has the requested σ: compare with a noiseless render.
    let mut quiet = camera();
    quiet.pixel_noise_sigma = 0.0;
    let q = Renderer::new(&world(), &quiet, Path::new("."), 5)
        .unwrap()
        .render(&pose(), 3);
    let (mut s1, mut s2, mut n) = (0.0, 0.0, 0.0);
    for (&x, &y) in a.gray.iter().zip(&q.gray) {
        if (5..250).contains(&y) {
            let e = f64::from(x) - f64::from(y);
            s1 += e;
            s2 += e * e;
            n += 1.0;
        }
    }
    let (mean, sd) = (s1 / n, (s2 / n - (s1 / n).powi(2)).sqrt());
    println!("pixel noise: mean {mean:.4}, sd {sd:.4} (σ = 2 plus two roundings: expect √(4 + 2/12) = 2.041)");
    assert!(mean.abs() < 0.02 && (sd - (4.0f64 + 2.0 / 12.0).sqrt()).abs() < 0.01);
}

#[test]
fn one_and_two_threads_render_identically() {
    let r = Renderer::new(&world(), &camera(), Path::new("."), 5).unwrap();
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| r.render(&pose(), 7))
    };
    assert_eq!(run(1), run(2));
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sim_render_misc_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn png_textures_load_rgb_as_luminance() {
    let dir = temp_dir("png");
    // A 2×1 RGB PNG: pure red and pure green.
    sim::image_io::write_rgb_png(&dir.join("rg.png"), 2, 1, &[255, 0, 0, 0, 255, 0]).unwrap();
    let spec = TextureSpec::Png {
        path: "rg.png".into(),
        texel_m: 0.5,
    };
    let m = sim::texture::Material::bake(&spec, (1.0, 1.0), &dir).unwrap();
    // Texel centres: red (Y = 76) at u = 0.25, green (Y = 150) at u = 0.75.
    assert!((m.sample(0.25, 0.25, 0.0) - 76.0).abs() < 1e-3);
    assert!((m.sample(0.75, 0.25, 0.0) - 150.0).abs() < 1e-3);
    // Rendered on a quad filling the view centre.
    let mut w = world();
    w.quads.push(QuadSpec {
        center: (0.55, 0.0, 0.15),
        rpy_deg: (90.0, 0.0, -90.0),
        size: (0.4, 0.4),
        texture: spec,
    });
    let mut cam = camera();
    cam.pixel_noise_sigma = 0.0;
    cam.vignetting = 0.0;
    let r = Renderer::new(&w, &cam, &dir, 1).unwrap();
    let f = r.render(
        &camera_pose_in_world(0.0, 0.0, 0.0, &MountSpec::default()),
        0,
    );
    let centre = f.depth_m[242 * 640 + 301];
    assert!((f64::from(centre) - 0.5).abs() < 1e-5, "{centre}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn missing_png_and_bad_parameters_are_typed_errors() {
    let cam = camera();
    let mut w = world();
    w.walls[0].texture = TextureSpec::Png {
        path: "does/not/exist.png".into(),
        texel_m: 0.01,
    };
    match Renderer::new(&w, &cam, Path::new("/nonexistent"), 1) {
        Err(RenderError::World(WorldError::Texture {
            source: TextureError::Png { .. },
            ..
        })) => {}
        other => panic!("expected a PNG texture error, got {other:?}"),
    }
    let bad_textures = [
        TextureSpec::Checker {
            square_m: 0.0,
            dark: 0,
            light: 255,
            margin_m: 0.0,
        },
        TextureSpec::Noise {
            seed: 1,
            scale_m: 0.1,
            octaves: 0,
            texel_m: 0.01,
        },
        TextureSpec::Poster {
            seed: 1,
            shapes: 3,
            texel_m: -0.01,
            tile_m: (0.6, 0.45),
        },
        TextureSpec::Bricks {
            brick_m: (0.2, f64::NAN),
            mortar_m: 0.01,
            seed: 0,
            texel_m: 0.01,
        },
    ];
    for t in bad_textures {
        let mut w = world();
        w.floor = Some(t.clone());
        match Renderer::new(&w, &cam, Path::new("."), 1) {
            Err(RenderError::World(WorldError::Texture {
                source: TextureError::BadParameter { .. },
                ..
            })) => {}
            other => panic!("{t:?}: expected BadParameter, got {other:?}"),
        }
    }
    // A 1 mm texel over a 100 m² noise tile is refused, not allocated.
    let mut w = world();
    w.floor = Some(TextureSpec::Noise {
        seed: 1,
        scale_m: 1.0,
        octaves: 2,
        texel_m: 0.001,
    });
    assert!(matches!(
        Renderer::new(&w, &cam, Path::new("."), 1),
        Err(RenderError::World(WorldError::Texture {
            source: TextureError::TooLarge { .. },
            ..
        }))
    ));
    let mut w = world();
    w.walls[0].height_m = -1.0;
    assert!(matches!(
        Renderer::new(&w, &cam, Path::new("."), 1),
        Err(RenderError::World(WorldError::Geometry(_)))
    ));
    let mut w = world();
    w.walls[0].points = vec![(0.0, 0.0), (0.0, 0.0)];
    assert!(matches!(
        Renderer::new(&w, &cam, Path::new("."), 1),
        Err(RenderError::World(WorldError::Geometry(_)))
    ));
    let mut c = camera();
    c.pixel_noise_sigma = -1.0;
    assert!(matches!(
        Renderer::new(&world(), &c, Path::new("."), 1),
        Err(RenderError::BadSetting { .. })
    ));
    let mut c = camera();
    c.supersample = 0;
    assert!(matches!(
        Renderer::new(&world(), &c, Path::new("."), 1),
        Err(RenderError::Camera(_))
    ));
}
