//! Relocalization (#15 item 5): `scenarios/kidnapped.ron` maps the thesis square in one lap,
//! is kidnapped onto a mapped view and later blacked out for 3 s; the SLAM must find itself
//! again quickly and exactly, never falsely. A kidnap into a place never mapped must never
//! relocalize, a blank world must stay lost cleanly, relocalization must be inert when nothing
//! is lost, and bad `Kidnap` / `Blackout` / `relocalization` input names its field.

use std::path::Path;

use slam::vo::TrackingState;
use twin::runner::reloc_report::RelocReport;
use twin::runner::report::report;
use twin::runner::{run_vslam, run_vslam_shared, RunOptions, RunRecord};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn text(name: &str) -> String {
    std::fs::read_to_string(root().join("scenarios").join(name)).expect("scenario file")
}

fn parse(text: &str) -> Result<sim::spec::scenario::Scenario, sim::scenario::ScenarioError> {
    sim::spec::scenario::Scenario::from_str(text, "test.ron", &root().join("scenarios"))
}

/// `kidnapped.ron` with its motion after the mapping lap replaced by `after_lap`.
fn kidnapped_with(after_lap: &str) -> sim::spec::scenario::Scenario {
    let t = text("kidnapped.ron");
    let (a, rest) = t.split_once("        Kidnap(").expect("kidnap step");
    let (_, b) = rest.split_once("    ],\n    noise").expect("end of motion");
    parse(&format!("{a}{after_lap}    ],\n    noise{b}")).expect("valid scenario")
}

fn reloc(rec: &RunRecord) -> RelocReport {
    report(rec, 10)
        .relocalization
        .expect("a run with a kidnap or blackout has relocalization metrics")
}

#[test]
fn kidnapped_relocalizes_within_2_s_of_a_mapped_view_and_to_2_cm() {
    let s = parse(&text("kidnapped.ron")).expect("kidnapped.ron");
    let rec = run_vslam(s, &RunOptions::default()).expect("run");
    let r = reloc(&rec);
    eprintln!("{r:#?}");
    assert_eq!(r.reloc_events, 2, "one kidnap, one blackout");
    assert!(r.reloc_lost_detected >= 2, "both losses detected: {r:?}");
    assert_eq!(r.relocalizations_false, 0);
    for e in &r.reloc_event_list {
        assert!(e.mapped_view_s.is_some(), "{e:?}: it sees a mapped place");
        let t = e.time_to_relocalize_s.expect("relocalized");
        // Measured 1.5 s (kidnap: a hypothesis, then its confirmation one keyframe later) and
        // 0.6 s (blackout); the gate is 3 s.
        assert!(t <= 2.0, "{e:?}");
        // Measured 1.4 cm / 0.15° and 0.9 cm / 0.37°; the gate is 5 cm.
        assert!(e.error_m.expect("error") <= 0.02, "{e:?}");
        assert!(e.error_deg.expect("error") <= 1.0, "{e:?}");
    }
    assert!(r.reloc_time_s.expect("time") <= 3.0);
    assert!(r.reloc_error_m.expect("error") <= 0.05);
    let kidnap = &r.reloc_event_list[0];
    assert_eq!(kidnap.kind, "kidnap");
    // The kidnap is found against the database, the blackout by re-tracking its last view.
    let db = rec
        .results
        .iter()
        .filter(|f| {
            matches!(
                f.tracking,
                TrackingState::Relocalized(slam::vo::Relocalization::Database { .. })
            )
        })
        .count();
    assert_eq!(db, 1);
}

#[test]
fn a_kidnap_into_a_place_never_mapped_never_relocalizes() {
    // The corner beyond the square's second corner, facing away from every mapped view, then
    // a minute of slow turns there (135° to 315° and back, four times): over 100 keyframes
    // query the database.
    let s = kidnapped_with(
        "        Kidnap(to: (1.4, -0.4, 135.0)),
        Repeat(times: 4, steps: [
            Turn(degrees: 180.0, rpm: 5.0),
            Turn(degrees: -180.0, rpm: 5.0),
        ]),
",
    );
    let rec = run_vslam(s, &RunOptions::default()).expect("run");
    let r = reloc(&rec);
    eprintln!("{r:#?}");
    let e = &r.reloc_event_list[0];
    assert_eq!(e.mapped_view_s, None, "the test place must be unmapped");
    assert_eq!(r.relocalizations, 0);
    assert_eq!(r.relocalizations_false, 0);
    assert!(r.reloc_lost_detected >= 1);
    let after = rec
        .t_s
        .iter()
        .position(|&t| t >= e.t_s + 2.0)
        .expect("frames");
    assert!(
        rec.results[after..]
            .iter()
            .all(|f| f.tracking == TrackingState::Lost),
        "it stays lost"
    );
    let keyframes = rec.keyframe[after..].iter().filter(|&&k| k).count();
    let seconds = rec.t_s.last().expect("frames") - rec.t_s[after];
    eprintln!("{keyframes} keyframes in {seconds:.1} s lost");
    assert!(
        keyframes >= 100 && seconds >= 50.0,
        "{keyframes} keyframes queried"
    );
}

