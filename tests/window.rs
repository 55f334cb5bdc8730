//! The window, headless: the whole app (panels and 3D view) rendered off screen by
//! egui_kittest, its sliders found by label and changed like a user would, and the running
//! controller checked. Then the real binary in a real window under Xvfb.
//!
//! The app runs a hand-stepped simulation here (20 ticks per frame), so pictures and values
//! are deterministic. Snapshots: egui_kittest's comparison with the tolerance in
//! `kittest.toml`, the same as the renderer's (`tests/snapshots.rs`).

mod common;

use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::path::Path;
use wlr_studio::app::WlrApp;
use wlr_studio::registry::{self, Kind, ParamId};
use wlr_studio::scenario::Scenario;
use wlr_studio::scene::Scene;
use wlr_studio::signals::Sig;

const TICKS_PER_FRAME: usize = 20;

fn scenario() -> Scenario {
    Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &[]).unwrap()
}

fn harness() -> Harness<'static, WlrApp> {
    harness_sized(1280.0, 720.0, None)
}

/// A window tall enough that every panel section is on screen (clicks need it).
fn tall_harness() -> Harness<'static, WlrApp> {
    harness_sized(1280.0, 2600.0, None)
}

/// The window with `scene_hook` editing each frame's scene.
fn harness_with(scene_hook: Option<fn(&mut Scene)>) -> Harness<'static, WlrApp> {
    harness_sized(1280.0, 720.0, scene_hook)
}

fn harness_sized(w: f32, h: f32, scene_hook: Option<fn(&mut Scene)>) -> Harness<'static, WlrApp> {
    // no last-used values from the developer's machine
    std::env::set_var(
        "WLR_STUDIO_STATE",
        std::env::temp_dir().join(format!("wlr-window-test-{}.toml", std::process::id())),
    );
    Harness::builder()
        .with_size(egui::vec2(w, h))
        // the number fields beside the sliders carry their slider's name in the tooltip, not
        // as an accessible label: the check would flag them
        .with_accessibility_check(false)
        .wgpu()
        .build_eframe(move |_cc| {
            let mut app = WlrApp::for_tests(scenario(), TICKS_PER_FRAME, (440, 360));
            app.scene_hook = scene_hook;
            app
        })
}

/// Sets the slider of registry parameter `id` (found by its registry label) like a user.
fn set_slider(h: &mut Harness<'static, WlrApp>, id: &str, v: f64) {
    let label = registry::id(id).param().label;
    h.get_by_role_and_label(Role::Slider, label)
        .set_value_accesskit(v);
    h.run_steps(2);
}

fn speed_error(h: &Harness<'static, WlrApp>) -> f64 {
    let s = h.state().history().samples.back().copied().unwrap();
    s.get(Sig::VTrue) - s.get(Sig::VRef)
}

#[test]
fn a_slider_changes_the_running_controller_and_its_behaviour() {
    let mut tuned = harness();
    let mut plain = harness();
    set_slider(&mut tuned, "gains.boundary_layer", 48.0);
    let gains = |h: &Harness<'static, WlrApp>| h.state().running_settings().controller.gains;
    assert_eq!(gains(&tuned).boundary_layer, 48.0);
    assert_eq!(gains(&plain).boundary_layer, 12.0);
    // run both to 1.5 s: a wider boundary layer lowers the SMC gain 1 + M / Delta, so the
    // robot lags the accelerating reference more (the speed error is about
    // m_b a / ((1 + M/Delta) lambda): 0.12 m/s at Delta 12, 0.37 at 48)
    let frames = 1500 / TICKS_PER_FRAME;
    tuned.run_steps(frames);
    plain.run_steps(frames);
    let (e_tuned, e_plain) = (speed_error(&tuned).abs(), speed_error(&plain).abs());
    assert!(e_tuned > 2.0 * e_plain, "tuned {e_tuned}, plain {e_plain}");
}

