//! The desktop window: eframe + egui panels around the 3D view, the live simulation on its
//! own thread, Rerun on request. Composition only: the panels (`ui`) return commands, the
//! simulation (`live`) applies them between physics steps, the renderer (`render`) draws the
//! scene (`scene`) in an egui-wgpu paint callback.
//!
//! For tests the same window runs with a hand-stepped simulation and the 3D view rendered off
//! screen into a texture (egui_kittest's renderer has no depth buffer for a paint callback).

use crate::live::{Command, Feed, Live, RunState, Snapshot, Stepped};
use crate::presets::{last_used_path, Preset};
use crate::registry::Settings;
use crate::render::{self, Renderer};
use crate::scenario::Scenario;
use crate::scene::{self, Camera, FrictionView, Overlays, Scene};
use crate::telemetry::{Sink, Telemetry};
use crate::ui::{self, AppRequest, UiState};
pub use tune::TuneProgress;
use tune::WindowTune;

mod tune;
use eframe::egui_wgpu;
use glam::{DVec3, Vec3};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the window drives: the simulation on its own thread ([`Live`]), or a hand-stepped twin
/// for tests ([`SteppedBackend`]). The window sends commands and reads snapshots, the plots'
/// feed, the scenario and the settings through this alone, so either runs the same window.
pub trait Backend {
    fn send(&mut self, c: Command);
    fn snapshot(&self) -> Snapshot;
    /// The plots' samples since the last call.
    fn drain(&self) -> Vec<Feed>;
    fn scenario(&self) -> Arc<Scenario>;
    fn settings(&self) -> Settings;
    /// Once a frame, before the snapshot: a stepped backend advances here.
    fn frame(&mut self) {}
    /// Whether the simulation advances with the frames rather than the wall clock (then the
    /// window has no frame rate to show).
    fn stepped(&self) -> bool {
        false
    }
    /// Every tick's record since the last reset, where the backend keeps them (the stepped
    /// twin of the tests); none otherwise.
    fn trace(&self) -> Vec<crate::session::TickRecord> {
        Vec::new()
    }
}

impl Backend for Live {
    fn send(&mut self, c: Command) {
        Live::send(self, c)
    }
    fn snapshot(&self) -> Snapshot {
        Live::snapshot(self)
    }
    fn drain(&self) -> Vec<Feed> {
        Live::drain(self)
    }
    fn scenario(&self) -> Arc<Scenario> {
        Live::scenario(self)
    }
    fn settings(&self) -> Settings {
        Live::settings(self)
    }
}

/// The hand-stepped twin, advanced `ticks_per_frame` control ticks each frame.
pub struct SteppedBackend {
    pub sim: Box<Stepped>,
    pub ticks_per_frame: usize,
}

impl Backend for SteppedBackend {
    fn send(&mut self, c: Command) {
        self.sim.send(c)
    }
    fn snapshot(&self) -> Snapshot {
        self.sim.snapshot()
    }
    fn drain(&self) -> Vec<Feed> {
        self.sim.drain()
    }
    fn scenario(&self) -> Arc<Scenario> {
        self.sim.scenario()
    }
    fn settings(&self) -> Settings {
        self.sim.settings()
    }
    fn frame(&mut self) {
        self.sim.advance(self.ticks_per_frame);
    }
    fn stepped(&self) -> bool {
        true
    }
    fn trace(&self) -> Vec<crate::session::TickRecord> {
        self.sim.trace().to_vec()
    }
}

/// How the 3D view reaches the screen.
enum View3d {
    /// An egui-wgpu paint callback into the window's own pass (depth Depth32Float).
    Callback,
    /// Rendered off screen and shown as an image (tests); keeps the last texture.
    Texture {
        renderer: Box<render::Headless>,
        texture: Option<egui::TextureHandle>,
    },
    /// No GPU state: the panels only.
    None,
}

