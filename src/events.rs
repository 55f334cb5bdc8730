//! Scripted disturbances: a scenario's `[[events]]`, each at a simulated time, one of a push
//! on the torso, a ramp of the ground's friction, a registry value set, a NaN injected, and
//! what the window's user does (a new speed plan, the friction patches edited, the torso
//! dragged, the robot steered), so that a window session saved as a scenario replays exactly.
//! Plain data and its checks; `session::Session` applies them tick by tick, so a run, a
//! sweep, a tune and the window see the same disturbance at the same tick.
//!
//! ```toml
//! [[events]]
//! at_s = 2.0
//! push = { force_n = [60.0, 0.0, 0.0], for_s = 0.2 }   # on the torso's CoM, world frame
//! [[events]]
//! at_s = 3.0
//! ground_mu = { to = 0.2, over_s = 0.5 }               # the whole ground's mu ramps
//! [[events]]
//! at_s = 4.0
//! set = { id = "gains.lambda", to = 120.0 }            # any live registry parameter
//! [[events]]
//! at_s = 5.0
//! inject = "estimator"                                 # a NaN there: the run stops, named
//! [[events]]
//! at_s = 5.5
//! plan = [{ to_mps = 1.0, over_s = 2.0 }]              # a new speed plan from now
//! [[events]]
//! at_s = 6.0
//! patches = [{ from_m = 3.0, to_m = 5.0, mu = 0.1 }]   # the friction patches replaced
//! [[events]]
//! at_s = 6.5
//! drag = [40.0, 0.0, 0.0]      # a force held on the torso's CoM (N, world); [0, 0, 0] lets go
//! [[events]]
//! at_s = 7.0
//! steer = 0.5                  # a yaw-rate reference held (rad/s, + left); 0 lets go
//! ```

use crate::control::trajectory::Segment;
use crate::fault::Stage;
use crate::registry::{self, Apply, ParamId, Range, RangeError, Settings};
use crate::world::FrictionPatch;
use glam::DVec3;
use serde::Deserialize;

/// The largest push force (N): about 20 times the paper robot's weight, far past any fall.
pub const MAX_PUSH_N: f64 = 10_000.0;

/// The largest |yaw-rate reference| a plan's segment or a steer may ask for (rad/s): a turn
/// of radius 1 m at 5 m/s.
pub const MAX_YAW_RATE_RADPS: f64 = 5.0;

/// One scripted disturbance.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// When it starts (s, simulated, from the run's t = 0).
    pub at_s: f64,
    pub action: Action,
}

/// What an event does.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// A force on the torso's CoM (world frame, N) for `for_s`.
    Push { force_n: DVec3, for_s: f64 },
    /// The whole ground's mu goes linearly from its value at `at_s` to `to` over `over_s`
    /// (0: at once). The friction patches keep theirs, and the predictor's mu stays what the
    /// settings say: the robot is not told (a `set` of `slip.mu` tells it).
    GroundMu { to: f64, over_s: f64 },
    /// A registry parameter set to `to` by the registry's rules, as a slider would.
    Set { id: ParamId, to: f64 },
    /// A NaN written into a stage (one of [`INJECTABLE`]): the run stops with a fault naming
    /// that stage (`fault`), which is what the divergence checks' tests ask.
    Inject { stage: Stage },
    /// A new speed plan from now (the plan restarts from the current reference).
    Plan { segments: Vec<Segment> },
    /// The ground's friction patches replaced (the ground's own mu stays as it is).
    Patches { patches: Vec<FrictionPatch> },
    /// A force held on the torso's CoM (world frame, N) until the next drag (zero lets go):
    /// the window's mouse drag, as the force it became.
    Drag { force_n: DVec3 },
    /// A yaw-rate reference (rad/s, + turns left) added to the plan's until the next steer
    /// (zero lets go): the window's steering keys.
    Steer { yaw_rate_radps: f64 },
}

/// The stages an `inject` event can write a NaN into: the measured sensors, the estimator's
/// and the torso controller's memories, the applied torques and the force on the torso.
pub const INJECTABLE: [Stage; 5] = [
    Stage::Sensors,
    Stage::Estimator,
    Stage::Torso,
    Stage::Motors,
    Stage::Physics,
];

