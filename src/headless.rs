//! Headless runs: a scenario as fast as it goes, its trace to `trace.csv`, its metrics to
//! `metrics.json`, a summary beside the paper's numbers on stdout.

use crate::control::trajectory::Phase;
use crate::scenario::Scenario;
use crate::sensors::{joint_index, LEFT, RIGHT, WHEEL};
use crate::session::{Session, TickRecord};
use crate::signals::{Sig, SIGNALS};
use crate::sim::SimFault;
use glam::DVec2;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a run measured. Errors are the engine's true state minus the reference.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Metrics {
    pub scenario: String,
    pub fell: bool,
    pub fall_time_s: Option<f64>,
    pub fault: Option<String>,
    /// Stopped early by Ctrl-C.
    pub interrupted: bool,
    pub duration_s: f64,
    pub speed_error_max_abs_mps: f64,
    /// Of the peak reference speed.
    pub speed_error_max_pct: f64,
    pub speed_error_at_1_5_s_mps: Option<f64>,
    pub speed_error_at_4_5_s_mps: Option<f64>,
    pub height_error_min_m: f64,
    pub height_error_max_m: f64,
    pub pitch_error_min_rad: f64,
    pub pitch_error_max_rad: f64,
    /// Largest |engine's yaw - heading reference| (rad).
    pub heading_error_max_rad: f64,
    /// Largest lateral drift (m): the torso CoM's distance, across the reference heading, from
    /// the reference path, which starts at the torso's start and advances at the true forward
    /// speed (the torso's velocity along its true heading) along the reference heading.
    pub lateral_drift_max_m: f64,
    /// Engine-measured |F|/N, either wheel, while in contact.
    pub friction_ratio_max: f64,
    /// The estimator's (Eq. 11) demanded |F|/N.
    pub friction_ratio_est_max: f64,
    /// Largest |wheel centre speed - omega r| while in contact (m/s).
    pub slip_speed_max_mps: f64,
    /// The longest stretch of ticks in which a load-bearing wheel slips faster than
    /// [`SLIP_STRETCH_MPS`] (s): how long a slip took to recover (the friction envelope's
    /// check, README).
    pub slip_longest_s: f64,
    /// The longest time from a replanning until the demanded |F|/N of both wheels is back
    /// under the predictor's mu - eps (s); 0 with no replanning, none if one never came back.
    pub back_in_cone_max_s: Option<f64>,
    /// RMS of Eq. 11's estimated (unfiltered) minus engine-measured normal force, both
    /// wheels, in contact (N).
    pub contact_force_est_error_rms_n: f64,
    pub replan_times_s: Vec<f64>,
    pub decel_start_times_s: Vec<f64>,
    /// When the reference's plan ended at its last target (s).
    pub reference_done_s: Option<f64>,
    /// First time the true speed is within 2 % (at least 0.02 m/s) of the final target and
    /// stays there to the end (s).
    pub target_reached_s: Option<f64>,
    pub knee_torque_mean_first_0_2_s_nm: f64,
    /// Chattering: the total variation of the six commanded joint torques per simulated
    /// second, summed over the joints (N m/s): sum over joints and ticks of |tau_k - tau_k-1|,
    /// over the run's simulated time. A smooth torque profile gives a few N m/s per joint; a
    /// torque that switches sign every tick gives thousands.
    pub chatter_torque_tv_nm_per_s: f64,
    /// Chattering: the mean square of the wheel torques above [`CHATTER_CUTOFF_HZ`]
    /// ((N m)^2, the two wheels averaged): each commanded wheel torque through a second-order
    /// Butterworth high-pass filter, squared and averaged over the run.
    pub chatter_wheel_hf_power: f64,
    /// The fraction of ticks in which a commanded torque met its motor's limit
    /// (`gains.torque_limits`).
    pub torque_limited_frac: f64,
    /// The fraction of ticks in which the sliding variable is outside the boundary layer,
    /// |s| > Delta (Eq. 18: where sat(s) switches as sign(s) rather than s / Delta).
    pub s_outside_boundary_frac: f64,
    /// Peak mechanical power per joint over the run (W), hip, knee, wheel of the left leg.
    pub peak_power_w: PeakPower,
    pub steps: u64,
    pub wall_s: f64,
    pub steps_per_s: f64,
    /// The renderer's adapter, when screenshots were taken.
    pub adapter: Option<serde_json::Value>,
}

