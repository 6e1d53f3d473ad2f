//! The camera sensor (`sim::sensor`): identity, MJPEG, Poisson–Gaussian noise statistics, auto
//! exposure lag, cos⁴ vignetting, thin-lens defocus, thread-count determinism and the errors.
//! Every assertion is against exact maths or a sampling bound; the measured numbers are printed
//! (`cargo test --release -p sim --test sensor -- --nocapture`).

use std::path::Path;

use sim::camera_model::camera_pose_in_world;
use sim::render::{RenderedFrame, Renderer};
use sim::scenario::ScenarioError;
use sim::sensor::jpeg::{encode_gray, psnr_db};
use sim::sensor::{quantise, Sensor, SensorError};
use sim::spec::scenario::Scenario;
use sim::spec::sensor::DefocusSpec;
use sim::spec::sensor::NoiseSpec;
use sim::spec::sensor::VignettingSpec;
use sim::spec::sensor::{ExposureControl, ExposureSpec, SensorSpec, TimeConstant};

/// The thesis camera's intrinsics.
const FX: f64 = 816.2478;
const CX: f64 = 301.3167;
const CY: f64 = 242.6526;
const W: u32 = 640;
const H: u32 = 480;
/// The thesis frame period (10 Hz).
const PERIOD: f64 = 0.1;

fn sensor(spec: &SensorSpec) -> Sensor {
    Sensor::new(spec, W, H, FX, CX, CY, PERIOD, 7).expect("valid sensor")
}

fn flat(v: f32) -> Vec<f32> {
    vec![v; (W * H) as usize]
}

/// A frame of the thesis square (Poster walls, noise floor) from the start pose, rendered with
/// the renderer's vignetting and noise off, as radiance.
fn thesis_frame() -> RenderedFrame {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/thesis_square.ron");
    let sc = Scenario::from_path(&path).expect("thesis scenario");
    assert_eq!(
        (sc.camera.pixel_noise_sigma, sc.camera.vignetting),
        (0.0, 0.0)
    );
    let r = Renderer::new(&sc.world, &sc.camera, &sc.base_dir, sc.seed).expect("renderer");
    let pose = camera_pose_in_world(0.3, 0.2, 0.35, &sc.camera.mount);
    r.render(&pose, 0)
}

fn radiance_of(f: &RenderedFrame) -> Vec<f32> {
    f.gray.iter().map(|&v| f32::from(v)).collect()
}

fn mean(v: &[u8]) -> f64 {
    v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64
}

fn fixed(nominal: f64, t: f64, g: f64) -> Option<ExposureSpec> {
    Some(ExposureSpec {
        nominal_exposure_s: nominal,
        control: ExposureControl::Fixed {
            exposure_s: t,
            gain: g,
        },
    })
}

#[test]
fn sensor_default_is_identity_round_and_clamp() {
    let mut s = sensor(&SensorSpec::default());
    assert!(s.is_identity());
    assert_eq!((s.exposure_s(), s.gain()), (0.0, 1.0));
    let specials = [
        -3.0f32,
        0.0,
        0.49,
        0.5,
        1.5,
        127.4999,
        254.5,
        255.0,
        300.0,
        f32::NAN,
        f32::INFINITY,
    ];
    let rad: Vec<f32> = (0..W * H)
        .map(|k| {
            specials
                .get(k as usize)
                .copied()
                .unwrap_or((k % 997) as f32 * 0.2731)
        })
        .collect();
    let expect: Vec<u8> = rad
        .iter()
        .map(|&v| (v.clamp(0.0, 255.0) + 0.5) as u8)
        .collect();
    assert_eq!(&expect[..11], &[0, 0, 0, 1, 2, 127, 255, 255, 255, 0, 255]);
    assert_eq!(s.capture(&rad, &[], 0), expect);
    // A fixed exposure equal to the nominal one at gain 1 is the identity as well.
    let mut f = sensor(&SensorSpec {
        exposure: fixed(0.02, 0.02, 1.0),
        vignetting: Some(VignettingSpec { strength: 0.0 }),
        ..SensorSpec::default()
    });
    assert!(f.is_identity());
    assert_eq!(f.exposure_s(), 0.02);
    assert_eq!(f.capture(&rad, &[], 0), expect);
    // The rendered 8-bit frame passes through unchanged.
    let frame = thesis_frame();
    assert_eq!(
        s.capture(&radiance_of(&frame), &frame.depth_m, 1),
        frame.gray
    );
}