impl Event {
    /// When its effect ends (s): the push's end, the ramp's end, its start for a set.
    pub fn end_s(&self) -> f64 {
        match self.action {
            Action::Push { for_s, .. } => self.at_s + for_s,
            Action::GroundMu { over_s, .. } => self.at_s + over_s,
            _ => self.at_s,
        }
    }

    /// The event as the scenario file writes it (one `[[events]]` table).
    pub fn to_toml(&self) -> toml::Table {
        let mut t = toml::Table::new();
        t.insert("at_s".into(), toml::Value::Float(self.at_s));
        let vec3 = |v: DVec3| toml::Value::try_from(v.to_array()).expect("three floats");
        let (key, value) = match &self.action {
            Action::Push { force_n, for_s } => {
                let mut p = toml::Table::new();
                p.insert("force_n".into(), vec3(*force_n));
                p.insert("for_s".into(), toml::Value::Float(*for_s));
                ("push", toml::Value::Table(p))
            }
            Action::GroundMu { to, over_s } => {
                let mut r = toml::Table::new();
                r.insert("to".into(), toml::Value::Float(*to));
                r.insert("over_s".into(), toml::Value::Float(*over_s));
                ("ground_mu", toml::Value::Table(r))
            }
            Action::Set { id, to } => {
                let mut r = toml::Table::new();
                r.insert("id".into(), toml::Value::String(id.param().id.into()));
                r.insert("to".into(), toml::Value::Float(*to));
                ("set", toml::Value::Table(r))
            }
            Action::Inject { stage } => ("inject", toml::Value::String(stage.name().into())),
            Action::Plan { segments } => (
                "plan",
                toml::Value::try_from(segments).expect("segments are plain numbers"),
            ),
            Action::Patches { patches } => (
                "patches",
                toml::Value::try_from(patches).expect("patches are plain numbers"),
            ),
            Action::Drag { force_n } => ("drag", vec3(*force_n)),
            Action::Steer { yaw_rate_radps } => ("steer", toml::Value::Float(*yaw_rate_radps)),
        };
        t.insert(key.into(), value);
        t
    }
}

/// An event as the scenario file writes it: `at_s` and exactly one action.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventToml {
    at_s: f64,
    push: Option<PushToml>,
    ground_mu: Option<RampToml>,
    set: Option<SetToml>,
    inject: Option<String>,
    plan: Option<Vec<Segment>>,
    patches: Option<Vec<FrictionPatch>>,
    drag: Option<[f64; 3]>,
    steer: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PushToml {
    force_n: [f64; 3],
    for_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RampToml {
    to: f64,
    #[serde(default)]
    over_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SetToml {
    id: String,
    to: f64,
}

fn bad(field: String, value: String, range: &str) -> RangeError {
    RangeError {
        field,
        value,
        range: range.into(),
    }
}

/// The file's events, each with exactly one action and a known parameter id; the ranges are
/// checked by [`validate`] once the settings are whole.
pub fn from_toml(events: Vec<EventToml>) -> Result<Vec<Event>, RangeError> {
    events
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            let at_s = e.at_s;
            let mut actions = actions_of(i, e)?;
            if actions.len() != 1 {
                return Err(bad(
                    format!("events[{i}]"),
                    format!("{} actions", actions.len()),
                    "exactly one of push, ground_mu, set, inject, plan, patches, drag, steer",
                ));
            }
            Ok(Event {
                at_s,
                action: actions.remove(0),
            })
        })
        .collect()
}

/// Every action an event's table names (one, when it is right).
fn actions_of(i: usize, e: EventToml) -> Result<Vec<Action>, RangeError> {
    let mut actions = Vec::new();
    if let Some(p) = e.push {
        actions.push(Action::Push {
            force_n: DVec3::from_array(p.force_n),
            for_s: p.for_s,
        });
    }
    if let Some(r) = e.ground_mu {
        actions.push(Action::GroundMu {
            to: r.to,
            over_s: r.over_s,
        });
    }
    if let Some(name) = e.inject {
        let stage = Stage::from_name(&name)
            .filter(|s| INJECTABLE.contains(s))
            .ok_or_else(|| {
                bad(
                    format!("events[{i}].inject"),
                    format!("\"{name}\""),
                    &format!("one of {}", INJECTABLE.map(|s| s.name()).join(", ")),
                )
            })?;
        actions.push(Action::Inject { stage });
    }
    if let Some(s) = e.set {
        let id = registry::lookup(&s.id).ok_or_else(|| {
            bad(
                format!("events[{i}].set.id"),
                format!("\"{}\"", s.id),
                "a registry parameter's id (docs/reference.md lists them)",
            )
        })?;
        actions.push(Action::Set { id, to: s.to });
    }
    if let Some(segments) = e.plan {
        actions.push(Action::Plan { segments });
    }
    if let Some(patches) = e.patches {
        actions.push(Action::Patches { patches });
    }
    if let Some(f) = e.drag {
        actions.push(Action::Drag {
            force_n: DVec3::from_array(f),
        });
    }
    if let Some(yaw_rate_radps) = e.steer {
        actions.push(Action::Steer { yaw_rate_radps });
    }
    Ok(actions)
}

