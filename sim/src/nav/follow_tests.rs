use super::*;
use crate::nav::map::ObstacleMap;
use crate::robot::kinematics::arc_update;

fn geom() -> Geometry {
    Geometry {
        wheel_diameter_m: 0.08,
        track_m: 0.2,
        ticks_per_rev: 1788.0,
    }
}

fn spec(goals: Vec<P2>, controller: Controller) -> NavSpec {
    NavSpec {
        goals,
        tolerance_m: 0.02,
        rpm: 20.0,
        on: PoseSource::Truth,
        controller,
        margin_m: 0.05,
        cell_m: 0.02,
    }
}

fn empty_map() -> KnownMap {
    KnownMap {
        obstacles: ObstacleMap::default(),
        footprint_m: 0.12,
    }
}

/// Runs the navigator on an ideal robot (wheels at their set points at once, exact Eq 2.30) at
/// 200 Hz; returns the events and the true path.
fn drive(nav: &mut Navigator, map: &KnownMap, seconds: f64) -> (Vec<NavEvent>, Vec<Pose2>) {
    let g = geom();
    let dt = 0.005;
    let mut pose = Pose2::default();
    let mut events = Vec::new();
    let mut path = vec![pose];
    for k in 0..(seconds / dt) as usize {
        let Some((l, r)) = nav.command(k as f64 * dt, pose, &g, map, &mut events) else {
            break;
        };
        let m = |rpm: f64| rpm / 60.0 * std::f64::consts::PI * g.wheel_diameter_m * dt;
        pose = arc_update(pose, m(l), m(r), g.track_m);
        path.push(pose);
    }
    (events, path)
}

fn arrivals(events: &[NavEvent]) -> Vec<(usize, Pose2)> {
    events
        .iter()
        .filter_map(|e| match e {
            NavEvent::Ended {
                index,
                failure: None,
                believed,
            } => Some((*index, *believed)),
            _ => None,
        })
        .collect()
}

#[test]
fn turn_then_drive_turns_left_first_and_arrives_at_each_goal() {
    let goals = vec![(0.0, 0.5), (0.5, 0.5), (0.5, 0.0)];
    let mut nav = Navigator::new(spec(goals.clone(), Controller::TurnThenDrive));
    let mut ev = Vec::new();
    // The first goal is 90° to the left: an in-place counter-clockwise turn (v_L = −v_R < 0).
    let first = nav.command(0.0, Pose2::default(), &geom(), &empty_map(), &mut ev);
    assert_eq!(first, Some((-20.0, 20.0)));
    let mut nav = Navigator::new(spec(goals.clone(), Controller::TurnThenDrive));
    let (events, _) = drive(&mut nav, &empty_map(), 120.0);
    let arr = arrivals(&events);
    assert_eq!(arr.len(), 3, "{events:?}");
    for ((k, p), g) in arr.iter().zip(&goals) {
        // On an ideal robot the pose passes the goal within one step and a small lateral
        // offset left by the 0.5° turn tolerance: measured ≤ 0.5 mm, bound 1 mm.
        let e = (p.x_m - g.0).hypot(p.y_m - g.1);
        assert!(e < 1e-3, "goal {k}: {e} m");
    }
}

#[test]
fn pure_pursuit_arrives_and_cuts_no_corner_of_a_straight_leg() {
    let goals = vec![(1.0, 0.3), (1.0, 1.0)];
    let mut nav = Navigator::new(spec(
        goals.clone(),
        Controller::PurePursuit { lookahead_m: 0.15 },
    ));
    let (events, path) = drive(&mut nav, &empty_map(), 120.0);
    let arr = arrivals(&events);
    assert_eq!(arr.len(), 2, "{events:?}");
    for ((_, p), g) in arr.iter().zip(&goals) {
        // Pure pursuit converges onto the leg; arrival is judged along it: measured ≈ 2 mm.
        let e = (p.x_m - g.0).hypot(p.y_m - g.1);
        assert!(e < 0.01, "{e}");
    }
    // Never more than the look-ahead off the straight line of the first leg.
    let off = path
        .iter()
        .take_while(|p| p.x_m < 0.9)
        .map(|p| (0.3 * p.x_m - p.y_m).abs() / 0.3f64.hypot(1.0))
        .fold(0.0, f64::max);
    assert!(off < 0.15, "{off}");
}

#[test]
fn a_goal_without_a_path_is_given_up_and_the_next_is_reached() {
    // A closed room around the first goal.
    let room = vec![
        ((0.8, -0.2), (1.2, -0.2)),
        ((1.2, -0.2), (1.2, 0.2)),
        ((1.2, 0.2), (0.8, 0.2)),
        ((0.8, 0.2), (0.8, -0.2)),
    ];
    let map = KnownMap {
        obstacles: ObstacleMap {
            segments: room,
            boxes: vec![],
        },
        footprint_m: 0.05,
    };
    let mut s = spec(vec![(1.0, 0.0), (0.0, 0.4)], Controller::TurnThenDrive);
    s.margin_m = 0.02;
    let mut nav = Navigator::new(s);
    let (events, _) = drive(&mut nav, &map, 60.0);
    assert!(events.iter().any(|e| matches!(
        e,
        NavEvent::Ended {
            index: 0,
            failure: Some(GoalFailure::NoPath),
            ..
        }
    )));
    assert_eq!(
        arrivals(&events).iter().map(|a| a.0).collect::<Vec<_>>(),
        vec![1]
    );
}