#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct PeakPower {
    pub hip_w: f64,
    pub knee_w: f64,
    pub wheel_w: f64,
}

/// Accumulates the metrics tick by tick, reading the signal catalogue.
#[derive(Debug, Clone)]
pub struct MetricsBuilder {
    m: Metrics,
    peak_ref_speed: f64,
    n_err_sq: f64,
    n_err_count: u64,
    final_target: f64,
    knee_sum: f64,
    knee_count: u64,
    /// The reference path's point (world x, y, m) and the time it is at (s).
    path_m: Option<(DVec2, f64)>,
    chatter: Chatter,
    dt_s: f64,
    /// Ticks of the slip stretch going on.
    slip_ticks: u64,
    /// The predictor's mu - eps, and the earliest replanning not yet back inside it (s).
    cone_limit: f64,
    out_of_cone_since_s: Option<f64>,
}

/// A slip faster than this counts toward [`Metrics::slip_longest_s`] (m/s): the estimator's
/// slip gate, below which a wheel's odometry is still believed.
pub const SLIP_STRETCH_MPS: f64 = 0.05;

/// The high-pass cut-off of [`Metrics::chatter_wheel_hf_power`] (Hz): above the speed, height
/// and pitch loops' bandwidths (a few Hz) and below the 500 Hz Nyquist rate of the 1 kHz
/// control tick, so what passes is the switching of sat(s), not the manoeuvre.
pub const CHATTER_CUTOFF_HZ: f64 = 20.0;

/// The chattering sums, tick by tick.
#[derive(Debug, Clone, Default)]
struct Chatter {
    last_tau_nm: Option<[f64; 6]>,
    tv_nm: f64,
    wheel_hp: [HighPass; 2],
    hf_sq_sum: f64,
    s_outside: u64,
    torque_limited: u64,
}

/// A second-order Butterworth high-pass filter, by the bilinear transform with the cut-off
/// pre-warped (direct form I). It starts as if its first input had always been there, so a
/// constant input gives exactly 0 and the run's first torque is no step.
#[derive(Debug, Clone, Copy, Default)]
pub struct HighPass {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
    started: bool,
}

impl HighPass {
    pub fn new(cutoff_hz: f64, dt_s: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz * dt_s).tan();
        let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
        HighPass {
            b: [norm, -2.0 * norm, norm],
            a: [
                2.0 * (k * k - 1.0) * norm,
                (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
            ],
            ..Default::default()
        }
    }