/// Options from the command line.
#[derive(Debug, Clone, Default)]
pub struct GuiOptions {
    pub quit_after_s: Option<f64>,
    pub screenshot: Option<PathBuf>,
    pub report: bool,
    pub rerun: Option<Sink>,
    /// Leave the 3D view out (`gui --hide 3d`).
    pub hide_3d: bool,
    /// Leave the plots out (`gui --hide plots`).
    pub hide_plots: bool,
    /// Start from the scenario alone, without the last used values (`gui --fresh`).
    pub fresh: bool,
    /// Start with A pinned: A = the scenario with this preset, B = the scenario (`gui --ab`).
    pub ab: Option<Preset>,
    /// A tune to start with the window (`gui --tune`), as the tune panel would.
    pub tune: Option<ui::TuneForm>,
    /// Where the window's tunes write (`gui --tune-out`; default `out/window-tune`).
    pub tune_dir: Option<PathBuf>,
    /// With `quit_after_s`: close as soon as the window's tune has ended (`gui --quit-after-tune`).
    pub quit_after_tune: bool,
    /// Draw meshes at the file's full detail, with no levels of detail (`gui --full-detail`).
    pub full_detail: bool,
}

pub struct WlrApp {
    backend: Box<dyn Backend>,
    st: UiState,
    /// The scenario as loaded (its robot, for drawing), and its load count.
    scenario: Arc<Scenario>,
    /// The file it was loaded from (what a tune started from the window loads).
    scenario_file: PathBuf,
    /// The tune started from the window, running or done.
    tune: Option<WindowTune>,
    scenario_epoch: u64,
    view3d: View3d,
    camera: Option<Camera>,
    /// The robot's heading when the camera last turned with it (rad).
    camera_heading_rad: f32,
    adapter: String,
    /// Whether egui feathers lines and shapes (off on a CPU adapter: [`WlrApp::new`]).
    feathering: bool,
    /// Triangles the 3D view drew in the last frame, all passes (the `--report` line).
    triangles_drawn: u64,
    frame_times: std::collections::VecDeque<Instant>,
    fps_samples: Vec<f64>,
    rtf_samples: Vec<f64>,
    options: GuiOptions,
    screenshot_requested: bool,
    screenshot_rx: Option<std::sync::mpsc::Receiver<Arc<egui::ColorImage>>>,
    /// When the last used values are next saved (a drag changes them every frame).
    remember_due: Option<Instant>,
    exit_code: Arc<std::sync::atomic::AtomicI32>,
    drag_origin: Option<egui::Pos2>,
    pan_offset: Vec3,
    /// Test hook: edits each frame's scene before the 3D view draws it (`tests/window.rs`
    /// recolours the torso to show that the window's snapshot comparison sees it); else `None`.
    pub scene_hook: Option<fn(&mut Scene)>,
}

/// GPU resources of the paint callback, kept in egui-wgpu's callback resources.
struct CallbackResources {
    renderer: Renderer,
    list: Option<render::DrawList>,
}

struct SceneCallback {
    scene: Scene,
    /// The view's width and height in physical pixels.
    view_px: [f32; 2],
}

impl egui_wgpu::CallbackTrait for SceneCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<CallbackResources>() {
            r.list = Some(r.renderer.prepare(device, queue, &self.scene, self.view_px));
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<CallbackResources>() {
            if let Some(list) = &r.list {
                r.renderer.draw_with_sky(pass, list);
            }
        }
    }
}

/// The depth format of eframe's pass with `depth_buffer: 32`.
pub const WINDOW_DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

