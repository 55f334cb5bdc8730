//! The window's panels: sliders for every tunable value, run controls, live plots, status.
//! UI code edits a working copy of the settings and returns [`Command`]s; it never steps the
//! simulation itself (egui's demo backend panel, rapier's testbed `RunMode`).

use crate::control::params::{Range, GAIN_FIELDS};
use crate::control::trajectory::Segment;
use crate::control::ControllerConfig;
use crate::live::{Command, LiveView, RunState};
use crate::sim::FrictionPatch;
use egui::{Color32, RichText, Ui};
use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, VLine};

/// What the panels edit between frames (the working copy and the form fields).
#[derive(Debug, Clone)]
pub struct UiState {
    pub config: ControllerConfig,
    pub defaults: ControllerConfig,
    pub ground_mu: f64,
    pub default_ground_mu: f64,
    pub patches: Vec<FrictionPatch>,
    pub target_mps: f64,
    pub ramp_s: f64,
    pub push_n: f64,
    pub push_s: f64,
    pub new_patch: FrictionPatch,
    pub preset_path: String,
    pub preset_name: Option<String>,
    pub scenario_path: String,
    pub freeze_plots: bool,
    pub frozen: Option<LiveView>,
    pub show_help: bool,
    pub message: Option<String>,
    pub speed: f64,
    pub rerun_on: bool,
}

impl UiState {
    pub fn new(view: &LiveView, scenario_path: &str) -> Self {
        // the plan's fastest segment: what the target-speed slider starts at
        let last = view
            .config
            .reference
            .segments
            .iter()
            .copied()
            .max_by(|a, b| a.to_mps.abs().total_cmp(&b.to_mps.abs()))
            .unwrap_or(Segment {
                to_mps: 1.0,
                over_s: 3.0,
            });
        UiState {
            config: view.config.clone(),
            defaults: view.scenario.controller.clone(),
            ground_mu: view.ground_mu,
            default_ground_mu: view.scenario.ground.mu,
            patches: view.patches.clone(),
            target_mps: last.to_mps,
            ramp_s: last.over_s,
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
            freeze_plots: false,
            frozen: None,
            show_help: false,
            message: None,
            speed: 1.0,
            rerun_on: false,
        }
    }
}

/// Panel-level requests the app handles itself (files, Rerun).
#[derive(Debug, Clone, PartialEq)]
pub enum AppRequest {
    SavePreset(String),
    LoadPreset(String),
    LoadScenario(String),
    Rerun(bool),
}

/// The range a slider sweeps (a sensible part of the allowed range; exact values beyond it
/// are typed in the number field, clamped to the allowed range).
fn slider_range(name: &str, allowed: &Range) -> (f64, f64) {
    let (lo, hi) = match name {
        "lambda" => (1.0, 300.0),
        "boundary_layer" => (0.5, 60.0),
        "adapt_rate" => (0.0, 500.0),
        "c_max" => (0.0, 600.0),
        "c0" => (0.0, 600.0),
        "kp_z" => (0.0, 20000.0),
        "kd_z" => (0.0, 2000.0),
        "kp_pitch" => (0.0, 3000.0),
        "kd_pitch" => (0.0, 300.0),
        "k_g" => (0.0, 2.0),
        _ => (allowed.min, allowed.max),
    };
    (lo.max(allowed.min), hi.min(allowed.max))
}

