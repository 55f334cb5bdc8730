//! `wlr-studio bench`: the simulation's steps per second with the controller running and no
//! logging or rendering (the free-running robot of `paper_velocity`), a whole run's (the
//! record and the metrics too), and the controller's time per tick, as medians of several
//! runs. A timed run that falls or faults is an error, not a rate.

use crate::control::Controller;
use crate::model::RobotModel;
use crate::scenario::Scenario;
use crate::sensors::Sensors;
use crate::session::Session;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The scenario the benchmark runs, compiled in so it needs no working directory.
pub const BENCH_SCENARIO: &str = include_str!("../assets/scenarios/paper_velocity.toml");

#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchResult {
    /// Steps per second with the ideal sensors and motors (the paper's setting): median, min,
    /// max over the runs.
    pub steps_per_s: f64,
    pub steps_per_s_min: f64,
    pub steps_per_s_max: f64,
    /// Steps per second with both realistic profiles (`hardware`), the runs alternated with
    /// the ideal ones, and its ratio to the ideal median.
    pub steps_per_s_realistic: f64,
    pub realistic_ratio: f64,
    /// The controller alone per tick (ns, median), on the ideal run's sensor readings and on
    /// the realistic run's (noisy, quantised, delayed: the estimator's filters and gates at
    /// work).
    pub controller_tick_ns: f64,
    pub controller_tick_ns_noisy: f64,
    /// The sensor and motor models alone per tick (ns, median): `Hardware::measure` and
    /// `Hardware::actuate` on the realistic run's readings.
    pub hardware_tick_ns: f64,
    /// Steps per second of a whole run as `run` and `sweep` make it (`Session::step`, the
    /// engine's truth and the tick record, the metrics), ideal profiles: median. The MuJoCo
    /// comparison uses `steps_per_s` (the physics and the controller, as MuJoCo's bench
    /// times the physics and its controller).
    pub steps_per_s_whole_run: f64,
    pub runs: usize,
    /// The steps each timed run ran: the whole scenario (a run that ends early is an error).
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

/// `paper_velocity` as the benchmark runs it, with `sets` (`bench --set`) on top: an error
/// names a bad key or value.
pub fn scenario(sets: &[String]) -> Result<Scenario, crate::scenario::ScenarioError> {
    bench_scenario(&[], sets)
}

fn bench_scenario(
    extra: &[&str],
    sets: &[String],
) -> Result<Scenario, crate::scenario::ScenarioError> {
    let mut all: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    all.extend(sets.iter().cloned());
    Scenario::from_str(
        BENCH_SCENARIO,
        std::path::Path::new("assets/scenarios/paper_velocity.toml"),
        &all,
    )
}

/// One timed run of `scenario` through [`Session::step_fast`] (the physics and the controller,
/// no record), checked for a fall after every tick as `run` does: its steps per second, or
/// the fault that ended it early. A run that falls is not a benchmark of the upright robot,
/// so its rate is not reported.
fn timed_fast_run(scenario: &Scenario, what: &str) -> Result<(f64, u64), String> {
    let mut session = Session::new(scenario.clone());
    let start = Instant::now();
    let mut done = 0u64;
    for _ in 0..scenario.steps() {
        let r = session.step_fast().and_then(|()| session.sim.fall_check());
        if let Err(f) = r {
            return Err(format!(
                "a timed {what} run ended early, after {done} steps: {f}"
            ));
        }
        done += 1;
    }
    Ok((done as f64 / start.elapsed().as_secs_f64(), done))
}

/// One timed whole run of `scenario` as `wlr-studio run` and `sweep` make it (`Session::step`
/// with the engine's truth read, the tick record, the metrics): its steps per second, or the
/// fault that ended it early.
fn timed_whole_run(scenario: &Scenario) -> Result<(f64, u64), String> {
    let m = crate::headless::simulate_metrics(scenario.clone(), &AtomicBool::new(false));
    if m.fell {
        return Err(format!(
            "a timed whole run ended early, after {} steps: {}",
            m.steps,
            m.fault.as_deref().unwrap_or("a fault")
        ));
    }
    Ok((m.steps as f64 / m.wall_s, m.steps))
}