/// A speed plan's segments in their ranges (`field` names the list: `reference.segments`).
pub fn check_segments(field: &str, segments: &[Segment]) -> Result<(), RangeError> {
    for (i, seg) in segments.iter().enumerate() {
        Range::closed(-20.0, 20.0).check(&format!("{field}[{i}].to_mps"), seg.to_mps)?;
        Range::open_min(0.0, 3600.0).check(&format!("{field}[{i}].over_s"), seg.over_s)?;
        Range::closed(-MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS)
            .check(&format!("{field}[{i}].yaw_rate_radps"), seg.yaw_rate_radps)?;
    }
    Ok(())
}

/// Friction patches in their ranges (`field` names the list: `ground.patch`).
pub fn check_patches(field: &str, patches: &[FrictionPatch]) -> Result<(), RangeError> {
    for (i, p) in patches.iter().enumerate() {
        Range::open_min(0.0, 10.0).check(&format!("{field}[{i}].mu"), p.mu)?;
        Range::closed(-1e6, 1e6).check(&format!("{field}[{i}].from_m"), p.from_m)?;
        Range::closed(p.from_m, 1e6).check(&format!("{field}[{i}].to_m (>= from_m)"), p.to_m)?;
    }
    Ok(())
}

/// A force's size: finite and at most [`MAX_PUSH_N`].
fn check_force(field: String, force_n: DVec3) -> Result<(), RangeError> {
    let n = force_n.length();
    if !n.is_finite() || n > MAX_PUSH_N {
        return Err(bad(
            field,
            format!("{force_n:?}"),
            &format!("finite, |F| <= {MAX_PUSH_N} N"),
        ));
    }
    Ok(())
}

/// Every event inside the run and its ranges: a time in [0, duration_s), a push's force
/// finite and at most [`MAX_PUSH_N`], over a time that ends within the run; a ramp's mu in
/// the ground's range, over a time >= 0; a set's value in its parameter's range, for a
/// parameter that applies live (one that applies at reset cannot change during a run).
pub fn validate(s: &Settings) -> Result<(), RangeError> {
    let d = s.duration_s;
    let ground_range = registry::ids::GROUND_MU.param().range;
    for (i, e) in s.events.iter().enumerate() {
        let f = |name: &str| format!("events[{i}].{name}");
        Range::closed(0.0, f64::MAX).check(&f("at_s"), e.at_s)?;
        if e.at_s >= d {
            return Err(bad(
                f("at_s"),
                format!("{}", e.at_s),
                &format!("[0, duration_s = {d})"),
            ));
        }
        match &e.action {
            Action::Push { force_n, for_s } => {
                check_force(f("push.force_n"), *force_n)?;
                Range::open_min(0.0, d - e.at_s).check(&f("push.for_s"), *for_s)?;
            }
            Action::GroundMu { to, over_s } => {
                ground_range.check(&f("ground_mu.to"), *to)?;
                Range::closed(0.0, 3600.0).check(&f("ground_mu.over_s"), *over_s)?;
            }
            Action::Plan { segments } => {
                if segments.is_empty() {
                    return Err(bad(
                        f("plan"),
                        "[]".into(),
                        "a list of at least one { to_mps, over_s }",
                    ));
                }
                check_segments(&f("plan"), segments)?;
            }
            Action::Patches { patches } => check_patches(&f("patches"), patches)?,
            Action::Drag { force_n } => check_force(f("drag"), *force_n)?,
            Action::Steer { yaw_rate_radps } => {
                Range::closed(-MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS)
                    .check(&f("steer"), *yaw_rate_radps)?
            }
            Action::Set { id, to } => {
                let (id, to) = (*id, *to);
                let p = id.param();
                if p.apply == Apply::Reset {
                    return Err(bad(
                        f("set.id"),
                        format!("\"{}\"", p.id),
                        "a parameter that applies while running (this one applies at reset: \
                         set it in the scenario instead)",
                    ));
                }
                p.range.check(&f("set.to"), to)?;
            }
            Action::Inject { .. } => {}
        }
    }
    // the sets in the order they play, on a copy: each within its bound given the others
    // (`slip.eps` below `slip.mu`, ...) as it will be then. Without sets there is nothing to
    // play, and no copy is made (this runs for every sweep point and tune candidate).
    if !s
        .events
        .iter()
        .any(|e| matches!(e.action, Action::Set { .. }))
    {
        return Ok(());
    }
    let mut trial = s.clone();
    for (i, e) in s.events.iter().enumerate() {
        if let Action::Set { id, to } = e.action {
            registry::set(&mut trial, id, to).map_err(|err| RangeError {
                field: format!("events[{i}].set.to ({})", err.field),
                ..err
            })?;
        }
    }
    Ok(())
}