#[test]
fn sensor_fixed_exposure_scales_brightness_by_exposure_times_gain() {
    // b = t·g / t_nom = 0.015 · 2 / 0.01 = 3.
    let mut s = sensor(&SensorSpec {
        exposure: fixed(0.01, 0.015, 2.0),
        ..SensorSpec::default()
    });
    assert!(!s.is_identity());
    assert_eq!((s.exposure_s(), s.gain()), (0.015, 2.0));
    let rad: Vec<f32> = (0..W * H).map(|k| (k % 100) as f32 * 0.9).collect();
    let expect: Vec<u8> = rad.iter().map(|&v| quantise(v * 3.0)).collect();
    assert_eq!(s.capture(&rad, &[], 0), expect);
}

#[test]
fn sensor_jpeg_is_deterministic_and_psnr_rises_with_quality() {
    let frame = thesis_frame();
    let (w, h) = (frame.width as usize, frame.height as usize);
    let a = encode_gray(&frame.gray, w, h, 80).unwrap();
    let b = encode_gray(&frame.gray, w, h, 80).unwrap();
    assert_eq!(a, b, "JPEG bytes differ between two encodes");
    assert_eq!(&a[..2], &[0xFF, 0xD8], "not a JPEG (SOI)");
    let rad = radiance_of(&frame);
    let mut psnr = Vec::new();
    for q in [30u32, 60, 80, 90] {
        let spec = SensorSpec {
            jpeg_quality: Some(q),
            ..SensorSpec::default()
        };
        let out1 = sensor(&spec).capture(&rad, &frame.depth_m, 0);
        let out2 = sensor(&spec).capture(&rad, &frame.depth_m, 0);
        assert_eq!(out1, out2, "quality {q}: decoded frames differ");
        assert_ne!(out1, frame.gray, "quality {q}: no compression loss at all");
        let p = psnr_db(&frame.gray, &out1);
        let bytes = encode_gray(&frame.gray, w, h, q as u8).unwrap().len();
        println!("JPEG quality {q}: PSNR {p:.2} dB, {bytes} bytes");
        psnr.push(p);
    }
    assert!(psnr[2] >= 30.0, "quality 80 PSNR {:.2} dB < 30", psnr[2]);
    assert!(
        psnr[0] < psnr[1] && psnr[1] < psnr[2] && psnr[2] < psnr[3],
        "{psnr:?}"
    );
}

/// Sample mean, variance and the standard error of the variance, √((m4 − s⁴)/n).
fn moments(v: &[u8]) -> (f64, f64, f64) {
    let n = v.len() as f64;
    let m = mean(v);
    let (mut m2, mut m4) = (0.0, 0.0);
    for &x in v {
        let d = f64::from(x) - m;
        m2 += d * d;
        m4 += d.powi(4);
    }
    let var = m2 / (n - 1.0);
    let m4 = m4 / n;
    (m, var, ((m4 - var * var) / n).sqrt())
}

#[test]
fn sensor_noise_matches_the_poisson_gaussian_model() {
    let (fw, read) = (13_700.0, 3.0);
    let n = f64::from(W * H);
    // (gain, radiance): the output mean is g·L, the conversion gain K = g·255 / FW.
    for (g, l) in [
        (1.0, 20.0),
        (1.0, 60.0),
        (1.0, 120.0),
        (1.0, 200.0),
        (4.0, 5.0),
        (4.0, 15.0),
        (4.0, 40.0),
        (8.0, 3.0),
    ] {
        let mut s = sensor(&SensorSpec {
            exposure: fixed(0.01, 0.01, g),
            noise: Some(NoiseSpec {
                full_well_e: fw,
                read_noise_e: read,
            }),
            ..SensorSpec::default()
        });
        let k = s.conversion_gain().unwrap();
        assert!((k - g * 255.0 / fw).abs() < 1e-15);
        let out = s.capture(&flat(l as f32), &[], 3);
        let (m, var, se_var) = moments(&out);
        let m_model = g * l;
        // Photon transfer: Var = K·mean + (K·σ_read)² + 1/12 (rounding).
        let var_model = k * m_model + (k * read).powi(2) + 1.0 / 12.0;
        let z_mean = (m - m_model) / (var_model / n).sqrt();
        let z_var = (var - var_model) / se_var;
        println!(
            "noise g {g} L {l}: mean {m:.4} (model {m_model}), var {var:.5} (model {var_model:.5}), z {z_mean:+.2} / {z_var:+.2}"
        );
        assert!(z_mean.abs() < 5.0, "mean {m} vs {m_model}");
        assert!(z_var.abs() < 5.0, "variance {var} vs {var_model}");
    }
    // Beyond the full well every pixel saturates.
    let mut s = sensor(&SensorSpec {
        noise: Some(NoiseSpec {
            full_well_e: fw,
            read_noise_e: read,
        }),
        ..SensorSpec::default()
    });
    assert!(s.capture(&flat(400.0), &[], 0).iter().all(|&v| v == 255));
}