/// One tunable value: a slider over its usual range, a number field for exact values within
/// the allowed range, the unit, a tooltip with the paper's equation, and a reset button.
/// Returns whether it changed.
#[allow(clippy::too_many_arguments)] // one call per slider, each argument a distinct fact
pub fn tunable(
    ui: &mut Ui,
    label: &str,
    unit: &str,
    tip: &str,
    v: &mut f64,
    sweep: (f64, f64),
    allowed: Range,
    default: f64,
) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        let lo = if allowed.min_exclusive {
            allowed.min + 1e-6 * (allowed.max - allowed.min).max(1e-6)
        } else {
            allowed.min
        };
        let mut s = v.clamp(sweep.0, sweep.1);
        let r = ui
            .add(
                egui::Slider::new(&mut s, sweep.0.max(lo)..=sweep.1)
                    .text(label)
                    .show_value(false),
            )
            .on_hover_text(tip);
        if r.changed() {
            *v = s;
            changed = true;
        }
        let d = ui
            .add(
                egui::DragValue::new(v)
                    .range(lo..=allowed.max)
                    .speed(((sweep.1 - sweep.0) / 300.0).max(1e-4))
                    .suffix(format!(" {unit}")),
            )
            .on_hover_text(format!("{tip}. Allowed {}", allowed.describe()));
        changed |= d.changed();
        if ui
            .small_button("default")
            .on_hover_text(format!("reset {label} to {default}"))
            .clicked()
        {
            *v = default;
            changed = true;
        }
    });
    changed
}

fn eq_tip(name: &str, eq: &str) -> String {
    let what = match name {
        "lambda" => "weight of the speed error in s = e' + lambda e",
        "boundary_layer" => "Delta: sat(s) is linear inside |s| < Delta",
        "adapt_rate" => "p: c-hat grows by p |s| per second",
        "c_max" => "M: the bound of c-hat",
        "c0" => "initial c-hat",
        "kp_z" => "height stiffness",
        "kd_z" => "height damping",
        "kp_pitch" => "pitch stiffness",
        "kd_pitch" => "pitch damping",
        "k_g" => "weight of G-hat's gravity part in the torque solver",
        _ => "",
    };
    format!("{eq}: {what}")
}