impl WlrApp {
    /// The window's app, with the simulation on its own thread. A simulation thread that
    /// cannot start is an error, shown by the caller.
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        scenario: Scenario,
        scenario_path: &str,
        options: GuiOptions,
    ) -> Result<Self, String> {
        let mut feathering = true;
        let (view3d, adapter) = match &cc.wgpu_render_state {
            Some(rs) => {
                let mut renderer = Renderer::new(&rs.device, rs.target_format, WINDOW_DEPTH, 1);
                if options.full_detail {
                    renderer.set_lod_tolerance_px(0.0);
                }
                rs.renderer
                    .write()
                    .callback_resources
                    .insert(CallbackResources {
                        renderer,
                        list: None,
                    });
                if rs.adapter.get_info().device_type == wgpu::DeviceType::Cpu {
                    // a software rasteriser is fill-bound: no feathered (blended) edge
                    // around every line and shape (text keeps its anti-aliased glyphs);
                    // 19 -> 24 frames/s at 1280x720 on lavapipe (docs/benchmarks.md)
                    cc.egui_ctx
                        .tessellation_options_mut(|o| o.feathering = false);
                    feathering = false;
                }
                (View3d::Callback, summary(&rs.adapter))
            }
            None => (View3d::None, "no GPU state".into()),
        };
        let (scenario, restored) = if options.fresh {
            (scenario, None)
        } else {
            apply_last_used(scenario, last_used_path().as_deref())
        };
        let b = Preset::of(&scenario.settings);
        let live = Live::start(scenario)
            .map_err(|e| format!("cannot start the simulation thread: {e}"))?;
        if let Some(a) = &options.ab {
            // A's values, pinned; then B's back, and both from the start again, so that both
            // settle under B's values as a reset does (settled under A's, B's first ticks
            // carried A's chattering: |F|/N near 2 at t = 0 with ab-sharp.toml)
            live.send(Command::Preset(a.clone()));
            live.send(Command::PinA);
            live.send(Command::Preset(b));
            live.send(Command::Reset);
        }
        let mut app = Self::with_backend(Box::new(live), view3d, adapter, scenario_path, options);
        app.feathering = feathering;
        app.st.message = restored;
        Ok(app)
    }

    /// The window's app for headless tests: stepped `ticks_per_frame` ticks per frame, the
    /// 3D view rendered off screen at `size`.
    pub fn for_tests(scenario: Scenario, ticks_per_frame: usize, size: (u32, u32)) -> Self {
        let (view3d, adapter) = match render::Headless::new(size.0, size.1) {
            Ok(r) => {
                let a = format!(
                    "{} ({}, {})",
                    r.adapter.name, r.adapter.backend, r.adapter.device_type
                );
                (
                    View3d::Texture {
                        renderer: Box::new(r),
                        texture: None,
                    },
                    a,
                )
            }
            Err(e) => (View3d::None, e.to_string()),
        };
        let mut sim = Box::new(Stepped::new(scenario));
        // the tests compare what the window ran with a replay of its saved session
        sim.keep_trace();
        let backend = Box::new(SteppedBackend {
            sim,
            ticks_per_frame,
        });
        Self::with_backend(
            backend,
            view3d,
            adapter,
            "assets/scenarios/paper_velocity.toml",
            GuiOptions::default(),
        )
    }

    fn with_backend(
        backend: Box<dyn Backend>,
        view3d: View3d,
        adapter: String,
        scenario_path: &str,
        options: GuiOptions,
    ) -> Self {
        let scenario = backend.scenario();
        let snapshot = backend.snapshot();
        let mut app = WlrApp {
            st: UiState {
                robot_has_meshes: scene::description_has_visuals(&scenario.description),
                ..UiState::new(&backend.settings(), &scenario.settings, scenario_path)
            },
            scenario,
            scenario_file: PathBuf::from(scenario_path),
            tune: None,
            scenario_epoch: snapshot.scenario_epoch,
            backend,
            view3d,
            camera: None,
            camera_heading_rad: 0.0,
            adapter,
            feathering: true,
            triangles_drawn: 0,
            frame_times: Default::default(),
            fps_samples: Vec::new(),
            rtf_samples: Vec::new(),
            options,
            screenshot_requested: false,
            screenshot_rx: None,
            remember_due: None,
            exit_code: Arc::new(std::sync::atomic::AtomicI32::new(0)),
            drag_origin: None,
            pan_offset: Vec3::ZERO,
            scene_hook: None,
        };
        if let Some(sink) = app.options.rerun.clone() {
            app.open_rerun(&sink, 1);
        }
        if let Some(form) = app.options.tune.clone() {
            app.start_tune(form);
        }
        app
    }

    /// The latest snapshot of the simulation (tests).
    pub fn snapshot(&self) -> Snapshot {
        self.backend.snapshot()
    }

    /// The plots' data (tests).
    pub fn history(&self) -> &ui::History {
        &self.st.history
    }

    /// The settings as the simulation has them (tests).
    pub fn running_settings(&self) -> Settings {
        self.backend.settings()
    }

    /// Every tick's record since the last reset, from the stepped twin (tests); none live.
    pub fn trace(&self) -> Vec<crate::session::TickRecord> {
        self.backend.trace()
    }

    /// The UI's draft of the settings (tests).
    pub fn draft(&self) -> &Settings {
        &self.st.draft
    }

    /// Opens a Rerun stream of every `every`-th control tick and hands it to the simulation,
    /// which records each tick as it steps.
    fn open_rerun(&mut self, sink: &Sink, every: u64) {
        match Telemetry::open(
            sink,
            &self.scenario.name,
            &self.scenario.description,
            &self.st.draft,
            every,
        ) {
            Ok((t, warning)) => {
                self.st.rerun_on = t.is_active();
                self.st.message = warning.or(Some(format!(
                    "streaming to Rerun (every {every} control tick{})",
                    if every == 1 { "" } else { "s" }
                )));
                self.backend.send(Command::Stream(Some(Box::new(t))));
            }
            Err(e) => {
                self.st.message = Some(e.to_string());
                self.st.rerun_on = false;
            }
        }
    }

    fn handle(&mut self, r: AppRequest) {
        match r {
            AppRequest::SavePreset(p) => {
                let preset = Preset::of(&self.st.draft);
                self.st.message = Some(match preset.save(&PathBuf::from(&p)) {
                    Ok(()) => {
                        self.st.preset_name = file_name(&p);
                        format!("saved {p}")
                    }
                    Err(e) => e.to_string(),
                });
            }
            AppRequest::LoadPreset(p) => match Preset::load(&PathBuf::from(&p)) {
                Ok(preset) => match preset.apply(&mut self.st.draft) {
                    Ok(_) => {
                        self.backend.send(Command::Preset(preset));
                        self.st.preset_name = file_name(&p);
                        self.st.message = Some(format!("loaded {p}"));
                        self.remember_soon();
                    }
                    Err(e) => self.st.message = Some(e.to_string()),
                },
                Err(e) => self.st.message = Some(e.to_string()),
            },
            AppRequest::LoadScenario(p) => match Scenario::load(&PathBuf::from(&p), &[]) {
                // the panels follow when the simulation reports the new scenario's epoch
                Ok(s) => {
                    self.backend.send(Command::Load(Box::new(s)));
                    self.scenario_file = PathBuf::from(&p);
                    self.st.message = Some(format!("opening {p}"));
                }
                Err(e) => self.st.message = Some(e.to_string()),
            },
            AppRequest::SaveRecording(p) => {
                // the live thread holds the recording; its answer is the run's message
                self.backend.send(Command::SaveRecording(PathBuf::from(p)));
            }
            AppRequest::Rerun(Some(every)) => {
                let sink = if crate::telemetry::viewer_reachable(rerun::DEFAULT_CONNECT_URL) {
                    Sink::Connect(rerun::DEFAULT_CONNECT_URL.into())
                } else {
                    Sink::Spawn
                };
                self.open_rerun(&sink, every);
            }
            AppRequest::Rerun(None) => {
                self.backend.send(Command::Stream(None));
                self.st.message = Some("Rerun stream closed".into());
            }
            AppRequest::StartTune(form) => self.start_tune(form),
            AppRequest::CancelTune => self.cancel_tune(),
            AppRequest::ApplyValues(values) => self.apply_values(values),
            AppRequest::OpenSweep(p) => {
                let read = std::fs::read_to_string(&p).map_err(|e| e.to_string());
                let table = read.and_then(|t| {
                    crate::workbench::sweep::SweepTable::parse(&t).map_err(|e| e.to_string())
                });
                self.st.message = Some(match table {
                    Ok(t) => {
                        let line = format!(
                            "opened {p}: {} runs over {} parameters",
                            t.rows.len(),
                            t.params.len()
                        );
                        self.st.sweep.open(t);
                        line
                    }
                    Err(e) => format!("cannot open {p}: {e}"),
                });
            }
        }
    }

    /// A new scenario in the simulation: the panels start over on it.
    fn follow_scenario(&mut self, snapshot: &Snapshot) {
        if snapshot.scenario_epoch == self.scenario_epoch {
            return;
        }
        self.scenario_epoch = snapshot.scenario_epoch;
        self.scenario = self.backend.scenario();
        let path = self.st.scenario_path.clone();
        let rerun_on = self.st.rerun_on;
        self.st = UiState {
            robot_has_meshes: scene::description_has_visuals(&self.scenario.description),
            ..UiState::new(&self.scenario.settings, &self.scenario.settings, &path)
        };
        self.st.rerun_on = rerun_on;
        self.st.message = Some(format!("opened {path}"));
        self.camera = None;
    }

    /// Saves the last used values in a second (debounced: a slider drag changes them every
    /// frame).
    fn remember_soon(&mut self) {
        self.remember_due = Some(Instant::now() + Duration::from_secs(1));
    }

    /// Keeps the current gains as the last used values (restored at the next start).
    fn remember(&mut self) {
        self.remember_due = None;
        if let Some(path) = last_used_path() {
            if let Err(e) = Preset::of(&self.st.draft).save(&path) {
                self.st.message = Some(e.to_string());
            }
        }
    }

    /// The frame rate over the last second (None when stepped by a test: no wall clock).
    fn record_frame(&mut self, view: &Snapshot) -> Option<f64> {
        if self.backend.stepped() {
            return None;
        }
        let now = Instant::now();
        self.frame_times.push_back(now);
        while self.frame_times.len() > 2
            && now.duration_since(self.frame_times[0]).as_secs_f64() > 1.0
        {
            self.frame_times.pop_front();
        }
        let fps = if self.frame_times.len() > 1 {
            (self.frame_times.len() - 1) as f64
                / now
                    .duration_since(self.frame_times[0])
                    .as_secs_f64()
                    .max(1e-6)
        } else {
            0.0
        };
        if view.t_s > 1.0 {
            self.fps_samples.push(fps);
            self.rtf_samples.push(view.real_time_factor);
        }
        Some(fps)
    }

    fn scene_for(&self, view: &Snapshot) -> Scene {
        let friction = view.control.map(|c| FrictionView {
            mu: c.mu_assumed,
            eps: c.eps,
            demanded: c.contact_est,
        });
        let overlays = Overlays {
            collision_shapes: self.st.collision_shapes,
            ..Overlays::default()
        };
        let mut scene = scene::build(
            &self.scenario.description,
            &view.truth,
            &self.st.draft.ground,
            friction.as_ref(),
            &overlays,
            self.camera,
        );
        if let Some(ab) = &view.ab {
            let heading = scene::follow_heading_rad(&view.truth);
            let d = &self.scenario.description;
            let side = (heading, self.st.ghost_beside);
            scene::add_ghost(&mut scene, d, &ab.truth, side, &overlays);
        }
        scene
    }

    /// The central 3D view: the camera's input, the torso's drag, the picture and the run's
    /// state over it.
    fn view_3d(&mut self, ui: &mut egui::Ui, view: &Snapshot) {
        let rect = ui.available_rect_before_wrap();
        let resp = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let mut scene = self.scene_for(view);
        if let Some(hook) = self.scene_hook {
            hook(&mut scene);
        }
        let Some(camera) = self.steer_camera(ui, &resp, rect, view, scene.camera) else {
            return; // a double click went back to the default camera
        };
        scene.camera = camera;
        self.drag_torso(ui, &resp, rect, camera);
        self.paint_scene(ui, rect, scene);
        if view.state != RunState::Running {
            let text = match &view.state {
                RunState::Paused => "paused".to_string(),
                RunState::Faulted(why) => format!("{why}\npress R to reset"),
                RunState::Running => String::new(),
            };
            ui.painter().text(
                rect.center_top() + egui::vec2(0.0, 30.0),
                egui::Align2::CENTER_CENTER,
                text,
                egui::FontId::proportional(20.0),
                egui::Color32::from_rgb(200, 40, 40),
            );
        }
    }

    /// The camera this frame: it follows the robot (its target, and its yaw as the robot
    /// turns) with the user's orbit (right drag), pan (middle or shift-left drag) and zoom
    /// (scroll) on top. A double click goes back to the scene's default and returns `None`.
    fn steer_camera(
        &mut self,
        ui: &egui::Ui,
        resp: &egui::Response,
        rect: egui::Rect,
        view: &Snapshot,
        default: Camera,
    ) -> Option<Camera> {
        let heading = scene::follow_heading_rad(&view.truth);
        if self.camera.is_none() {
            self.camera_heading_rad = heading;
        }
        let cam = self.camera.get_or_insert(default);
        // the camera turns with the robot, so the side view (or the user's) stays beside it
        let turned = (heading - self.camera_heading_rad + std::f32::consts::PI)
            .rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        cam.yaw_rad += turned;
        self.camera_heading_rad = heading;
        if resp.dragged_by(egui::PointerButton::Secondary) {
            let d = resp.drag_delta();
            cam.orbit(-d.x * 0.008, d.y * 0.008);
        }
        if resp.dragged_by(egui::PointerButton::Middle)
            || (resp.dragged_by(egui::PointerButton::Primary) && ui.input(|i| i.modifiers.shift))
        {
            let d = resp.drag_delta();
            let mut c = *cam;
            c.target = Vec3::ZERO;
            c.pan(-d.x / rect.height(), d.y / rect.height());
            self.pan_offset += c.target;
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                cam.zoom((-scroll * 0.002).exp());
            }
        }
        if resp.double_clicked() {
            self.camera = None;
            self.pan_offset = Vec3::ZERO;
            return None;
        }
        // follow the robot: the target moves with it, plus the user's pan
        let scale = scene::robot_scale(&self.scenario.description);
        cam.target = scene::follow_target(&view.truth, scale) + self.pan_offset;
        Some(*cam)
    }

    /// Left drag (without shift) pulls the torso: the pointer's travel along the view's
    /// horizontal, in metres at the target's distance, sent to the simulation, which turns it
    /// into a force (`sim::drag_force_n`); released with the button.
    fn drag_torso(&mut self, ui: &egui::Ui, resp: &egui::Response, rect: egui::Rect, cam: Camera) {
        if resp.dragged_by(egui::PointerButton::Primary) && !ui.input(|i| i.modifiers.shift) {
            let origin = *self
                .drag_origin
                .get_or_insert(resp.interact_pointer_pos().unwrap_or(rect.center()));
            if let Some(p) = resp.interact_pointer_pos() {
                let metres_per_px =
                    2.0 * cam.distance_m * (0.5 * cam.fov_y_rad).tan() / rect.height();
                let right = cam.view().inverse().x_axis.truncate();
                let travel = right * (p.x - origin.x) * metres_per_px;
                self.backend.send(Command::Drag(travel.as_dvec3()));
                ui.painter().line_segment(
                    [origin, p],
                    egui::Stroke::new(2.0, egui::Color32::from_rgb(240, 120, 20)),
                );
            }
        } else if self.drag_origin.take().is_some() {
            self.backend.send(Command::Drag(DVec3::ZERO));
        }
    }

    /// Draws the scene into `rect`: through the paint callback, into an off-screen texture
    /// (tests), or a notice when there is no GPU state.
    fn paint_scene(&mut self, ui: &mut egui::Ui, rect: egui::Rect, scene: Scene) {
        let view_px = (rect.size() * ui.ctx().pixels_per_point()).into();
        match &mut self.view3d {
            View3d::Callback => {
                // the callback draws the sky too (`Renderer::draw_with_sky`)
                ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                    rect,
                    SceneCallback { scene, view_px },
                ));
            }
            View3d::Texture { renderer, texture } => {
                // the off-screen target follows the view's size, so the picture is not stretched
                let want = (
                    rect.width().round().max(16.0) as u32,
                    rect.height().round().max(16.0) as u32,
                );
                if renderer.size() != want {
                    if let Ok(r) = render::Headless::new(want.0, want.1) {
                        **renderer = r;
                    }
                }
                if let Ok(px) = renderer.render(&scene) {
                    let (w, h) = renderer.size();
                    let img =
                        egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], &px);
                    match texture {
                        Some(t) => t.set(img, egui::TextureOptions::LINEAR),
                        None => {
                            *texture = Some(ui.ctx().load_texture(
                                "3d-view",
                                img,
                                egui::TextureOptions::LINEAR,
                            ))
                        }
                    }
                }
                if let Some(t) = texture {
                    ui.painter().image(
                        t.id(),
                        rect,
                        egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                        egui::Color32::WHITE,
                    );
                }
            }
            View3d::None => {
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "3D view unavailable: no GPU state",
                    egui::FontId::proportional(16.0),
                    egui::Color32::GRAY,
                );
            }
        }
    }

    /// The frame-rate report: the median frame rate and real-time factor.
    pub fn report(&self) -> Option<(f64, f64)> {
        Some((median(&self.fps_samples)?, median(&self.rtf_samples)?))
    }
}