#[test]
fn sensor_noise_is_seeded_per_frame_and_identical_for_any_thread_count() {
    let frame = thesis_frame();
    let rad = radiance_of(&frame);
    let spec = SensorSpec {
        exposure: Some(ExposureSpec {
            nominal_exposure_s: 0.01,
            control: ExposureControl::Auto {
                target_mean: 110.0,
                max_exposure_s: 0.03,
                min_exposure_s: 1e-4,
                max_gain: 4.0,
                time_constant: TimeConstant::Frames(2.0),
                initial_exposure_s: None,
            },
        }),
        vignetting: Some(VignettingSpec { strength: 1.0 }),
        noise: Some(NoiseSpec {
            full_well_e: 13_700.0,
            read_noise_e: 3.0,
        }),
        defocus: Some(DefocusSpec {
            focus_distance_m: 0.6,
            f_number: 2.0,
            pixel_pitch_um: 5.6,
        }),
        jpeg_quality: Some(80),
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut s = sensor(&spec);
            (0..3)
                .map(|f| s.capture(&rad, &frame.depth_m, f))
                .collect::<Vec<_>>()
        })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two, "1 and 2 threads differ");
    assert_ne!(one[0], one[1], "frames 0 and 1 have the same noise");
    let other_seed = Sensor::new(&spec, W, H, FX, CX, CY, PERIOD, 8)
        .unwrap()
        .capture(&rad, &frame.depth_m, 0);
    assert_ne!(other_seed, one[0], "seeds 7 and 8 have the same noise");
}

fn auto(tau: TimeConstant) -> SensorSpec {
    SensorSpec {
        exposure: Some(ExposureSpec {
            nominal_exposure_s: 0.01,
            control: ExposureControl::Auto {
                target_mean: 120.0,
                max_exposure_s: 0.015,
                min_exposure_s: 1e-4,
                max_gain: 4.0,
                time_constant: tau,
                initial_exposure_s: Some(0.01),
            },
        }),
        ..SensorSpec::default()
    }
}

/// A horizontal ramp of mean `mean` (±50 % across the image).
fn ramp(mean: f32) -> Vec<f32> {
    (0..W * H)
        .map(|k| mean * (0.5 + (k % W) as f32 / (W - 1) as f32))
        .collect()
}

