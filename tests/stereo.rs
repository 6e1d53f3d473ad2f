//! Stereo gates on `scenarios/stereo_square.ron` (thesis §1.1 Figure 2, §4.3.1, §4.3.3): the
//! rectification from the rig's calibration puts corresponding points on one row, block matching
//! on textured walls is dense and accurate, the diamond search agrees with the exhaustive one,
//! and the VO scaled by stereo depth tracks as well as the VO scaled by the encoders.
//! `cargo test --release --test stereo -- --nocapture` prints the measured numbers.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use sim::camera_model::camera_pose_in_world;
use sim::spec::scenario::Scenario;
use sim::stereo_rig::StereoRig;
use slam::stereo::{BlockMatchConfig, Search, StereoSide};
use slam::vo::stereo_scale::ScaleSource;
use twin::bridge::slam_config;
use twin::runner::report::report;
use twin::runner::{run_vslam, RunOptions};
use twin::stereo::{evaluate, integer_agreement, project_world, rectify_scenario, render_frames};

fn scenario() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stereo_square.ron");
    Scenario::from_path(&path).expect("stereo_square loads")
}

/// Frames facing a textured wall: the start (wall 1.75 m ahead) and halfway along the first side.
const FRAMES: [u64; 2] = [0, 60];

fn cfg(block: usize) -> BlockMatchConfig {
    BlockMatchConfig {
        block,
        max_disp: 128,
        ..BlockMatchConfig::default()
    }
}

#[test]
fn rectified_correspondences_share_a_row() {
    let s = scenario();
    let rig = StereoRig::of(&s.camera).expect("rig");
    let rect = rectify_scenario(&s).expect("rectified");
    let w_t_cl = camera_pose_in_world(0.3, -0.2, 0.4, &s.camera.mount);
    let (mut n, mut worst_dv, mut worst_dd) = (0, 0f64, 0f64);
    for i in 0..15 {
        for j in 0..11 {
            // Points spread over the common field of view at 0.8–3.5 m.
            let z = 0.8 + 0.17 * ((i * 7 + j * 3) % 16) as f64;
            let p_c = Vector3::new(
                (i as f64 - 7.0) * 0.025 * z,
                (j as f64 - 5.0) * 0.025 * z,
                z,
            );
            let p_w: Point3<f64> = w_t_cl * Point3::from(p_c);
            let Some(ul) = project_world(&s.camera, &w_t_cl, &p_w) else {
                continue;
            };
            let Some(ur) = project_world(&rig.right, &rig.right_pose(&w_t_cl), &p_w) else {
                continue;
            };
            let inside = |u: &nalgebra::Vector2<f64>| {
                u.x >= 0.0 && u.y >= 0.0 && u.x <= 639.0 && u.y <= 479.0
            };
            if !(inside(&ul) && inside(&ur)) {
                continue;
            }
            let rl = rect.rectify_point(StereoSide::Left, ul).expect("left");
            let rr = rect.rectify_point(StereoSide::Right, ur).expect("right");
            let z_rect = (rect.r1_rect * p_c).z;
            let d_true = rect.focal_px() * rect.baseline_m / z_rect;
            worst_dv = worst_dv.max((rl.y - rr.y).abs());
            worst_dd = worst_dd.max(((rl.x - rr.x) - d_true).abs());
            n += 1;
        }
    }
    println!(
        "rectification: {n} points, worst row difference {worst_dv:.2e} px, worst disparity \
         error {worst_dd:.2e} px (f {:.2} px, b {:.4} m)",
        rect.focal_px(),
        rect.baseline_m
    );
    assert!(n > 100, "only {n} points visible in both cameras");
    assert!(worst_dv < 0.01, "rows differ by {worst_dv} px");
    assert!(worst_dd < 0.01, "disparity off by {worst_dd} px");
}

