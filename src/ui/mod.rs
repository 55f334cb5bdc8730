//! The window's panels: a slider for every registry parameter, run controls, live plots,
//! status. UI code edits one draft of the settings ([`UiState::draft`]) with the registry's
//! rules and returns intent [`Command`]s (set parameter id to value, replace the plan, push,
//! ...); it never steps the simulation itself (egui's demo backend panel, rapier's testbed
//! `RunMode`).

mod ab;
mod plots;
mod sweep;
mod tune;
pub use ab::score_table;
pub use plots::{decimate_min_max, plots};
pub use sweep::SweepView;
pub use tune::{TuneForm, TuneView};

use crate::control::trajectory::Segment;
use crate::live::{Command, Feed, RunState, Snapshot, HISTORY_S};
use crate::registry::{self, ids, Apply, Group, Kind, Param, ParamId, Settings, PARAMS};
use crate::signals::Sample;
use crate::world::{FrictionPatch, Profile};
use egui::{Color32, RichText, Ui};
use std::collections::VecDeque;

/// The plots' data: samples and replanning times of the last [`HISTORY_S`] seconds.
#[derive(Debug, Clone, Default)]
pub struct History {
    pub samples: VecDeque<Sample>,
    /// Robot A's samples while settings are pinned (drawn dashed beside B's).
    pub samples_a: VecDeque<Sample>,
    pub replans: VecDeque<f64>,
}

impl History {
    /// Takes in what the simulation fed since the last frame.
    pub fn extend(&mut self, feed: impl IntoIterator<Item = Feed>) {
        for f in feed {
            match f {
                Feed::Sample(s) => self.samples.push_back(*s),
                Feed::SampleA(s) => self.samples_a.push_back(*s),
                Feed::Replan(t) => self.replans.push_back(t),
                Feed::Reset => {
                    self.samples.clear();
                    self.samples_a.clear();
                    self.replans.clear();
                }
            }
        }
        let Some(now) = self.samples.back().map(|s| s.t_s) else {
            return;
        };
        while self
            .samples
            .front()
            .is_some_and(|s| s.t_s < now - HISTORY_S)
        {
            self.samples.pop_front();
        }
        while self
            .samples_a
            .front()
            .is_some_and(|s| s.t_s < now - HISTORY_S)
        {
            self.samples_a.pop_front();
        }
        while self.replans.front().is_some_and(|&t| t < now - HISTORY_S) {
            self.replans.pop_front();
        }
    }
}

/// What the panels edit between frames: the draft of the settings and the form fields.
#[derive(Debug, Clone)]
pub struct UiState {
    /// The one draft: every registry value as the UI has set it (the simulation applies the
    /// same rules to the same commands, so the two agree).
    pub draft: Settings,
    /// The scenario's values, for the "default" buttons.
    pub defaults: Settings,
    pub push_n: f64,
    pub push_s: f64,
    pub new_patch: FrictionPatch,
    pub preset_path: String,
    pub preset_name: Option<String>,
    pub scenario_path: String,
    /// Where "save run as scenario" writes the session's recording.
    pub recording_path: String,
    pub history: History,
    /// The plots' history while frozen.
    pub frozen: Option<History>,
    pub show_help: bool,
    pub message: Option<String>,
    pub speed: f64,
    /// The yaw rate the arrow keys ask for now (rad/s, + left).
    pub steer_radps: f64,
    pub rerun_on: bool,
    /// Stream every N-th control tick to Rerun.
    pub rerun_every: u64,
    /// While A is pinned: its ghost drawn beside B rather than over it.
    pub ghost_beside: bool,
    /// Whether the robot has meshes of its own (then the toolbar offers the collision view).
    pub robot_has_meshes: bool,
    /// The collision shapes drawn instead of the robot's meshes.
    pub collision_shapes: bool,
    /// The next tune's parameters, budget and cost.
    pub tune: TuneForm,
    /// The sweep opened in the window.
    pub sweep: SweepView,
}

