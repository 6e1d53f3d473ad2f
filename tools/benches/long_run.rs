//! Flat cost over long runs (#15 item 5): `scenarios/long_corridor.ron`, ten laps of the
//! corridor, about 20,000 frames and 33 min of robot time. One simulation feeds three
//! estimators on one thread: the project's fused estimator, the same with loop closure as the
//! scenario's `slam` section sets it (solves deferred while the loops agree, `defer_chi2`), and
//! that loop closer solving the graph at every loop. Each frame's on-CPU time of each estimator is read from the thread's
//! scheduler clock, and the bench prints the mean per frame over every 1,000 frames, the
//! last-against-first ratio (goal ≤ 1.2×), each loop closer against the fused estimator over
//! the whole run and its last 1,000 frames (goal ≤ 1.2×), and the keyframe database and graph
//! sizes per lap (linear growth). Peak memory is measured outside, with
//! `/usr/bin/time -v twin run scenarios/long_corridor.ron`.
//!
//! One sample of the whole run (a few minutes): `cargo bench --bench long_run`.

use std::path::Path;
use std::time::Instant;

use nalgebra::Vector3;
use slam::vo::Frame;
use twin::runner::estimator::{Estimate, Estimator, VslamEstimator};
use twin::runner::run_with;

fn main() {
    divan::main();
}

/// Nanoseconds this thread has run on a CPU (the wall clock where the kernel does not say).
fn thread_ns(t0: Instant) -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| t0.elapsed().as_nanos() as u64)
}

/// The fused estimator and two loop closers on the same frames, each call timed on its own:
/// one deferring solves while the loops agree (`defer_chi2`, the scenario's or the χ²(3)
/// median) and the same solving the graph at every loop.
struct Trio {
    fused: VslamEstimator,
    every: VslamEstimator,
    loops: VslamEstimator,
    t0: Instant,
    /// Per frame: (fused ns, every-loop ns, scenario's loop closer ns).
    ns: Vec<(u64, u64, u64)>,
    /// Per frame: (keyframes in the loop closer's database, graph edges).
    sizes: Vec<(usize, usize)>,
}

impl Estimator for Trio {
    fn name(&self) -> &str {
        "fused + loops"
    }
    fn wants_image(&self, w: &[slam::vo::WheelReading]) -> bool {
        self.fused.wants_image(w) || self.every.wants_image(w) || self.loops.wants_image(w)
    }
    fn process(&mut self, frame: &Frame<'_>) -> Estimate {
        let a = thread_ns(self.t0);
        self.fused.process(frame);
        let b = thread_ns(self.t0);
        self.every.process(frame);
        let c = thread_ns(self.t0);
        let e = self.loops.process(frame);
        let d = thread_ns(self.t0);
        self.ns.push((b - a, c - b, d - c));
        let lc = self.loops.vslam().loop_closer();
        self.sizes
            .push(lc.map_or((0, 0), |l| (l.nodes().len(), l.edges().len())));
        e
    }
    fn end_of_sequence(&mut self, last: Option<&slam::GrayImage>) {
        self.every.end_of_sequence(last);
        self.loops.end_of_sequence(last);
    }
    fn final_trajectory(&mut self) -> Option<Vec<Vector3<f64>>> {
        self.loops.final_trajectory()
    }
}

#[divan::bench(sample_count = 1, sample_size = 1)]
fn long_corridor_flat_cost(bencher: divan::Bencher) {
    trio_bench(bencher, "long_corridor");
}

/// #15 item 4 on `corridor_loop` (2,205 frames, 26 loops): the loop closers against the fused
/// estimator per frame (goal ≤ 1.2×). The scenario solves at every loop; the third column
/// defers solves at the χ²(3) median as `long_corridor` does.
#[divan::bench(sample_count = 1, sample_size = 1)]
fn corridor_loop_per_frame(bencher: divan::Bencher) {
    trio_bench(bencher, "corridor_loop");
}

