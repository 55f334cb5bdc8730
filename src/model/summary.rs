//! What `wlr-studio robot URDF` prints: a URDF as the paper's robot was understood (bodies,
//! roles, the model's parameters, limits, the rest pose), for an engineer to check before
//! tuning.

use super::description::NOMINAL_HIP_HEIGHT_FRACTION;
use super::import::Imported;
use super::posture::balanced_posture;
use super::roles::Role;
use std::fmt::Write;

/// The summary, one fact a line, in SI units.
pub fn summary(r: &Imported) -> String {
    let mut s = String::new();
    let d = &r.description;
    let _ = writeln!(
        s,
        "bodies (fixed joints merged), mass and CoM in the body's frame:"
    );
    for b in &r.merged.bodies {
        let c = b.mass.com_m;
        let _ = writeln!(
            s,
            "  {:<24} {:>9.3} kg  CoM ({:.4}, {:.4}, {:.4}) m  {} link(s)",
            b.name,
            b.mass.mass_kg,
            c.x + 0.0,
            c.y + 0.0,
            c.z + 0.0,
            b.links.len()
        );
    }
    let _ = writeln!(s, "joint roles ({}):", r.roles_found_by());
    for role in Role::ALL {
        let j = r.joint(role);
        let map = r.maps[role.leg()][role.joint()];
        let range = match r.ranges_rad[role.leg()][role.joint()] {
            Some((lo, hi)) => format!("range [{lo:.3}, {hi:.3}] rad"),
            None => "continuous (no usable position limits)".to_string(),
        };
        let motor = match d.legs[role.leg()].limits[role.joint()] {
            Some(l) => format!("{} N m, {} rad/s", l.effort_nm, l.velocity_radps),
            None => "no motor limits".to_string(),
        };
        let _ = writeln!(
            s,
            "  {:<12} {:<20} paper angle = {:+} x file {:+.4} rad; {range}; {motor}",
            role.key(),
            j.name,
            map.sign,
            map.offset_rad + 0.0
        );
    }
    model_lines(&mut s, r);
    s
}