impl UiState {
    /// The panels for a scenario whose settings are `settings` (its file's values: `defaults`).
    pub fn new(settings: &Settings, defaults: &Settings, scenario_path: &str) -> Self {
        // the plan's fastest segment: what the target-speed slider starts at
        UiState {
            draft: settings.clone(),
            defaults: defaults.clone(),
            push_n: 150.0,
            push_s: 0.2,
            new_patch: FrictionPatch {
                from_m: 2.0,
                to_m: 4.0,
                mu: 0.15,
            },
            preset_path: "assets/presets/paper.toml".into(),
            preset_name: None,
            scenario_path: scenario_path.into(),
            recording_path: "out/session.toml".into(),
            history: History::default(),
            frozen: None,
            show_help: false,
            message: None,
            speed: 1.0,
            steer_radps: 0.0,
            rerun_on: false,
            rerun_every: 1,
            ghost_beside: false,
            robot_has_meshes: false,
            collision_shapes: false,
            tune: TuneForm::default(),
            sweep: SweepView::at("out/sweep/sweep.csv"),
        }
    }

    /// Sets `id` in the draft with the registry's rules and returns the command that does the
    /// same in the simulation (or shows why not).
    pub fn set(&mut self, id: ParamId, v: f64) -> Option<Command> {
        match registry::set(&mut self.draft, id, v) {
            Ok(_) => Some(Command::Set(id, v)),
            Err(e) => {
                self.message = Some(e.to_string());
                None
            }
        }
    }
}

/// Panel-level requests the app handles itself (files, Rerun).
#[derive(Debug, Clone, PartialEq)]
pub enum AppRequest {
    SavePreset(String),
    LoadPreset(String),
    LoadScenario(String),
    /// Save the run since its start (the last reset) as a scenario that replays it.
    SaveRecording(String),
    /// Stream to Rerun (every N-th tick), or stop.
    Rerun(Option<u64>),
    /// Start a tune in the background on the current scenario with the sliders' values.
    StartTune(TuneForm),
    CancelTune,
    /// Pin the current settings as A, then set these values (a tune's best, a sweep's cell)
    /// for B.
    ApplyValues(Vec<(ParamId, f64)>),
    /// Read a `sweep.csv` into the sweep view.
    OpenSweep(String),
}

/// The tooltip of a parameter: what it does, its symbol and equation, its range, when it
/// applies.
fn tooltip(p: &Param, allowed: &str) -> String {
    let mut t = p.tip.to_string();
    if !p.symbol.is_empty() {
        t.push_str(&format!("\n{} ({})", p.symbol, p.id));
    } else {
        t.push_str(&format!("\n{}", p.id));
    }
    if !p.equation.is_empty() {
        t.push_str(&format!(", {}", p.equation));
    }
    t.push_str(&format!("\nallowed {allowed}"));
    if p.apply == Apply::Reset {
        t.push_str("\napplies on reset");
    }
    t
}

/// One registry parameter's row: a slider over its usual range (log where the registry says),
/// a number field for exact values within the allowed range, the unit, a tooltip, a reset
/// button. Switches are checkboxes. Returns the new value when the user changed it.
pub fn param_row(ui: &mut Ui, id: ParamId, draft: &Settings, default: f64) -> Option<f64> {
    let p = id.param();
    let tip = tooltip(p, &p.describe_allowed(draft));
    let v = draft.get(id);
    let new = ui
        .horizontal(|ui| match p.kind {
            Kind::Choice(names) => choice_widget(ui, p, names, &tip, v),
            Kind::Switch => switch_widget(ui, p, &tip, v),
            _ => number_widgets(ui, p, p.allowed(draft), &tip, v, default),
        })
        .inner;
    new.filter(|&n| n != v)
}