/// The median of the finite values (the upper one of an even count), none of none: the
/// window's frame-rate report and its tune's.
fn median(v: &[f64]) -> Option<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied()
}

/// Panels without a background fill: the window's clear colour shows through. On a software
/// rasteriser (lavapipe) filling panel rectangles is most of a frame's cost (docs/tech-notes.md, section 2).
fn bare_panel() -> egui::Frame {
    egui::Frame::NONE.inner_margin(6)
}

/// The window's clear colour: egui's panel colour, so bare panels look like filled ones.
const CLEAR: [f32; 4] = [27.0 / 255.0, 27.0 / 255.0, 27.0 / 255.0, 1.0];

fn summary(a: &wgpu::Adapter) -> String {
    let s = crate::render::AdapterSummary::of(a);
    format!("{} ({}, {})", s.name, s.backend, s.device_type)
}

fn file_name(p: &str) -> Option<String> {
    PathBuf::from(p)
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
}

/// The last used values over the scenario's, if a valid file is there (a preset: the
/// predictor's mu stays the scenario's), and the line the status bar shows about it: the file
/// restored, or why it was not. `gui --fresh` skips this.
fn apply_last_used(mut scenario: Scenario, path: Option<&Path>) -> (Scenario, Option<String>) {
    let Some(path) = path.filter(|p| p.exists()) else {
        return (scenario, None);
    };
    let shown = path.display();
    let note = match Preset::load(path) {
        Ok(p) => {
            let mut settings = scenario.settings.clone();
            match p.apply(&mut settings) {
                Ok(_) => {
                    scenario.settings = settings;
                    format!("last used values restored from {shown} (gui --fresh: the scenario's alone)")
                }
                Err(e) => format!("last used values in {shown} not applied: {e}"),
            }
        }
        Err(e) => format!("last used values in {shown} not read: {e}"),
    };
    (scenario, Some(note))
}