/// The paper's parameters and the rest pose.
fn model_lines(s: &mut String, r: &Imported) {
    let d = &r.description;
    let leg = &d.legs[0];
    let (l1, l2) = (leg.crus_length_m(), leg.thigh_length_m());
    let _ = writeln!(
        s,
        "the paper's model (left leg; the right's in brackets where it differs):"
    );
    let _ = writeln!(
        s,
        "  m_b {:.3} kg (torso: the root body); total {:.3} kg",
        d.torso.mass_kg,
        d.total_mass_kg()
    );
    let _ = writeln!(
        s,
        "  I_by {:.5} kg m^2 (the torso about its lateral axis)",
        d.torso.inertia_kgm2.y_axis.y
    );
    let right = &d.legs[1];
    let pair = |a: f64, b: f64| {
        let (a, b) = (format!("{a:.4}"), format!("{b:.4}"));
        if a == b {
            a
        } else {
            format!("{a} ({b})")
        }
    };
    let ball = matches!(leg.wheel.shape, super::description::Shape::Sphere { .. });
    let _ = writeln!(
        s,
        "  L2 (thigh) {} m, L1 (crus) {} m, r {} m{}",
        pair(l2, right.thigh_length_m()),
        pair(l1, right.crus_length_m()),
        pair(leg.wheel_radius_m(), right.wheel_radius_m()),
        if ball {
            " (ball wheels: a collision sphere)"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "  z_1 {:.4} m (the hips' height from the torso's CoM), hips {:.4} m apart",
        d.z1_m(),
        (leg.hip_in_torso_m.y - right.hip_in_torso_m.y).abs()
    );
    for (name, link, length) in [
        ("thigh", &leg.thigh, l2),
        ("crus", &leg.crus, l1),
        ("wheel", &leg.wheel, 0.0),
    ] {
        let c = link.com_in_link_m;
        let along = if length > 0.0 {
            format!(", {:.3} of the way along", -c.z / length + 0.0)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "  {name:<5} {:.4} kg, CoM {:.4} m down the link and {:.4} m across{along}, I_yy {:.6} kg m^2",
            link.mass_kg, -c.z + 0.0, c.x + 0.0, link.inertia_kgm2.y_axis.y
        );
    }
    rest_lines(s, r);
}

/// The hip and knee of the left leg whose angle in `q` (paper angles, [`crate::sensors::JOINT_NAMES`]
/// order) is outside its joint's range, each as "name (angle outside [lo, hi])".
pub fn outside_ranges(r: &Imported, q: &[f64; 6]) -> Vec<String> {
    (0..2)
        .filter_map(|k| {
            let (lo, hi) = r.ranges_rad[0][k]?;
            (q[k] < lo || q[k] > hi).then(|| {
                format!(
                    "{} ({:.4} outside [{lo:.4}, {hi:.4}])",
                    r.joint(Role::ALL[k]).name,
                    q[k]
                )
            })
        })
        .collect()
}

/// The rest pose at the nominal hip height, in the paper's and the file's angles.
fn rest_lines(s: &mut String, r: &Imported) {
    let d = &r.description;
    let hip_height = d.nominal_hip_height_m();
    let (q, ahead) = balanced_posture(d, hip_height);
    let _ = writeln!(
        s,
        "rest pose at hips {hip_height:.3} m above the axles ({NOMINAL_HIP_HEIGHT_FRACTION} (L1 + L2)): hip {:.4}, knee {:.4} rad (paper angles), the hips {:.4} m ahead of the axles",
        q[0], q[1], ahead
    );
    let _ = writeln!(
        s,
        "  suggested nominal height (the torso's CoM above the ground, reference.height_m): {:.4} m",
        d.nominal_height_m()
    );
    let file = |k: usize| {
        let m = r.maps[0][k];
        (q[k] - m.offset_rad) * m.sign
    };
    let _ = writeln!(
        s,
        "  in the file's angles: {} {:.4}, {} {:.4} rad",
        r.joint(Role::LeftHip).name,
        file(0),
        r.joint(Role::LeftKnee).name,
        file(1)
    );
    let outside = outside_ranges(r, &q);
    let _ = if outside.is_empty() {
        writeln!(s, "  inside the joints' ranges")
    } else {
        writeln!(s, "  OUTSIDE the range of {}", outside.join(", "))
    };
    if !r.meshes.is_empty() {
        let visuals: Vec<_> = r.description.links().flat_map(|l| &l.visuals).collect();
        let triangles: usize = visuals.iter().map(|v| v.mesh.triangles()).sum();
        let primitives = visuals.iter().filter(|v| v.primitive).count();
        let _ = writeln!(
            s,
            "meshes: {} found, {} visuals drawn{}, {triangles} triangles (the window's `collision` shows the shapes below instead)",
            r.meshes.len(),
            visuals.len(),
            if primitives > 0 {
                format!(" ({primitives} of them boxes, cylinders and spheres)")
            } else {
                String::new()
            }
        );
    }
    let undrawn: Vec<String> = r
        .meshes
        .iter()
        .filter(|(_, p)| !super::meshes::is_drawn(p))
        .map(|(link, p)| format!("{link}: {}", p.display()))
        .collect();
    if !undrawn.is_empty() {
        let _ = writeln!(
            s,
            "not drawn (only STL meshes are; those links are drawn by their shapes): {}",
            undrawn.join(", ")
        );
    }
    if !r.stand_ins.is_empty() {
        let _ = writeln!(
            s,
            "collision view: stand-ins for {} (no box or cylinder collision)",
            r.stand_ins.join(", ")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::import::{import_str, ImportOptions};

    /// The shipped robot's summary states the paper's numbers.
    #[test]
    fn the_shipped_robot_reads_as_the_papers() {
        let text = include_str!("../../assets/wlr.urdf");
        let r = import_str(text, &ImportOptions::default()).unwrap();
        let s = summary(&r);
        for want in [
            "joint roles (by name)",
            "left_hip     hip_l                paper angle = +1 x file +0.0000 rad",
            "m_b 40.000 kg (torso: the root body); total 48.000 kg",
            "L2 (thigh) 0.5000 m, L1 (crus) 0.5000 m, r 0.1500 m",
            "z_1 -0.1000 m",
            "hips 0.3000 m apart",
            "300 N m, 60 rad/s",
        ] {
            assert!(s.contains(want), "`{want}` not in\n{s}");
        }
    }
}