/// The left panel: every tunable value. Returns the commands for the simulation.
pub fn settings_panel(
    ui: &mut Ui,
    st: &mut UiState,
    requests: &mut Vec<AppRequest>,
) -> Vec<Command> {
    let mut out = Vec::new();
    let mut config_changed = false;
    let defaults = st.defaults.clone();
    egui::ScrollArea::vertical().show(ui, |ui| {
        ui.heading("Controller");
        let groups: [(&str, &[&str]); 3] = [
            (
                "Speed: adaptive sliding mode (Eq. 14-19)",
                &["lambda", "boundary_layer", "adapt_rate", "c_max", "c0"],
            ),
            (
                "Height and pitch: PD (Eq. 20-21)",
                &["kp_z", "kd_z", "kp_pitch", "kd_pitch"],
            ),
            ("Torque solver (Eq. 22)", &["k_g"]),
        ];
        for (title, names) in groups {
            egui::CollapsingHeader::new(title)
                .default_open(true)
                .show(ui, |ui| {
                    for name in names {
                        let (_, unit, range, eq) = GAIN_FIELDS
                            .iter()
                            .find(|f| f.0 == *name)
                            .copied()
                            .expect("a gain");
                        let default = defaults.gains.get(name).unwrap_or(0.0);
                        let mut allowed = range;
                        if *name == "c0" {
                            allowed.max = st.config.gains.c_max;
                        }
                        let v = st.config.gains.get_mut(name).expect("a gain");
                        if tunable(
                            ui,
                            name,
                            unit,
                            &eq_tip(name, eq),
                            v,
                            slider_range(name, &range),
                            allowed,
                            default,
                        ) {
                            config_changed = true;
                        }
                    }
                    if *names == ["lambda", "boundary_layer", "adapt_rate", "c_max", "c0"] {
                        config_changed |= ui
                            .checkbox(
                                &mut st.config.gains.accel_feedforward,
                                "acceleration feedforward m_b x_ref''",
                            )
                            .on_hover_text("beyond the paper: cuts the speed error tenfold")
                            .changed();
                    }
                    if names.contains(&"kp_pitch") {
                        config_changed |= ui
                            .checkbox(
                                &mut st.config.gains.moment_feedforward,
                                "cancel the hip force's pitch moment",
                            )
                            .on_hover_text(
                                "beyond the paper: removes the pitch error while accelerating",
                            )
                            .changed();
                    }
                });
        }
        st.config.gains.c0 = st.config.gains.c0.min(st.config.gains.c_max);

        egui::CollapsingHeader::new("Slippage and replanning (Eq. 23-30)")
            .default_open(true)
            .show(ui, |ui| {
                config_changed |= ui
                    .checkbox(
                        &mut st.config.slip.enabled,
                        "predictor replans the reference",
                    )
                    .changed();
                let mu_range = Range::open_min(0.0, 10.0);
                if tunable(
                    ui,
                    "ground mu",
                    "",
                    "the ground's Coulomb friction, applied to the simulation at once",
                    &mut st.ground_mu,
                    (0.02, 1.5),
                    mu_range,
                    st.default_ground_mu,
                ) {
                    out.push(Command::Ground {
                        mu: st.ground_mu,
                        patches: st.patches.clone(),
                    });
                    // the predictor assumes the ground's mu, keeping eps's share
                    let share = st.config.slip.eps / st.config.slip.mu;
                    st.config.slip.mu = st.ground_mu;
                    st.config.slip.eps = (share * st.ground_mu).min(0.999 * st.ground_mu);
                    config_changed = true;
                }
                let eps_allowed = Range::closed(0.0, 0.999 * st.config.slip.mu);
                config_changed |= tunable(
                    ui,
                    "eps",
                    "",
                    "Eq. 26: the predictor's margin, in [0, mu)",
                    &mut st.config.slip.eps,
                    (0.0, 0.999 * st.config.slip.mu),
                    eps_allowed,
                    (defaults.slip.eps / defaults.slip.mu * st.config.slip.mu)
                        .min(0.999 * st.config.slip.mu),
                );
                config_changed |= tunable(
                    ui,
                    "T_para",
                    "s",
                    "Eq. 28-29: duration of the deceleration phase",
                    &mut st.config.slip.t_para_s,
                    (0.1, 5.0),
                    Range::open_min(0.0, 60.0),
                    defaults.slip.t_para_s,
                );
                config_changed |= tunable(
                    ui,
                    "blend",
                    "s",
                    "beyond the paper: blend into x_bmax''; 0 is the paper's switch",
                    &mut st.config.slip.blend_s,
                    (0.0, 1.0),
                    Range::closed(0.0, 5.0),
                    defaults.slip.blend_s,
                );
            });

        egui::CollapsingHeader::new("Reference")
            .default_open(true)
            .show(ui, |ui| {
                let mut plan = false;
                plan |= tunable(
                    ui,
                    "target speed",
                    "m/s",
                    "the next quintic segment's target",
                    &mut st.target_mps,
                    (-5.0, 8.0),
                    Range::closed(-20.0, 20.0),
                    3.0,
                );
                plan |= tunable(
                    ui,
                    "ramp time",
                    "s",
                    "duration of the quintic to the target",
                    &mut st.ramp_s,
                    (0.5, 10.0),
                    Range::open_min(0.0, 3600.0),
                    3.0,
                );
                if ui
                    .button("go to target")
                    .on_hover_text("replace the plan with one quintic from the current reference")
                    .clicked()
                    || plan
                {
                    out.push(Command::Segments(vec![Segment {
                        to_mps: st.target_mps,
                        over_s: st.ramp_s,
                    }]));
                }
                let h_default = defaults.reference.height_m;
                config_changed |= tunable(
                    ui,
                    "height",
                    "m",
                    "nominal torso CoM height (Eq. 20's z_d)",
                    &mut st.config.reference.height_m,
                    (0.7, 1.2),
                    Range::closed(0.6, 1.24),
                    h_default,
                );
            });

        egui::CollapsingHeader::new("Disturbances")
            .default_open(false)
            .show(ui, |ui| {
                tunable(
                    ui,
                    "push force",
                    "N",
                    "horizontal force on the torso's CoM (negative pushes back)",
                    &mut st.push_n,
                    (-600.0, 600.0),
                    Range::closed(-5000.0, 5000.0),
                    150.0,
                );
                tunable(
                    ui,
                    "push time",
                    "s",
                    "how long the push lasts",
                    &mut st.push_s,
                    (0.01, 1.0),
                    Range::open_min(0.0, 10.0),
                    0.2,
                );
                if ui.button("push").on_hover_text("P").clicked() {
                    out.push(Command::Push {
                        force_n: glam::DVec3::new(st.push_n, 0.0, 0.0),
                        duration_s: st.push_s,
                    });
                }
                ui.separator();
                ui.label("friction patch (x from, to, mu)");
                ui.horizontal(|ui| {
                    ui.add(
                        egui::DragValue::new(&mut st.new_patch.from_m)
                            .speed(0.1)
                            .suffix(" m"),
                    )
                    .on_hover_text("patch start x");
                    ui.add(
                        egui::DragValue::new(&mut st.new_patch.to_m)
                            .speed(0.1)
                            .suffix(" m"),
                    )
                    .on_hover_text("patch end x");
                    ui.add(
                        egui::DragValue::new(&mut st.new_patch.mu)
                            .speed(0.01)
                            .range(0.01..=10.0),
                    )
                    .on_hover_text("patch mu");
                    if ui.button("add patch").clicked() && st.new_patch.to_m > st.new_patch.from_m {
                        st.patches.push(st.new_patch);
                        out.push(Command::Ground {
                            mu: st.ground_mu,
                            patches: st.patches.clone(),
                        });
                    }
                });
                let mut remove = None;
                for (i, p) in st.patches.iter().enumerate() {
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
                    st.patches.remove(i);
                    out.push(Command::Ground {
                        mu: st.ground_mu,
                        patches: st.patches.clone(),
                    });
                }
            });

        egui::CollapsingHeader::new("Presets and files")
            .default_open(false)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.add(egui::TextEdit::singleline(&mut st.preset_path).desired_width(170.0))
                        .on_hover_text("preset file ([gains] and [slip] tables)");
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
            });
    });
    if config_changed {
        out.push(Command::Config(Box::new(st.config.clone())));
    }
    out
}

