//! The live simulation behind the window: a [`Session`] stepped in real time at the physics
//! rate on its own thread, commanded through [`Command`]s, publishing a [`LiveView`] that the
//! UI reads. The simulation never waits for drawing: each pass steps as many ticks as the
//! clock (times the speed factor) asks, at most [`MAX_CATCH_UP_S`] of simulated time, so when
//! the machine cannot keep up the real-time factor drops (and is shown) rather than the UI
//! freezing.
//!
//! Faults (a fall, a NaN) pause the run with the reason; nothing panics.

use crate::control::trajectory::Segment;
use crate::control::{ControllerConfig, TickTrace};
use crate::scenario::Scenario;
use crate::session::{Session, TickRecord};
use crate::sim::{FrictionPatch, Truth};
use glam::DVec3;
use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the UI asks of the simulation. Applied between physics steps.
#[derive(Debug, Clone)]
pub enum Command {
    Play,
    Pause,
    /// One control tick (while paused).
    Step,
    /// Back to the scenario's start with the current gains and ground.
    Reset,
    /// Simulated seconds per real second, in [0.1, 4].
    Speed(f64),
    /// New gains and settings (validated by the UI's ranges).
    Config(Box<ControllerConfig>),
    /// A new speed plan from now on.
    Segments(Vec<Segment>),
    /// Ground friction and patches.
    Ground {
        mu: f64,
        patches: Vec<FrictionPatch>,
    },
    /// A horizontal force on the torso (N, world x) for a duration (s).
    Push {
        force_n: DVec3,
        duration_s: f64,
    },
    /// A held force on the torso (mouse drag), zero to release.
    Drag(DVec3),
    /// Replace the scenario (a new file), keeping nothing.
    Load(Box<Scenario>),
    /// Stop the thread.
    Quit,
}

/// The state of the run, for the status bar.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    Running,
    Paused,
    /// Stopped by a fault: the reason. Reset to go on.
    Faulted(String),
}

/// A sample of the traces for the live plots, decimated to [`PLOT_RATE_HZ`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotSample {
    pub t_s: f64,
    pub v_ref: f64,
    pub v: f64,
    pub e_z_mm: f64,
    pub e_pitch_rad: f64,
    pub s: f64,
    pub c_hat: f64,
    pub ratio_est: [f64; 2],
    pub slip_flag: bool,
    pub torques: [f64; 6],
    pub fx_n: f64,
}

/// Plot samples per simulated second.
pub const PLOT_RATE_HZ: f64 = 100.0;
/// Seconds of history kept for the plots.
pub const HISTORY_S: f64 = 12.0;
/// Most simulated time one pass may step when behind (s).
pub const MAX_CATCH_UP_S: f64 = 0.05;

/// What the UI reads each frame.
#[derive(Debug, Clone)]
pub struct LiveView {
    pub state: RunState,
    pub t_s: f64,
    /// Simulated seconds per wall-clock second, measured over the last second.
    pub real_time_factor: f64,
    pub speed: f64,
    pub truth: Option<Truth>,
    pub last: Option<TickTrace>,
    /// The latest tick whole (for streaming from the window).
    pub record: Option<TickRecord>,
    pub config: ControllerConfig,
    pub ground_mu: f64,
    pub patches: Vec<FrictionPatch>,
    pub history: VecDeque<PlotSample>,
    /// Times the predictor fired (replanning events) within the history.
    pub replans: VecDeque<f64>,
    pub scenario: Box<Scenario>,
}

/// The handle the UI holds: send commands, read the view.
pub struct Live {
    tx: Sender<Command>,
    view: Arc<Mutex<LiveView>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

struct Runner {
    session: Session,
    state: RunState,
    speed: f64,
    push: Option<(DVec3, f64)>,
    drag: DVec3,
    last: Option<TickRecord>,
    history: VecDeque<PlotSample>,
    replans: VecDeque<f64>,
    next_sample_s: f64,
}

impl Runner {
    fn new(scenario: Scenario) -> Self {
        Runner {
            session: Session::new(scenario),
            state: RunState::Running,
            speed: 1.0,
            push: None,
            drag: DVec3::ZERO,
            last: None,
            history: VecDeque::new(),
            replans: VecDeque::new(),
            next_sample_s: 0.0,
        }
    }