/// A choice parameter's list; the chosen index when it changed.
fn choice_widget(ui: &mut Ui, p: &Param, names: &[&str], tip: &str, v: f64) -> Option<f64> {
    let mut i = v.round().max(0.0) as usize;
    let before = i;
    egui::ComboBox::from_label(p.label)
        .selected_text(names.get(i).copied().unwrap_or(""))
        .show_ui(ui, |ui| {
            for (k, name) in names.iter().enumerate() {
                ui.selectable_value(&mut i, k, *name);
            }
        })
        .response
        .on_hover_text(tip);
    on_reset_label(ui, p);
    (i != before).then_some(i as f64)
}

/// A switch's checkbox; 1 or 0 when it changed.
fn switch_widget(ui: &mut Ui, p: &Param, tip: &str, v: f64) -> Option<f64> {
    let mut on = v != 0.0;
    let changed = ui.checkbox(&mut on, p.label).on_hover_text(tip).changed();
    on_reset_label(ui, p);
    changed.then_some(if on { 1.0 } else { 0.0 })
}

/// A number's slider over its usual range, its field over the allowed range and its default
/// button; the new value when one of them changed it.
fn number_widgets(
    ui: &mut Ui,
    p: &Param,
    allowed: registry::Range,
    tip: &str,
    mut v: f64,
    default: f64,
) -> Option<f64> {
    let mut changed = false;
    let sweep = (
        allowed.clamp(p.slider.0),
        allowed.clamp(p.slider.1).max(allowed.clamp(p.slider.0)),
    );
    let mut s = v.clamp(sweep.0, sweep.1);
    let mut slider = egui::Slider::new(&mut s, sweep.0..=sweep.1)
        .text(p.label)
        .show_value(false)
        .logarithmic(p.log);
    if p.kind == Kind::Count {
        slider = slider.integer();
    }
    if ui.add(slider).on_hover_text(tip).changed() {
        v = s;
        changed = true;
    }
    let lo = allowed.clamp(allowed.min);
    let hi = allowed.clamp(allowed.max);
    let mut field = egui::DragValue::new(&mut v)
        .range(lo..=hi)
        .speed(((sweep.1 - sweep.0) / 300.0).max(1e-4));
    if !p.unit.is_empty() && p.unit != "1" {
        field = field.suffix(format!(" {}", p.unit));
    }
    if p.kind == Kind::Count {
        field = field.fixed_decimals(0);
    }
    changed |= ui.add(field).on_hover_text(tip).changed();
    on_reset_label(ui, p);
    if ui
        .small_button("default")
        .on_hover_text(format!("back to the scenario's {}", p.format(default)))
        .clicked()
    {
        v = default;
        changed = true;
    }
    changed.then_some(v)
}

/// "on reset" beside a parameter that applies at the next reset.
fn on_reset_label(ui: &mut Ui, p: &Param) {
    if p.apply == Apply::Reset {
        ui.label(RichText::new("on reset").small().weak())
            .on_hover_text("applies at the next reset (R)");
    }
}

/// Every registry parameter of `group`, as rows; returns the commands.
fn group_rows(ui: &mut Ui, st: &mut UiState, group: Group) -> Vec<Command> {
    let mut out = Vec::new();
    for id in ParamId::all().filter(|id| id.param().group == group) {
        let default = st.defaults.get(id);
        if let Some(v) = param_row(ui, id, &st.draft, default) {
            out.extend(st.set(id, v));
        }
    }
    out
}