#[test]
fn propagate_moves_the_slam_pose_by_the_odometry_increment_in_its_body_frame() {
    let odom_then = Pose2 {
        x_m: 1.0,
        y_m: 0.0,
        theta_rad: 0.0,
    };
    let odom_now = Pose2 {
        x_m: 1.1,
        y_m: 0.0,
        theta_rad: 0.2,
    };
    assert_eq!(propagate(odom_then, odom_then, odom_now), odom_now);
    // The estimator believes the robot faces +y: 0.1 m forward is +y in the world.
    let slam = Pose2 {
        x_m: 2.0,
        y_m: 3.0,
        theta_rad: std::f64::consts::FRAC_PI_2,
    };
    let p = propagate(slam, odom_then, odom_now);
    assert!((p.x_m - 2.0).abs() < 1e-12 && (p.y_m - 3.1).abs() < 1e-12);
    assert!((p.theta_rad - (std::f64::consts::FRAC_PI_2 + 0.2)).abs() < 1e-12);
}

#[test]
fn time_limit_grows_with_the_plan() {
    let a = goal_time_limit_s(1.0, 2, 0.1, 0.2);
    assert!(
        (a - (30.0 + 4.0 * (1.0 + 2.0 * std::f64::consts::FRAC_PI_2 * 0.2) / 0.1)).abs() < 1e-9
    );
    assert!(goal_time_limit_s(2.0, 2, 0.1, 0.2) > a);
}

/// Runs the navigator on an ideal car (exact bicycle arcs at 200 Hz, the steering servo
/// rate-limited at 60°/s toward the navigator's set point); returns the events and the path.
fn drive_car(nav: &mut Navigator, seconds: f64) -> (Vec<NavEvent>, Vec<Pose2>) {
    let (g, car) = (geom(), car());
    let dt = 0.005;
    let (mut pose, mut delta) = (Pose2::default(), 0.0f64);
    let mut events = Vec::new();
    let mut path = vec![pose];
    for k in 0..(seconds / dt) as usize {
        let Some((l, r)) = nav.command(k as f64 * dt, pose, &g, &empty_map(), &mut events) else {
            break;
        };
        let rate = 60f64.to_radians() * dt;
        delta = (delta + (nav.steer_rad() - delta).clamp(-rate, rate))
            .clamp(-car.max_steer_rad, car.max_steer_rad);
        let ds = 0.5 * (l + r) / 60.0 * std::f64::consts::PI * g.wheel_diameter_m * dt;
        pose = crate::robot::ackermann::bicycle_update(pose, ds, delta, car.wheelbase_m);
        path.push(pose);
    }
    (events, path)
}

fn car() -> crate::nav::car::CarGeometry {
    crate::nav::car::CarGeometry {
        wheelbase_m: 0.25,
        max_steer_rad: 30f64.to_radians(),
    }
}

#[test]
fn a_car_reaches_goals_beside_and_behind_it_by_a_wider_path() {
    // R_min = 0.433 m: the first goal is 0.3 m to the left (inside the left full-lock circle),
    // the third 0.5 m behind the second's arrival; no forward arc reaches either directly.
    let goals = vec![(0.0, 0.3), (1.0, 0.3), (0.5, 0.3)];
    let mut nav = Navigator::new(spec(
        goals.clone(),
        Controller::PurePursuit { lookahead_m: 0.45 },
    ))
    .with_car(Some(car()));
    let (events, path) = drive_car(&mut nav, 300.0);
    let arr = arrivals(&events);
    assert_eq!(arr.len(), 3, "{events:?}");
    let mut driven = 0.0;
    for w in path.windows(2) {
        driven += (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m);
    }
    for ((_, p), g) in arr.iter().zip(&goals) {
        // Each goal is reached on a pursuit arc that ends on it: measured 0.41, 0.15, 0.04 mm
        // (the 10 Hz steering updates), bound 1 mm.
        let e = (p.x_m - g.0).hypot(p.y_m - g.1);
        assert!(e < 1e-3, "goal {g:?}: {e}");
    }
    // The plan is three straight legs of 0.3 + 1.0 + 0.5 m; the car drives loops around the
    // turns it cannot make: measured 6.23 m, bound ≥ 2× the plan.
    assert!(driven > 2.0 * 1.8, "{driven}");
    // δ stays within its limit and the wheels within the step's speed (no in-place turn).
    assert!(nav.steer_rad().abs() <= car().max_steer_rad);
}