impl WlrApp {
    /// Draws the toolbar, the status bar, the settings, the plots, the 3D view and the help;
    /// returns the commands for the simulation and the requests for the app.
    fn panels(
        &mut self,
        ui: &mut egui::Ui,
        view: &Snapshot,
        fps: Option<f64>,
        tune: Option<&ui::TuneView>,
    ) -> (Vec<Command>, Vec<AppRequest>) {
        let mut commands = Vec::new();
        let mut requests = Vec::new();
        egui::Panel::top("toolbar")
            .frame(bare_panel())
            .show(ui, |ui| {
                commands.extend(ui::toolbar(ui, &mut self.st, view, &mut requests));
            });
        egui::Panel::bottom("status")
            .frame(bare_panel())
            .show(ui, |ui| {
                commands.extend(ui::status_bar(ui, view, fps, &self.adapter, &self.st));
            });
        egui::Panel::left("settings")
            .frame(bare_panel())
            .resizable(true)
            .default_size(420.0)
            .show(ui, |ui| {
                commands.extend(ui::settings_panel(ui, &mut self.st, tune, &mut requests));
            });
        if !self.options.hide_plots || view.ab.is_some() {
            egui::Panel::right("plots")
                .frame(bare_panel())
                .resizable(true)
                .default_size(380.0)
                .show(ui, |ui| {
                    ui::score_table(ui, view);
                    if !self.options.hide_plots {
                        ui::plots(ui, &mut self.st);
                    }
                });
        }
        egui::CentralPanel::no_frame().show(ui, |ui| {
            if self.options.hide_3d {
                ui.centered_and_justified(|ui| ui.label("3D view hidden (gui --hide 3d)"));
            } else {
                self.view_3d(ui, view);
            }
        });
        ui::help_window(ui.ctx(), &mut self.st);
        (commands, requests)
    }