#[test]
fn sensor_auto_exposure_follows_the_first_order_lag() {
    let tau = 4.0;
    let mut s = sensor(&auto(TimeConstant::Frames(tau)));
    // Converged on the bright scene: mean 120 at the initial 10 ms.
    let m0 = mean(&s.capture(&ramp(120.0), &[], 0));
    assert!((m0 - 120.0).abs() < 0.05, "{m0}");
    // The scene halves from frame 1 on: the AE has to double E = t·g, beyond max_exposure_s
    // (15 ms), so the gain takes the rest (4/3).
    let dark = ramp(60.0);
    let mut means = Vec::new();
    let mut exposures = Vec::new();
    for f in 1..=40u64 {
        let (t, g) = s.exposure_at(f);
        assert!(
            (1e-4..=0.015 + 1e-15).contains(&t),
            "exposure {t} out of bounds"
        );
        assert!((1.0..=4.0).contains(&g), "gain {g} out of bounds");
        exposures.push((t, g));
        means.push(mean(&s.capture(&dark, &[], f)));
    }
    let m1 = means[0];
    assert!((m1 - 60.0).abs() < 0.05, "{m1}");
    // The fraction of the step covered after n frames is 1 − exp(−n/τ); at n = τ, 1 − e⁻¹.
    for (n, m) in means.iter().enumerate().take(13).skip(1) {
        let frac = (m - m1) / (120.0 - m1);
        let model = 1.0 - (-(n as f64) / tau).exp();
        assert!((frac - model).abs() < 0.005, "n {n}: {frac} vs {model}");
    }
    let after_tau = means[tau as usize];
    println!(
        "AE: frame mean {m1:.2} → {after_tau:.2} after τ = 4 frames (model {:.2}), {:.2} after 40; (t, g) at the end {:?}",
        m1 + (120.0 - m1) * (1.0 - (-1.0f64).exp()),
        means[39],
        exposures[39]
    );
    assert!(
        (means[39] - 120.0).abs() < 0.1,
        "did not converge: {}",
        means[39]
    );
    let (t, g) = exposures[39];
    assert!(
        (t - 0.015).abs() < 1e-12 && (g - 4.0 / 3.0).abs() < 1e-3,
        "{t} {g}"
    );
    // τ in seconds (0.4 s at 0.1 s per frame) is the same lag.
    let mut sec = sensor(&auto(TimeConstant::Seconds(0.4)));
    sec.capture(&ramp(120.0), &[], 0);
    for (f, e) in (1..=10u64).zip(&exposures) {
        let (t, g) = sec.exposure_at(f);
        assert!((t - e.0).abs() < 1e-12 && (g - e.1).abs() < 1e-12);
        sec.capture(&dark, &[], f);
    }
    // Skipped frames: capturing frames 1 and 5 only gives frame 5 the exposure that four
    // consecutive updates towards the same target give.
    let mut skip = sensor(&auto(TimeConstant::Frames(tau)));
    skip.capture(&ramp(120.0), &[], 0);
    let (t1, g1) = skip.exposure_at(1);
    let m1s = mean(&skip.capture(&dark, &[], 1));
    let e_skip = skip.exposure_at(5);
    let e_star = t1 * g1 * 120.0 / m1s;
    let e_model = e_star + (t1 * g1 - e_star) * (-4.0 / tau).exp();
    assert!(
        (e_skip.0 * e_skip.1 - e_model).abs() < 1e-12,
        "{e_skip:?} vs {e_model}"
    );
    assert_eq!(skip.exposure_s(), skip.exposure_at(2).0);
}

#[test]
fn sensor_vignetting_is_cos4_of_the_field_angle() {
    for k in [1.0f64, 0.5] {
        let mut s = sensor(&SensorSpec {
            vignetting: Some(VignettingSpec { strength: k }),
            ..SensorSpec::default()
        });
        let out = s.capture(&flat(200.0), &[], 0);
        for (i, j) in [(301u32, 243u32), (0, 0), (639, 0), (639, 479), (100, 400)] {
            let t2 = ((f64::from(i) - CX).powi(2) + (f64::from(j) - CY).powi(2)) / (FX * FX);
            let cos4 = (1.0 / (1.0 + t2)).powi(2);
            let v = 1.0 - k * (1.0 - cos4);
            assert!((s.vignetting_gain(i, j) - v).abs() < 1e-6);
            let px = out[(j * W + i) as usize];
            assert!(
                (f64::from(px) - 200.0 * v).abs() <= 0.5 + 1e-4,
                "({i},{j}): {px} vs {}",
                200.0 * v
            );
        }
        // Farthest corner: θ = 27.0°, cos⁴θ = 0.630.
        let corner = s.vignetting_gain(639, 0);
        assert!(
            (corner - (1.0 - k * (1.0 - 0.63036))).abs() < 1e-4,
            "{corner}"
        );
    }
}

/// Position (pixels, linear interpolation) where the row profile first reaches `level`.
fn crossing(row: &[u8], level: f64) -> f64 {
    for i in 1..row.len() {
        let (a, b) = (f64::from(row[i - 1]), f64::from(row[i]));
        if a < level && b >= level {
            return (i - 1) as f64 + (level - a) / (b - a);
        }
    }
    f64::NAN
}