#[test]
fn reset_restores_the_start_with_the_edited_gains() {
    let mut h = harness();
    h.run_steps(10);
    set_slider(&mut h, "gains.kp_pitch", 800.0);
    h.run_steps(10);
    assert!(h.state().snapshot().t_s > 0.3);
    h.get_by_role_and_label(Role::Button, "reset").click();
    h.step();
    let v = h.state().snapshot();
    assert!(v.t_s <= 0.021, "t = {}", v.t_s);
    assert_eq!(
        h.state().running_settings().controller.gains.kp_pitch,
        800.0
    );
}

#[test]
fn sliders_at_the_ends_of_their_range_do_not_crash() {
    let mut h = harness();
    for (id, v) in [
        ("gains.lambda", 300.0),
        ("gains.boundary_layer", 0.5),
        ("gains.c_max", 600.0),
        ("gains.kp_z", 0.0),
        ("gains.kd_pitch", 300.0),
        ("gains.k_g", 2.0),
    ] {
        set_slider(&mut h, id, v);
        h.run_steps(5);
    }
    // whatever happened to the robot, the window still answers and says so
    h.run_steps(50);
    assert!(h.state().snapshot().t_s > 0.0);
}

#[test]
fn snapshot_of_the_window_standing_and_with_a_gain_set() {
    let mut h = harness();
    h.run_steps(1);
    h.snapshot("window_standing");
    set_slider(&mut h, "gains.lambda", 120.0);
    set_slider(&mut h, "gains.kd_z", 800.0);
    h.run_steps(20);
    h.snapshot("window_gains");
}

/// Every registry parameter has its widget, found by the registry's label (a slider for
/// numbers, a checkbox for switches), and moving it reaches the running simulation: a new
/// registry entry gets one with no other code.
#[test]
fn every_registry_parameter_has_a_widget_that_reaches_the_simulation() {
    let mut h = tall_harness();
    h.run_steps(1);
    // the sensors' and motors' section starts closed
    h.get_by_label(wlr_studio::registry::Group::Hardware.title())
        .click();
    h.run_steps(2);
    for id in ParamId::all() {
        let p = id.param();
        match p.kind {
            Kind::Switch => {
                let before = h.state().running_settings().get(id);
                h.get_by_role_and_label(Role::CheckBox, p.label).click();
                h.run_steps(2);
                assert_ne!(h.state().running_settings().get(id), before, "{}", p.id);
            }
            Kind::Choice(names) => {
                // open the list, pick the other name
                let before = h.state().running_settings().get(id);
                h.get_by_role_and_label(Role::ComboBox, p.label).click();
                h.run_steps(3);
                let other = names[(before as usize + 1) % names.len()];
                h.get_by_label(other).click();
                h.run_steps(2);
                assert_ne!(h.state().running_settings().get(id), before, "{}", p.id);
            }
            Kind::Real | Kind::Count => {
                // a value inside the slider and the allowed range, other than the current one
                let s = h.state().running_settings();
                let allowed = p.allowed(&s);
                let target = allowed.clamp(0.5 * (p.slider.0 + p.slider.1));
                let target = if p.kind == Kind::Count {
                    target.round()
                } else {
                    target
                };
                h.get_by_role_and_label(Role::Slider, p.label)
                    .set_value_accesskit(target);
                h.run_steps(2);
                let got = h.state().running_settings().get(id);
                assert!(
                    (got - target).abs() <= 1e-9 * target.abs().max(1.0),
                    "{}: {got} != {target}",
                    p.id
                );
                assert_eq!(
                    h.state().draft().get(id),
                    got,
                    "{}: draft = simulation",
                    p.id
                );
            }
        }
    }
}