#[test]
fn textured_walls_are_dense_and_accurate_and_fattening_grows_with_the_block() {
    let s = scenario();
    let rect = rectify_scenario(&s).expect("rectified");
    let frames = render_frames(&s, &FRAMES).expect("rendered");
    let mut fattening = Vec::new();
    for block in [5, 9, 15] {
        let mut fat = 0.0;
        for f in &frames {
            let ev = evaluate(&rect, f, &cfg(block)).expect("evaluated");
            let m = &ev.summary;
            println!(
                "frame {} block {block:2}: valid {:.1} % of {} wall px, median |dZ|/Z (Z<=3 m) \
                 {:.2} %, wall bad>1px {:.2} %, near-edge bad>1px {:.1} % of {}, fattening \
                 {:.2} px",
                f.index,
                100.0 * m.wall_valid_fraction,
                m.wall_pixels,
                m.median_abs_depth_err_pct,
                100.0 * m.wall_bad1_fraction,
                100.0 * m.edge_bad1_fraction,
                m.edge_pixels,
                m.fattening_px
            );
            if block == 9 {
                println!("  depth (m)   px      valid %  median |dZ|/Z %");
                for b in &m.curve {
                    println!(
                        "  {:.2}-{:.2}  {:6}  {:6.1}  {:6.2}",
                        b.depth_lo_m,
                        b.depth_hi_m,
                        b.pixels,
                        100.0 * b.valid_fraction,
                        b.median_abs_err_pct
                    );
                }
                assert!(
                    m.wall_pixels > 20_000,
                    "too few wall pixels: {}",
                    m.wall_pixels
                );
                // Measured at block 9: 99.8 % (frame 0), 98.8 % (frame 60) valid; median depth
                // error 0.08 % on both. Gates: ≥ 97 % and ≤ 0.15 % (was ≥ 90 % and ≤ 2 %).
                assert!(
                    m.wall_valid_fraction >= 0.97,
                    "frame {}: {:.1} % valid",
                    f.index,
                    100.0 * m.wall_valid_fraction
                );
                assert!(
                    m.median_abs_depth_err_pct <= 0.15,
                    "frame {}: median depth error {:.2} %",
                    f.index,
                    m.median_abs_depth_err_pct
                );
            }
            fat += m.fattening_px / frames.len() as f64;
        }
        fattening.push(fat);
    }
    println!("fattening (px) for blocks 5, 9, 15: {fattening:.2?}");
    assert!(
        fattening[2] > fattening[0],
        "a larger block must fatten foreground edges more: {fattening:?}"
    );
}

#[test]
fn diamond_search_agrees_with_exhaustive() {
    let s = scenario();
    let rect = rectify_scenario(&s).expect("rectified");
    let frames = render_frames(&s, &FRAMES[..1]).expect("rendered");
    let integer = |search| BlockMatchConfig {
        subpixel: false,
        search,
        ..cfg(9)
    };
    let ex = evaluate(&rect, &frames[0], &integer(Search::Exhaustive)).expect("exhaustive");
    let di = evaluate(&rect, &frames[0], &integer(Search::Diamond { max_dy: 0 })).expect("diamond");
    let (both, agree) = integer_agreement(&ex.disparity, &di.disparity);
    println!(
        "diamond vs exhaustive: {both} pixels valid in both, {:.2} % same integer disparity; \
         evaluations {} vs {}; valid {} vs {}",
        100.0 * agree,
        di.disparity.evaluations,
        ex.disparity.evaluations,
        di.disparity.valid_count(),
        ex.disparity.valid_count()
    );
    assert!(both > 20_000, "too few pixels valid in both: {both}");
    // Measured 99.99 % of 135,461 pixels (was gated at ≥ 98 %).
    assert!(agree >= 0.999, "only {:.2} % agree", 100.0 * agree);
}