/// The events in the order they start (a stable sort: equal times keep the file's order).
pub fn sorted(events: &[Event]) -> Vec<Event> {
    let mut v = events.to_vec();
    v.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
    v
}

/// The pushes' start times, in order (the disturbance-rejection metrics' windows).
pub fn push_times_s(events: &[Event]) -> Vec<f64> {
    sorted(events)
        .iter()
        .filter(|e| matches!(e.action, Action::Push { .. }))
        .map(|e| e.at_s)
        .collect()
}

/// A run's scripted disturbances as they play: which event is next, the pushes going on and
/// the ramp of the ground's mu.
#[derive(Debug, Clone, Default)]
pub struct Script {
    events: Vec<Event>,
    next: usize,
    /// Pushes going on: force and end time (s).
    pushes: Vec<(DVec3, f64)>,
    /// The ramp going on: start time, start mu, end mu, duration.
    ramp: Option<(f64, f64, f64, f64)>,
}

/// What the script asks of the tick at `t_s`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Due {
    /// The scripted force on the torso this tick (N, world).
    pub push_n: DVec3,
    /// The ground's mu this tick, when a ramp is going on or just set it.
    pub ground_mu: Option<f64>,
    /// Registry values to set now, in the file's order.
    pub sets: Vec<(ParamId, f64)>,
    /// A stage to write a NaN into this tick.
    pub inject: Option<Stage>,
    /// A speed plan to start now.
    pub plan: Option<Vec<Segment>>,
    /// Friction patches to put down now.
    pub patches: Option<Vec<FrictionPatch>>,
    /// A held force to change to now (N, world).
    pub drag_n: Option<DVec3>,
    /// A held yaw-rate reference to change to now (rad/s).
    pub steer_radps: Option<f64>,
}

impl Script {
    pub fn new(events: &[Event]) -> Script {
        Script {
            events: sorted(events),
            ..Default::default()
        }
    }

    /// Whether there is nothing to play (no events, no push going on): the tick need not ask.
    pub fn is_empty(&self) -> bool {
        self.events.is_empty() && self.pushes.is_empty()
    }

    /// A push from outside the script (the window's), starting at `t_s`: it joins the
    /// scripted ones and ends as they do, so that a window's push saved as an event replays
    /// on the same ticks.
    pub fn push_now(&mut self, t_s: f64, force_n: DVec3, for_s: f64) {
        self.pushes.push((force_n, t_s + for_s));
    }

