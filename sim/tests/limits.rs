//! Issue #17 item 7: every input finding, refused up front with an error naming the field and the
//! limit (each of these once aborted on an allocation, panicked, ran forever or exited 0 with
//! `null` metrics), and the run-time guard on simulated time for what the up-front estimate
//! cannot see. Every case runs under a 10 s watchdog.

mod common;

use std::sync::mpsc;
use std::time::Duration;

use sim::scenario::limits::*;
use sim::simulation::Simulation;
use sim::spec::scenario::{Limits, Scenario, DEFAULT_MAX_SIM_SECONDS};

/// Runs `f` on a thread and fails the test if it takes more than 10 s (a hang).
fn within_10_s<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(10))
        .unwrap_or_else(|_| panic!("{what}: no answer within 10 s"))
}

const WALLS: &str = "(points: [(-2.0, -2.0), (3.0, -2.0), (3.0, 3.0), (-2.0, 3.0)], closed: true, \
     height_m: 0.6, texture: Noise(seed: 1, scale_m: 0.2, octaves: 2, texel_m: 0.01))";

/// A small valid scenario with one section replaced.
fn text(walls: &str, floor: &str, robot: &str, camera: &str, motion: &str, noise: &str) -> String {
    let walls = if walls.is_empty() { WALLS } else { walls };
    let motion = if motion.is_empty() {
        "Straight(metres: 0.2, rpm: 20.0)"
    } else {
        motion
    };
    format!(
        "(name: \"t\", seed: 1, world: (walls: [{walls}], floor: {floor}), robot: ({robot}), \
         camera: ({camera}), motion: [{motion}], noise: ({noise}))"
    )
}

/// The error of a scenario that must be refused; checks that it names `field` and `limit`.
fn refused(label: &str, t: String, field: &str, limit: &str) {
    let label = label.to_string();
    let msg = within_10_s(&label.clone(), move || {
        match Scenario::from_str(&t, "t.ron", &common::scenarios_dir()) {
            Ok(_) => Err(format!("{label}: accepted")),
            Err(e) => Ok(e.to_string()),
        }
    })
    .unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{msg}");
    assert!(msg.contains(field), "{msg}\nshould name {field}");
    assert!(msg.contains(limit), "{msg}\nshould name the limit {limit}");
}

fn robot(r: &str) -> String {
    text("", "None", r, "", "", "")
}
fn camera(c: &str) -> String {
    text("", "None", "", c, "", "")
}
fn motion(m: &str) -> String {
    text("", "None", "", "", m, "")
}

#[test]
fn allocations_sized_by_the_input_are_bounded() {
    let png = "../tests/corpus/png/huge_header.png";
    refused(
        "wall PNG 100000x100000",
        text(
            &format!(
                "(points: [(-2.0, -2.0), (3.0, -2.0)], height_m: 0.6, texture: Png(path: \"{png}\", texel_m: 0.01))"
            ),
            "None",
            "",
            "",
            "",
            "",
        ),
        "world.walls[0].texture.path",
        "8192",
    );
    refused(
        "floor PNG 100000x100000",
        text(
            "",
            &format!("Some(Png(path: \"{png}\", texel_m: 0.01))"),
            "",
            "",
            "",
            "",
        ),
        "world.floor.path",
        "8192",
    );
    refused(
        "camera width 2^32-1",
        camera("width: 4294967295"),
        "camera.width",
        &MAX_IMAGE_SIDE.to_string(),
    );
    refused(
        "camera 100000x100000",
        camera("width: 100000, height: 100000"),
        "camera.width",
        &MAX_IMAGE_SIDE.to_string(),
    );
    refused(
        "camera 8192x8192",
        camera("width: 8192, height: 8192, cx: 4096.0, cy: 4096.0"),
        "camera",
        &MAX_IMAGE_PIXELS.to_string(),
    );
    refused(
        "supersample 9",
        camera("supersample: 9"),
        "camera.supersample",
        &MAX_SUPERSAMPLE.to_string(),
    );
    refused(
        "rays",
        camera("width: 4096, height: 4096, cx: 2048.0, cy: 2048.0, supersample: 3"),
        "camera.supersample",
        &MAX_RAYS_PER_FRAME.to_string(),
    );
    refused(
        "poster shapes 2^32-1",
        text(
            "(points: [(-2.0, -2.0), (3.0, -2.0)], height_m: 0.6, texture: Poster(seed: 1, shapes: 4294967295, texel_m: 0.01))",
            "None",
            "",
            "",
            "",
            "",
        ),
        "world.walls[0].texture.shapes",
        &MAX_POSTER_SHAPES.to_string(),
    );
}