#[test]
fn sensor_defocus_matches_the_thin_lens_circle_of_confusion() {
    let (n_f, pitch) = (2.0, 5.6e-6);
    let f = FX * pitch;
    // Step edge between columns 319 and 320: 20 → 220.
    let rad: Vec<f32> = (0..W * H)
        .map(|k| if k % W < 320 { 20.0 } else { 220.0 })
        .collect();
    for (focus, z) in [(1.0, 1.0), (1.0, 0.2), (1.0, 0.1), (0.3, 3.0)] {
        let mut s = sensor(&SensorSpec {
            defocus: Some(DefocusSpec {
                focus_distance_m: focus,
                f_number: n_f,
                pixel_pitch_um: pitch * 1e6,
            }),
            ..SensorSpec::default()
        });
        let depth = flat(z as f32);
        let out = s.capture(&rad, &depth, 0);
        let c = f * f * (z - focus).abs() / (n_f * z * (focus - f));
        let sigma = c / pitch / 4.0;
        assert!((s.defocus_sigma_px(z) - sigma).abs() < 1e-9);
        if z == focus {
            let sharp: Vec<u8> = rad.iter().map(|&v| quantise(v)).collect();
            assert_eq!(out, sharp, "edge at the focus distance is not sharp");
            // A point stays a point.
            let mut point = flat(0.0);
            point[(240 * W + 320) as usize] = 200.0;
            let p = s.capture(&point, &depth, 1);
            assert_eq!(p.iter().filter(|&&v| v > 0).count(), 1);
            println!("defocus: z = s = {focus} m: sharp");
            continue;
        }
        // 10–90 % rise of a Gaussian-blurred step = 2·1.2816·σ.
        let row = &out[(240 * W) as usize..(241 * W) as usize];
        let width = crossing(row, 200.0) - crossing(row, 40.0);
        let measured = width / (2.0 * 1.281_551_6);
        println!(
            "defocus: s {focus} m, z {z} m: CoC {:.2} px, σ thin lens {sigma:.3} px, measured {measured:.3} px",
            c / pitch
        );
        assert!(
            (measured / sigma - 1.0).abs() < 0.10,
            "σ {measured} vs {sigma}"
        );
    }
}

fn err_of(spec: &SensorSpec) -> SensorError {
    Sensor::new(spec, W, H, FX, CX, CY, PERIOD, 0).expect_err("must be refused")
}

