//! wren, the second robot (`assets/robots/wren_description`, written by
//! `scripts/make-wren.py`): what the loader makes of a CAD-style export, against values
//! computed by hand from the file, and its meshes as the renderer and the stream get them.

use std::path::Path;
use std::sync::Arc;
use wlr_studio::model::description::Link;
use wlr_studio::model::RobotDescription;
use wlr_studio::sim::{Ground, Sim, SimParams};

const WREN: &str = "assets/robots/wren_description/urdf/wren.urdf";

fn wren() -> RobotDescription {
    RobotDescription::from_urdf_file(Path::new(WREN)).expect("wren imports")
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

/// The torso is the base and everything fixed to it: battery, lid, camera, IMU board (on the
/// lid) and both hip motors; each leg's thigh carries its knee motor, the wheel its tire.
#[test]
fn wren_has_its_hand_computed_parameters() {
    let d = wren();
    // base 4.2, battery 0.9, lid 0.2, camera 0.08, IMU 0.01, hip motors 2 x 0.3
    let m_b = 4.2 + 0.9 + 0.2 + 0.08 + 0.01 + 0.6;
    assert!(near(d.torso.mass_kg, m_b), "{}", d.torso.mass_kg);
    // each part's CoM in the base frame: base (0.01, 0, 0.04), battery (0, 0, 0.1) +
    // (-0.02, 0, 0.02), lid (0, 0, 0.116), camera (0.115, 0, 0.06), IMU on the lid (0.03, 0,
    // 0.124), hip motors (0, +-0.12, -0.03)
    let com = d.torso.com_in_link_m;
    let x = (4.2 * 0.01 - 0.9 * 0.02 + 0.08 * 0.115 + 0.01 * 0.03) / m_b;
    let z = (4.2 * 0.04 + 0.9 * 0.12 + 0.2 * 0.116 + 0.08 * 0.06 + 0.01 * 0.124 - 0.6 * 0.03) / m_b;
    assert!(
        (com.x - x).abs() < 1e-12 && (com.z - z).abs() < 1e-12,
        "{com}"
    );
    assert!(com.y.abs() < 1e-12, "{com}");
    assert!(near(d.z1_m(), -0.03 - com.z), "{}", d.z1_m());
    let m_leg = 0.45 + 0.2 + 0.3 + 0.35 + 0.15;
    assert!((d.total_mass_kg() - (m_b + 2.0 * m_leg)).abs() < 1e-12);
    for (i, leg) in d.legs.iter().enumerate() {
        assert!(near(leg.thigh_length_m(), 0.2) && near(leg.crus_length_m(), 0.2));
        // the tire's cylinder, not the hub's 0.06
        assert_eq!(leg.wheel_radius_m(), 0.08);
        assert!(near(
            leg.hip_in_torso_m.y,
            if i == 0 { 0.12 } else { -0.12 }
        ));
        // the thigh (0.45 kg at (0.05, 0.09) in its file frame, y down the leg) with the knee
        // motor (0.2 kg at the knee, (0.12, 0.16)): (0.0465, 0.0725) / 0.65 from the hip,
        // along the link (0.6, 0.8) and across it
        let t = leg.thigh.com_in_link_m;
        assert!(near(leg.thigh.mass_kg, 0.65));
        assert!(
            (t.z + (0.6 * 0.0465 + 0.8 * 0.0725) / 0.65).abs() < 1e-12,
            "{t}"
        );
        assert!(
            (t.x - (0.8 * 0.0465 - 0.6 * 0.0725) / 0.65).abs() < 1e-12,
            "{t}"
        );
        // lateral: the file's z (the robot's left) at +-0.01 x 0.45 / 0.65
        let lateral = if i == 0 { 0.0045 } else { -0.0045 } / 0.65;
        assert!((t.y - lateral).abs() < 1e-12, "{t}");
        // the calf, as the fixture's: 0.098 along, -0.014 across
        let c = leg.crus.com_in_link_m;
        assert!(near(c.z, -0.098) && near(c.x, -0.014), "crus {c}");
        assert!(near(leg.wheel.mass_kg, 0.5));
    }
}

/// The rest pose stands: at the nominal height `init` writes, the whole robot's CoM is over
/// the axles' midpoint within 1 mm (the bound), though the file's zero pose has the
/// thigh forward and the calf back.
#[test]
fn the_rest_pose_puts_the_whole_com_over_the_wheels() {
    let d = wren();
    let height_m = d.nominal_height_m();
    let sim = Sim::standing(
        &d,
        Ground {
            mu: 1.0,
            patches: vec![],
        },
        height_m,
        SimParams::default(),
    );
    let t = sim.truth();
    let axles = 0.5 * (t.axle_m(0).x + t.axle_m(1).x);
    assert!(
        (t.com_m.x - axles).abs() < 1e-3,
        "CoM x {} against the axles' {axles}",
        t.com_m.x
    );
}

fn links(d: &RobotDescription) -> Vec<&Link> {
    d.links().collect()
}

/// Every visual is drawn: binary STL by `package://`, the IMU board's ASCII STL by a relative
/// path; each file read once (the two thighs draw one mesh); the named materials' colours,
/// sRGB in the file, linear here.
#[test]
fn wrens_meshes_are_loaded_once_and_coloured() {
    let d = wren();
    let all = links(&d);
    // torso: base, battery, lid, camera, IMU board, 2 hip motors; thigh: thigh, knee
    // motor; calf; wheel: hub, tire
    let counts: Vec<usize> = all.iter().map(|l| l.visuals.len()).collect();
    assert_eq!(counts, [7, 2, 1, 2, 2, 1, 2], "{counts:?}");
    let (left, right) = (&d.legs[0].thigh.visuals[0], &d.legs[1].thigh.visuals[0]);
    assert!(
        Arc::ptr_eq(&left.mesh, &right.mesh),
        "one thigh mesh shared"
    );
    let triangles: usize = all
        .iter()
        .flat_map(|l| &l.visuals)
        .map(|v| v.mesh.triangles())
        .sum();
    // scripts/make-wren.py prints the same count
    assert_eq!(triangles, 40596);
    // the IMU board (ASCII) among the torso's, with its file's normals
    let imu = d
        .torso
        .visuals
        .iter()
        .find(|v| v.mesh.source.ends_with("imu_board.stl"))
        .expect("the ASCII STL is drawn");
    assert!(imu.mesh.normals.iter().all(|n| {
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        (l - 1.0).abs() < 1e-5
    }));
    // rubber (0.08 0.08 0.09 sRGB) on the tire: ((0.08 + 0.055) / 1.055)^2.4 = 0.0071944
    // linear (the sRGB curve's power segment, 0.08 > 0.04045)
    let tire = d.legs[0].wheel.visuals.last().unwrap();
    assert!((tire.rgba[0] - 0.0071944).abs() < 1e-6, "{:?}", tire.rgba);
    // the binary files' zero normals were computed from the winding: unit length
    let base = &d.torso.visuals[0].mesh;
    assert!(base
        .normals
        .iter()
        .all(|n| (n[2].abs() + n[0].abs() + n[1].abs()) > 0.99));
}

/// The same file read from text (no folder to find meshes in) draws nothing of its own but
/// simulates the same robot: visuals are drawing only.
#[test]
fn visuals_do_not_change_the_robot() {
    let d = wren();
    let text = std::fs::read_to_string(WREN).unwrap();
    let bare = RobotDescription::from_urdf_str(&text).unwrap();
    assert!(links(&bare).iter().all(|l| l.visuals.is_empty()));
    let mut drawn = d.clone();
    for l in [&mut drawn.torso].into_iter().chain(
        drawn
            .legs
            .iter_mut()
            .flat_map(|l| [&mut l.thigh, &mut l.crus, &mut l.wheel]),
    ) {
        l.visuals.clear();
    }
    assert_eq!(drawn, bare);
}
