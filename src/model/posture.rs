//! The robot's rest pose: the posture that balances it over its wheels (a function of the
//! description alone; the simulation starts from it).

use super::description::RobotDescription;
use super::link_mass;
use glam::DVec3;
use std::f64::consts::FRAC_PI_2;

/// The posture that puts the hips `hip_height_m` above the axles with the whole robot's CoM
/// over the contact points, knees forward, torso level: the robot stands still without
/// friction. The links' CoMs where they are (off their axes too), the torso's where it is
/// ahead of or behind the hips. Returns joint angles in [`crate::sensors::JOINT_NAMES`] order and the
/// hips' offset ahead of the axle.
pub fn balanced_posture(d: &RobotDescription, hip_height_m: f64) -> ([f64; 6], f64) {
    let leg = &d.legs[0];
    let (l1, l2) = (leg.crus_length_m(), leg.thigh_length_m());
    let (m1, m2) = (leg.crus.mass_kg, leg.thigh.mass_kg);
    // each link's CoM (the paper's rods: at the middle, on the axis) and the torso's ahead of
    // the hips (the paper's: 0)
    let (crus, thigh) = (link_mass(&leg.crus, l1), link_mass(&leg.thigh, l2));
    let torso_ahead_m = -d.hip_from_com_m(0).x;
    let m_b_half = d.torso.mass_kg / 2.0;
    let h = hip_height_m.min(0.999 * (l1 + l2));
    // For a hip offset `dx` ahead of the axle: absolute crus and thigh angles (knee forward).
    let ik = |dx: f64| {
        let dist = (dx * dx + h * h).sqrt().min(0.999 * (l1 + l2));
        let to_hip = h.atan2(dx);
        // angle at the axle between the axle-hip line and the crus
        let cos_a = ((l1 * l1 + dist * dist - l2 * l2) / (2.0 * l1 * dist)).clamp(-1.0, 1.0);
        let phi1 = to_hip - cos_a.acos();
        let knee = DVec3::new(l1 * phi1.cos(), 0.0, l1 * phi1.sin());
        let phi2 = (h - knee.z).atan2(dx - knee.x);
        (phi1, phi2)
    };
    let moment = |dx: f64| {
        let (phi1, phi2) = ik(dx);
        let x1 = crus.rod_m / 2.0 * (phi1 + crus.offset_rad).cos();
        let x2 = l1 * phi1.cos() + thigh.rod_m / 2.0 * (phi2 + thigh.offset_rad).cos();
        m_b_half * (dx + torso_ahead_m) + m1 * x1 + m2 * x2
    };
    let (mut lo, mut hi) = (-0.3, 0.3);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if moment(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let dx = 0.5 * (lo + hi);
    let (phi1, phi2) = ik(dx);
    // phi2 = pi/2 - beta - q_hip, phi1 = phi2 - q_knee (see control::estimator), beta = 0
    let q_hip = FRAC_PI_2 - phi2;
    let q_knee = phi2 - phi1;
    ([q_hip, q_knee, 0.0, q_hip, q_knee, 0.0], dx)
}