#[test]
fn sensor_bad_settings_name_the_field_and_limit() {
    let e = |exp: ExposureControl| SensorSpec {
        exposure: Some(ExposureSpec {
            nominal_exposure_s: 0.01,
            control: exp,
        }),
        ..SensorSpec::default()
    };
    let ae = |f: &dyn Fn(&mut ExposureControl)| {
        let mut c = ExposureControl::Auto {
            target_mean: 120.0,
            max_exposure_s: 0.05,
            min_exposure_s: 1e-4,
            max_gain: 4.0,
            time_constant: TimeConstant::Frames(3.0),
            initial_exposure_s: None,
        };
        f(&mut c);
        e(c)
    };
    let set = |c: &mut ExposureControl, which: &str, v: f64| {
        if let ExposureControl::Auto {
            target_mean,
            max_exposure_s,
            min_exposure_s,
            max_gain,
            time_constant,
            initial_exposure_s,
        } = c
        {
            match which {
                "target" => *target_mean = v,
                "max" => *max_exposure_s = v,
                "min" => *min_exposure_s = v,
                "gain" => *max_gain = v,
                "frames" => *time_constant = TimeConstant::Frames(v),
                "seconds" => *time_constant = TimeConstant::Seconds(v),
                _ => *initial_exposure_s = Some(v),
            }
        }
    };
    let noise = |fw: f64, r: f64| SensorSpec {
        noise: Some(NoiseSpec {
            full_well_e: fw,
            read_noise_e: r,
        }),
        ..SensorSpec::default()
    };
    let defocus = |s: f64, n: f64, p: f64| SensorSpec {
        defocus: Some(DefocusSpec {
            focus_distance_m: s,
            f_number: n,
            pixel_pitch_um: p,
        }),
        ..SensorSpec::default()
    };
    let cases: Vec<(SensorSpec, &str)> = vec![
        (
            SensorSpec {
                jpeg_quality: Some(0),
                ..SensorSpec::default()
            },
            "jpeg_quality",
        ),
        (
            SensorSpec {
                jpeg_quality: Some(101),
                ..SensorSpec::default()
            },
            "jpeg_quality",
        ),
        (noise(-1.0, 3.0), "noise.full_well_e"),
        (noise(f64::NAN, 3.0), "noise.full_well_e"),
        (noise(13_700.0, -0.1), "noise.read_noise_e"),
        (noise(13_700.0, f64::INFINITY), "noise.read_noise_e"),
        (
            SensorSpec {
                exposure: Some(ExposureSpec {
                    nominal_exposure_s: 0.0,
                    control: ExposureControl::Fixed {
                        exposure_s: 0.01,
                        gain: 1.0,
                    },
                }),
                ..SensorSpec::default()
            },
            "exposure.nominal_exposure_s",
        ),
        (
            e(ExposureControl::Fixed {
                exposure_s: 0.2,
                gain: 1.0,
            }),
            "exposure.control.exposure_s",
        ),
        (
            e(ExposureControl::Fixed {
                exposure_s: -0.01,
                gain: 1.0,
            }),
            "exposure.control.exposure_s",
        ),
        (
            e(ExposureControl::Fixed {
                exposure_s: 0.01,
                gain: 0.5,
            }),
            "exposure.control.gain",
        ),
        (
            ae(&|c| set(c, "max", 0.2)),
            "exposure.control.max_exposure_s",
        ),
        (
            ae(&|c| set(c, "max", f64::NAN)),
            "exposure.control.max_exposure_s",
        ),
        (
            ae(&|c| set(c, "target", 300.0)),
            "exposure.control.target_mean",
        ),
        (
            ae(&|c| set(c, "min", 0.06)),
            "exposure.control.min_exposure_s",
        ),
        (ae(&|c| set(c, "gain", 0.9)), "exposure.control.max_gain"),
        (
            ae(&|c| set(c, "frames", -1.0)),
            "exposure.control.time_constant.Frames",
        ),
        (
            ae(&|c| set(c, "seconds", f64::NAN)),
            "exposure.control.time_constant.Seconds",
        ),
        (
            ae(&|c| set(c, "initial", 0.07)),
            "exposure.control.initial_exposure_s",
        ),
        (
            SensorSpec {
                vignetting: Some(VignettingSpec { strength: -0.1 }),
                ..SensorSpec::default()
            },
            "vignetting.strength",
        ),
        (
            SensorSpec {
                vignetting: Some(VignettingSpec { strength: 3.0 }),
                ..SensorSpec::default()
            },
            "vignetting.strength",
        ),
        (defocus(0.004, 2.0, 5.6), "defocus.focus_distance_m"),
        (defocus(1.0, 0.0, 5.6), "defocus.f_number"),
        (defocus(1.0, 2.0, f64::NAN), "defocus.pixel_pitch_um"),
    ];
    for (spec, field) in &cases {
        let err = err_of(spec);
        assert_eq!(err.field(), *field, "{err}");
        assert!(
            err.to_string().starts_with(&format!("sensor.{field} = ")),
            "{err}"
        );
    }
    // The messages carry the limit.
    assert_eq!(
        err_of(&ae(&|c| set(c, "max", 0.2))).to_string(),
        "sensor.exposure.control.max_exposure_s = 0.2: must be in (0, 0.1] s (the frame period)"
    );
    assert_eq!(
        err_of(&SensorSpec {
            jpeg_quality: Some(101),
            ..SensorSpec::default()
        })
        .to_string(),
        "sensor.jpeg_quality = 101: must be in 1..=100"
    );
    let corner = err_of(&SensorSpec {
        vignetting: Some(VignettingSpec { strength: 3.0 }),
        ..SensorSpec::default()
    });
    assert!(corner.to_string().contains("2.705"), "{corner}");
    // Constructor arguments.
    let d = SensorSpec::default();
    let field = |r: Result<Sensor, SensorError>| r.expect_err("refused").field();
    assert_eq!(field(Sensor::new(&d, 0, H, FX, CX, CY, PERIOD, 0)), "width");
    assert_eq!(
        field(Sensor::new(&d, W, 0, FX, CX, CY, PERIOD, 0)),
        "height"
    );
    assert_eq!(field(Sensor::new(&d, W, H, 0.0, CX, CY, PERIOD, 0)), "fx");
    assert_eq!(
        field(Sensor::new(&d, W, H, FX, f64::NAN, CY, PERIOD, 0)),
        "cx"
    );
    assert_eq!(
        field(Sensor::new(&d, W, H, FX, CX, CY, 0.0, 0)),
        "frame_period_s"
    );
    let jpeg = SensorSpec {
        jpeg_quality: Some(80),
        ..d.clone()
    };
    assert_eq!(
        field(Sensor::new(&jpeg, 70_000, 4, FX, CX, CY, PERIOD, 0)),
        "width"
    );
    // Wrong buffer lengths.
    let mut s = sensor(&defocus(1.0, 2.0, 5.6));
    let e = s.try_capture(&flat(1.0)[1..], &flat(1.0), 0).unwrap_err();
    assert_eq!(e.field(), "radiance");
    let e = s.try_capture(&flat(1.0), &[], 0).unwrap_err();
    assert_eq!(
        e,
        SensorError::BufferLength {
            what: "depth_m",
            got: 0,
            expected: (W * H) as usize
        }
    );
    // capture() reads short buffers as zeros instead of failing.
    let short = s.capture(&flat(100.0)[..10], &[], 0);
    assert_eq!(short.len(), (W * H) as usize);
    // (Depth reads as infinity there: σ 0.47 px, so the ten bright pixels stay near where they are.)
    assert!(short[..10].iter().all(|&v| v > 0));
    assert!(short[20..640]
        .iter()
        .chain(&short[3 * 640..])
        .all(|&v| v == 0));
}

