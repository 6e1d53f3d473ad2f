//! Flat cost over long runs (#15 item 5): `scenarios/long_corridor.ron`, ten laps of the
//! corridor, about 20,000 frames and 33 min of robot time. One simulation feeds two estimators
//! on one thread: the project's fused estimator and the same with loop closure (the scenario's
//! `slam` section). Each frame's on-CPU time of each estimator is read from the thread's
//! scheduler clock, and the bench prints the mean per frame over every 1,000 frames, the
//! last-against-first ratio (goal ≤ 1.2×), the loop closer against the fused estimator over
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

/// The fused estimator and the loop closer on the same frames, each call timed on its own.
struct Pair {
    fused: VslamEstimator,
    loops: VslamEstimator,
    t0: Instant,
    /// Per frame: (fused ns, loop-closing ns).
    ns: Vec<(u64, u64)>,
    /// Per frame: (keyframes in the loop closer's database, graph edges).
    sizes: Vec<(usize, usize)>,
}

impl Estimator for Pair {
    fn name(&self) -> &str {
        "fused + loops"
    }
    fn wants_image(&self, w: &[slam::vo::WheelReading]) -> bool {
        self.fused.wants_image(w) || self.loops.wants_image(w)
    }
    fn process(&mut self, frame: &Frame<'_>) -> Estimate {
        let a = thread_ns(self.t0);
        self.fused.process(frame);
        let b = thread_ns(self.t0);
        let e = self.loops.process(frame);
        let c = thread_ns(self.t0);
        self.ns.push((b - a, c - b));
        let lc = self.loops.vslam().loop_closer();
        self.sizes
            .push(lc.map_or((0, 0), |l| (l.nodes().len(), l.edges().len())));
        e
    }
    fn end_of_sequence(&mut self, last: Option<&slam::GrayImage>) {
        self.loops.end_of_sequence(last);
    }
    fn final_trajectory(&mut self) -> Option<Vec<Vector3<f64>>> {
        self.loops.final_trajectory()
    }
}

#[divan::bench(sample_count = 1, sample_size = 1)]
fn long_corridor_flat_cost(bencher: divan::Bencher) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/long_corridor.ron");
    let s = sim::spec::scenario::Scenario::from_path(&path).expect("long_corridor");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    bencher.bench_local(|| {
        pool.install(|| {
            let cal = twin::bridge::true_calibration(&s);
            let with_loops = twin::bridge::slam_config(&s).expect("config");
            let mut fused_cfg = with_loops.clone();
            fused_cfg.loop_closure.enabled = false;
            let vocabulary = twin::vocab::default_vocabulary().expect("vocabulary");
            let mut pair = Pair {
                fused: VslamEstimator::new(fused_cfg, cal, None).expect("fused"),
                loops: VslamEstimator::new(with_loops, cal, Some(vocabulary)).expect("loops"),
                t0: Instant::now(),
                ns: Vec::new(),
                sizes: Vec::new(),
            };
            let rec = run_with(s.clone(), &mut pair, false).expect("run");
            report(&pair, rec.t_s.len(), &rec);
        })
    });
}

/// The fused estimator's time of a frame.
fn fu(x: &(u64, u64)) -> u64 {
    x.0
}

/// The loop-closing estimator's time of a frame.
fn lo(x: &(u64, u64)) -> u64 {
    x.1
}

fn report(p: &Pair, frames: usize, rec: &twin::runner::RunRecord) {
    let ms = |r: std::ops::Range<usize>, f: fn(&(u64, u64)) -> u64| {
        let n = r.len().max(1) as f64;
        p.ns[r].iter().map(f).sum::<u64>() as f64 / n / 1e6
    };
    eprintln!("frames {frames}; per 1,000 frames: fused ms/frame, loop-closing ms/frame, keyframes, graph edges");
    for w in (0..frames).step_by(1000) {
        let r = w..(w + 1000).min(frames);
        let (k, e) = p.sizes[r.end - 1];
        let (a, b) = (r.start, r.end);
        eprintln!(
            "  {a:>5}–{b:<5} {:7.3} {:7.3} {:6} {:7}",
            ms(r.clone(), fu),
            ms(r, lo),
            k,
            e
        );
    }
    let (first, last) = (0..1000.min(frames), frames.saturating_sub(1000)..frames);
    eprintln!(
        "last/first 1,000 frames: fused {:.2}×, loop-closing {:.2}× (goal ≤ 1.2×)",
        ms(last.clone(), fu) / ms(first.clone(), fu),
        ms(last.clone(), lo) / ms(first, lo)
    );
    eprintln!(
        "loop-closing / fused: whole run {:.2}×, last 1,000 frames {:.2}× (goal ≤ 1.2×)",
        ms(0..frames, lo) / ms(0..frames, fu),
        ms(last.clone(), lo) / ms(last, fu)
    );
    let r = twin::runner::report::report(rec, 10);
    eprintln!(
        "loops closed {}, loop-closed ATE {:.2} cm, keyframes {}, sim {:.2} ms/frame",
        p.loops.loops().len(),
        100.0 * r.ate_rmse_m,
        p.sizes.last().map_or(0, |s| s.0),
        rec.sim_seconds * 1e3 / frames.max(1) as f64
    );
}
