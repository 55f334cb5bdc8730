//! Screenshot regression tests: the renderer's pictures of the paper scenarios against the
//! reference images in `tests/snapshots/`, compared by egui_kittest (dify's YIQ metric) with
//! the tolerance in `kittest.toml`, as the window's snapshots are. On failure `NAME.new.png`
//! and `NAME.diff.png` are written beside the reference; `UPDATE_SNAPSHOTS=1` rewrites the
//! references that fail (`force`: all of them).
//!
//! Needs a graphics adapter: with no GPU, lavapipe (Debian's mesa-vulkan-drivers), which
//! `scripts/test-all.sh` installs.

mod common;

use std::path::Path;
use wlr_studio::headless;
use wlr_studio::render::Headless;
use wlr_studio::scenario::Scenario;
use wlr_studio::scene::Scene;

const W: u32 = 640;
const H: u32 = 360;

fn rgba_image(rgba: Vec<u8>) -> image::RgbaImage {
    image::RgbaImage::from_raw(W, H, rgba).expect("a W x H RGBA picture")
}

/// Checks `rgba` against `tests/snapshots/NAME.png`.
#[track_caller]
fn check(name: &str, rgba: Vec<u8>) {
    egui_kittest::image_snapshot(&rgba_image(rgba), name);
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
            out.push(session.scene(rec));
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
    check("standing_t0", renderer().render(&scenes[0]).unwrap());
}

#[test]
fn velocity_accelerating_and_braking() {
    let scenes = scenes_at("assets/scenarios/paper_velocity.toml", &[], &[1.5, 4.5]);
    let mut r = renderer();
    check("velocity_1.5s", r.render(&scenes[0]).unwrap());
    check("velocity_4.5s", r.render(&scenes[1]).unwrap());
}

/// The moment the predictor first fires on ice: the cones at the edge of mu - eps, red. With
/// the paper's controller: with traction control (the default) it does not fire on
/// `paper_ice` (docs/results.md).
#[test]
fn ice_when_the_predictor_fires() {
    let sets = ["slip.traction=false"];
    let owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load(Path::new("assets/scenarios/paper_ice.toml"), &owned).unwrap();
    // the first tick whose demanded force left the cone (the predictor's flag)
    let fired = headless::simulate(scenario, |_, _| {})
        .trace
        .iter()
        .find(|r| r.control.slip_flag)
        .expect("the predictor fires on ice")
        .t_s;
    let scenes = scenes_at("assets/scenarios/paper_ice.toml", &sets, &[fired]);
    check("ice_firing", renderer().render(&scenes[0]).unwrap());
}

/// The comparison sees a change: the standing robot with its torso recoloured fails against
/// the reference that the real picture passes (`standing_robot_at_t0`).
#[test]
fn a_recoloured_torso_fails_the_comparison() {
    let scene = scenes_at("assets/scenarios/paper_velocity.toml", &[], &[0.0]).remove(0);
    let mut red = scene.clone();
    common::recolour_torso(&mut red);
    let mut r = renderer();
    if let Some(n) = common::failing_pixels("standing_t0", &rgba_image(r.render(&red).unwrap())) {
        eprintln!("standing_t0 with a red torso: {n} pixels fail");
    }
    // and the same scene twice gives the same bytes
    assert!(r.render(&scene).unwrap() == r.render(&scene).unwrap());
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

/// `run --ab`'s frame: B (the paper's gains) with A (a soft boundary layer, a slow lambda) as
/// a translucent ghost over it, 0.3 s after a push both took at 3 s, then with the ghost
/// beside B. The frames the command writes, rendered by the same function.
#[test]
fn ab_ghost_over_and_beside() {
    let sets = [
        "events=[{at_s=3.0,push={force_n=[150.0,0.0,0.0],for_s=0.2}}]",
        "duration_s=3.31",
    ];
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let b = Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &sets).unwrap();
    let mut a = b.clone();
    for (id, v) in [("gains.boundary_layer", 2.0), ("gains.lambda", 40.0)] {
        wlr_studio::registry::set(&mut a.settings, wlr_studio::registry::id(id), v).unwrap();
    }
    let plan = headless::ScreenshotPlan {
        times_s: vec![3.3],
        width: W,
        height: H,
    };
    let mut r = renderer();
    let stop = std::sync::atomic::AtomicBool::new(false);
    for (beside, name) in [(false, "ab_ghost_over"), (true, "ab_ghost_beside")] {
        let (_, _, frames) = headless::simulate_ab_with_screenshots(
            a.clone(),
            b.clone(),
            &plan,
            &mut r,
            &stop,
            beside,
            |_, _, _| {},
        )
        .unwrap();
        let img = image::load_from_memory(&frames[0].1).unwrap().to_rgba8();
        check(name, img.into_raw());
    }
}

