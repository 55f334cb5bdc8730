//! The scene (what the renderer draws) is right where numbers can say so: proportions from the
//! URDF, wheels on the ground, force arrows pointing the right way, the CoM ahead of the
//! wheels while accelerating and behind while braking (the paper's Fig. 5).

use std::path::Path;
use wlr_studio::headless;
use wlr_studio::scenario::Scenario;
use wlr_studio::scene::{palette, Primitive, Scene};
use wlr_studio::session::TickRecord;

fn at(times: &[f64]) -> Vec<(Scene, TickRecord)> {
    let scenario = Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &[]).unwrap();
    let mut out = Vec::new();
    let mut next = 0;
    headless::simulate(scenario, |session, rec| {
        while next < times.len() && rec.t_s >= times[next] - 0.0005 {
            out.push((session.scene(rec), *rec));
            next += 1;
        }
    });
    out
}

fn with_color(s: &Scene, c: [f32; 4]) -> Vec<&wlr_studio::scene::Solid> {
    s.solids.iter().filter(|x| x.color == c).collect()
}

#[test]
fn proportions_come_from_the_urdf_and_wheels_touch_the_ground() {
    let (scene, _) = &at(&[0.0])[0];
    let torso = with_color(scene, palette::TORSO);
    assert_eq!(torso.len(), 1);
    match torso[0].primitive {
        Primitive::Box { half_extents } => assert_eq!(half_extents.to_array(), [0.15, 0.1, 0.1]),
        p => panic!("torso drawn as {p:?}"),
    }
    let wheels = with_color(scene, palette::WHEEL);
    assert_eq!(wheels.len(), 2);
    for w in wheels {
        match w.primitive {
            Primitive::Cylinder { radius, .. } => {
                assert_eq!(radius, 0.15);
                let centre = w.world_from_local.w_axis;
                // the wheel's lowest point on the ground, to the soft contact's depth (< 1 mm)
                assert!(
                    (centre.z - radius).abs() < 1e-3,
                    "wheel bottom at {}",
                    centre.z - radius
                );
                // the cylinder's axis is the world's y (lateral)
                let axis = w.world_from_local.z_axis.truncate().normalize();
                assert!(axis.y.abs() > 0.999, "{axis}");
            }
            p => panic!("wheel drawn as {p:?}"),
        }
    }
    for c in [palette::THIGH, palette::CRUS] {
        for l in with_color(scene, c) {
            match l.primitive {
                Primitive::Cylinder {
                    radius,
                    half_length,
                } => assert_eq!((radius, half_length), (0.03, 0.25)),
                p => panic!("{p:?}"),
            }
        }
    }
}

#[test]
fn arrows_point_up_and_along_the_push_and_the_com_leads_while_accelerating() {
    let frames = at(&[1.5, 4.5]);
    for (k, (scene, rec)) in frames.iter().enumerate() {
        let accelerating = k == 0;
        // normal-force arrows point up
        // an arrow is a cylinder shaft (and its cone head), one per wheel in contact: both
        // wheels bear load at these instants, so two shafts of each kind must be drawn
        let shafts = |items: &[&wlr_studio::scene::Solid]| {
            items
                .iter()
                .filter(|i| matches!(i.primitive, Primitive::Cylinder { .. }))
                .count()
        };
        let normals = with_color(scene, palette::NORMAL_FORCE);
        assert_eq!(shafts(&normals), 2, "t {}: normal-force arrows", rec.t_s);
        for n in &normals {
            if let Primitive::Cylinder { .. } = n.primitive {
                assert!(n.world_from_local.z_axis.truncate().normalize().z > 0.999);
            }
        }
        // friction arrows point forward while accelerating, backward while braking
        let friction = with_color(scene, palette::FRICTION_FORCE);
        assert_eq!(shafts(&friction), 2, "t {}: friction arrows", rec.t_s);
        for f in &friction {
            if let Primitive::Cylinder { .. } = f.primitive {
                let dir = f.world_from_local.z_axis.truncate().normalize();
                assert!(
                    if accelerating {
                        dir.x > 0.999
                    } else {
                        dir.x < -0.999
                    },
                    "t {}: {dir}",
                    rec.t_s
                );
            }
        }
        // Fig. 5: the CoM ahead of the support point while accelerating, behind while braking
        let support_x = 0.5 * (rec.truth.link_poses[3].0.x + rec.truth.link_poses[6].0.x);
        let lead = rec.truth.com_m.x - support_x;
        assert!(
            if accelerating {
                lead > 0.01
            } else {
                lead < -0.01
            },
            "t {}: lead {lead}",
            rec.t_s
        );
    }
}