    /// `--quit-after-s`: once the simulation reaches it, a screenshot of the window (with
    /// `--screenshot`), then close.
    fn quit_when_due(&mut self, ui: &mut egui::Ui, view: &Snapshot) {
        if let Some(limit) = self.options.quit_after_s {
            let tune_ended = self.options.quit_after_tune
                && self
                    .tune_progress()
                    .is_some_and(|t| t.state != crate::workbench::background::TuneState::Running);
            if (view.t_s >= limit || tune_ended) && !self.screenshot_requested {
                self.screenshot_requested = true;
                if self.options.screenshot.is_some() {
                    let (tx, rx) = std::sync::mpsc::channel();
                    ui.ctx().request_screenshot(move |img| {
                        let _ = tx.send(img);
                    });
                    self.screenshot_rx = Some(rx);
                } else {
                    ui.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
        }
        let Some(img) = self
            .screenshot_rx
            .as_ref()
            .and_then(|rx| rx.try_recv().ok())
        else {
            return;
        };
        if let Some(path) = &self.options.screenshot {
            let [w, h] = img.size;
            let png = render::encode_png(w as u32, h as u32, img.as_raw());
            let ok =
                png.and_then(|b| crate::output::write_atomic(path, &b).map_err(|e| e.to_string()));
            if let Err(e) = ok {
                eprintln!(
                    "error: cannot write the window screenshot {}: {e}",
                    path.display()
                );
                self.exit_code
                    .store(1, std::sync::atomic::Ordering::Relaxed);
            }
        }
        ui.send_viewport_cmd(egui::ViewportCommand::Close);
    }
}

impl eframe::App for WlrApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        if let Some(rs) = frame.wgpu_render_state() {
            // the last frame's draw list (this frame's is made after this returns)
            if let Some(r) = rs
                .renderer
                .read()
                .callback_resources
                .get::<CallbackResources>()
            {
                self.triangles_drawn = r.list.as_ref().map_or(0, |l| l.triangles());
            }
        }
        self.backend.frame();
        let view = self.backend.snapshot();
        self.follow_scenario(&view);
        self.st.history.extend(self.backend.drain());
        let fps = self.record_frame(&view);
        let tune = self.watch_tune(fps, view.real_time_factor);
        let (commands, requests) = self.panels(ui, &view, fps, tune.as_ref());
        if commands
            .iter()
            .any(|c| matches!(c, Command::Set(..) | Command::Preset(_)))
        {
            self.remember_soon();
        }
        for c in commands {
            self.backend.send(c);
        }
        for r in requests {
            self.handle(r);
        }
        if self.remember_due.is_some_and(|due| Instant::now() >= due) {
            self.remember();
        }
        self.quit_when_due(ui, &view);
        ui.request_repaint();
    }

    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        CLEAR
    }

    fn on_exit(&mut self) {
        self.remember();
        // the simulation thread finishes the Rerun stream when it ends
        if self.options.report {
            let line = match self.report() {
                Some((fps, rtf)) => format!(
                    "window: {fps:.1} fps (median), real-time factor {rtf:.2} (median){}, \
                     {} triangles a frame (the last)",
                    if self.feathering {
                        ""
                    } else {
                        ", no feathering (CPU adapter)"
                    },
                    self.triangles_drawn
                ),
                None => "window: too short a run to report".to_string(),
            };
            // a closed standard output (`gui --report | head -0`) loses the line, not the
            // window's orderly exit: println! would panic here
            use std::io::Write as _;
            let _ = writeln!(std::io::stdout(), "{line}");
            if let Some(tune) = self.tune_report() {
                let _ = writeln!(std::io::stdout(), "{tune}");
            }
        }
    }
}