/// The left panel: every registry parameter by group, the plan, disturbances, files.
/// Returns the commands for the simulation.
pub fn settings_panel(
    ui: &mut Ui,
    st: &mut UiState,
    tune: Option<&TuneView>,
    requests: &mut Vec<AppRequest>,
) -> Vec<Command> {
    let mut out = Vec::new();
    egui::ScrollArea::vertical().show(ui, |ui| {
        // first: one line closed, and what it moves is right below it
        egui::CollapsingHeader::new("Tune (in the background)")
            .default_open(tune.is_some())
            .show(ui, |ui| tune::tune_rows(ui, st, tune, requests));
        egui::CollapsingHeader::new("Sweep map")
            .default_open(false)
            .show(ui, |ui| sweep::sweep_rows(ui, st, requests));
        ui.heading("Controller");
        for group in Group::ALL {
            // the sensors and motors start closed: the paper's setting needs none of them,
            // and their long units would widen the panel
            egui::CollapsingHeader::new(group.title())
                .default_open(group != Group::Hardware)
                .show(ui, |ui| {
                    out.extend(group_rows(ui, st, group));
                    if group == Group::Reference {
                        out.extend(plan_rows(ui, st));
                    }
                });
        }
        egui::CollapsingHeader::new("Disturbances")
            .default_open(false)
            .show(ui, |ui| out.extend(disturbance_rows(ui, st)));
        egui::CollapsingHeader::new("Presets and files")
            .default_open(false)
            .show(ui, |ui| file_rows(ui, st, requests));
    });
    debug_assert!(PARAMS.iter().all(|p| Group::ALL.contains(&p.group)));
    out
}

/// A free number with a slider (the disturbances' fields, which are not registry
/// parameters: they are what the next command will carry).
fn number_row(
    ui: &mut Ui,
    label: &str,
    unit: &str,
    tip: &str,
    v: &mut f64,
    sweep: (f64, f64),
) -> bool {
    ui.horizontal(|ui| {
        let r = ui
            .add(
                egui::Slider::new(v, sweep.0..=sweep.1)
                    .text(label)
                    .show_value(false),
            )
            .on_hover_text(tip);
        let d = ui
            .add(
                egui::DragValue::new(v)
                    .range(sweep.0..=sweep.1)
                    .speed((sweep.1 - sweep.0) / 300.0)
                    .suffix(format!(" {unit}")),
            )
            .on_hover_text(tip);
        r.changed() || d.changed()
    })
    .inner
}

/// The speed plan's button: one quintic to the target (the registry's `reference.target_mps`
/// and `reference.ramp_s`, whose rows are above it) in place of the whole plan.
fn plan_rows(ui: &mut Ui, st: &mut UiState) -> Vec<Command> {
    if ui
        .button("go to target")
        .on_hover_text("replace the plan with one quintic from the current reference")
        .clicked()
    {
        let segments = vec![Segment {
            to_mps: st.draft.get(ids::TARGET_MPS),
            over_s: st.draft.get(ids::RAMP_S),
            yaw_rate_radps: 0.0,
        }];
        st.draft.controller.reference.segments = segments.clone();
        return vec![Command::Plan(segments)];
    }
    Vec::new()
}

fn disturbance_rows(ui: &mut Ui, st: &mut UiState) -> Vec<Command> {
    let mut out = Vec::new();
    number_row(
        ui,
        "push force",
        "N",
        "horizontal force on the torso's CoM (negative pushes back)",
        &mut st.push_n,
        (-600.0, 600.0),
    );
    number_row(
        ui,
        "push time",
        "s",
        "how long the push lasts",
        &mut st.push_s,
        (0.01, 1.0),
    );
    if ui.button("push").on_hover_text("P").clicked() {
        out.push(push(st));
    }
    ui.separator();
    ui.label("friction patch (x from, to, mu)");
    let patches = &mut st.draft.ground.patches;
    let mut changed = false;
    ui.horizontal(|ui| {
        let p = &mut st.new_patch;
        ui.add(egui::DragValue::new(&mut p.from_m).speed(0.1).suffix(" m"))
            .on_hover_text("patch start x");
        ui.add(egui::DragValue::new(&mut p.to_m).speed(0.1).suffix(" m"))
            .on_hover_text("patch end x");
        ui.add(
            egui::DragValue::new(&mut p.mu)
                .speed(0.01)
                .range(0.01..=10.0),
        )
        .on_hover_text("patch mu");
        if ui.button("add patch").clicked() && p.to_m > p.from_m {
            patches.push(*p);
            changed = true;
        }
    });
    let mut remove = None;
    for (i, p) in patches.iter().enumerate() {
        ui.horizontal(|ui| {
            ui.label(format!(
                "{:.1} .. {:.1} m, mu {:.2}",
                p.from_m, p.to_m, p.mu
            ));
            if ui.small_button("remove").clicked() {
                remove = Some(i);
            }
        });
    }
    if let Some(i) = remove {
        patches.remove(i);
        changed = true;
    }
    if changed {
        out.push(Command::Patches(patches.clone()));
    }
    out
}