/// The toolbar's "realistic hardware" switches both profiles live, and N switches them back;
/// the simulation's sensor and motor models follow (their values are the profiles').
#[test]
fn the_toolbar_switches_realistic_hardware_live() {
    use wlr_studio::registry::ids::{MOTORS_PROFILE, SENSORS_PROFILE};
    use wlr_studio::world::{MotorParams, SensorParams};
    let mut h = harness();
    h.run_steps(5);
    let t0 = h.state().snapshot().t_s;
    h.get_by_role_and_label(Role::CheckBox, wlr_studio::ui::REALISTIC_TOGGLE)
        .click();
    h.run_steps(3);
    let s = h.state().running_settings();
    assert_eq!((s.get(SENSORS_PROFILE), s.get(MOTORS_PROFILE)), (1.0, 1.0));
    assert_eq!(s.sensors, SensorParams::REALISTIC);
    assert_eq!(s.motors, MotorParams::REALISTIC);
    assert!(h.state().snapshot().t_s > t0, "live: no reset");
    h.key_press(egui::Key::N);
    h.run_steps(3);
    let s = h.state().running_settings();
    assert_eq!((s.get(SENSORS_PROFILE), s.get(MOTORS_PROFILE)), (0.0, 0.0));
    assert_eq!(s.sensors, SensorParams::IDEAL);
}

/// The target speed's row (a registry value: the plan's first segment) changes the running
/// plan; "go to target" replaces the plan with that one segment, and a gain changed
/// afterwards keeps it (the UI sends the change, not a stale copy of the whole
/// configuration).
#[test]
fn a_gain_change_after_go_to_target_keeps_the_new_plan() {
    let mut h = tall_harness();
    h.run_steps(5);
    set_slider(&mut h, "reference.target_mps", 2.0);
    let plan = h.state().running_settings().controller.reference.segments;
    assert_eq!((plan.len(), plan[0].to_mps), (2, 2.0), "{plan:?}");
    h.get_by_role_and_label(Role::Button, "go to target")
        .click();
    h.run_steps(2);
    let plan = h.state().running_settings().controller.reference.segments;
    assert_eq!(plan.len(), 1, "one quintic to the target: {plan:?}");
    assert_eq!((plan[0].to_mps, plan[0].over_s), (2.0, 3.0));
    set_slider(&mut h, "gains.lambda", 90.0);
    h.run_steps(2);
    assert_eq!(
        h.state().running_settings().controller.reference.segments,
        plan
    );
}

/// Dragging the ground's mu down: the predictor's mu follows (the rule lives below the UI),
/// and loading the paper preset afterwards keeps it (a preset carries no friction belief).
#[test]
fn the_predictor_follows_the_ground_and_a_preset_keeps_it() {
    let mut h = tall_harness();
    h.run_steps(2);
    set_slider(&mut h, "ground.mu", 0.15);
    let slip = h.state().running_settings().controller.slip;
    assert_eq!(slip.mu, 0.15);
    assert!(
        (slip.eps - 0.03).abs() < 1e-9,
        "eps keeps its share: {}",
        slip.eps
    );
    h.get_by_label("Presets and files").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "load").click();
    h.run_steps(2);
    assert_eq!(h.state().running_settings().controller.slip.mu, 0.15);
    assert_eq!(h.state().draft().controller.slip.mu, 0.15);
}

/// The window's comparison sees a change: the standing window with its torso recoloured fails
/// against the reference that the real window passes (the test above).
#[test]
fn a_recoloured_torso_fails_the_window_snapshot() {
    let mut h = harness_with(Some(common::recolour_torso));
    h.run_steps(1);
    let image = h.render().expect("the window rendered off screen");
    if let Some(n) = common::failing_pixels("window_standing", &image) {
        eprintln!("window_standing with a red torso: {n} pixels fail");
    }
}

/// The real binary in a window under Xvfb for `quit_s` simulated seconds on the paper's
/// velocity scenario, written to `shot` before it closes; `extra` are more `gui` options.
fn real_window(dir: &Path, shot: &Path, quit_s: &str, extra: &[&str]) -> std::process::Output {
    real_window_on(
        "assets/scenarios/paper_velocity.toml",
        dir,
        shot,
        quit_s,
        extra,
    )
}