    pub fn filter(&mut self, x: f64) -> f64 {
        if !self.started {
            self.x = [x, x];
            self.started = true;
        }
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

impl MetricsBuilder {
    pub fn new(scenario: &Scenario) -> Self {
        MetricsBuilder {
            m: Metrics {
                scenario: scenario.name.clone(),
                fell: false,
                fall_time_s: None,
                fault: None,
                interrupted: false,
                duration_s: scenario.settings.duration_s,
                speed_error_max_abs_mps: 0.0,
                speed_error_max_pct: 0.0,
                speed_error_at_1_5_s_mps: None,
                speed_error_at_4_5_s_mps: None,
                height_error_min_m: 0.0,
                height_error_max_m: 0.0,
                pitch_error_min_rad: 0.0,
                pitch_error_max_rad: 0.0,
                heading_error_max_rad: 0.0,
                lateral_drift_max_m: 0.0,
                friction_ratio_max: 0.0,
                friction_ratio_est_max: 0.0,
                slip_speed_max_mps: 0.0,
                slip_longest_s: 0.0,
                back_in_cone_max_s: Some(0.0),
                contact_force_est_error_rms_n: 0.0,
                replan_times_s: vec![],
                decel_start_times_s: vec![],
                reference_done_s: None,
                target_reached_s: None,
                knee_torque_mean_first_0_2_s_nm: 0.0,
                chatter_torque_tv_nm_per_s: 0.0,
                chatter_wheel_hf_power: 0.0,
                s_outside_boundary_frac: 0.0,
                torque_limited_frac: 0.0,
                peak_power_w: PeakPower::default(),
                steps: 0,
                wall_s: 0.0,
                steps_per_s: 0.0,
                adapter: None,
            },
            peak_ref_speed: 0.0,
            n_err_sq: 0.0,
            n_err_count: 0,
            final_target: scenario.final_target_mps(),
            knee_sum: 0.0,
            knee_count: 0,
            path_m: None,
            chatter: Chatter {
                wheel_hp: [HighPass::new(CHATTER_CUTOFF_HZ, scenario.settings.sim.dt_s); 2],
                ..Default::default()
            },
            dt_s: scenario.settings.sim.dt_s,
            slip_ticks: 0,
            cone_limit: scenario.settings.controller.slip.mu
                - scenario.settings.controller.slip.eps,
            out_of_cone_since_s: None,
        }
    }

    pub fn add(&mut self, r: &TickRecord) {
        let drift = self.lateral_drift(r);
        let m = &mut self.m;
        let c = &r.control;
        let ev = Sig::ESpeed.read(r);
        let ez = Sig::EHeight.read(r);
        let ep = Sig::EPitch.read(r);
        m.speed_error_max_abs_mps = m.speed_error_max_abs_mps.max(ev.abs());
        self.peak_ref_speed = self.peak_ref_speed.max(Sig::VRef.read(r).abs());
        if (r.t_s - 1.5).abs() < 1e-9 {
            m.speed_error_at_1_5_s_mps = Some(ev);
        }
        if (r.t_s - 4.5).abs() < 1e-9 {
            m.speed_error_at_4_5_s_mps = Some(ev);
        }
        if m.steps == 0 {
            // start from the first sample (0 would hide an error that never changes sign)
            (m.height_error_min_m, m.height_error_max_m) = (ez, ez);
            (m.pitch_error_min_rad, m.pitch_error_max_rad) = (ep, ep);
        }
        m.height_error_min_m = m.height_error_min_m.min(ez);
        m.height_error_max_m = m.height_error_max_m.max(ez);
        m.pitch_error_min_rad = m.pitch_error_min_rad.min(ep);
        m.pitch_error_max_rad = m.pitch_error_max_rad.max(ep);
        m.heading_error_max_rad = m.heading_error_max_rad.max(Sig::EHeading.read(r).abs());
        m.lateral_drift_max_m = m.lateral_drift_max_m.max(drift.abs());
        let slip_speed = [Sig::SlipSpeedL, Sig::SlipSpeedR];
        let mut slipping = false;
        for w in [LEFT, RIGHT] {
            let truth = r.truth.contacts[w].force();
            if let Some(ratio) = truth.friction_ratio() {
                m.friction_ratio_max = m.friction_ratio_max.max(ratio);
                let slip = slip_speed[w].read(r).abs();
                m.slip_speed_max_mps = m.slip_speed_max_mps.max(slip);
                slipping |= slip > SLIP_STRETCH_MPS;
                self.n_err_sq += (c.contact_raw[w].normal_n - truth.normal_n).powi(2);
                self.n_err_count += 1;
            }
            if let Some(ratio) = c.contact_est[w].friction_ratio() {
                m.friction_ratio_est_max = m.friction_ratio_est_max.max(ratio);
            }
        }
        self.slip_ticks = if slipping { self.slip_ticks + 1 } else { 0 };
        m.slip_longest_s = m.slip_longest_s.max(self.slip_ticks as f64 * self.dt_s);
        // back in the cone: both demanded ratios at most mu - eps (none, off the ground, is in)
        let in_cone = [Sig::RatioEstL, Sig::RatioEstR].iter().all(|s| {
            let ratio = s.read(r);
            ratio.is_nan() || ratio <= self.cone_limit
        });
        if let (Some(t0), true) = (self.out_of_cone_since_s, in_cone) {
            if let Some(back) = &mut m.back_in_cone_max_s {
                *back = back.max(r.t_s - t0);
            }
            self.out_of_cone_since_s = None;
        }
        if c.replanned {
            m.replan_times_s.push(r.t_s);
            self.out_of_cone_since_s.get_or_insert(r.t_s);
        }
        if c.decel_started {
            m.decel_start_times_s.push(r.t_s);
        }
        if m.reference_done_s.is_none() && c.phase == Phase::Done {
            m.reference_done_s = Some(r.t_s);
        }
        let tol = (0.02 * self.final_target.abs()).max(0.02);
        if (Sig::VTrue.read(r) - self.final_target).abs() > tol || c.phase != Phase::Done {
            m.target_reached_s = None;
        } else if m.target_reached_s.is_none() {
            m.target_reached_s = Some(r.t_s);
        }
        if r.t_s < 0.2 {
            self.knee_sum += 0.5 * (Sig::TauKneeL.read(r) + Sig::TauKneeR.read(r));
            self.knee_count += 1;
        }
        let tau = c.torques_nm;
        let ch = &mut self.chatter;
        if let Some(last) = ch.last_tau_nm {
            ch.tv_nm += tau
                .iter()
                .zip(last)
                .map(|(t, l)| (t - l).abs())
                .sum::<f64>();
        }
        ch.last_tau_nm = Some(tau);
        for (hp, w) in ch.wheel_hp.iter_mut().zip([LEFT, RIGHT]) {
            ch.hf_sq_sum += 0.5 * hp.filter(tau[joint_index(w, WHEEL)]).powi(2);
        }
        if Sig::S.read(r).abs() > c.boundary_layer_mps2 {
            ch.s_outside += 1;
        }
        ch.torque_limited += u64::from(c.torque_limited);
        let peak = |sigs: [Sig; 2]| sigs.iter().map(|s| s.read(r).abs()).fold(0.0, f64::max);
        let pp = &mut m.peak_power_w;
        pp.hip_w = pp.hip_w.max(peak([Sig::PowHipL, Sig::PowHipR]));
        pp.knee_w = pp.knee_w.max(peak([Sig::PowKneeL, Sig::PowKneeR]));
        pp.wheel_w = pp.wheel_w.max(peak([Sig::PowWheelL, Sig::PowWheelR]));
        m.steps += 1;
    }

    /// The torso's lateral offset from the reference path at `r` (m, + to the left of the
    /// reference heading), the path advanced from the last tick at this tick's speed and
    /// reference heading.
    fn lateral_drift(&mut self, r: &TickRecord) -> f64 {
        let torso = r.truth.torso_com_m.truncate();
        let (path, t_path) = *self.path_m.get_or_insert((torso, r.t_s));
        let dt = r.t_s - t_path;
        let along = |yaw: f64| DVec2::new(yaw.cos(), yaw.sin());
        let yaw_ref = Sig::YawRef.read(r);
        let forward_mps = r
            .truth
            .torso_vel_mps
            .truncate()
            .dot(along(Sig::Yaw.read(r)));
        let path = path + along(yaw_ref) * forward_mps * dt;
        self.path_m = Some((path, r.t_s));
        along(yaw_ref).perp_dot(torso - path)
    }

    pub fn fault(&mut self, f: &SimFault) {
        match f {
            SimFault::Fell { t_s, .. } => {
                self.m.fell = true;
                self.m.fall_time_s = Some(*t_s);
            }
            SimFault::NotFinite { t_s } => {
                self.m.fell = true;
                self.m.fall_time_s = Some(*t_s);
            }
        }
        self.m.fault = Some(f.to_string());
        self.m.target_reached_s = None;
    }

    pub fn interrupted(&mut self, t_s: f64) {
        self.m.interrupted = true;
        self.m.fault = Some(format!("interrupted at t = {t_s:.3} s"));
    }

    pub fn finish(mut self, wall_s: f64) -> Metrics {
        let m = &mut self.m;
        m.speed_error_max_pct = if self.peak_ref_speed > 0.0 {
            100.0 * m.speed_error_max_abs_mps / self.peak_ref_speed
        } else {
            0.0
        };
        m.contact_force_est_error_rms_n = if self.n_err_count > 0 {
            (self.n_err_sq / self.n_err_count as f64).sqrt()
        } else {
            0.0
        };
        m.knee_torque_mean_first_0_2_s_nm = if self.knee_count > 0 {
            self.knee_sum / self.knee_count as f64
        } else {
            0.0
        };
        let sim_s = m.steps as f64 * self.dt_s;
        if m.steps > 0 {
            let ch = &self.chatter;
            m.chatter_torque_tv_nm_per_s = ch.tv_nm / sim_s;
            m.chatter_wheel_hf_power = ch.hf_sq_sum / m.steps as f64;
            m.s_outside_boundary_frac = ch.s_outside as f64 / m.steps as f64;
            m.torque_limited_frac = ch.torque_limited as f64 / m.steps as f64;
        }
        if self.out_of_cone_since_s.is_some() {
            m.back_in_cone_max_s = None;
        }
        m.wall_s = wall_s;
        m.steps_per_s = if wall_s > 0.0 {
            m.steps as f64 / wall_s
        } else {
            0.0
        };
        self.m
    }
}

/// Why a run could not write its results.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// A run's results in memory.
pub struct RunResult {
    pub metrics: Metrics,
    pub trace: Vec<TickRecord>,
}

/// Runs `scenario` to its end or to a fault, calling `each` after every tick (for
/// screenshots). A fall ends the run and is reported in the metrics.
pub fn simulate(scenario: Scenario, each: impl FnMut(&Session, &TickRecord)) -> RunResult {
    simulate_until(scenario, &std::sync::atomic::AtomicBool::new(false), each)
}

/// [`simulate`], stopping early (and saying so in the metrics) once `stop` is set: Ctrl-C.
pub fn simulate_until(
    scenario: Scenario,
    stop: &std::sync::atomic::AtomicBool,
    mut each: impl FnMut(&Session, &TickRecord),
) -> RunResult {
    let mut trace = Vec::with_capacity(scenario.steps() as usize);
    let metrics = run_loop(
        scenario,
        stop,
        |_| {},
        |session, rec| {
            each(session, rec);
            trace.push(*rec);
        },
    );
    RunResult { metrics, trace }
}

/// A run's metrics only, keeping no trace (the sweeps' and the tuner's runs).
pub fn simulate_metrics(scenario: Scenario, stop: &std::sync::atomic::AtomicBool) -> Metrics {
    run_loop(scenario, stop, |_| {}, |_, _| {})
}

/// A run's metrics, calling `before` ahead of every tick with the session (a disturbance
/// applied by time: the tests' pushes).
pub fn simulate_metrics_with(scenario: Scenario, before: impl FnMut(&mut Session)) -> Metrics {
    run_loop(
        scenario,
        &std::sync::atomic::AtomicBool::new(false),
        before,
        |_, _| {},
    )
}

fn run_loop(
    scenario: Scenario,
    stop: &std::sync::atomic::AtomicBool,
    mut before: impl FnMut(&mut Session),
    mut each: impl FnMut(&Session, &TickRecord),
) -> Metrics {
    let steps = scenario.steps();
    let mut metrics = MetricsBuilder::new(&scenario);
    let mut session = Session::new(scenario);
    let start = std::time::Instant::now();
    for _ in 0..steps {
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            metrics.interrupted(session.sim.time_s());
            break;
        }
        before(&mut session);
        match session.step() {
            Ok(rec) => {
                metrics.add(&rec);
                each(&session, &rec);
                if let Err(f) = session.sim.fall_check() {
                    metrics.fault(&f);
                    break;
                }
            }
            Err(f) => {
                metrics.fault(&f);
                break;
            }
        }
    }
    metrics.finish(start.elapsed().as_secs_f64())
}

/// The trace as CSV text: a header (`t_s`, then every signal's column), then one row per
/// control tick. Numbers are printed in Rust's shortest round-trip form, so equal runs give
/// equal bytes.
pub fn trace_csv(trace: &[TickRecord]) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity((trace.len() + 1) * (SIGNALS.len() + 1) * 12);
    out.push_str("t_s");
    for s in SIGNALS {
        out.push(',');
        out.push_str(s.csv);
    }
    out.push('\n');
    for r in trace {
        let _ = write!(out, "{}", r.t_s);
        for s in SIGNALS {
            let _ = write!(out, ",{}", (s.read)(r));
        }
        out.push('\n');
    }
    out
}