fn push(st: &UiState) -> Command {
    Command::Push {
        force_n: glam::DVec3::new(st.push_n, 0.0, 0.0),
        duration_s: st.push_s,
    }
}

fn file_rows(ui: &mut Ui, st: &mut UiState, requests: &mut Vec<AppRequest>) {
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut st.preset_path).desired_width(170.0))
            .on_hover_text("preset file: the [gains] and [slip] tables (not the predictor's mu)");
        if ui.button("save").clicked() {
            requests.push(AppRequest::SavePreset(st.preset_path.clone()));
        }
        if ui.button("load").clicked() {
            requests.push(AppRequest::LoadPreset(st.preset_path.clone()));
        }
    });
    ui.label(format!(
        "preset: {}",
        st.preset_name.as_deref().unwrap_or("(scenario's gains)")
    ));
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut st.scenario_path).desired_width(170.0))
            .on_hover_text("scenario file");
        if ui.button("open scenario").clicked() {
            requests.push(AppRequest::LoadScenario(st.scenario_path.clone()));
        }
    });
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut st.recording_path).desired_width(170.0))
            .on_hover_text(
                "the run since the last reset as a scenario file: its settings then, and every \
                 push, drag, slider, patch, plan and steer since as [[events]]; \
                 `wlr-studio run FILE` replays it tick for tick",
            );
        if ui.button("save run as scenario").clicked() {
            requests.push(AppRequest::SaveRecording(st.recording_path.clone()));
        }
    });
}

/// The toolbar: run controls, speed, Rerun. Keyboard shortcuts are handled here too.
pub fn toolbar(
    ui: &mut Ui,
    st: &mut UiState,
    view: &Snapshot,
    requests: &mut Vec<AppRequest>,
) -> Vec<Command> {
    let mut out = Vec::new();
    let keys = Keys {
        typing: ui.ctx().egui_wants_keyboard_input(),
    };
    ui.horizontal(|ui| {
        run_controls(ui, keys, view.state == RunState::Running, &mut out);
        ui.separator();
        speed_control(ui, st, keys, &mut out);
        if keys.pressed(ui, egui::Key::P) {
            out.push(push(st));
        }
        // steering (beyond the paper): the arrows set a yaw rate while held
        let steer = STEER_RATE_RADPS
            * (f64::from(u8::from(keys.held(ui, egui::Key::ArrowLeft)))
                - f64::from(u8::from(keys.held(ui, egui::Key::ArrowRight))));
        if steer != st.steer_radps {
            st.steer_radps = steer;
            out.push(Command::Steer(steer));
        }
        ui.separator();
        ab::controls(ui, st, keys, view, &mut out);
        ui.separator();
        realistic_toggle(ui, st, keys, &mut out);
        ui.separator();
        if st.robot_has_meshes {
            ui.checkbox(&mut st.collision_shapes, "collision")
                .on_hover_text(
                    "C: the collision shapes (what the simulation touches) instead of the meshes",
                );
            if keys.pressed(ui, egui::Key::C) {
                st.collision_shapes = !st.collision_shapes;
            }
            ui.separator();
        }
        rerun_controls(ui, st, requests);
        if ui.button("help").on_hover_text("H").clicked()
            || keys.pressed(ui, egui::Key::H)
            || keys.pressed(ui, egui::Key::F1)
        {
            st.show_help = !st.show_help;
        }
    });
    out
}