/// A run of `scenario` for `steps` ticks (or until it faults): what the sensors read exactly,
/// what the hardware models made of it, and the torques the controller commanded.
fn log_readings(scenario: &Scenario, steps: u64) -> (Vec<Sensors>, Vec<Sensors>, Vec<[f64; 6]>) {
    let mut s = Session::new(scenario.clone());
    let mut exact: Vec<Sensors> = Vec::with_capacity(steps as usize);
    let mut measured: Vec<Sensors> = Vec::with_capacity(steps as usize);
    let mut torques = Vec::with_capacity(steps as usize);
    for _ in 0..steps {
        let e = s.sim.sensors();
        let m = s.hardware.measure(&e);
        let t = s.controller.tick(s.sim.time_s(), s.sim.params().dt_s, &m);
        exact.push(e);
        measured.push(m);
        torques.push(t.torques_nm);
        let rates = std::array::from_fn(|k| e.encoders[k].rate_radps);
        let applied = s.hardware.actuate(t.torques_nm, rates);
        s.sim.set_torques(applied);
        if s.sim.step().is_err() {
            break;
        }
    }
    (exact, measured, torques)
}

/// The controller alone on logged `readings`: nanoseconds per tick. What it commands goes
/// into `sink`, so the work is not optimised away.
fn time_controller(
    model: RobotModel,
    scenario: &Scenario,
    readings: &[Sensors],
    sink: &mut f64,
) -> f64 {
    let dt = scenario.settings.sim.dt_s;
    let mut controller = Controller::new(model, scenario.settings.controller.clone());
    let start = Instant::now();
    for (k, s) in readings.iter().enumerate() {
        let t = controller.tick(k as f64 * dt, dt, s);
        *sink +=
            t.torques_nm[crate::sensors::joint_index(crate::sensors::LEFT, crate::sensors::KNEE)];
    }
    start.elapsed().as_nanos() as f64 / readings.len().max(1) as f64
}

/// The sensor and motor models of `scenario` alone on logged exact readings and torques:
/// nanoseconds per tick.
fn time_hardware(
    scenario: &Scenario,
    exact: &[Sensors],
    torques: &[[f64; 6]],
    sink: &mut f64,
) -> f64 {
    let s = &scenario.settings;
    let mut hw =
        crate::hardware::Hardware::new(&scenario.description, s.sensors, s.motors, s.sim.dt_s);
    let start = Instant::now();
    for (e, t) in exact.iter().zip(torques) {
        let m = hw.measure(e);
        let rates = std::array::from_fn(|k| e.encoders[k].rate_radps);
        let applied = hw.actuate(*t, rates);
        *sink += m.imu.gyro_radps.y + applied[0];
    }
    start.elapsed().as_nanos() as f64 / exact.len().max(1) as f64
}

