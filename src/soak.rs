//! `wlr-studio soak`: the window's simulation loop (the live runner, driven through its own
//! [`Command`] path, as `live::Stepped` drives it in the window's tests: no drawing, no clock)
//! for hours of simulated time, with a random action every half second: a registry value
//! anywhere in its allowed range (its ends included), pushes, drags, friction patches, mu
//! ramps, speed plans, resets, preset loads, scenario switches, A pinned and unpinned (A/B:
//! two robots in lockstep, the replays checking that B's run is untouched by A) and NaNs
//! injected into a stage of the tick (`Command::Inject`), seeded. It counts panics
//! (each caught, the runner rebuilt), faults shown and recovered (a fall or a NaN pauses the
//! run; the soak resets it, as a user would, and after three falls in a row each within a
//! second of its reset reloads the first scenario, whose values stand the robot), the
//! resident memory after the warm-up and at the end, the slowest tick and when it came, and
//! each action.
//!
//! Left out of the random values: `sim.dt_s` and the solver's iteration counts, which set how
//! much work a simulated second is (at their ends a soak hour would take days), not how the
//! loop copes; they are covered by `tests/registry.rs` and the sweeps.

use crate::control::trajectory::Segment;
use crate::live::{Command, RunState, Stepped};
use crate::presets::Preset;
use crate::registry::{Kind, ParamId};
use crate::scenario::Scenario;
use crate::session::Session;
use crate::signals::Digest;
use crate::world::FrictionPatch;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Simulated time between two random actions (s).
pub const ACTION_EVERY_S: f64 = 0.5;
/// The warm-up: memory is first read after this share of the soak (at least a simulated
/// minute), once the buffers have grown to their working size.
pub const WARM_UP_SHARE: f64 = 0.1;

/// The registry values a soak does not draw (see the module's doc).
pub const NOT_DRAWN: [&str; 4] = [
    "sim.dt_s",
    "sim.solver_iterations",
    "sim.pgs_iterations",
    "sim.stabilization_iterations",
];

/// What a soak did and saw.
#[derive(Debug, Clone)]
pub struct SoakReport {
    pub sim_s: f64,
    pub wall_s: f64,
    pub ticks: u64,
    pub actions: BTreeMap<&'static str, u64>,
    pub panics: Vec<String>,
    /// Faults shown (the run paused with a reason) and recovered by a reset.
    pub faults: u64,
    pub fault_kinds: BTreeMap<String, u64>,
    /// Reloads of the first scenario after falls in a row.
    pub reloads: u64,
    pub rss_after_warm_up_mb: f64,
    pub rss_end_mb: f64,
    pub rss_max_mb: f64,
    /// The slowest tick (ms), the simulated time of the soak it came at, and the action
    /// just before it.
    pub worst_tick_ms: f64,
    pub worst_tick_at_s: f64,
    pub worst_tick_after: &'static str,
    /// The runs between two resets (or loads) saved as scenarios (`recording`) and replayed:
    /// how many, how many gave the window's trace (its digest) bit for bit, and each that did
    /// not, with why.
    pub replays: u64,
    pub replays_matched: u64,
    pub replay_failures: Vec<String>,
}

impl SoakReport {
    fn empty() -> SoakReport {
        SoakReport {
            sim_s: 0.0,
            wall_s: 0.0,
            ticks: 0,
            actions: BTreeMap::new(),
            panics: Vec::new(),
            faults: 0,
            fault_kinds: BTreeMap::new(),
            reloads: 0,
            rss_after_warm_up_mb: 0.0,
            rss_end_mb: 0.0,
            rss_max_mb: 0.0,
            worst_tick_ms: 0.0,
            worst_tick_at_s: 0.0,
            worst_tick_after: "start",
            replays: 0,
            replays_matched: 0,
            replay_failures: Vec::new(),
        }
    }

    /// Whether it met its goals: no panic, memory flat within 5 MB after the warm-up.
    pub fn passed(&self) -> bool {
        self.panics.is_empty()
            && (self.rss_end_mb - self.rss_after_warm_up_mb) <= 5.0
            && self.replay_failures.is_empty()
    }