#[test]
fn relocalization_on_a_blank_world_gives_up_cleanly() {
    let t = text("textureless.ron").replace(
        "            Turn(degrees: 90.0, rpm: 20.0),\n        ]),\n    ],",
        "            Turn(degrees: 90.0, rpm: 20.0),\n        ]),\n        \
         Kidnap(to: (1.0, 0.4, 90.0)),\n        Straight(metres: 0.5, rpm: 20.0),\n    ],",
    );
    let s = parse(&t).expect("textureless with a kidnap");
    assert!(s.motion.len() == 3, "the kidnap was added");
    let mut cfg = twin::bridge::slam_config(&s).expect("config");
    cfg.loop_closure.enabled = true;
    cfg.relocalization.enabled = true;
    let rec = run_vslam(
        s,
        &RunOptions {
            slam: Some(cfg),
            ..Default::default()
        },
    )
    .expect("run");
    let r = reloc(&rec);
    eprintln!("{r:?}");
    assert_eq!(r.relocalizations, 0);
    assert_eq!(r.relocalizations_false, 0);
    let last = rec.results.last().expect("frames");
    assert_eq!(last.tracking, TrackingState::Lost, "it stays lost");
    for f in &rec.results {
        assert!(f.pose.iter().all(|v| v.is_finite()), "{f:?}");
        assert!(f.cov.iter().all(|v| v.is_finite()), "{f:?}");
    }
    assert!(rec.estimate.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn relocalization_is_inert_when_nothing_is_lost() {
    let s = parse(&text("thesis_square.ron")).expect("thesis_square");
    let mut off = twin::bridge::slam_config(&s).expect("config");
    off.loop_closure.enabled = true;
    let mut on = off.clone();
    on.relocalization.enabled = true;
    let cal = twin::bridge::true_calibration(&s);
    let recs = run_vslam_shared(s, &[(cal, off), (cal, on)], false).expect("run");
    let (a, b) = (&recs[0], &recs[1]);
    assert_eq!(a.estimate, b.estimate);
    assert_eq!(a.results.len(), b.results.len());
    for (x, y) in a.results.iter().zip(&b.results) {
        assert_eq!((x.pose, x.cov, x.status), (y.pose, y.cov, y.status));
        assert_eq!(y.tracking, TrackingState::Tracking);
    }
    assert_eq!(a.loops, b.loops);
    assert!(report(a, 10).relocalization.is_none());
}

fn invalid(from: &str, to: &str) -> String {
    let t = text("kidnapped.ron");
    assert!(t.contains(from), "{from}");
    parse(&t.replace(from, to))
        .expect_err("invalid scenario")
        .to_string()
}

#[test]
fn bad_kidnap_and_blackout_steps_name_their_field() {
    let blackout = "Blackout(seconds: 3.0)";
    for (bad, field, why) in [
        ("Blackout(seconds: -1.0)", "motion[6].seconds", "> 0"),
        ("Blackout(seconds: NaN)", "motion[6].seconds", "finite"),
        ("Blackout(seconds: 1e6)", "motion[6].seconds", "limit"),
    ] {
        let e = invalid(blackout, bad);
        assert!(e.contains(field) && e.contains(why), "{bad}: {e}");
    }
    let kidnap = "Kidnap(to: (1.0, 0.4, 90.0))";
    for (bad, field, why) in [
        ("Kidnap(to: (NaN, 0.4, 90.0))", "motion[1].to.0", "finite"),
        ("Kidnap(to: (1.0, inf, 90.0))", "motion[1].to.1", "finite"),
        ("Kidnap(to: (1.0, 0.4, NaN))", "motion[1].to.2", "finite"),
        (
            "Kidnap(to: (1.8, 0.4, 90.0))",
            "motion[1].to",
            "cannot be put there",
        ),
        (
            "Kidnap(to: (5000.0, 0.4, 90.0))",
            "motion[1].to.0",
            "world limit",
        ),
    ] {
        let e = invalid(kidnap, bad);
        assert!(e.contains(field) && e.contains(why), "{bad}: {e}");
    }
    let e = invalid(kidnap, "Kidnap(to: (1.0, 0.4))");
    assert!(e.contains("test.ron"), "{e}");
}

#[test]
fn bad_relocalization_settings_name_their_field() {
    let t = text("kidnapped.ron").replace(
        "relocalization: (enabled: true)",
        "relocalization: (enabled: true, max_failures: 0)",
    );
    let s = parse(&t).expect("the scenario itself is valid");
    let e = format!(
        "{:#}",
        run_vslam(s, &RunOptions::default()).expect_err("invalid")
    );
    assert!(e.contains("relocalization.max_failures"), "{e}");
    let t = text("kidnapped.ron").replace(
        "relocalization: (enabled: true)",
        "relocalization: (enabled: true, lost_sigma_m: -1.0)",
    );
    let s = parse(&t).expect("the scenario itself is valid");
    let e = format!(
        "{:#}",
        run_vslam(s, &RunOptions::default()).expect_err("invalid")
    );
    assert!(e.contains("relocalization.lost_sigma_m"), "{e}");
}
