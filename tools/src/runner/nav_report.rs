//! The numbers of navigation: per goal, the goal error (the TRUE position at the instant the
//! robot believed it had arrived, against the goal), success within the tolerance, the true path
//! length against the planned one, chassis collisions, the least clearance of the true robot
//! centre path to the obstacles (distance − footprint radius) and the time taken; and their
//! summary over the run. Frames: world x forward, y left, metres (goals are world points; the
//! estimator's start-pose frame plays no part, the truth is compared directly).

use serde::Serialize;

use super::RunRecord;

/// One goal of a `Navigate` step.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct GoalReport {
    /// Flattened step index.
    pub step: usize,
    /// Goal index within the step.
    pub index: usize,
    /// The goal, world metres.
    pub goal: (f64, f64),
    /// Pose source the controller steered on.
    pub on: String,
    /// The robot believed it had arrived (false: no path or timeout, see `failure`).
    pub arrived: bool,
    /// Why the goal was given up.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// True position at arrival vs the goal, metres.
    pub goal_error_m: f64,
    /// Arrived and truly within `tolerance_m`.
    pub success: bool,
    /// The step's tolerance, metres.
    pub tolerance_m: f64,
    /// True path length for this goal, metres.
    pub path_length_m: f64,
    /// Planned path length, metres.
    pub planned_length_m: f64,
    /// Chassis contacts begun.
    pub collisions: u64,
    /// Least clearance of the true centre path, metres (distance to obstacles − footprint).
    pub min_clearance_m: f64,
    /// Time from setting off to the believed arrival, seconds.
    pub time_s: f64,
}

/// The navigation part of a run's report (flattened into its JSON, so gates can name it).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct NavReport {
    /// Every goal, in order.
    pub nav_goals: Vec<GoalReport>,
    /// Goals attempted.
    pub nav_goals_total: usize,
    /// Goals the robot believed it reached.
    pub nav_goals_arrived: usize,
    /// Goals not arrived (`total − arrived`; gate it with `Max(0)`).
    pub nav_goals_missed: usize,
    /// Goals truly within their tolerance.
    pub nav_goals_success: usize,
    /// Largest goal error of an arrived goal, metres.
    pub nav_goal_error_max_m: f64,
    /// Median goal error of arrived goals, metres.
    pub nav_goal_error_median_m: f64,
    /// Collisions over all goals.
    pub nav_collisions: u64,
    /// Least clearance over all goals, metres.
    pub nav_min_clearance_m: f64,
    /// True path length over all goals, metres.
    pub nav_path_length_m: f64,
    /// Planned length over all goals, metres.
    pub nav_planned_length_m: f64,
    /// True / planned length.
    pub nav_path_ratio: f64,
    /// Time over all goals, seconds.
    pub nav_time_s: f64,
}

/// Median of a list (0 when empty).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The navigation report, `None` for a run without `Navigate` steps.
pub fn nav_report(rec: &RunRecord) -> Option<NavReport> {
    if rec.navigation.is_empty() {
        return None;
    }
    let goals: Vec<GoalReport> = rec
        .navigation
        .iter()
        .map(|g| GoalReport {
            step: g.step,
            index: g.index,
            goal: g.goal,
            on: format!("{:?}", g.on),
            arrived: g.arrived,
            failure: g.failure.map(|f| format!("{f:?}")),
            goal_error_m: g.goal_error_m(),
            success: g.success(),
            tolerance_m: g.tolerance_m,
            path_length_m: g.driven_length_m,
            planned_length_m: g.planned_length_m,
            collisions: g.collisions,
            min_clearance_m: g.min_clearance_m,
            time_s: g.end_s - g.start_s,
        })
        .collect();
    let arrived: Vec<f64> = goals
        .iter()
        .filter(|g| g.arrived)
        .map(|g| g.goal_error_m)
        .collect();
    let sum = |f: fn(&GoalReport) -> f64| goals.iter().map(f).sum::<f64>();
    let (path, planned) = (sum(|g| g.path_length_m), sum(|g| g.planned_length_m));
    Some(NavReport {
        nav_goals_total: goals.len(),
        nav_goals_arrived: arrived.len(),
        nav_goals_missed: goals.len() - arrived.len(),
        nav_goals_success: goals.iter().filter(|g| g.success).count(),
        nav_goal_error_max_m: arrived.iter().copied().fold(0.0, f64::max),
        nav_goal_error_median_m: median(arrived),
        nav_collisions: goals.iter().map(|g| g.collisions).sum(),
        nav_min_clearance_m: goals
            .iter()
            .map(|g| g.min_clearance_m)
            .fold(f64::INFINITY, f64::min),
        nav_path_length_m: path,
        nav_planned_length_m: planned,
        nav_path_ratio: if planned > 0.0 { path / planned } else { 0.0 },
        nav_time_s: sum(|g| g.time_s),
        nav_goals: goals,
    })
}

/// The navigation block of the readable table.
pub fn nav_table(n: &NavReport) -> String {
    let mut s = format!(
        "  navigation: {}/{} goals arrived, {} within tolerance; goal error max {:.2} cm, median \
         {:.2} cm; {} collisions; clearance ≥ {:.1} cm; path {:.2} m of {:.2} m planned ({:.3}×)\n",
        n.nav_goals_arrived,
        n.nav_goals_total,
        n.nav_goals_success,
        100.0 * n.nav_goal_error_max_m,
        100.0 * n.nav_goal_error_median_m,
        n.nav_collisions,
        100.0 * n.nav_min_clearance_m,
        n.nav_path_length_m,
        n.nav_planned_length_m,
        n.nav_path_ratio
    );
    s += "    goal            on        error cm  ok  path m  plan m  coll  clear cm  time s\n";
    for g in &n.nav_goals {
        s += &format!(
            "    ({:5.2}, {:5.2})  {:<8} {:9.2}  {:<3} {:6.2}  {:6.2}  {:4}  {:8.1}  {:6.1}{}\n",
            g.goal.0,
            g.goal.1,
            g.on,
            100.0 * g.goal_error_m,
            if g.success { "yes" } else { "no" },
            g.path_length_m,
            g.planned_length_m,
            g.collisions,
            100.0 * g.min_clearance_m,
            g.time_s,
            g.failure
                .as_deref()
                .map(|f| format!("  {f}"))
                .unwrap_or_default()
        );
    }
    s
}