/// Opens the window on `scenario` and runs until it closes. Returns the exit status.
pub fn run(
    scenario: Scenario,
    scenario_path: &str,
    options: GuiOptions,
    size: (f32, f32),
) -> Result<i32, String> {
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([size.0, size.1])
            .with_title("wlr-studio"),
        depth_buffer: 32,
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration {
            surface: egui_wgpu::SurfaceConfig {
                present_mode: wgpu::PresentMode::AutoNoVsync,
                desired_maximum_frame_latency: Some(1),
            },
            ..Default::default()
        },
        ..Default::default()
    };
    let code = Arc::new(std::sync::atomic::AtomicI32::new(0));
    let code_in = Arc::clone(&code);
    let path = scenario_path.to_string();
    eframe::run_native(
        "wlr-studio",
        native,
        Box::new(move |cc| {
            let mut app = WlrApp::new(cc, scenario, &path, options)?;
            app.exit_code = code_in;
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| format!("the window could not open: {e}"))?;
    Ok(code.load(std::sync::atomic::Ordering::Relaxed))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario() -> Scenario {
        Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &[]).unwrap()
    }

    /// The restored file is named, a bad one is named with its error and changes nothing, and
    /// no file (or `--fresh`, which passes none) leaves the scenario as it is, silently.
    #[test]
    fn the_last_used_values_are_applied_and_named() {
        let dir = std::env::temp_dir().join(format!("wlr-last-used-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("last.toml");
        std::fs::write(&good, "[gains]\nlambda = 42.0\n").unwrap();
        let (s, note) = apply_last_used(scenario(), Some(&good));
        assert_eq!(s.settings.controller.gains.lambda, 42.0);
        let note = note.unwrap();
        assert!(
            note.contains("restored") && note.contains("last.toml"),
            "{note}"
        );

        let bad = dir.join("bad.toml");
        std::fs::write(&bad, "[gains]\nlambda = -1.0\n").unwrap();
        let (s, note) = apply_last_used(scenario(), Some(&bad));
        assert_eq!(s.settings, scenario().settings);
        let note = note.unwrap();
        assert!(
            note.contains("bad.toml") && note.contains("lambda"),
            "{note}"
        );

        let (s, note) = apply_last_used(scenario(), Some(&dir.join("absent.toml")));
        assert_eq!((s.settings, note), (scenario().settings, None));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