#[test]
fn stereo_scaled_vo_tracks_as_well_as_encoder_scaled_vo() {
    let seeds = [1u64, 2];
    // Measured stereo-scaled VO ATE: 5.61 cm (seed 1), 2.52 cm (seed 2); ratios 1.04 and 1.15.
    // Gates: 1.5 × each ATE, and the ratio ≤ 1.3 (was only the ratio, ≤ 1.5).
    let ate_bound_m = [0.084, 0.038];
    let mut ratios = Vec::new();
    for (seed, bound) in seeds.into_iter().zip(ate_bound_m) {
        let run = |scale| {
            let s = scenario();
            let mut cfg = slam_config(&s).expect("config");
            cfg.scale = scale;
            let opts = RunOptions {
                seed: Some(seed),
                slam: Some(cfg),
                ..RunOptions::default()
            };
            report(&run_vslam(s, &opts).expect("run"), 10)
        };
        let enc = run(ScaleSource::Encoders);
        let st = run(ScaleSource::Stereo);
        println!(
            "seed {seed}: VO ATE encoder-scaled {:.4} m, stereo-scaled {:.4} m (ratio {:.2}); \
             fused {:.4} vs {:.4} m; distance {:.2} vs {:.2} m",
            enc.ate_rmse_vo_m,
            st.ate_rmse_vo_m,
            st.ate_rmse_vo_m / enc.ate_rmse_vo_m,
            enc.ate_rmse_m,
            st.ate_rmse_m,
            enc.distance_m,
            st.distance_m
        );
        assert!(
            st.ate_rmse_vo_m <= bound,
            "seed {seed}: stereo-scaled VO ATE {} m > {bound} m",
            st.ate_rmse_vo_m
        );
        ratios.push(st.ate_rmse_vo_m / enc.ate_rmse_vo_m);
    }
    for r in &ratios {
        assert!(
            *r <= 1.3,
            "stereo-scaled VO ATE is {r:.2} x the encoder-scaled one"
        );
    }
}

/// Issue #17: from about frame 30 the walls are nearer than f·b/64 ≈ 1.47 m, and 64 disparities
/// used to give `valid 6 %`, `0 wall pixels` and a `NaN` median without a word. `twin stereo` now
/// reads the range the frame needs from the rig and the true wall depths: frame 45 needs more
/// than 64, the default is raised to a multiple of 16 that covers it (with a note), a given range
/// that is too short draws a warning naming `--disparities`, and frame 0 keeps the default.
#[test]
fn the_disparity_range_follows_the_nearest_wall() {
    use twin::cmd::stereo::{choose_disparities, DEFAULT_DISPARITIES};
    use twin::stereo::{disparities_needed, rectified_truth};
    let s = scenario();
    let rect = rectify_scenario(&s).expect("rectified");
    let frames = render_frames(&s, &[0, 45]).expect("frames");
    let need = |f| disparities_needed(&rect, &rectified_truth(&rect, f)).expect("sees a wall");
    let (n0, z0) = need(&frames[0]);
    let (n45, z45) = need(&frames[1]);
    eprintln!("nearest wall: frame 0 {z0:.3} m ({n0} disparities), frame 45 {z45:.3} m ({n45})");
    assert!(n0 <= DEFAULT_DISPARITIES, "frame 0 needs {n0}");
    assert!(n45 > DEFAULT_DISPARITIES, "frame 45 needs {n45}");
    assert_eq!(
        choose_disparities(None, Some((n0, z0)), 640),
        (DEFAULT_DISPARITIES, None)
    );
    let (n, note) = choose_disparities(None, Some((n45, z45)), 640);
    assert!(n >= n45 && n % 16 == 0, "{n}");
    assert!(note.expect("a note").contains("--disparities"));
    let (n, warn) = choose_disparities(Some(64), Some((n45, z45)), 640);
    assert_eq!(n, 64, "a given range is kept");
    assert!(warn.expect("a warning").contains("--disparities"));
    // With the chosen range frame 45 is matched densely on the walls.
    let (n, _) = choose_disparities(None, Some((n45, z45)), 640);
    let ev = evaluate(&rect, &frames[1], &cfg_with(9, n)).expect("evaluate");
    eprintln!(
        "frame 45 with {n} disparities: valid {:.1} %, {} wall pixels, wall valid {:.1} %, median {:.2} %",
        100.0 * ev.summary.valid_fraction,
        ev.summary.wall_pixels,
        100.0 * ev.summary.wall_valid_fraction,
        ev.summary.median_abs_depth_err_pct
    );
    // Measured: 158,629 wall pixels, 98.8 % of them valid, median depth error 0.08 %.
    assert!(
        ev.summary.wall_pixels > 100_000
            && ev.summary.wall_valid_fraction >= 0.97
            && ev.summary.median_abs_depth_err_pct <= 0.15,
        "frame 45 with {n} disparities"
    );
}

fn cfg_with(block: usize, max_disp: i32) -> BlockMatchConfig {
    BlockMatchConfig {
        block,
        max_disp,
        ..BlockMatchConfig::default()
    }
}