#[test]
fn scripts_longer_than_the_time_limit_are_refused_up_front() {
    let limit = "3600 s of simulated time (raise it with --max-sim-seconds)";
    for m in [
        "Wait(seconds: 1e6)",
        "Straight(metres: 1e9, rpm: 20.0)",
        "Turn(degrees: 1e9, rpm: 20.0)",
        "Drive(left_rpm: 10.0, right_rpm: 10.0, seconds: 1e9)",
        "Straight(metres: 4294967296.0, rpm: 20.0)",
        "Wait(seconds: 1.0), Repeat(times: 4000, steps: [Wait(seconds: 1.0)])",
    ] {
        let field = if m.starts_with("Wait(seconds: 1.0)") {
            "motion[1]"
        } else {
            "motion[0]"
        };
        refused(m, motion(m), field, limit);
    }
    refused(
        "Arc radius 1e308",
        motion("Arc(radius_m: 1e308, degrees: 90.0, rpm: 20.0)"),
        "motion[0].radius_m",
        &format!("{MAX_COORD_M} m"),
    );
    refused(
        "Waypoints at 1e9 m",
        motion("Waypoints(points: [(1e9, 0.0)], rpm: 20.0)"),
        "motion[0].points[0].0",
        &format!("{MAX_COORD_M} m"),
    );
    // The limit can be raised: a 2-hour wait passes with 3 hours allowed, and is simulated
    // (physics only) up to the limit only when asked.
    let two_hours = motion("Wait(seconds: 7200.0)");
    assert!(Scenario::from_str(&two_hours, "t.ron", &common::scenarios_dir()).is_err());
    let s = Scenario::from_str_with(
        &two_hours,
        "t.ron",
        &common::scenarios_dir(),
        Limits {
            max_sim_seconds: 3.0 * 3600.0,
        },
    )
    .expect("raised limit");
    assert_eq!(s.nominal_duration_s().0, 7200.0);
    let bad = Scenario::from_str_with(
        &two_hours,
        "t.ron",
        &common::scenarios_dir(),
        Limits {
            max_sim_seconds: f64::NAN,
        },
    )
    .expect_err("NaN limit")
    .to_string();
    assert!(bad.contains("--max-sim-seconds"), "{bad}");
}