    /// The figures, one per line, with units.
    pub fn lines(&self) -> Vec<String> {
        let mut v = vec![
            format!(
                "simulated {:.2} h ({} ticks) in {:.0} s wall, {:.0}x real time",
                self.sim_s / 3600.0,
                self.ticks,
                self.wall_s,
                self.sim_s / self.wall_s.max(1e-9)
            ),
            format!("panics: {} (goal 0)", self.panics.len()),
            format!(
                "faults shown and recovered: {} ({}; {} reloads of the first scenario after \
                 {REFALLS_BEFORE_RELOAD} quick falls in a row)",
                self.faults,
                self.fault_kinds
                    .iter()
                    .map(|(k, n)| format!("{k} {n}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                self.reloads
            ),
            format!(
                "resident memory: {:.1} MB after warm-up, {:.1} MB at the end ({:+.1} MB; goal: \
                 within 5 MB), {:.1} MB at most",
                self.rss_after_warm_up_mb,
                self.rss_end_mb,
                self.rss_end_mb - self.rss_after_warm_up_mb,
                self.rss_max_mb
            ),
            format!(
                "slowest tick: {:.2} ms at {:.1} s simulated, after `{}`",
                self.worst_tick_ms, self.worst_tick_at_s, self.worst_tick_after
            ),
        ];
        let total: u64 = self.actions.values().sum();
        v.push(format!(
            "actions: {total} ({})",
            self.actions
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        v.push(format!(
            "runs saved as scenarios and replayed: {}, the window's trace bit for bit: {} (goal: all)",
            self.replays, self.replays_matched
        ));
        for p in &self.panics {
            v.push(format!("panic: {p}"));
        }
        for f in &self.replay_failures {
            v.push(format!("replay: {f}"));
        }
        v
    }
}

/// The resident set size of this process (MB), from /proc (0 where there is none).
pub fn rss_mb() -> f64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: f64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .unwrap_or(0.0);
    pages * 4096.0 / 1e6
}

/// The soak's inputs: the scenarios it switches between and the presets it loads.
pub struct SoakInputs {
    pub scenarios: Vec<Scenario>,
    pub presets: Vec<Preset>,
}

impl SoakInputs {
    /// The shipped scenarios and presets under `assets`.
    pub fn shipped(assets: &Path) -> Result<SoakInputs, String> {
        let list = |dir: &str| -> Result<Vec<PathBuf>, String> {
            let d = assets.join(dir);
            let mut v: Vec<PathBuf> = std::fs::read_dir(&d)
                .map_err(|e| format!("cannot read {}: {e}", d.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            v.sort();
            Ok(v)
        };
        let scenarios = list("scenarios")?
            .iter()
            .map(|p| Scenario::load(p, &[]).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        let presets = list("presets")?
            .iter()
            .map(|p| Preset::load(p).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        if scenarios.is_empty() {
            return Err(format!(
                "no scenarios in {}",
                assets.join("scenarios").display()
            ));
        }
        Ok(SoakInputs { scenarios, presets })
    }
}

/// A value for `id` drawn anywhere in its allowed range given `settings` (an end one time in
/// five), whole for counts and choices.
fn draw_value(rng: &mut impl Rng, id: ParamId, settings: &crate::registry::Settings) -> f64 {
    let p = id.param();
    let r = p.allowed(settings);
    match p.kind {
        Kind::Switch => f64::from(u8::from(rng.random_bool(0.5))),
        Kind::Choice(names) => rng.random_range(0..names.len()) as f64,
        Kind::Count | Kind::Real => {
            // the usual range mostly, the allowed one's ends sometimes
            let (lo, hi) = (r.clamp(r.min), r.clamp(r.max));
            let v = match rng.random_range(0..10) {
                0 => lo,
                1 => hi,
                _ => {
                    let (a, b) = (r.clamp(p.slider.0), r.clamp(p.slider.1));
                    a + rng.random::<f64>() * (b - a).max(0.0)
                }
            };
            let v = if p.kind == Kind::Count { v.round() } else { v };
            r.clamp(v)
        }
    }
}

/// Up to three friction patches around the robot at `x_m` (m), of mu 0.05 to 1.5.
fn random_patches(rng: &mut impl Rng, x_m: f64) -> Vec<FrictionPatch> {
    let n = rng.random_range(0..4);
    (0..n)
        .map(|_| {
            let from_m = x_m + rng.random_range(-2.0..6.0);
            FrictionPatch {
                from_m,
                to_m: from_m + rng.random_range(0.1..4.0),
                mu: rng.random_range(0.05..1.5),
            }
        })
        .collect()
}

/// A speed plan of one to three segments, -4 to 6 m/s, turning up to 0.8 rad/s.
fn random_plan(rng: &mut impl Rng) -> Vec<Segment> {
    let n = rng.random_range(1..4);
    (0..n)
        .map(|_| Segment {
            to_mps: rng.random_range(-4.0..6.0),
            over_s: rng.random_range(0.5..5.0),
            yaw_rate_radps: rng.random_range(-0.8..0.8),
        })
        .collect()
}

/// One random action as the window would send it; its name for the counts.
fn action(
    rng: &mut impl Rng,
    inputs: &SoakInputs,
    stepped: &Stepped,
    ids: &[ParamId],
) -> (&'static str, Vec<Command>) {
    let settings = stepped.settings();
    match rng.random_range(0..100) {
        0..=39 => {
            let id = ids[rng.random_range(0..ids.len())];
            (
                "set",
                vec![Command::Set(id, draw_value(rng, id, &settings))],
            )
        }
        40..=51 => {
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            let f = rng.random_range(10.0..250.0);
            let force_n = DVec3::new(a.cos() * f, a.sin() * f, 0.0);
            let duration_s = rng.random_range(0.05..0.5);
            (
                "push",
                vec![Command::Push {
                    force_n,
                    duration_s,
                }],
            )
        }
        52..=59 => {
            let travel = DVec3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.2..0.2),
            );
            let release = rng.random_bool(0.5);
            (
                "drag",
                vec![Command::Drag(if release { DVec3::ZERO } else { travel })],
            )
        }
        60..=67 => {
            let x = stepped.snapshot().truth.com_m.x;
            ("patches", vec![Command::Patches(random_patches(rng, x))])
        }
        68..=75 => {
            let id = crate::registry::ids::GROUND_MU;
            (
                "mu ramp",
                vec![Command::Set(id, rng.random_range(0.08..1.5))],
            )
        }
        76..=85 => ("plan", vec![Command::Plan(random_plan(rng))]),
        86 => ("pin A", vec![Command::PinA]),
        87 => ("unpin", vec![Command::Unpin]),
        88 => ("reset", vec![Command::Reset]),
        89 => {
            let stages = crate::events::INJECTABLE;
            let stage = stages[rng.random_range(0..stages.len())];
            ("nan", vec![Command::Inject(stage)])
        }
        90..=94 if !inputs.presets.is_empty() => {
            let p = inputs.presets[rng.random_range(0..inputs.presets.len())].clone();
            ("preset", vec![Command::Preset(p)])
        }
        90..=94 => ("reset", vec![Command::Reset]),
        _ => {
            let s = inputs.scenarios[rng.random_range(0..inputs.scenarios.len())].clone();
            ("scenario", vec![Command::Load(Box::new(s))])
        }
    }
}

/// Soaks for `sim_s` simulated seconds from `inputs`' first scenario, seeded; `progress` is
/// called about every simulated minute with the simulated time done.
pub fn soak(
    inputs: &SoakInputs,
    sim_s: f64,
    seed: u64,
    mut progress: impl FnMut(f64),
) -> SoakReport {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let ids: Vec<ParamId> = ParamId::all()
        .filter(|id| !NOT_DRAWN.contains(&id.param().id))
        .collect();
    let mut s = Soaker {
        inputs,
        stepped: watched(inputs.scenarios[0].clone()),
        digest: Digest::default(),
        replay_dir: std::env::temp_dir().join(format!("wlr-soak-{}", std::process::id())),
        report: SoakReport::empty(),
        done_s: 0.0,
        last_action: "start",
        last_reset_s: f64::NEG_INFINITY,
        quick_falls: 0,
    };
    let warm_up_s = (WARM_UP_SHARE * sim_s).max(60.0_f64.min(sim_s / 2.0));
    let started = Instant::now();
    let mut next_action_s = ACTION_EVERY_S;
    let mut next_progress_s = 60.0;
    let mut warmed = false;
    while s.done_s < sim_s {
        s.tick();
        if s.done_s >= next_action_s {
            next_action_s += ACTION_EVERY_S;
            let (name, commands) = action(&mut rng, inputs, &s.stepped, &ids);
            s.act(name, commands);
        }
        if !warmed && s.done_s >= warm_up_s {
            warmed = true;
            s.report.rss_after_warm_up_mb = rss_mb();
        }
        if s.done_s >= next_progress_s {
            next_progress_s += 60.0;
            s.report.rss_max_mb = s.report.rss_max_mb.max(rss_mb());
            progress(s.done_s);
        }
    }
    s.check_replay();
    let _ = std::fs::remove_dir_all(&s.replay_dir);
    let mut report = s.report;
    report.sim_s = s.done_s;
    report.wall_s = started.elapsed().as_secs_f64();
    report.rss_end_mb = rss_mb();
    report.rss_max_mb = report.rss_max_mb.max(report.rss_end_mb);
    if !warmed {
        report.rss_after_warm_up_mb = report.rss_end_mb;
    }
    report
}

/// The soak going on: the runner, what it saw so far, the simulated time, the last action.
struct Soaker<'a> {
    inputs: &'a SoakInputs,
    stepped: Stepped,
    /// The digest of the window's trace since its last reset or load.
    digest: Digest,
    /// Where each run is saved as a scenario to be replayed.
    replay_dir: PathBuf,
    report: SoakReport,
    done_s: f64,
    last_action: &'static str,
    /// When the last reset after a fault was (s, soak time), and how many faults in a row came
    /// within [`REFALL_S`] of their reset.
    last_reset_s: f64,
    quick_falls: u32,
}

/// A fault this soon after the reset before it (s, simulated) counts as falling again at once.
pub const REFALL_S: f64 = 1.0;
/// After this many quick falls in a row the soak reloads the first scenario, as a user whose
/// values no longer stand the robot would.
pub const REFALLS_BEFORE_RELOAD: u32 = 3;

impl Soaker<'_> {
    /// After a panic: a fresh runner on the first scenario.
    fn rebuild(&mut self, p: &(dyn std::any::Any + Send)) {
        let text = panic_text(p, self.done_s, self.last_action);
        self.report.panics.push(text);
        self.stepped = watched(self.inputs.scenarios[0].clone());
        self.digest = Digest::default();
    }

    /// The run since the last reset or load, saved as a scenario (the window's "save run as
    /// scenario") and replayed as `run` would: its trace's digest must be the window's.
    fn check_replay(&mut self) {
        let window = std::mem::take(&mut self.digest);
        if window.ticks == 0 {
            return;
        }
        let path = self.replay_dir.join("run.toml");
        let _ = std::fs::remove_file(&path);
        self.stepped.send(Command::SaveRecording(path.clone()));
        self.report.replays += 1;
        let at = format!("the run ending at {:.3} s of the soak", self.done_s);
        let said = self.stepped.snapshot().message.unwrap_or_default();
        if !said.starts_with("saved") {
            self.report
                .replay_failures
                .push(format!("{at}: not saved: {said}"));
            return;
        }
        match Scenario::load(&path, &[]) {
            Ok(scenario) => {
                let replayed = replay(scenario);
                if replayed == window {
                    self.report.replays_matched += 1;
                } else {
                    // kept for a look: `wlr-studio run` on it shows the replay
                    let kept = std::env::temp_dir().join(format!(
                        "wlr-soak-replay-{}.toml",
                        self.report.replay_failures.len() + 1
                    ));
                    let _ = std::fs::copy(&path, &kept);
                    self.report.replay_failures.push(format!(
                        "{at}: replayed {} ticks, digest {:x}, against the window's {} ticks, {:x} \
                         (the saved run kept at {})",
                        replayed.ticks,
                        replayed.hash,
                        window.ticks,
                        window.hash,
                        kept.display()
                    ));
                }
            }
            Err(e) => {
                let saved = self.stepped.snapshot().message.unwrap_or_default();
                self.report
                    .replay_failures
                    .push(format!("{at}: the saved run did not load: {e} ({saved})"));
            }
        }
    }

    /// One control tick, timed; a fault is counted and reset, as a user would.
    fn tick(&mut self) {
        let dt = self.stepped.session().sim.params().dt_s;
        let t0 = Instant::now();
        let digest = &mut self.digest;
        let stepped = &mut self.stepped;
        let ok = std::panic::catch_unwind(AssertUnwindSafe(|| {
            stepped.advance(1);
            stepped.drain();
            stepped.drain_trace(|r| digest.add(r));
        }));
        let tick_ms = t0.elapsed().as_secs_f64() * 1e3;
        if let Err(p) = ok {
            self.rebuild(p.as_ref());
        }
        let r = &mut self.report;
        if tick_ms > r.worst_tick_ms {
            r.worst_tick_ms = tick_ms;
            r.worst_tick_at_s = self.done_s;
            r.worst_tick_after = self.last_action;
        }
        r.ticks += 1;
        self.done_s += dt;
        if let RunState::Faulted(why) = self.stepped.state().clone() {
            let r = &mut self.report;
            r.faults += 1;
            *r.fault_kinds.entry(fault_kind(&why)).or_default() += 1;
            let quick = self.done_s - self.last_reset_s < REFALL_S;
            self.quick_falls = if quick { self.quick_falls + 1 } else { 0 };
            self.check_replay();
            if self.quick_falls >= REFALLS_BEFORE_RELOAD {
                self.quick_falls = 0;
                let first = self.inputs.scenarios[0].clone();
                self.stepped.send(Command::Load(Box::new(first)));
                self.report.reloads += 1;
                self.last_action = "reload after falls";
            } else {
                self.stepped.send(Command::Reset);
                self.last_action = "reset after a fault";
            }
            self.last_reset_s = self.done_s;
        }
    }

    /// Sends an action's commands, counted under `name`.
    fn act(&mut self, name: &'static str, commands: Vec<Command>) {
        *self.report.actions.entry(name).or_default() += 1;
        self.last_action = name;
        if commands
            .iter()
            .any(|c| matches!(c, Command::Reset | Command::Load(_) | Command::PinA))
        {
            self.check_replay();
        }
        let sent = std::panic::catch_unwind(AssertUnwindSafe(|| {
            for c in commands {
                self.stepped.send(c);
            }
        }));
        if let Err(p) = sent {
            self.rebuild(p.as_ref());
        }
    }
}

/// A runner that keeps its ticks' records for the digest.
fn watched(scenario: Scenario) -> Stepped {
    let mut s = Stepped::new(scenario);
    s.keep_trace();
    s
}

/// The digest of `scenario` run as `wlr-studio run` runs it: to its end, a fall or a fault.
fn replay(scenario: Scenario) -> Digest {
    let steps = scenario.steps();
    let mut session = Session::new(scenario);
    let mut digest = Digest::default();
    for _ in 0..steps {
        match session.step() {
            Ok(rec) => {
                digest.add(&rec);
                if session.sim.fall_check().is_err() {
                    break;
                }
            }
            Err(_) => break,
        }
    }
    digest
}

fn panic_text(p: &(dyn std::any::Any + Send), at_s: f64, after: &str) -> String {
    let msg = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into());
    format!("at {at_s:.3} s simulated, after `{after}`: {msg}")
}

/// A fault's kind for the counts: what fell or what was not finite.
fn fault_kind(why: &str) -> String {
    // a divergence's message names its stage as "(stage):" (`fault::Divergence`)
    let stage = crate::fault::Stage::ALL
        .into_iter()
        .find(|s| why.starts_with("diverged") && why.contains(&format!("({}):", s.name())));
    if let Some(stage) = stage {
        format!("diverged in {}", stage.name())
    } else if why.contains("touched the ground") || why.contains("fell") {
        "fell".into()
    } else {
        why.chars().take(40).collect()
    }
}