/// Runs the benchmark `runs` times, with `sets` on the scenario. An error if a timed run
/// falls or faults (the fault named): its steps per second would not be the upright robot's.
pub fn run(runs: usize, sets: &[String]) -> Result<BenchResult, String> {
    let ideal = bench_scenario(&[], sets).map_err(|e| e.to_string())?;
    let realistic = bench_scenario(
        &[
            "sensors.profile=\"realistic\"",
            "motors.profile=\"realistic\"",
        ],
        sets,
    )
    .map_err(|e| e.to_string())?;
    let steps = ideal.steps();
    let runs = runs.max(1);
    // alternated, so a change of the machine's load falls on all three alike
    let (mut rates, mut rates_realistic, mut rates_whole) = (
        Vec::with_capacity(runs),
        Vec::with_capacity(runs),
        Vec::with_capacity(runs),
    );
    let mut steps_run = 0;
    for _ in 0..runs {
        let (rate, n) = timed_fast_run(&ideal, "ideal")?;
        rates.push(rate);
        steps_run = n;
        rates_realistic.push(timed_fast_run(&realistic, "realistic")?.0);
        rates_whole.push(timed_whole_run(&ideal)?.0);
    }
    // the readings each controller sees: exact, and through the realistic sensor models
    let (ideal_log, _, _) = log_readings(&ideal, steps);
    let (exact_log, noisy_log, torque_log) = log_readings(&realistic, steps);
    let model = RobotModel::from_description(&ideal.description);
    let mut sink = 0.0;
    let (mut tick_ns, mut tick_ns_noisy) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
    for _ in 0..runs {
        tick_ns.push(time_controller(model, &ideal, &ideal_log, &mut sink));
        tick_ns_noisy.push(time_controller(model, &realistic, &noisy_log, &mut sink));
    }
    let mut hardware_ns: Vec<f64> = (0..runs)
        .map(|_| time_hardware(&realistic, &exact_log, &torque_log, &mut sink))
        .collect();
    std::hint::black_box(sink);
    let (min, max) = rates
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    let steps_per_s = median(&mut rates);
    let steps_per_s_realistic = median(&mut rates_realistic);
    Ok(BenchResult {
        steps_per_s,
        steps_per_s_min: min,
        steps_per_s_max: max,
        steps_per_s_realistic,
        realistic_ratio: steps_per_s_realistic / steps_per_s,
        controller_tick_ns: median(&mut tick_ns),
        controller_tick_ns_noisy: median(&mut tick_ns_noisy),
        hardware_tick_ns: median(&mut hardware_ns),
        steps_per_s_whole_run: median(&mut rates_whole),
        runs,
        steps_per_run: steps_run,
    })
}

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
    /// The ratio of the two medians, and the median of each pair's own ratio (which a machine
    /// that changes speed between pairs moves less).
    pub ratio: f64,
    pub ratio_pairs: f64,
    /// The machine's own scaling in the same pairs ([`control_kernel`] on one thread and on
    /// `threads` at once): the ratio of its medians and the median of its pairs' ratios.
    pub control_ratio: f64,
    pub control_ratio_pairs: f64,
    /// `ratio_pairs / control_ratio_pairs`: how much of what the machine gave the sweep used.
    pub efficiency: f64,
    /// Each pair in order: runs/s on one thread and on `threads`, then the control's kernels/s
    /// on one thread and on `threads`.
    pub each_pair: Vec<[f64; 4]>,
}

/// The control of [`sweep_throughput`]: a compute kernel that keeps the floating-point units
/// busy, as the simulation's SIMD solver does (64 f32 multiply-adds an iteration, vectorised,
/// through L1 and no further), so that `threads` copies of it at once take as long as one
/// only where the machine gives each a whole core. Its ratio bounds what any such program's
/// could be in the same minutes: where the host runs two of these machines' vCPUs on one
/// physical core's two hardware threads (this project's 2-core KVM machines, on some hours),
/// they share those units and it falls toward 1, and the sweep's with it. A kernel of
/// dependent scalar chains, which leaves most of the units idle, scaled 2x in those minutes.
pub fn control_kernel(iters: u64) -> f64 {
    let mut x = [0.0f32; 64];
    for (i, v) in x.iter_mut().enumerate() {
        *v = 1.0 + i as f32 * 0.01;
    }
    for _ in 0..std::hint::black_box(iters) {
        for v in x.iter_mut() {
            *v = *v * 0.999_999 + 1e-6;
        }
        // through memory each iteration, as the solver's constraints are
        std::hint::black_box(&mut x);
    }
    std::hint::black_box(x.iter().map(|&v| f64::from(v)).sum())
}

/// Kernels per second: `n_threads` copies of `control_kernel(iters)` at once.
fn time_control(n_threads: usize, iters: u64) -> f64 {
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..n_threads {
            s.spawn(|| control_kernel(iters));
        }
    });
    n_threads as f64 / start.elapsed().as_secs_f64()
}