    /// The tick at `t_s`, the ground's mu being `ground_mu` before it: starts the events due
    /// by then, and returns the push, the ground's mu and the sets for this tick.
    pub fn tick(&mut self, t_s: f64, ground_mu: f64) -> Due {
        let mut due = Due::default();
        // a tick's time is a multiple of dt, summed: a tolerance far below dt
        let eps = 1e-9;
        while let Some(e) = self.events.get(self.next) {
            if e.at_s > t_s + eps {
                break;
            }
            self.next += 1;
            match e.action.clone() {
                Action::Push { force_n, for_s } => self.pushes.push((force_n, e.at_s + for_s)),
                Action::GroundMu { to, over_s } => {
                    let from = self.ramp.map_or(ground_mu, |r| ramp_at(r, t_s));
                    self.ramp = Some((e.at_s, from, to, over_s));
                }
                Action::Set { id, to } => due.sets.push((id, to)),
                Action::Inject { stage } => due.inject = Some(stage),
                Action::Plan { segments } => due.plan = Some(segments),
                Action::Patches { patches } => due.patches = Some(patches),
                Action::Drag { force_n } => due.drag_n = Some(force_n),
                Action::Steer { yaw_rate_radps } => due.steer_radps = Some(yaw_rate_radps),
            }
        }
        self.pushes.retain(|&(_, until)| t_s < until - eps);
        due.push_n = self.pushes.iter().map(|(f, _)| *f).sum();
        if let Some(r) = self.ramp {
            due.ground_mu = Some(ramp_at(r, t_s));
            if t_s >= r.0 + r.3 - eps {
                self.ramp = None;
            }
        }
        due
    }
}

/// The ramp's mu at `t_s`.
fn ramp_at((t0, from, to, over_s): (f64, f64, f64, f64), t_s: f64) -> f64 {
    if over_s <= 0.0 {
        return to;
    }
    let u = ((t_s - t0) / over_s).clamp(0.0, 1.0);
    from + u * (to - from)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn push(at_s: f64, fx: f64, for_s: f64) -> Event {
        Event {
            at_s,
            action: Action::Push {
                force_n: DVec3::new(fx, 0.0, 0.0),
                for_s,
            },
        }
    }

    #[test]
    fn pushes_add_up_and_end_on_their_tick() {
        let dt = 0.001;
        let mut s = Script::new(&[push(0.010, 10.0, 0.005), push(0.012, 5.0, 0.002)]);
        let forces: Vec<f64> = (0..20)
            .map(|k| s.tick(k as f64 * dt, 1.0).push_n.x)
            .collect();
        // 10 N over ticks 10..15, 5 N over ticks 12..14
        let expect = [0.0; 10]
            .iter()
            .chain(&[10.0, 10.0, 15.0, 15.0, 10.0])
            .chain(&[0.0; 5])
            .copied()
            .collect::<Vec<_>>();
        assert_eq!(forces, expect);
    }

    #[test]
    fn a_ramp_goes_linearly_and_a_second_starts_where_the_first_is() {
        let ramp = |at_s, to, over_s| Event {
            at_s,
            action: Action::GroundMu { to, over_s },
        };
        let mut s = Script::new(&[ramp(1.0, 0.2, 1.0), ramp(1.5, 1.0, 0.0)]);
        assert_eq!(s.tick(0.5, 1.0).ground_mu, None);
        assert!((s.tick(1.0, 1.0).ground_mu.unwrap() - 1.0).abs() < 1e-12);
        assert!((s.tick(1.25, 1.0).ground_mu.unwrap() - 0.8).abs() < 1e-12);
        // the second, at once: from 0.6 (where the first is at 1.5 s) to 1.0
        assert_eq!(s.tick(1.5, 0.6).ground_mu, Some(1.0));
        assert_eq!(s.tick(1.6, 1.0).ground_mu, None);
    }

    #[test]
    fn exactly_one_action_and_a_known_id() {
        let parse = |text: &str| -> Result<Vec<Event>, RangeError> {
            #[derive(Deserialize)]
            struct F {
                events: Vec<EventToml>,
            }
            from_toml(toml::from_str::<F>(text).unwrap().events)
        };
        let two = "[[events]]\nat_s = 1.0\npush = { force_n = [1.0, 0.0, 0.0], for_s = 0.1 }\nground_mu = { to = 0.5 }";
        let e = parse(two).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.value.as_str()),
            ("events[0]", "2 actions")
        );
        let none = "[[events]]\nat_s = 1.0";
        assert_eq!(parse(none).unwrap_err().value, "0 actions");
        let typo = "[[events]]\nat_s = 1.0\nset = { id = \"gains.lamda\", to = 3.0 }";
        assert_eq!(parse(typo).unwrap_err().field, "events[0].set.id");
        let ok = "[[events]]\nat_s = 1.0\nset = { id = \"gains.lambda\", to = 3.0 }";
        assert!(matches!(parse(ok).unwrap()[0].action, Action::Set { to, .. } if to == 3.0));
    }
}