#[test]
fn physical_values_must_be_plausible() {
    let cases: &[(&str, String, &str, &str)] = &[
        (
            "physics_hz 1e9",
            text("", "None", "", "", "", "").replace("noise: ()", "noise: (), physics_hz: 1e9"),
            "physics_hz",
            "10000 Hz",
        ),
        (
            "rate 1e-300",
            camera("rate_hz: 1e-300"),
            "camera.rate_hz",
            "0.1 Hz",
        ),
        (
            "wheel 1e-320",
            robot("wheel_diameter_m: 1e-320"),
            "robot.wheel_diameter_m",
            "[0.01, 2] m",
        ),
        (
            "wheel 1e308",
            robot("wheel_diameter_m: 1e308"),
            "robot.wheel_diameter_m",
            "[0.01, 2] m",
        ),
        (
            "track 1e308",
            robot("track_m: 1e308"),
            "robot.track_m",
            "[0.02, 5] m",
        ),
        (
            "track 1e-320",
            robot("track_m: 1e-320"),
            "robot.track_m",
            "[0.02, 5] m",
        ),
        (
            "max_rpm 1e308",
            robot("max_rpm: 1e308"),
            "robot.max_rpm",
            "10000 RPM",
        ),
        (
            "tau 1e308",
            robot("motor_tau_s: 1e308"),
            "robot.motor_tau_s",
            "[0, 10] s",
        ),
        (
            "max duty 0",
            robot("pid: (min_duty_pct: 0.0, max_duty_pct: 0.0)"),
            "robot.pid.max_duty_pct",
            "[1, 100] %",
        ),
        (
            "max duty 1e-300",
            robot("pid: (min_duty_pct: 0.0, max_duty_pct: 1e-300)"),
            "robot.pid.max_duty_pct",
            "[1, 100] %",
        ),
        (
            "start x 1e308",
            robot("start: (x_m: 1e308)"),
            "robot.start.x_m",
            "1000 m",
        ),
        (
            "start heading -1e300",
            robot("start: (theta_deg: -1e300)"),
            "robot.start.theta_deg",
            "[-3600, 3600] degrees",
        ),
        (
            "ticks",
            robot("ticks_per_rev: 4294967295"),
            "robot.ticks_per_rev",
            "1048576",
        ),
        (
            "mass",
            robot("mass_kg: 1e9"),
            "robot.mass_kg",
            "[0.01, 1000] kg",
        ),
        (
            "encoder sigma 1e308",
            text("", "None", "", "", "", "encoder_sigma_rpm: 1e308"),
            "noise.encoder_sigma_rpm",
            "100 RPM (robot.max_rpm",
        ),
        ("cx 1e17", camera("cx: 1e17"), "camera.cx", "[-640, 1280]"),
        (
            "k1 -1e300",
            camera("k1: -1e300"),
            "camera.k1",
            "[-1000, 1000]",
        ),
        ("fx", camera("fx: 1e12"), "camera.fx", "100000 px"),
        (
            "mount pitch 1e17",
            camera("mount: (pitch_deg: 1e17)"),
            "camera.mount.pitch_deg",
            "[-3600, 3600] degrees",
        ),
        (
            "wall height",
            text(
                "(points: [(-2.0, -2.0), (3.0, -2.0)], height_m: 1e9, texture: Uniform(gray: 1))",
                "None",
                "",
                "",
                "",
                "",
            ),
            "world.walls[0].height_m",
            "100 m",
        ),
    ];
    for (label, t, field, limit) in cases {
        refused(label, t.clone(), field, limit);
    }
}

#[test]
fn every_standard_scenario_is_within_the_limits() {
    for e in std::fs::read_dir(common::scenarios_dir())
        .expect("dir")
        .flatten()
    {
        let p = e.path();
        if common::is_robot_scenario(&p) {
            let s = Scenario::from_path(&p).unwrap_or_else(|e| panic!("{e}"));
            let (t, _) = s.nominal_duration_s();
            assert!(
                t > 0.0 && t < DEFAULT_MAX_SIM_SECONDS,
                "{}: {t} s",
                p.display()
            );
        }
    }
}

/// What the up-front estimate cannot see: motors limited to 1 % duty turn the wheels at 1 RPM,
/// so a 0.2 m straight the estimate puts at 2.4 s (at its 20 RPM set point) takes 48 s. With a
/// 10 s limit the simulation stops there with the step still running.
#[test]
fn a_run_that_never_ends_stops_at_the_time_limit() {
    let t = robot("pid: (min_duty_pct: 0.0, max_duty_pct: 1.0)");
    let (steps, hit, time) = within_10_s("stalled robot", move || {
        let s = Scenario::from_str_with(
            &t,
            "t.ron",
            &common::scenarios_dir(),
            Limits {
                max_sim_seconds: 10.0,
            },
        )
        .expect("valid: the estimate says 2.4 s");
        let mut sim = Simulation::new(&s).expect("sim");
        let mut frames = 0u64;
        while sim.advance_frame().is_some() {
            frames += 1;
            assert!(frames < 1_000_000, "runaway");
        }
        (sim.motion_step(), sim.time_limit_hit(), sim.time_s())
    });
    assert!(hit, "stopped by the limit");
    assert_eq!(steps, 0, "still on the first step");
    assert!((10.0..10.1).contains(&time), "{time} s");
}