/// The keyboard, for shortcuts: silent while a text field has the focus.
#[derive(Clone, Copy)]
struct Keys {
    typing: bool,
}

impl Keys {
    fn pressed(self, ui: &Ui, k: egui::Key) -> bool {
        !self.typing && ui.input(|i| i.key_pressed(k))
    }

    fn held(self, ui: &Ui, k: egui::Key) -> bool {
        !self.typing && ui.input(|i| i.key_down(k))
    }
}

/// Play or pause, one step, reset.
fn run_controls(ui: &mut Ui, keys: Keys, running: bool, out: &mut Vec<Command>) {
    if ui
        .button(if running { "pause" } else { "play" })
        .on_hover_text("Space")
        .clicked()
        || keys.pressed(ui, egui::Key::Space)
    {
        out.push(if running {
            Command::Pause
        } else {
            Command::Play
        });
    }
    if ui
        .button("step")
        .on_hover_text("S: one control tick while paused")
        .clicked()
        || keys.pressed(ui, egui::Key::S)
    {
        out.push(Command::Pause);
        out.push(Command::Step);
    }
    if ui
        .button("reset")
        .on_hover_text("R: back to the start with the current settings")
        .clicked()
        || keys.pressed(ui, egui::Key::R)
    {
        out.push(Command::Reset);
    }
}

/// The simulation's speed against the wall clock: a list, and + and - to step through it.
fn speed_control(ui: &mut Ui, st: &mut UiState, keys: Keys, out: &mut Vec<Command>) {
    let speeds = [0.1, 0.25, 0.5, 1.0, 2.0, 4.0];
    let before = st.speed;
    egui::ComboBox::from_label("speed")
        .selected_text(format!("x{}", st.speed))
        .show_ui(ui, |ui| {
            for s in speeds {
                ui.selectable_value(&mut st.speed, s, format!("x{s}"));
            }
        });
    let i = speeds.iter().position(|&s| s == st.speed).unwrap_or(3);
    if keys.pressed(ui, egui::Key::Plus) || keys.pressed(ui, egui::Key::Equals) {
        st.speed = speeds[(i + 1).min(speeds.len() - 1)];
    }
    if keys.pressed(ui, egui::Key::Minus) {
        st.speed = speeds[i.saturating_sub(1)];
    }
    if st.speed != before {
        out.push(Command::Speed(st.speed));
    }
}

/// Beyond the paper: both hardware profiles at once, live (`hardware`), by a checkbox or N.
fn realistic_toggle(ui: &mut Ui, st: &mut UiState, keys: Keys, out: &mut Vec<Command>) {
    let (sensors, motors) = (ids::SENSORS_PROFILE, ids::MOTORS_PROFILE);
    let realistic = Profile::Realistic as usize as f64;
    let mut on = st.draft.get(sensors) == realistic && st.draft.get(motors) == realistic;
    let clicked = ui
        .checkbox(&mut on, REALISTIC_TOGGLE)
        .on_hover_text(
            "N: the realistic sensors (IMU noise and bias, encoder counts, sample rates, \
             delay) and motors (torque-speed limits, bandwidth, friction), applied live; \
             off: ideal, the paper's. Each value is in \"Sensors and motors\".",
        )
        .changed();
    let pressed = keys.pressed(ui, egui::Key::N);
    if pressed {
        on = !on;
    }
    if clicked || pressed {
        let v = if on {
            realistic
        } else {
            Profile::Ideal as usize as f64
        };
        out.extend(st.set(sensors, v));
        out.extend(st.set(motors, v));
    }
}