/// The toolbar: run controls and speed. Keyboard shortcuts are handled here too.
pub fn toolbar(
    ui: &mut Ui,
    st: &mut UiState,
    view: &LiveView,
    requests: &mut Vec<AppRequest>,
) -> Vec<Command> {
    let mut out = Vec::new();
    let typing = ui.ctx().egui_wants_keyboard_input();
    let key = |ui: &Ui, k: egui::Key| !typing && ui.input(|i| i.key_pressed(k));
    let running = view.state == RunState::Running;
    ui.horizontal(|ui| {
        if ui
            .button(if running { "pause" } else { "play" })
            .on_hover_text("Space")
            .clicked()
            || key(ui, egui::Key::Space)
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
            || key(ui, egui::Key::S)
        {
            out.push(Command::Pause);
            out.push(Command::Step);
        }
        if ui
            .button("reset")
            .on_hover_text("R: back to the start with the current gains")
            .clicked()
            || key(ui, egui::Key::R)
        {
            out.push(Command::Reset);
        }
        ui.separator();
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
        if key(ui, egui::Key::Plus) || key(ui, egui::Key::Equals) {
            st.speed = speeds[(i + 1).min(speeds.len() - 1)];
        }
        if key(ui, egui::Key::Minus) {
            st.speed = speeds[i.saturating_sub(1)];
        }
        if st.speed != before {
            out.push(Command::Speed(st.speed));
        }
        if key(ui, egui::Key::P) {
            out.push(Command::Push {
                force_n: glam::DVec3::new(st.push_n, 0.0, 0.0),
                duration_s: st.push_s,
            });
        }
        ui.separator();
        if ui
            .checkbox(&mut st.rerun_on, "Rerun")
            .on_hover_text("stream to a Rerun viewer (connect; spawn if none)")
            .changed()
        {
            requests.push(AppRequest::Rerun(st.rerun_on));
        }
        if ui.button("help").on_hover_text("H").clicked()
            || key(ui, egui::Key::H)
            || key(ui, egui::Key::F1)
        {
            st.show_help = !st.show_help;
        }
    });
    out
}