    fn apply(&mut self, c: Command) -> bool {
        match c {
            Command::Play => {
                if self.state == RunState::Paused {
                    self.state = RunState::Running;
                }
            }
            Command::Pause => {
                if self.state == RunState::Running {
                    self.state = RunState::Paused;
                }
            }
            Command::Step => {
                if self.state == RunState::Paused {
                    self.tick();
                }
            }
            Command::Reset => {
                self.session.reset();
                self.state = RunState::Running;
                self.last = None;
                self.history.clear();
                self.replans.clear();
                self.next_sample_s = 0.0;
                self.push = None;
            }
            Command::Speed(s) => self.speed = s.clamp(0.1, 4.0),
            Command::Config(cfg) => {
                let segments_changed =
                    cfg.reference.segments != self.session.controller.config().reference.segments;
                let segments = cfg.reference.segments.clone();
                *self.session.controller.config_mut() = *cfg;
                if segments_changed {
                    let t = self.session.sim.time_s();
                    self.session.controller.set_segments(segments, t);
                }
            }
            Command::Segments(segments) => {
                let t = self.session.sim.time_s();
                self.session.controller.set_segments(segments, t);
            }
            Command::Ground { mu, patches } => {
                self.session
                    .sim
                    .set_ground(crate::sim::Ground { mu, patches });
            }
            Command::Push {
                force_n,
                duration_s,
            } => {
                self.push = Some((force_n, self.session.sim.time_s() + duration_s));
            }
            Command::Drag(f) => self.drag = f,
            Command::Load(s) => {
                *self = Runner::new(*s);
            }
            Command::Quit => return false,
        }
        true
    }

    fn tick(&mut self) {
        let t = self.session.sim.time_s();
        let push = match self.push {
            Some((f, until)) if t < until => f,
            Some(_) => {
                self.push = None;
                DVec3::ZERO
            }
            None => DVec3::ZERO,
        };
        self.session.sim.set_push(push + self.drag);
        match self.session.step() {
            Ok(rec) => {
                if rec.control.replanned {
                    self.replans.push_back(rec.t_s);
                }
                if rec.t_s >= self.next_sample_s {
                    self.next_sample_s = rec.t_s + 1.0 / PLOT_RATE_HZ;
                    self.history.push_back(sample(&rec));
                    while self
                        .history
                        .front()
                        .is_some_and(|s| s.t_s < rec.t_s - HISTORY_S)
                    {
                        self.history.pop_front();
                    }
                    while self
                        .replans
                        .front()
                        .is_some_and(|&r| r < rec.t_s - HISTORY_S)
                    {
                        self.replans.pop_front();
                    }
                }
                self.last = Some(rec);
                if let Err(f) = self.session.sim.fall_check() {
                    self.state = RunState::Faulted(f.to_string());
                }
            }
            Err(f) => self.state = RunState::Faulted(f.to_string()),
        }
    }

    fn view(&self, real_time_factor: f64) -> LiveView {
        let cfg = self.session.controller.config().clone();
        let ground = self.session.sim.ground();
        LiveView {
            state: self.state.clone(),
            t_s: self.session.sim.time_s(),
            real_time_factor,
            speed: self.speed,
            truth: Some(
                self.last
                    .map_or_else(|| self.session.sim.truth(), |r| r.truth),
            ),
            last: self.last.map(|r| r.control),
            record: self.last,
            config: cfg,
            ground_mu: ground.mu,
            patches: ground.patches.clone(),
            history: self.history.clone(),
            replans: self.replans.clone(),
            scenario: Box::new(self.session.scenario.clone()),
        }
    }
}

fn sample(r: &TickRecord) -> PlotSample {
    let c = &r.control;
    let ratio = |w: usize| {
        let f = &c.contact_est[w];
        if f.normal_n > 1.0 {
            f.friction_n.abs() / f.normal_n
        } else {
            f64::NAN
        }
    };
    PlotSample {
        t_s: r.t_s,
        v_ref: c.reference.speed_mps,
        v: r.truth.torso_vel_mps.x,
        e_z_mm: (r.truth.torso_com_m.z - c.reference.height_m) * 1000.0,
        e_pitch_rad: r.truth.pitch_rad,
        s: c.torso.s,
        c_hat: c.torso.c_hat,
        ratio_est: [ratio(0), ratio(1)],
        slip_flag: c.slip_flag,
        torques: c.torques_nm,
        fx_n: c.torso.w_d.fx_n,
    }
}

impl Live {
    /// Starts the simulation thread on `scenario`, running in real time.
    pub fn start(scenario: Scenario) -> Self {
        let (tx, rx) = std::sync::mpsc::channel();
        let runner = Runner::new(scenario);
        let view = Arc::new(Mutex::new(runner.view(0.0)));
        let shared = Arc::clone(&view);
        let thread = std::thread::Builder::new()
            .name("wlr-sim".into())
            .spawn(move || run(runner, rx, shared))
            .ok();
        Live { tx, view, thread }
    }