/// Runs `repeats` alternated pairs of batches (one thread, then `threads`) of `batch` runs of
/// the full `paper_velocity` each, with no trace, as `wlr-studio sweep` runs them, each batch
/// followed by the [`control_kernel`] on as many threads.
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
    // warm-up: threads started, caches filled; its length sizes the control's kernel, so
    // that the four parts of a pair take about as long each
    let batch_n_threads_s = batch as f64 / time_batch(threads)?;
    let probe = 2_000_000u64;
    let t = Instant::now();
    control_kernel(probe);
    let per_iter_s = t.elapsed().as_secs_f64().max(1e-9) / probe as f64;
    let iters = (batch_n_threads_s / per_iter_s).clamp(1e5, 1e10) as u64;
    // each pair: runs/s on 1 and on `threads`, then the control's kernels/s on 1 and on `threads`
    let mut each_pair = Vec::new();
    for _ in 0..repeats.max(1) {
        let (r1, c1) = (time_batch(1)?, time_control(1, iters));
        let (rn, cn) = (time_batch(threads)?, time_control(threads, iters));
        each_pair.push([r1, rn, c1, cn]);
    }
    let median_of =
        |f: fn(&[f64; 4]) -> f64| median(&mut each_pair.iter().map(f).collect::<Vec<_>>());
    let (r1, rn) = (median_of(|p| p[0]), median_of(|p| p[1]));
    let ratio_pairs = median_of(|p| p[1] / p[0]);
    let control_ratio_pairs = median_of(|p| p[3] / p[2]);
    Ok(ThroughputResult {
        threads,
        batch,
        repeats: repeats.max(1),
        runs_per_s_1_thread: r1,
        runs_per_s_n_threads: rn,
        steps_per_s_n_threads: rn * steps,
        ratio: rn / r1,
        ratio_pairs,
        control_ratio: median_of(|p| p[3]) / median_of(|p| p[2]),
        control_ratio_pairs,
        efficiency: ratio_pairs / control_ratio_pairs,
        each_pair,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_control_kernel_is_not_folded_away() {
        // its result depends on the iteration count, so the loop is run, not computed once
        let (a, b) = (control_kernel(1_000), control_kernel(2_000));
        assert!(a.is_finite() && b.is_finite());
        assert_ne!(a, b);
    }

    #[test]
    fn the_sweep_throughput_reports_its_ratios_and_the_control_beside_them() {
        // one pair of 2-run batches on 2 threads (a few full paper_velocity runs, ~1 s)
        let r = sweep_throughput(2, 2, 1).unwrap();
        let positive = |x: f64| x.is_finite() && x > 0.0;
        for x in [
            r.runs_per_s_1_thread,
            r.runs_per_s_n_threads,
            r.control_ratio,
            r.control_ratio_pairs,
        ] {
            assert!(positive(x), "{r:?}");
        }
        assert!((r.ratio - r.runs_per_s_n_threads / r.runs_per_s_1_thread).abs() < 1e-12);
        // with one pair, the pairs' median is that pair's ratio: the same as the medians'
        assert!((r.ratio_pairs - r.ratio).abs() < 1e-12, "{r:?}");
        assert!(
            (r.control_ratio_pairs - r.control_ratio).abs() < 1e-12,
            "{r:?}"
        );
        assert!((r.efficiency - r.ratio_pairs / r.control_ratio_pairs).abs() < 1e-12);
        assert_eq!(r.each_pair.len(), 1);
        let [r1, rn, c1, cn] = r.each_pair[0];
        assert_eq!((r1, rn), (r.runs_per_s_1_thread, r.runs_per_s_n_threads));
        assert!((cn / c1 - r.control_ratio).abs() < 1e-12);
        // every run of every batch was counted: steps/s is runs/s times paper_velocity's steps
        let steps = Scenario::from_str(
            BENCH_SCENARIO,
            std::path::Path::new("assets/scenarios/paper_velocity.toml"),
            &[],
        )
        .unwrap()
        .steps() as f64;
        assert!((r.steps_per_s_n_threads - r.runs_per_s_n_threads * steps).abs() < 1e-6);
    }
}