fn trio_bench(bencher: divan::Bencher, name: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.ron"));
    let s = sim::spec::scenario::Scenario::from_path(&path).expect("scenario");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    bencher.bench_local(|| {
        pool.install(|| {
            let cal = twin::bridge::true_calibration(&s);
            let mut with_loops = twin::bridge::slam_config(&s).expect("config");
            with_loops.loop_closure.enabled = true;
            if with_loops.loop_closure.defer_chi2.is_none() {
                with_loops.loop_closure.defer_chi2 = Some(2.37);
            }
            let mut fused_cfg = with_loops.clone();
            fused_cfg.loop_closure.enabled = false;
            let mut every_cfg = with_loops.clone();
            every_cfg.loop_closure.defer_chi2 = None;
            let vocabulary = twin::vocab::default_vocabulary().expect("vocabulary");
            let mut trio = Trio {
                fused: VslamEstimator::new(fused_cfg, cal, None).expect("fused"),
                every: VslamEstimator::new(every_cfg, cal, Some(vocabulary.clone()))
                    .expect("loops"),
                loops: VslamEstimator::new(with_loops, cal, Some(vocabulary)).expect("loops"),
                t0: Instant::now(),
                ns: Vec::new(),
                sizes: Vec::new(),
            };
            let rec = run_with(s.clone(), &mut trio, false).expect("run");
            eprintln!("{name}:");
            report(&trio, rec.t_s.len(), &rec);
        })
    });
}

/// The fused estimator's time of a frame.
fn fu(x: &(u64, u64, u64)) -> u64 {
    x.0
}

/// The loop closer's time of a frame, solving at every loop.
fn ev(x: &(u64, u64, u64)) -> u64 {
    x.1
}

/// The deferring loop closer's time of a frame.
fn lo(x: &(u64, u64, u64)) -> u64 {
    x.2
}

fn report(p: &Trio, frames: usize, rec: &twin::runner::RunRecord) {
    let ms = |r: std::ops::Range<usize>, f: fn(&(u64, u64, u64)) -> u64| {
        let n = r.len().max(1) as f64;
        p.ns[r].iter().map(f).sum::<u64>() as f64 / n / 1e6
    };
    eprintln!(
        "frames {frames}; per 1,000 frames, ms/frame: fused, loop-closing solving every loop, \
         the loop closer deferring solves; keyframes, graph edges"
    );
    for w in (0..frames).step_by(1000) {
        let r = w..(w + 1000).min(frames);
        let (k, e) = p.sizes[r.end - 1];
        let (a, b) = (r.start, r.end);
        eprintln!(
            "  {a:>5}–{b:<5} {:7.3} {:7.3} {:7.3} {:6} {:7}",
            ms(r.clone(), fu),
            ms(r.clone(), ev),
            ms(r, lo),
            k,
            e
        );
    }
    let (first, last) = (0..1000.min(frames), frames.saturating_sub(1000)..frames);
    for (name, f) in [
        ("fused", fu as fn(&(u64, u64, u64)) -> u64),
        ("every loop", ev),
        ("deferred", lo),
    ] {
        eprintln!("{name}: whole run {:.3} ms/frame", ms(0..frames, f));
    }
    for (name, f) in [
        ("every loop", ev as fn(&(u64, u64, u64)) -> u64),
        ("deferred", lo),
    ] {
        eprintln!(
            "{name}: last/first 1,000 frames {:.2}× (fused {:.2}×; goal ≤ 1.2×); \
             against fused: whole run {:.2}×, last 1,000 frames {:.2}× (goal ≤ 1.2×)",
            ms(last.clone(), f) / ms(first.clone(), f),
            ms(last.clone(), fu) / ms(first.clone(), fu),
            ms(0..frames, f) / ms(0..frames, fu),
            ms(last.clone(), f) / ms(last.clone(), fu)
        );
    }
    let solves = |e: &VslamEstimator| e.vslam().loop_closer().map_or(0, |l| l.solves());
    let r = twin::runner::report::report(rec, 10);
    eprintln!(
        "loops closed {} (every loop: {}), graph solves {} (every loop: {}), loop-closed ATE \
         {:.2} cm, keyframes {}, sim {:.2} ms/frame",
        p.loops.loops().len(),
        p.every.loops().len(),
        solves(&p.loops),
        solves(&p.every),
        100.0 * r.ate_rmse_m,
        p.sizes.last().map_or(0, |s| s.0),
        rec.sim_seconds * 1e3 / frames.max(1) as f64
    );
}