    pub fn send(&self, c: Command) {
        let _ = self.tx.send(c);
    }

    /// A copy of the latest view.
    pub fn view(&self) -> LiveView {
        match self.view.lock() {
            Ok(v) => v.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        let _ = self.tx.send(Command::Quit);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(mut runner: Runner, rx: Receiver<Command>, shared: Arc<Mutex<LiveView>>) {
    let dt = runner.session.scenario.sim.dt_s;
    let mut last = Instant::now();
    let mut owed_s = 0.0;
    let mut rtf_window = (Instant::now(), runner.session.sim.time_s());
    let mut rtf = 0.0;
    loop {
        // commands first, between physics steps
        loop {
            match rx.try_recv() {
                Ok(c) => {
                    if !runner.apply(c) {
                        return;
                    }
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => break,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => return,
            }
        }
        let now = Instant::now();
        let elapsed = now.duration_since(last).as_secs_f64();
        last = now;
        if runner.state == RunState::Running {
            owed_s = (owed_s + elapsed * runner.speed).min(MAX_CATCH_UP_S);
            while owed_s >= dt && runner.state == RunState::Running {
                runner.tick();
                owed_s -= dt;
            }
        } else {
            owed_s = 0.0;
        }
        let since = now.duration_since(rtf_window.0).as_secs_f64();
        if since >= 0.5 {
            let t = runner.session.sim.time_s();
            rtf = (t - rtf_window.1).max(0.0) / since;
            rtf_window = (now, t);
        }
        if let Ok(mut v) = shared.lock() {
            *v = runner.view(rtf);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// A simulation stepped by hand, for the window's headless tests: no thread, no clock;
/// [`Stepped::advance`] runs a fixed number of ticks, so pictures and values are
/// deterministic.
pub struct Stepped {
    runner: Runner,
}

impl Stepped {
    pub fn new(scenario: Scenario) -> Self {
        Stepped {
            runner: Runner::new(scenario),
        }
    }
    pub fn send(&mut self, c: Command) {
        self.runner.apply(c);
    }
    /// Runs `ticks` control ticks (if running).
    pub fn advance(&mut self, ticks: usize) {
        for _ in 0..ticks {
            if self.runner.state != RunState::Running {
                break;
            }
            self.runner.tick();
        }
    }
    pub fn view(&self) -> LiveView {
        self.runner.view(1.0)
    }
    pub fn session(&self) -> &Session {
        &self.runner.session
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scenario() -> Scenario {
        Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &[]).unwrap()
    }

    #[test]
    fn commands_pause_step_and_reset_keep_the_new_gains() {
        let mut s = Stepped::new(scenario());
        s.advance(100);
        assert!((s.view().t_s - 0.1).abs() < 1e-9);
        s.send(Command::Pause);
        s.advance(100);
        assert!((s.view().t_s - 0.1).abs() < 1e-9, "paused: no time passes");
        s.send(Command::Step);
        assert!((s.view().t_s - 0.101).abs() < 1e-9);
        let mut cfg = s.view().config;
        cfg.gains.boundary_layer = 20.0;
        s.send(Command::Config(Box::new(cfg)));
        s.send(Command::Reset);
        let v = s.view();
        assert_eq!(v.t_s, 0.0);
        assert_eq!(v.state, RunState::Running);
        assert_eq!(
            v.config.gains.boundary_layer, 20.0,
            "reset keeps the edited gains"
        );
    }

    #[test]
    fn a_big_push_is_a_fault_shown_not_a_crash() {
        let mut s = Stepped::new(scenario());
        s.send(Command::Push {
            force_n: DVec3::new(3000.0, 0.0, 0.0),
            duration_s: 0.5,
        });
        s.advance(3000);
        match s.view().state {
            RunState::Faulted(why) => assert!(why.contains("fell"), "{why}"),
            other => panic!("expected a fall, got {other:?}"),
        }
        s.send(Command::Reset);
        assert_eq!(s.view().state, RunState::Running);
    }

    /// The thread runs and answers commands (its pace is the benchmark's business, not a
    /// test's).
    #[test]
    fn the_thread_steps_and_pauses() {
        let live = Live::start(scenario());
        let deadline = Instant::now() + Duration::from_secs(20);
        while live.view().t_s == 0.0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(live.view().t_s > 0.0);
        live.send(Command::Pause);
        while live.view().state != RunState::Paused && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        let t = live.view().t_s;
        std::thread::sleep(Duration::from_millis(50));
        assert_eq!(live.view().t_s, t, "paused: no time passes");
    }
}