/// Streaming to Rerun: on or off, and every how many ticks.
fn rerun_controls(ui: &mut Ui, st: &mut UiState, requests: &mut Vec<AppRequest>) {
    if ui
        .checkbox(&mut st.rerun_on, "Rerun")
        .on_hover_text("stream every N-th control tick to a Rerun viewer (connect; spawn if none)")
        .changed()
    {
        requests.push(AppRequest::Rerun(st.rerun_on.then_some(st.rerun_every)));
    }
    ui.add_enabled(
        !st.rerun_on,
        egui::DragValue::new(&mut st.rerun_every)
            .range(1..=1000)
            .prefix("every "),
    )
    .on_hover_text("ticks per streamed row (1: every control tick, 1 kHz)");
}

/// The toolbar's checkbox for both hardware profiles.
pub const REALISTIC_TOGGLE: &str = "realistic hardware";

/// The yaw rate the arrow keys steer at (rad/s).
pub const STEER_RATE_RADPS: f64 = 0.5;

/// Shortcuts, for the help panel.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    ("S", "one control tick (pauses)"),
    ("R", "reset to the scenario's start, keeping the settings"),
    ("+ / -", "faster / slower (x0.1 .. x4)"),
    ("P", "push the torso (Disturbances)"),
    ("N", "realistic / ideal sensors and motors"),
    (
        "A",
        "pin the current settings as A (both start again; B follows the sliders)",
    ),
    ("U", "unpin A: one robot again"),
    ("G", "A's ghost beside B or over it"),
    (
        "C",
        "the collision shapes or the meshes (a robot with meshes)",
    ),
    (
        "Left / Right (held)",
        "steer: turn left / right at 0.5 rad/s",
    ),
    ("H, F1", "this help"),
    ("drag left", "pull the torso (a spring to the pointer)"),
    ("drag right", "orbit the camera"),
    ("drag middle, shift+drag", "pan"),
    ("wheel", "zoom"),
    ("double-click", "back to the side view, following"),
];

pub fn help_window(ctx: &egui::Context, st: &mut UiState) {
    egui::Window::new("Help")
        .open(&mut st.show_help)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for (k, what) in SHORTCUTS {
                    ui.monospace(*k);
                    ui.label(*what);
                    ui.end_row();
                }
            });
            ui.label("Hover a slider for its equation; type exact values in the number fields.");
        });
}

/// The status bar: time, real-time factor, frame rate, adapter, run state.
pub fn status_bar(
    ui: &mut Ui,
    view: &Snapshot,
    fps: Option<f64>,
    adapter: &str,
    st: &UiState,
) -> Vec<Command> {
    let mut out = Vec::new();
    ui.horizontal(|ui| {
        ui.monospace(format!("t {:7.3} s", view.t_s));
        ui.separator();
        let rtf_color =
            if view.state == RunState::Running && view.real_time_factor < 0.9 * view.speed {
                Color32::from_rgb(230, 120, 0)
            } else {
                ui.visuals().text_color()
            };
        ui.label(
            RichText::new(format!("real-time x{:.2}", view.real_time_factor)).color(rtf_color),
        )
        .on_hover_text("simulated seconds per wall-clock second over the last half second");
        ui.separator();
        ui.monospace(fps.map_or("stepped".to_string(), |f| format!("{f:5.1} fps")));
        ui.separator();
        ui.label(adapter);
        ui.separator();
        match &view.state {
            RunState::Running => {
                ui.label(RichText::new("running").color(Color32::from_rgb(40, 160, 70)));
            }
            RunState::Paused => {
                ui.label("paused");
            }
            RunState::Faulted(why) => {
                ui.label(
                    RichText::new(format!("stopped: {why}")).color(Color32::from_rgb(210, 50, 50)),
                );
                if ui.button("reset").clicked() {
                    out.push(Command::Reset);
                }
            }
        }
        if let Some(m) = view.message.as_ref().or(st.message.as_ref()) {
            ui.separator();
            ui.label(m);
        }
    });
    out
}