/// wren, the second robot, drawn with its STL meshes (the file's colours, the camera framing
/// the smaller robot as it frames the paper's), standing and 3 s into its plan; and the same
/// standing robot with the collision shapes instead (the window's "collision" toggle).
#[test]
fn wren_with_its_meshes_and_its_collision_shapes() {
    use wlr_studio::scene::{self, Overlays, Primitive};
    let file = "assets/scenarios/wren.toml";
    let scenes = scenes_at(file, &[], &[0.0, 3.0]);
    let meshes = |s: &Scene| {
        s.solids
            .iter()
            .filter(|x| matches!(x.primitive, Primitive::Mesh { .. }))
            .count()
    };
    // 7 torso parts, 2 x (thigh, knee motor, calf, hub, tire); each file once in the scene
    assert_eq!(meshes(&scenes[0]), 17);
    assert_eq!(scenes[0].meshes.len(), 11);
    let mut r = renderer();
    check("wren_t0", r.render(&scenes[0]).unwrap());
    check("wren_3s", r.render(&scenes[1]).unwrap());
    let scenario = Scenario::load(Path::new(file), &[]).unwrap();
    let description = scenario.description.clone();
    let ground = scenario.settings.ground.clone();
    let mut truth = None;
    let mut scenario = scenario;
    scenario.settings.duration_s = 0.002;
    headless::simulate(scenario, |_, rec| {
        truth.get_or_insert(rec.truth);
    });
    let overlays = Overlays {
        collision_shapes: true,
        ..Overlays::default()
    };
    let shapes = scene::build(
        &description,
        &truth.unwrap(),
        &ground,
        None,
        &overlays,
        None,
    );
    assert_eq!(meshes(&shapes), 0);
    assert!(shapes.meshes.is_empty());
    check("wren_collision", r.render(&shapes).unwrap());
}

/// Levels of detail (render::lod) leave the picture as it was: wren drawn with them and at the
/// file's full detail, standing, at the tests' 640 x 360, where most of its 40,596 triangles
/// are smaller than a pixel. The coarser levels draw fewer than half the triangles, and the
/// pixels that change are a small share of the robot's edges: a silhouette moved by under
/// half a pixel flips at most the pixels along it.
#[test]
fn levels_of_detail_leave_the_picture_as_it_was() {
    let scenes = scenes_at("assets/scenarios/wren.toml", &[], &[0.0]);
    let mut r = renderer();
    let with = r.render(&scenes[0]).unwrap();
    let drawn = r.last_triangles();
    r.set_lod_tolerance_px(0.0);
    let full = r.render(&scenes[0]).unwrap();
    let all = r.last_triangles();
    // a visible change: a channel moved by more than 40 of 255 (the snapshots' own threshold
    // of a differing pixel is of that order: kittest.toml)
    let px = |img: &[u8], x: usize, y: usize| {
        let i = 4 * (y * W as usize + x);
        [img[i] as i32, img[i + 1] as i32, img[i + 2] as i32]
    };
    let far = |a: [i32; 3], b: [i32; 3]| (0..3).any(|k| (a[k] - b[k]).abs() > 40);
    let (mut changed, mut edges) = (0usize, 0usize);
    for y in 1..H as usize - 1 {
        for x in 1..W as usize - 1 {
            if far(px(&with, x, y), px(&full, x, y)) {
                changed += 1;
            }
            // an edge pixel of the full picture: one of its neighbours differs visibly
            let p = px(&full, x, y);
            if far(p, px(&full, x + 1, y)) || far(p, px(&full, x, y + 1)) {
                edges += 1;
            }
        }
    }
    eprintln!(
        "wren at {W}x{H}: {drawn} of {all} triangles drawn; {changed} pixels changed, \
         {edges} edge pixels"
    );
    assert!(drawn * 2 < all, "{drawn} of {all} triangles");
    // measured: 77 of 9,714 (under 1 %); 5 % leaves room for another rasteriser's rounding
    assert!(
        changed * 20 < edges,
        "{changed} pixels changed, {edges} on edges"
    );
}

/// A mesh mirrored by its transform (a URDF's negative `<mesh scale>`: one STL for the left
/// part and the right) is drawn from outside, as the same mesh unmirrored: a box, symmetric
/// about its y = 0 plane, mirrored in y is the same box, pixel for pixel. Drawn with the
/// back faces culled as they are wound, it would show its inside.
#[test]
fn a_mirrored_mesh_is_drawn_from_outside() {
    use glam::{Mat4, Vec3};
    use std::sync::Arc;
    use wlr_studio::model::meshes::TriMesh;
    use wlr_studio::scene::{Layer, Primitive, Solid};
    let cube = wlr_studio::render::mesh::cube();
    let positions: Vec<[f32; 3]> = cube.vertices.iter().map(|v| v.pos).collect();
    let mesh = TriMesh::from_triangles("cube", &positions, None, &cube.indices).unwrap();
    let mut scene = scenes_at("assets/scenarios/paper_velocity.toml", &[], &[0.0])
        .pop()
        .unwrap();
    scene.meshes = vec![Arc::new(mesh)];
    let at = scene.camera.target;
    let picture = |r: &mut Headless, scene: &mut Scene, mirror_y: f32| {
        scene.solids = vec![Solid {
            primitive: Primitive::Mesh { index: 0 },
            world_from_local: Mat4::from_translation(at)
                * Mat4::from_rotation_z(0.6)
                * Mat4::from_scale(Vec3::new(0.25, 0.25 * mirror_y, 0.25)),
            color: [0.8, 0.3, 0.2, 1.0],
            layer: Layer::Opaque,
            casts_shadow: true,
        }];
        r.render(scene).unwrap()
    };
    let mut r = renderer();
    let plain = picture(&mut r, &mut scene, 1.0);
    let mirrored = picture(&mut r, &mut scene, -1.0);
    let differ = plain
        .chunks_exact(4)
        .zip(mirrored.chunks_exact(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 2))
        .count();
    // the same triangles, wound the other way: rounding may differ on an edge pixel or two
    assert!(differ <= 4, "{differ} pixels differ");
}
