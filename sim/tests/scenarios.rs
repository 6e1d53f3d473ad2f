//! Every file in scenarios/ parses and validates; malformed scenarios give one-line errors
//! naming the problem (with file:line:column for parse errors) and never panic.

mod common;

use sim::scenario::ScenarioError;
use sim::spec::scenario::Scenario;

#[test]
fn every_scenario_file_loads() {
    let mut n = 0;
    let mut entries: Vec<_> = std::fs::read_dir(common::scenarios_dir())
        .expect("scenarios dir")
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        if common::is_robot_scenario(&p) {
            let sc = Scenario::from_path(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(!sc.name.is_empty());
            assert_eq!(sc.base_dir, common::scenarios_dir());
            n += 1;
        }
    }
    assert!(n >= 4, "{n} scenario files");
}

fn err(text: &str) -> String {
    match common::parse(text) {
        Ok(_) => panic!("accepted a malformed scenario:\n{text}"),
        Err(e) => {
            let s = e.to_string();
            assert!(!s.contains('\n'), "multi-line error: {s}");
            eprintln!("{s}");
            s
        }
    }
}

const WALL: &str = "(points: [(1.0, -1.0), (1.0, 1.0)], height_m: 0.5, texture: Uniform(gray: 9))";
const MOTION: &str = "Straight(metres: 1.0, rpm: 20.0)";

#[test]
fn malformed_scenarios_give_precise_errors() {
    // Unknown field, on line 3, column 5, with the valid names listed.
    let e = err("(name: \"t\", seed: 1, world: (),\n  camera: (),\n  robot: (wheel_diamter: 0.08),\n  motion: [Wait(seconds: 1.0)])");
    assert!(e.starts_with("test.ron:3:"), "{e}");
    assert!(
        e.contains("unknown field \"wheel_diamter\"") && e.contains("\"wheel_diameter_m\""),
        "{e}"
    );
    // Missing required field.
    let e = err("(name: \"t\", world: (), camera: (), motion: [Wait(seconds: 1.0)])");
    assert!(
        e.starts_with("test.ron:1:") && e.contains("missing field \"seed\""),
        "{e}"
    );
    // Unknown motion variant.
    let e = err("(name: \"t\", seed: 1, world: (), camera: (),\nmotion: [Spin(seconds: 1.0)])");
    assert!(
        e.starts_with("test.ron:2:") && e.contains("unknown variant \"Spin\""),
        "{e}"
    );
    // Syntax error.
    let e = err("(name: \"t\", seed: 1,, world: ())");
    assert!(e.starts_with("test.ron:1:"), "{e}");

    let t =
        |walls: &str, robot: &str, motion: &str| common::scenario_text(walls, robot, motion, "");
    let e = err(&t(
        "(points: [(1.0, -1.0), (1.0, 1.0)], height_m: -0.5, texture: Uniform(gray: 9))",
        "",
        MOTION,
    ));
    assert!(
        e.contains("world.walls[0].height_m") && e.contains("must be > 0"),
        "{e}"
    );
    let e = err(&t(WALL, "wheel_diameter_m: NaN", MOTION));
    assert!(
        e.contains("robot.wheel_diameter_m") && e.contains("finite"),
        "{e}"
    );
    let e = err(&t(
        "(points: [(1.0, 1.0), (1.0, 1.0)], height_m: 0.5, texture: Uniform(gray: 9))",
        "",
        MOTION,
    ));
    assert!(
        e.contains("world.walls[0].points") && e.contains("zero length"),
        "{e}"
    );
    let e = err(&t(
        "(points: [(1.0, 1.0)], height_m: 0.5, texture: Uniform(gray: 9))",
        "",
        MOTION,
    ));
    assert!(e.contains("at least 2 points"), "{e}");
    let e = err(&t(WALL, "start: (x_m: 0.95, y_m: 0.0)", MOTION));
    assert!(
        e.contains("robot.start") && e.contains("spawned inside"),
        "{e}"
    );
    let e = err(&t("(points: [(1.0, -1.0), (1.0, 1.0)], height_m: 0.5, texture: Png(path: \"no_such.png\", texel_m: 0.01))", "", MOTION));
    assert!(
        e.contains("texture.path") && e.contains("PNG file not found") && e.contains("no_such.png"),
        "{e}"
    );
    let e = err(&format!(
        "(name: \"t\", seed: 1, world: (), camera: (), motion: [{MOTION}], physics_hz: 50.0)"
    ));
    assert!(e.contains("physics_hz") && e.contains(">= 100"), "{e}");
    let e = err(&format!(
        "(name: \"t\", seed: 1, world: (), camera: (fx: 0.0), motion: [{MOTION}])"
    ));
    assert!(e.contains("camera.fx"), "{e}");
    let e = err(&format!(
        "(name: \"t\", seed: 1, world: (), camera: (width: 0), motion: [{MOTION}])"
    ));
    assert!(e.contains("camera") && e.contains("non-zero"), "{e}");
    let e = err(&format!(
        "(name: \"t\", seed: 1, world: (boxes: [(center: (0.1, 0.0), size: (0.2, 0.2), height_m: 1.0, texture: Uniform(gray: 1))]), camera: (), motion: [{MOTION}])"
    ));
    assert!(
        e.contains("world.boxes[0]") && e.contains("spawned inside"),
        "{e}"
    );
    let e = err(&t(WALL, "", "Straight(metres: 1.0, rpm: 250.0)"));
    assert!(e.contains("motion[0].rpm") && e.contains("max_rpm"), "{e}");
    let e = err(&t(
        WALL,
        "",
        "Repeat(times: 2, steps: [Wait(seconds: inf)])",
    ));
    assert!(e.contains("motion[0].steps[0].seconds"), "{e}");
    let e = err(&t(WALL, "", ""));
    assert!(e.contains("motion") && e.contains("empty"), "{e}");
}

#[test]
fn missing_file_is_an_io_error() {
    let r = Scenario::from_path(std::path::Path::new("/nonexistent/x.ron"));
    assert!(matches!(r, Err(ScenarioError::Io { .. })));
}

#[test]
fn relative_png_paths_resolve_against_the_base_dir() {
    // Validation checks that the file exists and reads its header (the size is bounded before
    // the renderer allocates anything): a PNG that exists relative to the base directory passes,
    // the same name relative to another one does not, and a file that is not a PNG is refused.
    let png = "sweeps/results/stride/ate_rmse_m_vs_slam_stride.png";
    let text = format!("(name: \"t\", seed: 1, world: (floor: Some(Png(path: \"{png}\", texel_m: 0.01))), camera: (), motion: [Wait(seconds: 1.0)])");
    let sc = Scenario::from_str(&text, "rel.ron", &common::scenarios_dir())
        .expect("exists relative to scenarios/");
    assert_eq!(sc.base_dir, common::scenarios_dir());
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let e = Scenario::from_str(&text, "rel.ron", here).expect_err("not in sim/");
    assert!(
        e.to_string()
            .starts_with("rel.ron: world.floor.path: PNG file not found"),
        "{e}"
    );
    let not_png = text.replace(png, "src/lib.rs");
    let e = Scenario::from_str(&not_png, "rel.ron", here).expect_err("not a PNG");
    assert!(
        e.to_string().starts_with("rel.ron: world.floor.path: "),
        "{e}"
    );
}
