//! `wlr-studio bench`: the simulation's steps per second with the controller running and no
//! logging or rendering (the free-running robot of `paper_velocity`), and the controller's
//! time per tick, as medians of several runs.

use crate::control::Controller;
use crate::model::RobotModel;
use crate::scenario::Scenario;
use crate::sensors::Sensors;
use crate::session::Session;
use std::time::Instant;

/// The scenario the benchmark runs, compiled in so it needs no working directory.
pub const BENCH_SCENARIO: &str = include_str!("../assets/scenarios/paper_velocity.toml");

#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchResult {
    /// Median over runs of physics + controller steps per second.
    pub steps_per_s: f64,
    pub steps_per_s_min: f64,
    pub steps_per_s_max: f64,
    /// Median over runs of the controller's time per tick (ns).
    pub controller_tick_ns: f64,
    pub runs: usize,
    pub steps_per_run: u64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Median time to render and read back one frame of the robot (ms), `runs` frames after a
/// warm-up, at `width` x `height`, with the adapter used.
pub fn render(
    width: u32,
    height: u32,
    runs: usize,
) -> Result<(f64, crate::render::AdapterSummary), crate::render::RenderError> {
    let scenario = Scenario::from_str(
        BENCH_SCENARIO,
        std::path::Path::new("assets/scenarios/paper_velocity.toml"),
        &[],
    )
    .expect("the shipped paper_velocity scenario is valid (tested)");
    // the robot at 1.5 s of the run, accelerating
    let mut session = Session::new(scenario);
    let scene = loop {
        match session.step() {
            Ok(rec) if rec.t_s >= 1.499 => break session.scene(&rec),
            Ok(_) => {}
            Err(e) => {
                return Err(crate::render::RenderError::Readback(format!(
                    "the benchmark's run faulted before 1.5 s: {e}"
                )))
            }
        }
    };
    let mut r = crate::render::Headless::new(width, height)?;
    r.render(&scene)?; // pipelines and driver caches warm
    let mut ms = Vec::with_capacity(runs);
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let px = r.render(&scene)?;
        std::hint::black_box(px);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok((median(&mut ms), r.adapter.clone()))
}

/// Runs the benchmark `runs` times.
pub fn run(runs: usize) -> BenchResult {
    let scenario = Scenario::from_str(
        BENCH_SCENARIO,
        std::path::Path::new("assets/scenarios/paper_velocity.toml"),
        &[],
    )
    .expect("the shipped paper_velocity scenario is valid (tested)");
    let steps = scenario.steps();
    let runs = runs.max(1);
    let mut rates = Vec::with_capacity(runs);
    let mut sensors_log: Vec<Sensors> = Vec::new();
    for run in 0..runs {
        let mut session = Session::new(scenario.clone());
        let start = Instant::now();
        let mut done = 0u64;
        for _ in 0..steps {
            if session.step_fast().is_err() {
                break;
            }
            done += 1;
        }
        // the steps actually done: a run that stopped early did fewer than planned
        rates.push(done as f64 / start.elapsed().as_secs_f64());
        if run == 0 {
            // sensor readings for the controller-only timing, taken outside the timed loop
            let mut s = Session::new(scenario.clone());
            for _ in 0..steps {
                sensors_log.push(s.sim.sensors());
                if s.step_fast().is_err() {
                    break;
                }
            }
        }
    }
    let model = RobotModel::from_description(&scenario.description);
    let dt = scenario.settings.sim.dt_s;
    let mut tick_ns = Vec::with_capacity(runs);
    let mut sink = 0.0;
    for _ in 0..runs {
        let mut controller = Controller::new(model, scenario.settings.controller.clone());
        let start = Instant::now();
        for (k, s) in sensors_log.iter().enumerate() {
            let t = controller.tick(k as f64 * dt, dt, s);
            sink += t.torques_nm
                [crate::sensors::joint_index(crate::sensors::LEFT, crate::sensors::KNEE)];
        }
        tick_ns.push(start.elapsed().as_nanos() as f64 / sensors_log.len().max(1) as f64);
    }
    std::hint::black_box(sink);
    let (min, max) = rates
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    BenchResult {
        steps_per_s: median(&mut rates),
        steps_per_s_min: min,
        steps_per_s_max: max,
        controller_tick_ns: median(&mut tick_ns),
        runs,
        steps_per_run: steps,
    }
}

/// The sweep's throughput: batches of runs through the workbench's pool on one thread and on
/// `threads`, alternated so both see the same machine, as medians.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ThroughputResult {
    pub threads: usize,
    /// Runs of `paper_velocity` per batch.
    pub batch: usize,
    pub repeats: usize,
    pub runs_per_s_1_thread: f64,
    pub runs_per_s_n_threads: f64,
    /// Simulation steps per second, all threads together, on `threads`.
    pub steps_per_s_n_threads: f64,
    pub ratio: f64,
}

/// Runs `repeats` alternated pairs of batches (one thread, then `threads`) of `batch` runs of
/// the full `paper_velocity` each, with no trace, as `wlr-studio sweep` runs them.
pub fn sweep_throughput(
    threads: usize,
    batch: usize,
    repeats: usize,
) -> Result<ThroughputResult, String> {
    let scenario = Scenario::from_str(
        BENCH_SCENARIO,
        std::path::Path::new("assets/scenarios/paper_velocity.toml"),
        &[],
    )
    .expect("the shipped paper_velocity scenario is valid (tested)");
    let steps = scenario.steps() as f64;
    let stop = std::sync::atomic::AtomicBool::new(false);
    let time_batch = |n_threads: usize| -> Result<f64, String> {
        let jobs = (0..batch).map(|i| (i, scenario.clone())).collect();
        let start = Instant::now();
        let mut done = 0usize;
        crate::workbench::run_pool(jobs, n_threads, &stop, |_, _| done += 1)?;
        Ok(done as f64 / start.elapsed().as_secs_f64())
    };
    time_batch(threads)?; // warm-up: threads started, caches filled
    let (mut one, mut many) = (Vec::new(), Vec::new());
    for _ in 0..repeats.max(1) {
        one.push(time_batch(1)?);
        many.push(time_batch(threads)?);
    }
    let (r1, rn) = (median(&mut one), median(&mut many));
    Ok(ThroughputResult {
        threads,
        batch,
        repeats: repeats.max(1),
        runs_per_s_1_thread: r1,
        runs_per_s_n_threads: rn,
        steps_per_s_n_threads: rn * steps,
        ratio: rn / r1,
    })
}
