//! Screenshot regression tests: the renderer's pictures of the paper scenarios against the
//! reference images in `tests/snapshots/`, with the tolerance in
//! `tests/snapshots/tolerance.toml`. On failure `NAME.new.png` and `NAME.diff.png` are written
//! beside the reference; `UPDATE_SNAPSHOTS=1` rewrites the references.
//!
//! Needs a graphics adapter: with no GPU, lavapipe (Debian's mesa-vulkan-drivers), which
//! `scripts/test-all.sh` installs.

use std::path::{Path, PathBuf};
use wlr_studio::headless;
use wlr_studio::render::{encode_png, Headless};
use wlr_studio::scenario::Scenario;
use wlr_studio::scene::Scene;

const W: u32 = 640;
const H: u32 = 360;

#[derive(serde::Deserialize)]
struct Tolerance {
    threshold: f64,
    max_differing_fraction: f64,
}

fn tolerance() -> Tolerance {
    toml::from_str(&std::fs::read_to_string("tests/snapshots/tolerance.toml").unwrap()).unwrap()
}

fn yiq(p: &[u8]) -> (f64, f64, f64) {
    // blend over white by alpha, as pixelmatch does
    let a = p[3] as f64 / 255.0;
    let c = |v: u8| 255.0 + (v as f64 - 255.0) * a;
    let (r, g, b) = (c(p[0]), c(p[1]), c(p[2]));
    (
        r * 0.29889531 + g * 0.58662247 + b * 0.11448223,
        r * 0.59597799 - g * 0.27417610 - b * 0.32180189,
        r * 0.21147017 - g * 0.52261711 + b * 0.31114694,
    )
}

/// pixelmatch's colour distance, normalised to [0, 1].
fn delta(a: &[u8], b: &[u8]) -> f64 {
    let (y1, i1, q1) = yiq(a);
    let (y2, i2, q2) = yiq(b);
    let (dy, di, dq) = (y1 - y2, i1 - i2, q1 - q2);
    (0.5053 * dy * dy + 0.299 * di * di + 0.1957 * dq * dq) / 35215.0
}

/// Number of differing pixels and a diff image (differing pixels red over a faded copy).
fn compare(a: &[u8], b: &[u8], threshold: f64) -> (usize, Vec<u8>) {
    let mut diff = Vec::with_capacity(a.len());
    let mut n = 0;
    for (pa, pb) in a.chunks(4).zip(b.chunks(4)) {
        if delta(pa, pb) > threshold * threshold {
            n += 1;
            diff.extend([255, 0, 0, 255]);
        } else {
            let y = (yiq(pa).0 * 0.25 + 191.0) as u8;
            diff.extend([y, y, y, 255]);
        }
    }
    (n, diff)
}

fn decode(path: &Path) -> Option<(u32, u32, Vec<u8>)> {
    let img = image::open(path).ok()?.to_rgba8();
    Some((img.width(), img.height(), img.into_raw()))
}

/// Checks `rgba` against `tests/snapshots/NAME.png`.
fn check(name: &str, rgba: &[u8]) {
    let dir = PathBuf::from("tests/snapshots");
    let reference = dir.join(format!("{name}.png"));
    let new = dir.join(format!("{name}.new.png"));
    let diff_path = dir.join(format!("{name}.diff.png"));
    if std::env::var("UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1") {
        std::fs::write(&reference, encode_png(W, H, rgba).unwrap()).unwrap();
        let _ = std::fs::remove_file(&new);
        let _ = std::fs::remove_file(&diff_path);
        return;
    }
    let Some((w, h, expected)) = decode(&reference) else {
        std::fs::write(&new, encode_png(W, H, rgba).unwrap()).unwrap();
        panic!("no reference {reference:?}: wrote {new:?}; look at it, then run with UPDATE_SNAPSHOTS=1");
    };
    assert_eq!((w, h), (W, H), "{reference:?} has the wrong size");
    let tol = tolerance();
    let (n, diff) = compare(&expected, rgba, tol.threshold);
    let allowed = (tol.max_differing_fraction * (W * H) as f64) as usize;
    if n > allowed {
        std::fs::write(&new, encode_png(W, H, rgba).unwrap()).unwrap();
        std::fs::write(&diff_path, encode_png(W, H, &diff).unwrap()).unwrap();
        panic!("{name}: {n} pixels differ (allowed {allowed}); wrote {new:?} and {diff_path:?}");
    }
    let _ = std::fs::remove_file(&new);
    let _ = std::fs::remove_file(&diff_path);
}