/// Shortcuts, for the help panel.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    ("S", "one control tick (pauses)"),
    ("R", "reset to the scenario's start, keeping the gains"),
    ("+ / -", "faster / slower (x0.1 .. x4)"),
    ("P", "push the torso (Disturbances)"),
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
    view: &LiveView,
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
        if let Some(m) = &st.message {
            ui.separator();
            ui.label(m);
        }
    });
    out
}

/// The live plots: speed, height and pitch errors, s with its band, c-hat, |F|/N against the
/// cone with the predictor's firings, joint torques. The last seconds, rolling; freeze to
/// inspect (then drag and zoom).
pub fn plots(ui: &mut Ui, st: &mut UiState, live: &LiveView) {
    ui.horizontal(|ui| {
        if ui
            .checkbox(&mut st.freeze_plots, "freeze")
            .on_hover_text("stop the plots to inspect them (drag, zoom)")
            .changed()
        {
            st.frozen = if st.freeze_plots {
                Some(live.clone())
            } else {
                None
            };
        }
    });
    let view = st.frozen.as_ref().unwrap_or(live);
    let h = ((ui.available_height() - 30.0) / 5.0).max(60.0);
    let frozen = st.freeze_plots;
    let link = egui::Id::unique("wlr-time-axis");
    let plot = |id: &str| {
        Plot::new(id.to_string())
            .height(h)
            .legend(Legend::default())
            .link_axis(link, [true, false])
            .allow_drag(frozen)
            .allow_zoom(frozen)
            .allow_scroll(frozen)
            .x_axis_label("t (s)")
    };
    let series = |f: &dyn Fn(&crate::live::PlotSample) -> f64| -> PlotPoints<'static> {
        view.history
            .iter()
            .map(|s| [s.t_s, f(s)])
            .filter(|p| p[1].is_finite())
            .collect()
    };
    plot("speed").show(ui, |p| {
        p.line(Line::new("reference (m/s)", series(&|s| s.v_ref)));
        p.line(Line::new("actual (m/s)", series(&|s| s.v)));
    });
    plot("errors").show(ui, |p| {
        p.line(Line::new("height error (mm)", series(&|s| s.e_z_mm)));
        p.line(Line::new(
            "pitch error (mrad)",
            series(&|s| s.e_pitch_rad * 1000.0),
        ));
    });
    let delta = view.config.gains.boundary_layer;
    plot("smc").show(ui, |p| {
        p.line(Line::new("s (m/s^2)", series(&|s| s.s)));
        p.line(Line::new("c-hat / 10 (N)", series(&|s| s.c_hat / 10.0)));
        p.hline(HLine::new("+Delta", delta).color(Color32::GRAY));
        p.hline(HLine::new("-Delta", -delta).color(Color32::GRAY));
    });
    let (mu, eps) = (view.config.slip.mu, view.config.slip.eps);
    plot("friction").show(ui, |p| {
        p.line(Line::new(
            "|F|/N left (demanded)",
            series(&|s| s.ratio_est[0]),
        ));
        p.line(Line::new(
            "|F|/N right (demanded)",
            series(&|s| s.ratio_est[1]),
        ));
        p.hline(HLine::new("mu - eps", mu - eps).color(Color32::from_rgb(230, 150, 0)));
        p.hline(HLine::new("mu", mu).color(Color32::from_rgb(210, 40, 40)));
        for &t in &view.replans {
            p.vline(VLine::new("predictor fired", t).color(Color32::from_rgb(210, 40, 40)));
        }
    });
    plot("torques").show(ui, |p| {
        for (k, name) in ["hip", "knee", "wheel"].iter().enumerate() {
            p.line(Line::new(
                format!("{name} left (N m)"),
                series(&move |s| s.torques[k]),
            ));
        }
    });
}