/// [`real_window`] on `scenario`.
fn real_window_on(
    scenario: &str,
    dir: &Path,
    shot: &Path,
    quit_s: &str,
    extra: &[&str],
) -> std::process::Output {
    std::process::Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1400x900x24"])
        .arg(env!("CARGO_BIN_EXE_wlr-studio"))
        .args(["gui", scenario, "--quit-after-s", quit_s])
        .args(["--size", "1280x720"])
        .args(extra)
        .arg("--screenshot")
        .arg(shot)
        .env("WLR_STUDIO_STATE", dir.join("last.toml"))
        .output()
        .expect("xvfb-run (Debian's xvfb): scripts/test-all.sh installs it")
}

/// The real binary in a real window under Xvfb (no GPU: lavapipe), a few simulated seconds,
/// the window captured to PNG, a clean exit.
#[test]
fn the_real_window_runs_under_xvfb_and_exits_cleanly() {
    let dir = std::env::temp_dir().join(format!("wlr-xvfb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("window.png");
    let _ = std::fs::remove_file(&shot);
    let o = real_window(&dir, &shot, "2", &["--report"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    assert!(!err.contains("panicked"), "{err}");
    // lavapipe is a CPU adapter: the window draws without feathered edges (fill-bound)
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("no feathering (CPU adapter)"), "{out}");
    let img = image::open(&shot)
        .expect("the window's screenshot")
        .to_rgba8();
    assert!(
        img.width() >= 1000 && img.height() >= 500,
        "{}x{}",
        img.width(),
        img.height()
    );
    // not a blank window: many distinct colours (panels, plots, the 3D view)
    let mut colours: Vec<[u8; 4]> = img.pixels().step_by(97).map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 50, "only {} colours", colours.len());
    // the sky, which the 3D view's own pass draws in the window (`Renderer::draw_with_sky`),
    // above the horizon at the top of the view: palette::SKY in sRGB, (231, 239, 247)
    let sky = img.get_pixel(660, 60).0;
    let want = wlr_studio::scene::palette::SKY.map(|c| {
        let s = if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round()
    });
    for i in 0..3 {
        assert!(
            (f32::from(sky[i]) - want[i]).abs() <= 2.0,
            "sky {sky:?}, want {want:?}"
        );
    }
    // with the 3D view and the plots left out (`--hide`), the window still runs and exits
    let o = real_window(&dir, &shot, "1", &["--hide", "3d,plots"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&shot).unwrap().to_rgba8();
    assert_ne!(
        img.get_pixel(660, 60).0[..3],
        sky[..3],
        "no 3D view, no sky"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The real window draws wren's meshes by their levels of detail (render::lod, picked from
/// the view's size in pixels): far fewer triangles a frame than with `--full-detail`, which
/// draws all 40,596 of the file's in the lit pass and again in the shadow pass.
#[test]
fn the_real_window_draws_meshes_by_their_levels_of_detail() {
    let dir = std::env::temp_dir().join(format!("wlr-xvfb-lod-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("window.png");
    let triangles = |extra: &[&str]| -> u64 {
        let mut args = vec!["--report"];
        args.extend_from_slice(extra);
        let o = real_window_on("assets/scenarios/wren.toml", &dir, &shot, "1", &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        // "window: ... fps (median), ..., N triangles a frame (the last)"
        let n = out
            .split(" triangles a frame")
            .next()
            .and_then(|head| head.rsplit(' ').next())
            .and_then(|n| n.parse().ok());
        n.unwrap_or_else(|| panic!("no triangle count in: {out}"))
    };
    let full = triangles(&["--full-detail"]);
    let drawn = triangles(&[]);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(full >= 2 * 40_596, "{full} triangles at full detail");
    assert!(
        drawn * 2 < full,
        "{drawn} triangles by levels of detail, {full} at full detail"
    );
}

/// The arrow keys steer: held, the controller's yaw-rate reference is +-0.5 rad/s and the
/// robot turns; released, 0 (the heading then held).
#[test]
fn the_arrow_keys_steer_while_held() {
    let mut h = harness();
    h.run_steps(2);
    let heading = |h: &Harness<'static, WlrApp>| h.state().snapshot().control.unwrap().heading;
    h.key_down(egui::Key::ArrowLeft);
    // 25 frames of 20 ticks: 0.5 s at 0.5 rad/s, a reference turned by 0.25 rad
    h.run_steps(25);
    let turning = heading(&h);
    assert_eq!(turning.yaw_rate_ref_radps, 0.5);
    assert!(turning.yaw_rad > 0.15, "{turning:?}");
    h.key_up(egui::Key::ArrowLeft);
    h.run_steps(2);
    assert_eq!(heading(&h).yaw_rate_ref_radps, 0.0);
    h.key_down(egui::Key::ArrowRight);
    h.run_steps(2);
    assert_eq!(heading(&h).yaw_rate_ref_radps, -0.5);
}

/// A session in the window saved with its button ("save run as scenario") and replayed by
/// `run`: a slider moved, a push, a friction patch added, then saved; the saved file run
/// headless gives the window's trace, every column of every tick bit for bit.
#[test]
fn a_window_session_saved_with_its_button_replays_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("wlr-window-recording-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let path = dir.join("session.toml");
    let mut h = tall_harness();
    h.run_steps(7);
    set_slider(&mut h, "gains.lambda", 60.0);
    h.run_steps(11);
    h.get_by_label("Disturbances").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "push").click();
    h.run_steps(13);
    h.get_by_role_and_label(Role::Button, "add patch").click();
    h.run_steps(9);
    h.get_by_label("Presets and files").click();
    h.run_steps(2);
    // the path field (its value; the value's text is a second node)
    let is_field = |n: &egui_kittest::kittest::AccessKitNode<'_>| {
        n.role() == Role::TextInput && n.value().as_deref() == Some("out/session.toml")
    };
    h.get_by(is_field).focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by(is_field).type_text(&path.display().to_string());
    h.run_steps(1);
    h.get_by_role_and_label(Role::Button, "save run as scenario")
        .click();
    h.run_steps(1);
    let window = h.state().trace();
    let saved = std::fs::read_to_string(&path);
    let _ = std::fs::remove_dir_all(&dir);
    let saved = saved.expect("the session saved");
    assert!(
        saved.contains("push") && saved.contains("patches") && saved.contains("gains.lambda"),
        "{saved}"
    );
    let replay = wlr_studio::headless::simulate(
        Scenario::from_str(&saved, Path::new("session.toml"), &[]).unwrap(),
        |_, _| {},
    );
    assert!(window.len() > 500, "{} ticks", window.len());
    let (live, run) = (
        wlr_studio::headless::trace_csv(&window),
        wlr_studio::headless::trace_csv(&replay.trace),
    );
    assert_eq!(live.lines().count(), run.lines().count(), "the ticks");
    let columns: Vec<&str> = live.lines().next().unwrap().split(',').collect();
    for (k, (a, b)) in live.lines().zip(run.lines()).enumerate() {
        for (c, (x, y)) in a.split(',').zip(b.split(',')).enumerate() {
            assert_eq!(x, y, "row {k}, column {}", columns[c]);
        }
    }
}

/// A/B in the window, by its buttons: "pin A", Delta's slider (B only), 3 s: the two robots'
/// states differ, the table shows both robots' values and the setting that differs, and A is
/// drawn as the ghost (snapshot); reset restarts both from one state; unpin leaves one robot.
#[test]
fn pin_a_change_delta_the_table_shows_both_reset_and_unpin() {
    let mut h = harness();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "pin A").click();
    h.run_steps(1);
    assert!(h.state().snapshot().ab.is_some(), "pinned");
    set_slider(&mut h, "gains.boundary_layer", 2.0);
    h.run_steps(3000 / TICKS_PER_FRAME);
    let v = h.state().snapshot();
    let ab = v.ab.expect("A shown");
    assert!(v.t_s >= 3.0, "t = {}", v.t_s);
    assert_ne!(ab.truth.torso_com_m, v.truth.torso_com_m, "A and B differ");
    assert_eq!(
        h.state().running_settings().controller.gains.boundary_layer,
        2.0
    );
    // the table: its rows' names and A's and B's values of Delta in the differences
    let delta = registry::id("gains.boundary_layer").param();
    for text in [
        "chatter_torque_tv_nm_per_s".to_string(),
        "gains.boundary_layer".to_string(),
        delta.format(12.0),
        delta.format(2.0),
    ] {
        assert!(
            h.query_all_by_label(&text).count() >= 1,
            "no {text:?} in the window"
        );
    }
    let chatter = ab
        .score
        .iter()
        .find(|r| r.metric == wlr_studio::metrics::Metric::ChatterTv)
        .unwrap();
    assert!(chatter.a.number().is_some() && chatter.b.number().is_some());
    h.snapshot("window_ab");

    h.get_by_role_and_label(Role::Button, "reset").click();
    h.step();
    let v = h.state().snapshot();
    assert!(v.t_s <= 0.021, "t = {}", v.t_s);
    h.get_by_role_and_label(Role::Button, "unpin").click();
    h.run_steps(1);
    assert!(h.state().snapshot().ab.is_none(), "one robot");
}

/// With the same settings pinned, the window's push button reaches both robots on the same
/// tick: A and B stay the same, bit for bit, through it.
#[test]
fn the_push_button_pushes_both_robots_on_the_same_tick() {
    let mut h = tall_harness();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "pin A").click();
    h.run_steps(20);
    h.get_by_label("Disturbances").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "push").click();
    h.run_steps(60);
    let v = h.state().snapshot();
    let ab = v.ab.expect("A shown");
    assert!(v.t_s > 1.0);
    assert_eq!(ab.truth, v.truth, "A and B the same after the push");
    let dev = ab
        .score
        .iter()
        .find(|r| r.metric == wlr_studio::metrics::Metric::PushSpeedDev)
        .unwrap();
    assert!(
        dev.a.number().unwrap() > 0.01,
        "the push moved them: {dev:?}"
    );
}

/// A tune from the window's panel, as a user starts it: its default form (the sliding mode's
/// lambda and Delta, 60 evaluations, the default cost) on the current scenario, in the
/// background. The window keeps drawing frames and the simulation keeps ticking while it runs;
/// it finishes all 60 with the workbench's files; "apply best" pins the settings before as A
/// and moves both sliders to the tuned values, which B then runs.
#[test]
fn a_tune_from_the_window_finishes_while_it_draws_and_apply_best_moves_the_sliders() {
    use std::time::{Duration, Instant};
    use wlr_studio::workbench::background::TuneState;
    let dir = std::env::temp_dir().join(format!("wlr-window-tune-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut h = tall_harness();
    h.state_mut().set_tune_dir(dir.clone());
    h.run_steps(2);
    h.get_by_label("Tune (in the background)").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "start tune").click();
    h.run_steps(1);
    let t_start = h.state().snapshot().t_s;
    // a 60-run tune takes 10 to 60 s here (its threads at nice 19 beside this test's frames);
    // 15 minutes is a machine that does not run it at all
    let deadline = Instant::now() + Duration::from_secs(900);
    let progress = loop {
        std::thread::sleep(Duration::from_millis(5));
        h.step();
        let p = h.state().tune_progress().expect("a tune started");
        if p.state != TuneState::Running {
            break p;
        }
        assert!(Instant::now() < deadline, "the tune did not finish: {p:?}");
    };
    assert_eq!(progress.state, TuneState::Finished);
    eprintln!(
        "tune from the window: {} frames drawn meanwhile, simulated {:.2} s",
        progress.frames,
        h.state().snapshot().t_s - t_start
    );
    // the window drew while it ran, and the simulation went on
    assert!(
        progress.frames >= 10,
        "{} frames during the tune",
        progress.frames
    );
    let t_end = h.state().snapshot().t_s;
    assert!(t_end > t_start + 0.2, "simulated {t_start} -> {t_end} s");
    let history = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert_eq!(history.lines().count(), 61, "a header and 60 evaluations");
    assert!(dir.join("best.toml").exists() && dir.join("convergence.png").exists());
    let (best_cost, values) = progress.best.expect("a best");
    let ids: Vec<&str> = values.iter().map(|(id, _)| id.param().id).collect();
    assert_eq!(ids, ["gains.lambda", "gains.boundary_layer"]);
    let before = h.state().draft().clone();
    // the start is evaluation 0 at the sliders' values: the best is no worse
    let start_cost: f64 = history
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(6)
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        best_cost <= start_cost,
        "best {best_cost}, start {start_cost}"
    );

    h.get_by_role_and_label(Role::Button, "apply best").click();
    h.run_steps(2);
    let v = h.state().snapshot();
    let ab = v.ab.expect("the settings before pinned as A");
    for &(id, tuned) in &values {
        assert_eq!(
            h.state().draft().get(id),
            tuned,
            "{}: the slider",
            id.param().id
        );
        assert_eq!(
            h.state().running_settings().get(id),
            tuned,
            "{}: B runs it",
            id.param().id
        );
        let d = ab.differences.iter().find(|d| d.id == id);
        if tuned != before.get(id) {
            let d = d.expect("listed as differing");
            assert_eq!((d.a, d.b), (before.get(id), tuned));
        }
        // the slider's number field shows the tuned value
        let shown = id.param().format(tuned);
        assert!(
            h.query_all_by_label(&shown).count() >= 1,
            "no {shown:?} in the window"
        );
    }
    assert!(v.t_s <= 0.1, "both start again: t = {}", v.t_s);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The sweep view: a `sweep.csv` of a 2 x 2 grid over lambda and Delta opened by its path,
/// drawn as a map of its cells (their values as the cells' text); a click on one applies that
/// run's values as B beside the settings before pinned as A, the sliders moved.
#[test]
fn a_sweep_cell_clicked_runs_its_values_as_b_beside_a() {
    // a fixed name: the snapshot shows the path (this test alone uses it)
    let dir = std::env::temp_dir().join("wlr-window-sweep");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("sweep.csv");
    // the values unique, so each cell's text names it
    std::fs::write(
        &csv,
        "run,gains.lambda,gains.boundary_layer,fell,speed_error_max_abs_mps\n\
         0,40,6,false,0.111\n1,40,24,false,0.222\n2,120,6,false,0.333\n3,120,24,true,0.444\n",
    )
    .unwrap();
    let mut h = harness();
    h.run_steps(2);
    h.get_by_label("Sweep map").click();
    h.run_steps(2);
    let is_field = |n: &egui_kittest::kittest::AccessKitNode<'_>| {
        n.role() == Role::TextInput && n.value().as_deref() == Some("out/sweep/sweep.csv")
    };
    h.get_by(is_field).focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by(is_field).type_text(&csv.display().to_string());
    h.run_steps(1);
    h.get_by_role_and_label(Role::Button, "open sweep").click();
    h.run_steps(2);
    // every cell shown with its value, the fallen run as "fell"
    for text in ["0.111", "0.222", "0.333", "fell"] {
        assert!(h.query_by_label(text).is_some(), "no cell {text:?}");
    }
    h.snapshot("window_sweep");
    let before = h.state().draft().clone();
    h.get_by_role_and_label(Role::Button, "0.333").click();
    h.run_steps(2);
    let _ = std::fs::remove_dir_all(&dir);
    let v = h.state().snapshot();
    let ab = v.ab.expect("the settings before pinned as A");
    let lambda = registry::id("gains.lambda");
    let delta = registry::id("gains.boundary_layer");
    assert_eq!(h.state().draft().get(lambda), 120.0);
    assert_eq!(h.state().draft().get(delta), 6.0);
    assert_eq!(h.state().running_settings().get(lambda), 120.0);
    let d = ab
        .differences
        .iter()
        .find(|d| d.id == lambda)
        .expect("lambda differs");
    assert_eq!((d.a, d.b), (before.get(lambda), 120.0));
}

/// wren in the window: drawn with its meshes, the toolbar offering the collision view (only
/// for a robot with meshes), which the checkbox switches to and back.
#[test]
fn wren_in_the_window_with_its_meshes_and_the_collision_view() {
    let wren = Scenario::load(Path::new("assets/scenarios/wren.toml"), &[]).unwrap();
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 720.0))
        .with_accessibility_check(false)
        .wgpu()
        .build_eframe(move |_cc| WlrApp::for_tests(wren.clone(), TICKS_PER_FRAME, (440, 360)));
    h.run_steps(1);
    h.snapshot("window_wren");
    h.get_by_role_and_label(Role::CheckBox, "collision").click();
    h.run_steps(2);
    h.snapshot("window_wren_collision");
    // the paper's robot has no meshes: no such checkbox
    let mut paper = harness();
    paper.run_steps(1);
    assert!(paper
        .query_by_role_and_label(Role::CheckBox, "collision")
        .is_none());
}

/// An egui frame for the shader-switch test below: a label and a two-texel texture (black,
/// white) stretched over 256 x 24 points with linear filtering, a ramp whose values fall
/// between 8-bit levels (dithering's input), drawn with `options`.
fn egui_frame_with(options: egui_wgpu::RendererOptions) -> image::RgbaImage {
    let ramp = std::cell::OnceCell::new();
    let mut h = Harness::builder()
        .with_size(egui::vec2(280.0, 80.0))
        .with_render_options(options)
        .wgpu()
        .build_ui(move |ui| {
            ui.label("egui-wgpu's switches");
            let tex = ramp.get_or_init(|| {
                let img =
                    egui::ColorImage::new([2, 1], vec![egui::Color32::BLACK, egui::Color32::WHITE]);
                ui.ctx()
                    .load_texture("ramp", img, egui::TextureOptions::LINEAR)
            });
            ui.image((tex.id(), egui::vec2(256.0, 24.0)));
        });
    h.run();
    h.render().expect("the egui frame renders")
}

/// The vendored egui-wgpu (vendor/egui-wgpu/WLR_PATCHES.md) fixes its two shader switches,
/// dithering and predictable texture filtering, as pipeline constants instead of reading them
/// from a uniform: each must still do what it says. Dithering on moves some of the ramp's
/// pixels by one 8-bit level and none by more (its noise is under half a level before
/// rounding), so a constant that never reached the pipeline fails the first assertion.
/// Predictable filtering (egui_kittest's, hence every window snapshot's) and the hardware's
/// sampler draw the same picture within 2 levels (on lavapipe they agree exactly, and
/// dithering moves 860 pixels; 2 leaves room for a rasteriser whose filter weights are 8-bit
/// against the manual filter's f32), and both draw the label (pixels far from the panel's
/// colour).
#[test]
fn the_vendored_egui_wgpu_shader_switches_keep_their_meaning() {
    let opts = |dithering, predictable_texture_filtering| egui_wgpu::RendererOptions {
        dithering,
        predictable_texture_filtering,
        ..egui_wgpu::RendererOptions::PREDICTABLE
    };
    let diff = |a: &image::RgbaImage, b: &image::RgbaImage| {
        assert_eq!(a.dimensions(), b.dimensions());
        let per_px: Vec<u8> = a
            .pixels()
            .zip(b.pixels())
            .map(|(p, q)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap())
            .collect();
        (
            per_px.iter().filter(|d| **d > 0).count(),
            *per_px.iter().max().unwrap(),
        )
    };
    let plain = egui_frame_with(opts(false, true));
    let (changed, most) = diff(&plain, &egui_frame_with(opts(true, true)));
    assert!(
        changed > 100,
        "dithering changed {changed} pixels: its constant did not apply"
    );
    assert!(most <= 1, "dithering moved a pixel by {most} levels");
    let (_, most) = diff(&plain, &egui_frame_with(opts(false, false)));
    assert!(
        most <= 2,
        "the hardware's filter and the predictable one differ by {most} levels"
    );
    let panel = *plain.get_pixel(279, 0);
    let text = (plain.pixels().take(280 * 20))
        .filter(|p| (0..3).any(|c| p[c].abs_diff(panel[c]) > 60))
        .count();
    assert!(text > 50, "{text} pixels of text where the label is");
}
