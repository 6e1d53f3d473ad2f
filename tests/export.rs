//! Dataset export (parameter-study issue, tests 2 and 3): each format reads back with the
//! project's own readers to the printed precision; an export killed midway leaves nothing at the
//! target path.

use std::path::{Path, PathBuf};

use twin::export::{euroc, export, kitti, tum, Format};

fn tiny_scenario() -> PathBuf {
    // The thesis square cut to its first straight: a handful of frames keeps the test fast.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let text = std::fs::read_to_string(&src).expect("scenario");
    let dir = std::env::temp_dir().join(format!("vslam-twin-export-src-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let short = twin::scenario::replace_motion(&text, "[Straight(metres: 0.25, rpm: 20.0)]")
        .expect("truncate");
    let path = dir.join("short.ron");
    std::fs::write(&path, short).expect("write");
    path
}

#[test]
fn exports_read_back_exactly() {
    let scen = tiny_scenario();
    let out = std::env::temp_dir().join(format!("vslam-twin-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    export(
        Some(&scen),
        &[Format::Tum, Format::Euroc, Format::Kitti],
        &out,
        None,
        false,
    )
    .expect("export");
    // Reference: the same scenario simulated again (deterministic).
    let s = sim::spec::scenario::Scenario::from_path(&scen).expect("scenario");
    let mut twin = twin::source::Twin::new(s, true).expect("twin");
    let mut frames = Vec::new();
    while let Some(f) = twin.next_frame().expect("frame") {
        frames.push(f);
    }
    assert!(frames.len() > 5);
    // TUM: poses and timestamps to the printed precision, rgb/depth association exact, depth values.
    let gt = tum::read_trajectory(&out.join("tum/groundtruth.txt")).expect("tum gt");
    let rgb = tum::read_index(&out.join("tum/rgb.txt")).expect("rgb.txt");
    let depth = tum::read_index(&out.join("tum/depth.txt")).expect("depth.txt");
    assert_eq!(gt.len(), frames.len());
    assert_eq!(rgb.len(), depth.len());
    for ((t, p), f) in gt.iter().zip(&frames) {
        assert!((t - f.tick.t_s).abs() <= 5e-7);
        assert!((p.translation.vector - f.w_t_c.translation.vector).norm() < 1e-8);
        assert!(p.rotation.angle_to(&f.w_t_c.rotation) < 1e-8);
    }
    // TUM body ground truth: the truth pose, and body ∘ mount = the camera ground truth.
    let gb = tum::read_trajectory(&out.join("tum/groundtruth_body.txt")).expect("tum body gt");
    assert_eq!(gb.len(), frames.len());
    let mount = sim::spec::scenario::Scenario::from_path(&scen)
        .expect("scenario")
        .camera
        .mount;
    let b_t_c = sim::camera_model::camera_pose_in_world(0.0, 0.0, 0.0, &mount);
    for (((t, b), (_, c)), f) in gb.iter().zip(&gt).zip(&frames) {
        assert!((t - f.tick.t_s).abs() <= 5e-7);
        let tr = &f.tick.truth;
        assert!((b.translation.vector.x - tr.x_m).abs() < 1e-8);
        assert!((b.translation.vector.y - tr.y_m).abs() < 1e-8);
        assert!(b.translation.vector.z.abs() < 1e-12);
        let yaw = b.rotation.euler_angles().2;
        assert!(slam::se2::wrap_angle(yaw - tr.theta_rad).abs() < 1e-8);
        let composed = b * b_t_c;
        assert!((composed.translation.vector - c.translation.vector).norm() < 1e-8);
        assert!(composed.rotation.angle_to(&c.rotation) < 1e-8);
    }
    for ((ta, fa), (tb, fb)) in rgb.iter().zip(&depth) {
        assert_eq!(ta, tb, "rgb and depth share timestamps");
        assert_eq!(
            fa.trim_start_matches("rgb/"),
            fb.trim_start_matches("depth/")
        );
    }
    let (w, h, d) = sim::image_io::read_depth_png(&out.join("tum").join(&depth[3].1), 5000.0)
        .expect("depth png");
    let truth = frames[3].image.as_ref().expect("image");
    assert_eq!(
        (w as usize, h as usize),
        (truth.width as usize, truth.height as usize)
    );
    let worst = d
        .iter()
        .zip(&truth.depth_m)
        .filter(|(_, t)| t.is_finite() && **t > 0.0 && **t < 13.0)
        .map(|(a, t)| (a - t).abs())
        .fold(0.0f32, f32::max);
    assert!(worst <= 1.0 / 5000.0, "depth PNG error {worst} m");
    // EuRoC ground truth: body poses.
    let eg = euroc::read_groundtruth(&out.join("euroc/mav0/state_groundtruth_estimate0/data.csv"))
        .expect("euroc");
    assert_eq!(eg.len(), frames.len());
    for ((t, v), f) in eg.iter().zip(&frames) {
        assert_eq!(*t, twin::export::ns(f.tick.t_s));
        assert!((v[0] - f.tick.truth.x_m).abs() < 1e-8 && (v[1] - f.tick.truth.y_m).abs() < 1e-8);
        let yaw = 2.0 * v[6].atan2(v[3]);
        assert!(slam::se2::wrap_angle(yaw - f.tick.truth.theta_rad).abs() < 1e-8);
    }
    // KITTI: relative camera poses exactly (shortest round-trip formatting).
    let kp = kitti::read_poses(&out.join("kitti/poses.txt")).expect("kitti");
    let first = frames[0].w_t_c;
    for (m, f) in kp.iter().zip(&frames) {
        let rel = (first.inverse() * f.w_t_c).to_homogeneous();
        let err = (m - rel.fixed_view::<3, 4>(0, 0)).norm();
        assert!(err == 0.0, "KITTI pose differs by {err}");
    }
    // Calibration round trip.
    let cal =
        twin::calibration_io::read_calibration(&out.join("tum/calibration.yaml")).expect("yaml");
    let s = sim::spec::scenario::Scenario::from_path(&scen).expect("scenario");
    assert_eq!(cal, twin::bridge::true_calibration(&s));
    let _ = std::fs::remove_dir_all(&out);
}

/// Frames in `dir/rgb`.
fn rgb_frames(dir: &std::path::Path) -> usize {
    std::fs::read_dir(dir.join("rgb"))
        .map(|d| d.count())
        .unwrap_or(0)
}

/// The export is killed at an injected failure point (the hidden `--abort-after-frames 3` aborts
/// the process, with no unwinding or clean-up, right after frame 3 is on disk): the staging
/// directory holds exactly those 3 frames, and nothing exists at the target path.
#[test]
fn an_export_killed_midway_leaves_no_directory() {
    let out = std::env::temp_dir().join(format!("vslam-twin-export-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .args([
            "export",
            "--format",
            "tum",
            "--abort-after-frames",
            "3",
            "--out",
        ])
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn twin export");
    let pid = child.id();
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t0.elapsed().as_secs() > 120 {
            let _ = child.kill();
            panic!("twin export did not reach its failure point within 120 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert!(!status.success(), "the export was aborted: {status:?}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(status.signal(), Some(6), "killed by SIGABRT: {status:?}");
    }
    let staging = out.parent().expect("parent").join(format!(
        ".{}.partial-{pid}",
        out.file_name().expect("name").to_string_lossy()
    ));
    assert!(
        staging.is_dir(),
        "the killed export staged into {}",
        staging.display()
    );
    assert_eq!(
        rgb_frames(&staging),
        3,
        "exactly the frames written before the kill"
    );
    assert!(!out.exists(), "a killed export left {}", out.display());
    let _ = std::fs::remove_dir_all(&staging);
}

/// An error at frame 3 (the library's failure point) removes the staging directory and leaves
/// nothing at the target.
#[test]
fn an_export_failing_midway_cleans_up() {
    let out = std::env::temp_dir().join(format!("vslam-twin-export-fail-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut seen = None;
    let mut hook = |n: u64, dir: &std::path::Path| -> anyhow::Result<()> {
        if n == 3 {
            seen = Some((dir.to_path_buf(), rgb_frames(dir)));
            anyhow::bail!("injected failure after frame {n}");
        }
        Ok(())
    };
    let err = twin::export::export_with(
        None,
        &[twin::export::Format::Tum],
        &out,
        twin::export::ExportOptions {
            after_frame: Some(&mut hook),
            ..Default::default()
        },
    )
    .expect_err("the hook fails the export");
    assert!(
        err.to_string().contains("injected failure after frame 3"),
        "{err}"
    );
    let (staging, frames) = seen.expect("the hook ran at frame 3");
    assert_eq!(frames, 3);
    assert!(!staging.exists(), "staging {} removed", staging.display());
    assert!(!out.exists(), "a failed export left {}", out.display());
}

#[test]
fn mcap_exports_read_back_through_the_mcap_reader() {
    use twin::export::mcap::{read_topics, ros2, Profile};
    let scen = tiny_scenario();
    let s = sim::spec::scenario::Scenario::from_path(&scen).expect("scenario");
    let mut twin = twin::source::Twin::new(s, true).expect("twin");
    let mut frames = Vec::new();
    while let Some(f) = twin.next_frame().expect("frame") {
        frames.push(f);
    }
    let n = frames.len();
    for profile in [Profile::Foxglove, Profile::Ros2] {
        let out = std::env::temp_dir().join(format!(
            "vslam-twin-export-mcap-{profile:?}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&out);
        twin::export::export_with(
            Some(&scen),
            &[Format::Mcap],
            &out,
            twin::export::ExportOptions {
                profile,
                ..Default::default()
            },
        )
        .expect("export");
        let msgs = read_topics(&out.join("dataset.mcap"), &[]).expect("read");
        let count = |t: &str| msgs.iter().filter(|m| m.topic == t).count();
        let encoders: usize = frames.iter().map(|f| f.tick.encoders.len()).sum();
        match profile {
            Profile::Foxglove => {
                for t in [
                    "/camera/image",
                    "/camera/calibration",
                    "/truth/pose",
                    "/truth/twist",
                ] {
                    assert_eq!(count(t), n, "{t}");
                }
                assert_eq!((count("/tf"), count("/world")), (2 * n, 1));
                assert_eq!(count("/wheels"), encoders);
                // The truth poses are the body poses, the images the rendered pixels.
                let truth =
                    twin::eval::load::read_mcap_poses(&out.join("dataset.mcap"), "/truth/pose")
                        .expect("truth");
                for (p, f) in truth.poses.iter().zip(&frames) {
                    assert_eq!((p.x, p.y), (f.tick.truth.x_m, f.tick.truth.y_m));
                    assert!((p.t_s - f.tick.t_s).abs() < 1e-9);
                }
                let img = msgs
                    .iter()
                    .find(|m| m.topic == "/camera/image")
                    .expect("image");
                assert_eq!(img.schema, "foxglove.RawImage");
                let v: serde_json::Value = serde_json::from_slice(&img.data).expect("json");
                let mut b64 = String::new();
                twin::export::mcap::foxglove::base64_into(
                    &mut b64,
                    &frames[0].image.as_ref().expect("image").gray,
                );
                assert_eq!(v["data"].as_str(), Some(b64.as_str()));
                let world = msgs.iter().find(|m| m.topic == "/world").expect("scene");
                let v: serde_json::Value = serde_json::from_slice(&world.data).expect("json");
                assert!(v["entities"][0]["cubes"]
                    .as_array()
                    .is_some_and(|c| !c.is_empty()));
            }
            Profile::Ros2 => {
                for t in [
                    "/camera/image_raw",
                    "/camera/camera_info",
                    "/tf",
                    "/ground_truth/odom",
                ] {
                    assert_eq!(count(t), n, "{t}");
                }
                assert_eq!(count("/wheels/joint_states"), encoders);
                assert!(msgs.iter().all(|m| m.encoding == "cdr"));
                let buf = std::fs::read(out.join("dataset.mcap")).expect("mcap");
                let summary = mcap::Summary::read(&buf)
                    .expect("summary")
                    .expect("summary");
                assert!(summary.channels.values().all(|c| {
                    c.metadata.contains_key("offered_qos_profiles")
                        && c.schema.as_ref().is_some_and(|s| s.encoding == "ros2msg")
                }));
                // Every /tf message is the CDR of world → base_link → camera at that frame.
                let tfs: Vec<_> = msgs.iter().filter(|m| m.topic == "/tf").collect();
                for (m, f) in tfs.iter().zip(&frames) {
                    let t = &f.tick.truth;
                    let w_t_b = nalgebra::Isometry3::new(
                        nalgebra::Vector3::new(t.x_m, t.y_m, 0.0),
                        nalgebra::Vector3::z() * t.theta_rad,
                    );
                    let want = ros2::tf_message(
                        twin::export::ns(f.tick.t_s),
                        &[
                            ("world", "base_link", w_t_b),
                            ("base_link", "camera", w_t_b.inverse() * f.w_t_c),
                        ],
                    );
                    assert_eq!(m.data, want);
                }
            }
        }
        let _ = std::fs::remove_dir_all(&out);
    }
}