/// Runs `file` and returns the scenes at `times` (the state after the tick at each time).
fn scenes_at(file: &str, sets: &[&str], times: &[f64]) -> Vec<Scene> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let mut scenario = Scenario::load(Path::new(file), &sets).unwrap();
    scenario.settings.duration_s = times.iter().cloned().fold(0.0, f64::max) + 0.002;
    let mut out = Vec::new();
    let mut next = 0;
    headless::simulate(scenario, |session, rec| {
        while next < times.len() && rec.t_s >= times[next] - 0.0005 {
            out.push(headless::scene_of(session, rec));
            next += 1;
        }
    });
    assert_eq!(out.len(), times.len());
    out
}

fn renderer() -> Headless {
    Headless::new(W, H).expect("a graphics adapter: install mesa-vulkan-drivers (lavapipe)")
}

#[test]
fn standing_robot_at_t0() {
    let scenes = scenes_at("assets/scenarios/paper_velocity.toml", &[], &[0.0]);
    check("standing_t0", &renderer().render(&scenes[0]).unwrap());
}

#[test]
fn velocity_accelerating_and_braking() {
    let scenes = scenes_at("assets/scenarios/paper_velocity.toml", &[], &[1.5, 4.5]);
    let mut r = renderer();
    check("velocity_1.5s", &r.render(&scenes[0]).unwrap());
    check("velocity_4.5s", &r.render(&scenes[1]).unwrap());
}

/// The moment the predictor first fires on ice: the cones at the edge of mu - eps, red.
#[test]
fn ice_when_the_predictor_fires() {
    let scenario = Scenario::load(Path::new("assets/scenarios/paper_ice.toml"), &[]).unwrap();
    let fired = headless::simulate(scenario, |_, _| {})
        .metrics
        .replan_times_s[0];
    // the flag was raised in the tick before the replanning took effect
    let scenes = scenes_at("assets/scenarios/paper_ice.toml", &[], &[fired - 0.001]);
    check("ice_firing", &renderer().render(&scenes[0]).unwrap());
}

/// The comparison sees a change: the same scene with the torso recoloured fails it.
#[test]
fn a_recoloured_robot_fails_the_comparison() {
    let mut scene = scenes_at("assets/scenarios/paper_velocity.toml", &[], &[0.0]).remove(0);
    let mut r = renderer();
    let original = r.render(&scene).unwrap();
    scene.solids[0].color = [0.8, 0.1, 0.1, 1.0];
    let recoloured = r.render(&scene).unwrap();
    let tol = tolerance();
    let (n, _) = compare(&original, &recoloured, tol.threshold);
    let allowed = (tol.max_differing_fraction * (W * H) as f64) as usize;
    assert!(
        n > allowed,
        "a red torso differs in only {n} pixels (allowed {allowed})"
    );
    // and the same scene twice is identical
    assert!(
        r.render(&{
            scene.solids[0].color = wlr_studio::scene::palette::TORSO;
            scene
        })
        .unwrap()
            == original
    );
}

/// The follow camera keeps every part of the robot inside the picture, every half second of
/// both paper scenarios.
#[test]
fn follow_camera_keeps_the_robot_in_view_in_both_scenarios() {
    for (file, dur) in [
        ("assets/scenarios/paper_velocity.toml", 6.5),
        ("assets/scenarios/paper_ice.toml", 7.0),
    ] {
        let times: Vec<f64> = (0..=((dur * 2.0) as usize))
            .map(|k| k as f64 * 0.5)
            .filter(|t| *t <= dur - 0.01)
            .collect();
        for s in scenes_at(file, &[], &times) {
            let vp = s.camera.view_proj(W as f32 / H as f32);
            for solid in &s.solids {
                let p = vp * solid.world_from_local.w_axis;
                let ndc = p.truncate() / p.w;
                assert!(
                    p.w > 0.0 && ndc.x.abs() < 0.95 && ndc.y.abs() < 0.95,
                    "{file}: a part leaves the picture: {ndc}"
                );
            }
        }
    }
}