/// Writes `bytes` to `path` through a temporary file and a rename, so a reader never sees half
/// a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let err = |source| OutputError::Io {
        path: path.display().to_string(),
        source,
    };
    let tmp = path.with_extension("partial");
    let mut f = std::fs::File::create(&tmp).map_err(err)?;
    f.write_all(bytes).map_err(err)?;
    f.sync_all().map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// Requested screenshot times and image size, parsed from the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenshotPlan {
    pub times_s: Vec<f64>,
    pub width: u32,
    pub height: u32,
}

/// Parses `--screenshot-at T1,T2,...` against the run's duration.
pub fn parse_times(arg: &str, duration_s: f64) -> Result<Vec<f64>, String> {
    let mut times = Vec::new();
    for part in arg.split(',') {
        let t: f64 = part
            .trim()
            .parse()
            .map_err(|_| format!("--screenshot-at: `{part}` is not a time in seconds"))?;
        if !(t.is_finite() && (0.0..=duration_s).contains(&t)) {
            return Err(format!(
                "--screenshot-at: {t} is out of range: allowed [0, duration_s] = [0, {duration_s}]"
            ));
        }
        times.push(t);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    times.dedup();
    Ok(times)
}

/// Parses `--size WxH` (each in [16, 4096]).
pub fn parse_size(arg: &str) -> Result<(u32, u32), String> {
    let bad =
        || format!("--size: `{arg}` is not WIDTHxHEIGHT with each in [16, 4096], e.g. 640x360");
    let (w, h) = arg.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// The file name of the frame at `t_s`: `frame_<t>.png` with t in seconds to the millisecond,
/// e.g. `frame_1.500.png`.
pub fn frame_name(t_s: f64) -> String {
    format!("frame_{t_s:.3}.png")
}

/// The scene of the robot after `rec`'s tick, as the screenshots and the window draw it.
pub fn scene_of(session: &Session, rec: &TickRecord) -> crate::scene::Scene {
    session.scene(rec)
}

/// A rendered frame: its simulation time and PNG bytes.
pub type Frame = (f64, Vec<u8>);

/// Runs `scenario` and renders a frame at each of `plan.times_s` (the robot's state at that
/// time, which the tick at that time measured). Returns the run and the frames as (time, PNG bytes).
pub fn simulate_with_screenshots(
    scenario: Scenario,
    plan: &ScreenshotPlan,
    renderer: &mut crate::render::Headless,
    stop: &std::sync::atomic::AtomicBool,
    mut also: impl FnMut(&Session, &TickRecord),
) -> Result<(RunResult, Vec<Frame>), crate::render::RenderError> {
    let mut frames = Vec::new();
    let mut next = 0;
    let mut error = None;
    let dt = scenario.settings.sim.dt_s;
    let mut result = simulate_until(scenario, stop, |session, rec| {
        also(session, rec);
        while next < plan.times_s.len() && rec.t_s >= plan.times_s[next] - 0.5 * dt {
            let scene = scene_of(session, rec);
            match renderer.render(&scene) {
                Ok(rgba) => match crate::render::encode_png(plan.width, plan.height, &rgba) {
                    Ok(png) => frames.push((plan.times_s[next], png)),
                    Err(e) => error = Some(crate::render::RenderError::Readback(e)),
                },
                Err(e) => error = Some(e),
            }
            next += 1;
        }
    });
    if let Some(e) = error {
        return Err(e);
    }
    result.metrics.adapter = Some(serde_json::to_value(&renderer.adapter).unwrap_or_default());
    Ok((result, frames))
}

/// Creates the output directory (checked before the run, so a bad path fails early).
pub fn prepare_out_dir(dir: &Path) -> Result<PathBuf, OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    // Probe that it is writable now rather than after a long run.
    let probe = dir.join(".wlr-studio-write-test");
    std::fs::write(&probe, b"").map_err(|source| OutputError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(dir.to_path_buf())
}

/// The summary table printed after a run, beside the paper's figures where it has them.
pub fn summary(m: &Metrics) -> String {
    let mut s = String::new();
    let mm = |v: f64| format!("{:+.2} mm", v * 1000.0);
    let rows: Vec<(String, String, &str)> = vec![
        ("fell".into(), format!("{}", m.fell), "no"),
        (
            "speed error max".into(),
            format!(
                "{:.4} m/s ({:.3} % of peak)",
                m.speed_error_max_abs_mps, m.speed_error_max_pct
            ),
            "2.656 % (A)",
        ),
        (
            "speed error at 1.5 s / 4.5 s".into(),
            format!(
                "{} / {}",
                m.speed_error_at_1_5_s_mps
                    .map_or("-".into(), |v| format!("{v:+.4}")),
                m.speed_error_at_4_5_s_mps
                    .map_or("-".into(), |v| format!("{v:+.4}"))
            ),
            "-0.1204 / +0.1328 m/s (A)",
        ),
        (
            "height error".into(),
            format!(
                "{} .. {}",
                mm(m.height_error_min_m),
                mm(m.height_error_max_m)
            ),
            "-2.573 .. +4.84 mm (A)",
        ),
        (
            "pitch error".into(),
            format!(
                "{:+.4} .. {:+.4} rad",
                m.pitch_error_min_rad, m.pitch_error_max_rad
            ),
            "-0.0184 .. +0.0169 rad (A)",
        ),
        (
            "heading error / lateral drift max".into(),
            format!(
                "{:.4} deg / {:.3} m",
                m.heading_error_max_rad.to_degrees(),
                m.lateral_drift_max_m
            ),
            "- (planar)",
        ),
        (
            "knee torque standing".into(),
            format!("{:.1} N m", m.knee_torque_mean_first_0_2_s_nm.abs()),
            "about 45 N m (A)",
        ),
        (
            "peak power hip/knee/wheel".into(),
            format!(
                "{:.0} / {:.0} / {:.0} W",
                m.peak_power_w.hip_w, m.peak_power_w.knee_w, m.peak_power_w.wheel_w
            ),
            "10 / 100 / 300 W motors (A)",
        ),
        (
            "|F|/N max engine / estimated".into(),
            format!(
                "{:.4} / {:.4}",
                m.friction_ratio_max, m.friction_ratio_est_max
            ),
            "within mu = 0.15 (B)",
        ),
        (
            "slip speed max".into(),
            format!("{:.4} m/s", m.slip_speed_max_mps),
            "-",
        ),
        (
            "first replanning".into(),
            m.replan_times_s
                .first()
                .map_or("-".into(), |t| format!("{t:.3} s")),
            "1.115 s (B)",
        ),
        (
            "deceleration starts".into(),
            m.decel_start_times_s
                .first()
                .map_or("-".into(), |t| format!("{t:.3} s")),
            "1.719 s (B)",
        ),
        (
            "reference at target".into(),
            m.reference_done_s
                .map_or("-".into(), |t| format!("{t:.3} s")),
            "3.522 s (B)",
        ),
        (
            "chatter TV / wheel HF / |s|>Delta".into(),
            format!(
                "{:.0} N m/s / {:.3} (N m)^2 / {:.1} %",
                m.chatter_torque_tv_nm_per_s,
                m.chatter_wheel_hf_power,
                100.0 * m.s_outside_boundary_frac
            ),
            "-",
        ),
        (
            "N estimate error rms".into(),
            format!("{:.2} N", m.contact_force_est_error_rms_n),
            "-",
        ),
        (
            "speed".into(),
            format!(
                "{} steps in {:.2} s ({:.0} steps/s)",
                m.steps, m.wall_s, m.steps_per_s
            ),
            "-",
        ),
    ];
    s.push_str(&format!(
        "{:<32} {:<40} {}\n",
        "metric", "this run", "paper (Xin et al. 2019)"
    ));
    for (a, b, c) in rows {
        s.push_str(&format!("{a:<32} {b:<40} {c}\n"));
    }
    if let Some(f) = &m.fault {
        s.push_str(&format!("fault: {f}\n"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean square of a unit sine at `f_hz` after the chattering filter's transient.
    fn passed_power(f_hz: f64) -> f64 {
        let dt = 1e-3;
        let mut hp = HighPass::new(CHATTER_CUTOFF_HZ, dt);
        let n = 4000;
        let ys: Vec<f64> = (0..n)
            .map(|k| hp.filter((std::f64::consts::TAU * f_hz * k as f64 * dt).sin()))
            .collect();
        ys[1000..].iter().map(|y| y * y).sum::<f64>() / (n - 1000) as f64
    }

    #[test]
    fn the_chatter_filter_passes_switching_and_stops_the_manoeuvre() {
        // a unit sine has mean square 0.5; a 2nd-order Butterworth gives |H|^2 =
        // 1 / (1 + (fc/f)^4): 0.9985 at 100 Hz, 0.5 at the cut-off, 1e-4 at 2 Hz
        assert!((passed_power(100.0) - 0.5 * 0.9985).abs() < 0.01);
        assert!((passed_power(CHATTER_CUTOFF_HZ) - 0.25).abs() < 0.02);
        assert!(passed_power(2.0) < 0.5 * 2e-4);
        // a constant input gives 0 from the first sample on
        let mut hp = HighPass::new(CHATTER_CUTOFF_HZ, 1e-3);
        assert!((0..100).all(|_| hp.filter(45.0) == 0.0));
    }
}