#[test]
fn sensor_section_parses_from_ron_and_is_checked_with_the_scenario() {
    let text = "(exposure: Some((nominal_exposure_s: 0.01, control: Auto(target_mean: 110.0, \
                max_exposure_s: 0.05, max_gain: 8.0, time_constant: Frames(3.0)))), \
                vignetting: Some((strength: 1.0)), \
                noise: Some((full_well_e: 13700.0, read_noise_e: 3.0)), \
                defocus: Some((focus_distance_m: 1.0, f_number: 2.0, pixel_pitch_um: 5.6)), \
                jpeg_quality: Some(80))";
    let spec: SensorSpec = ron::from_str(text).expect("parses");
    assert_eq!(spec.jpeg_quality, Some(80));
    assert!(matches!(
        spec.exposure.as_ref().map(|e| &e.control),
        Some(ExposureControl::Auto { min_exposure_s, .. }) if *min_exposure_s == 1e-4
    ));
    assert_eq!(sensor(&spec).exposure_s(), 0.01);
    assert_eq!(
        ron::from_str::<SensorSpec>("()").unwrap(),
        SensorSpec::default()
    );
    assert!(ron::from_str::<SensorSpec>("(exposur: None)").is_err());
    assert!(ron::from_str::<SensorSpec>(
        "(exposure: Some((nominal_exposure_s: 0.01, control: Fixed(exposure_s: 0.01, gian: 1.0))))"
    )
    .is_err());
    // In a scenario the section sits under `camera:` and is validated with it.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/thesis_square.ron");
    let base = std::fs::read_to_string(&path).unwrap();
    let with = |sensor: &str| base.replace("camera: (),", &format!("camera: (sensor: {sensor}),"));
    let dir = path.parent().unwrap();
    let ok = Scenario::from_str(&with(text), "t.ron", dir).expect("valid sensor section");
    assert_eq!(ok.camera.sensor, spec);
    match Scenario::from_str(&with("(jpeg_quality: Some(0))"), "t.ron", dir) {
        Err(ScenarioError::Invalid { field, message, .. }) => {
            assert_eq!(field, "camera.sensor.jpeg_quality");
            assert_eq!(message, "must be in 1..=100, got 0");
        }
        other => panic!("{other:?}"),
    }
    // At 10 Hz the frame period is 0.1 s.
    let long = "(exposure: Some((nominal_exposure_s: 0.01, control: Fixed(exposure_s: 0.15))))";
    match Scenario::from_str(&with(long), "t.ron", dir) {
        Err(ScenarioError::Invalid { field, .. }) => {
            assert_eq!(field, "camera.sensor.exposure.control.exposure_s")
        }
        other => panic!("{other:?}"),
    }
}
