//! Gains for another robot: the defaults (tuned on the paper's 48 kg robot) carried over by
//! keeping each loop's closed-loop bandwidth and damping ratio, so that `wlr-studio init` writes
//! a scenario that balances the engineer's own robot before any tuning.
//!
//! Each loop is a PD (or a sliding surface) acting on one inertia of the robot, its *plant*:
//!
//! | gains | loop | plant P | bandwidth, damping |
//! |---|---|---|---|
//! | `kp_z`, `kd_z` | height, Eq. 20 | the torso's mass m_b (m_b z'' = f_z - m_b g, fed forward) | w = sqrt(kp / P), zeta = kd / (2 sqrt(kp P)) |
//! | `kp_pitch`, `kd_pitch` | pitch, Eq. 21 | the torso's pitch inertia about its CoM, I_by | same |
//! | `kp_roll`, `kd_roll` | roll (beyond the paper) | the torso's roll inertia about its CoM, I_bx, and gravity's roll stiffness G_x = g (m_b z_b + m_legs z_hips / 2) | kp: the larger of w kept and kp / G_x kept; kd: zeta kept |
//! | `kp_yaw`, `kd_yaw`, `ki_yaw` | heading (beyond the paper) | the whole robot's yaw inertia about the vertical through the hips' midpoint, I_z | the PID's three poles, each ki / P, kd / P, kp / P |
//! | `c_max`, `c0`, `adapt_rate` | speed, Eq. 17-19 | m_b | c-hat / m_b (an acceleration) and its rate per m/s^2 of s |
//! | `slip.lean_damping_ns_per_m`, `scissor_damping_ns_per_m` | traction, the scissor mode (beyond the paper) | m_b | the modes' decay rates, damping / m_b |
//!
//! Every such gain is the default times P_robot / P_paper: a loop `kp / P` (s^-2), `kd / P`
//! (s^-1) keeps w and zeta exactly. The roll loop also fights gravity, which nothing feeds
//! forward (the pitch loop's gravity moment is, Eq. 13): rolled by phi, the robot's weight above
//! the wheels tips it further by about G_x phi. G_x scales with m L, the inertia with m L^2, so on
//! a small robot the inertia rule alone leaves too little stiffness: the paper robot scaled to
//! 0.3 of its lengths, roll stiffness 4.6 x G_x where the paper's has 13 x, rolled onto one wheel
//! 4.6 s into its plan (`tests/init.rs`). So kp_roll = 600 max(I_bx / I_bx', G_x / G_x') (the
//! primes the paper robot's), and kd_roll = 40 sqrt((kp_roll / 600) (I_bx / I_bx')), which
//! keeps the damping ratio; the bandwidth then rises where gravity's rule wins, as sqrt(g / L)
//! does. `lambda` (1/s, the sliding surface's bandwidth),
//! `boundary_layer` and `adapt_dead_zone` (accelerations), `c_leak` (1/s), `k_g` and the
//! switches keep their values: none of them depends on a mass.
//!
//! Departure: Eq. 17's `s` term, f_x = -(s + c-hat sat(s / Delta)), has a unit coefficient
//! (1 kg), which the paper does not scale. The reaching dynamics inside the boundary layer,
//! (1 + c-hat / Delta) s / m_b, therefore gain (1 / m_b) relative to the paper robot's as m_b
//! falls: at m_b = 5 kg (0.125 x) the loop gain is 1.6 x the paper's 0.275 1/kg (0.45), at 40 kg equal.
//! Scaling the 1 would depart from Eq. 17; the sliding surface (lambda) sets the closed loop's
//! bandwidth once on it, and that is kept.
//!
//! The inertias are taken at the legs' zero pose (straight down, the description's frames);
//! the rest pose's bend changes the yaw inertia only through the links' own small tensors.

use super::params::Gains;
use crate::model::description::{Link, RobotDescription};

/// The inertias the gains scale with (see the module's table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plants {
    /// m_b (kg): the height and speed loops' plant.
    pub torso_mass_kg: f64,
    /// I_by (kg m^2): the pitch loop's.
    pub torso_pitch_kgm2: f64,
    /// I_bx (kg m^2): the roll loop's.
    pub torso_roll_kgm2: f64,
    /// G_x (N m/rad): gravity's roll stiffness, g (m_b z_b + m_legs z_hips / 2), the torso's CoM
    /// at `z_b` and the hips at `z_hips` above the ground in the nominal stance (hips
    /// `RobotDescription::nominal_hip_height_m` above the axles), the legs' CoM halfway up.
    pub roll_gravity_nm_per_rad: f64,
    /// I_z (kg m^2): the heading loop's, the whole robot about the vertical through the hips'
    /// midpoint.
    pub yaw_kgm2: f64,
}

impl Plants {
    /// The plants of robot `d`.
    pub fn of(d: &RobotDescription) -> Self {
        let torso = &d.torso;
        // the vertical through the hips' midpoint, in the torso frame
        let centre = 0.5 * (d.legs[0].hip_in_torso_m + d.legs[1].hip_in_torso_m);
        let about_centre = |link: &Link, origin: glam::DVec3| {
            let c = origin + link.com_in_link_m - centre;
            link.inertia_kgm2.z_axis.z + link.mass_kg * (c.x * c.x + c.y * c.y)
        };
        let mut yaw = about_centre(torso, glam::DVec3::ZERO);
        for leg in &d.legs {
            let thigh = leg.hip_in_torso_m;
            let crus = thigh + leg.knee_in_thigh_m;
            let wheel = crus + leg.wheel_in_crus_m;
            yaw += about_centre(&leg.thigh, thigh)
                + about_centre(&leg.crus, crus)
                + about_centre(&leg.wheel, wheel);
        }
        let z_hips = d.legs[0].wheel_radius_m() + d.nominal_hip_height_m();
        let z_b = z_hips - d.z1_m();
        let legs_kg = d.total_mass_kg() - torso.mass_kg;
        Plants {
            torso_mass_kg: torso.mass_kg,
            torso_pitch_kgm2: torso.inertia_kgm2.y_axis.y,
            torso_roll_kgm2: torso.inertia_kgm2.x_axis.x,
            roll_gravity_nm_per_rad: crate::model::GRAVITY_MPS2
                * (torso.mass_kg * z_b + legs_kg * z_hips / 2.0),
            yaw_kgm2: yaw,
        }
    }

    /// The plants of the robot the defaults were tuned on (`assets/wlr.urdf`).
    pub fn paper() -> Self {
        Plants::of(&RobotDescription::paper())
    }
}

/// The plant ratio a carried-over gain is multiplied by (the module's table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ratio {
    /// m_b: the height, speed and scissor loops.
    TorsoMass,
    /// I_by: the pitch loop.
    TorsoPitch,
    /// kp_roll's: the larger of I_bx's ratio and G_x's.
    RollStiffness,
    /// kd_roll's: I_bx's where that rule won kp_roll's, else sqrt(kp_roll's x I_bx's), which
    /// keeps the damping ratio.
    RollDamping,
    /// I_z: the heading loop.
    Yaw,
}

/// A gain's field in [`Gains`].
pub type GainField = fn(&mut Gains) -> &mut f64;

/// Every gain carried over to another robot: its key in a scenario's `[gains]`, its field, and
/// the plant ratio it is multiplied by; every other gain keeps its value. The one list that
/// [`scaled_gains`] applies and `wlr-studio init` writes out with each formula.
pub const SCALED_GAINS: [(&str, GainField, Ratio); 13] = [
    ("c_max", |g| &mut g.c_max, Ratio::TorsoMass),
    ("c0", |g| &mut g.c0, Ratio::TorsoMass),
    ("adapt_rate", |g| &mut g.adapt_rate, Ratio::TorsoMass),
    ("kp_z", |g| &mut g.kp_z, Ratio::TorsoMass),
    ("kd_z", |g| &mut g.kd_z, Ratio::TorsoMass),
    ("kp_pitch", |g| &mut g.kp_pitch, Ratio::TorsoPitch),
    ("kd_pitch", |g| &mut g.kd_pitch, Ratio::TorsoPitch),
    ("kp_roll", |g| &mut g.kp_roll, Ratio::RollStiffness),
    ("kd_roll", |g| &mut g.kd_roll, Ratio::RollDamping),
    ("kp_yaw", |g| &mut g.kp_yaw, Ratio::Yaw),
    ("kd_yaw", |g| &mut g.kd_yaw, Ratio::Yaw),
    ("ki_yaw", |g| &mut g.ki_yaw, Ratio::Yaw),
    (
        "scissor_damping_ns_per_m",
        |g| &mut g.scissor_damping_ns_per_m,
        Ratio::TorsoMass,
    ),
];

/// The plants of the robot the gains were tuned on (`from`) and of the one they are carried
/// over to (`to`): each [`Ratio`]'s factor and how it was reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ratios {
    pub from: Plants,
    pub to: Plants,
}

impl Ratios {
    /// Whether gravity's rule gives kp_roll's factor (the inertia's would leave too little
    /// stiffness: the module's doc).
    fn gravity_rules_roll(&self) -> bool {
        self.factor(Ratio::RollStiffness) != self.to.torso_roll_kgm2 / self.from.torso_roll_kgm2
    }

    /// The factor of `r`: exactly 1 where `from == to`.
    pub fn factor(&self, r: Ratio) -> f64 {
        let (a, b) = (&self.from, &self.to);
        let roll = b.torso_roll_kgm2 / a.torso_roll_kgm2;
        let roll_kp = roll.max(b.roll_gravity_nm_per_rad / a.roll_gravity_nm_per_rad);
        match r {
            Ratio::TorsoMass => b.torso_mass_kg / a.torso_mass_kg,
            Ratio::TorsoPitch => b.torso_pitch_kgm2 / a.torso_pitch_kgm2,
            Ratio::RollStiffness => roll_kp,
            Ratio::RollDamping if roll_kp == roll => roll,
            Ratio::RollDamping => (roll_kp * roll).sqrt(),
            Ratio::Yaw => b.yaw_kgm2 / a.yaw_kgm2,
        }
    }

    /// How `r`'s factor is reached, for a scenario's comment, its numbers written by `num`:
    /// "x m_b 8.89 / 40 kg".
    pub fn describe(&self, r: Ratio, num: fn(f64) -> String) -> String {
        let (a, b) = (&self.from, &self.to);
        let ratio = |what: &str, x: f64, y: f64, unit: &str| {
            format!("x {what} {} / {} {unit}", num(y), num(x))
        };
        let inertia = ratio("I_bx", a.torso_roll_kgm2, b.torso_roll_kgm2, "kg m^2");
        let gravity = || {
            ratio(
                "G_x",
                a.roll_gravity_nm_per_rad,
                b.roll_gravity_nm_per_rad,
                "N m/rad (gravity's roll stiffness: its ratio above I_bx's)",
            )
        };
        match r {
            Ratio::TorsoMass => ratio("m_b", a.torso_mass_kg, b.torso_mass_kg, "kg"),
            Ratio::TorsoPitch => ratio("I_by", a.torso_pitch_kgm2, b.torso_pitch_kgm2, "kg m^2"),
            Ratio::RollStiffness if self.gravity_rules_roll() => gravity(),
            Ratio::RollDamping if self.gravity_rules_roll() => format!(
                "x sqrt(kp_roll's {} x I_bx's {}): the damping ratio kept",
                num(self.factor(Ratio::RollStiffness)),
                num(b.torso_roll_kgm2 / a.torso_roll_kgm2)
            ),
            Ratio::RollStiffness | Ratio::RollDamping => inertia,
            Ratio::Yaw => ratio("I_z", a.yaw_kgm2, b.yaw_kgm2, "kg m^2"),
        }
    }
}

/// `base` (tuned on the robot whose plants are `from`) carried over to the robot whose plants
/// are `to`: each gain of [`SCALED_GAINS`] times its plant's ratio; the others as they are.
/// `from == to` returns `base` bit for bit.
pub fn scaled_gains(base: &Gains, from: &Plants, to: &Plants) -> Gains {
    let ratios = Ratios {
        from: *from,
        to: *to,
    };
    let mut g = *base;
    for (_, field, ratio) in SCALED_GAINS {
        *field(&mut g) *= ratios.factor(ratio);
    }
    g
}

/// Traction control's lean damping (N s/m) carried over like the speed loop's forces: times
/// the torso masses' ratio.
pub fn scaled_lean_damping(base_ns_per_m: f64, from: &Plants, to: &Plants) -> f64 {
    base_ns_per_m * (to.torso_mass_kg / from.torso_mass_kg)
}

/// A second-order loop's natural frequency (rad/s) and damping ratio for stiffness `kp`,
/// damping `kd` on plant `p`: what [`scaled_gains`] keeps.
pub fn bandwidth_and_damping(kp: f64, kd: f64, p: f64) -> (f64, f64) {
    ((kp / p).sqrt(), kd / (2.0 * (kp * p).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot unlike the paper's: every plant changed by a different factor; gravity's roll
    /// stiffness `roll_g` times the paper's.
    fn other(roll_g: f64) -> Plants {
        Plants {
            torso_mass_kg: 5.1,
            torso_pitch_kgm2: 0.0246,
            torso_roll_kgm2: 0.031,
            roll_gravity_nm_per_rad: roll_g * Plants::paper().roll_gravity_nm_per_rad,
            yaw_kgm2: 0.09,
        }
    }

    #[test]
    fn the_paper_robot_keeps_the_defaults_bit_for_bit() {
        let p = Plants::paper();
        assert_eq!(scaled_gains(&Gains::DEFAULT, &p, &p), Gains::DEFAULT);
        assert_eq!(scaled_lean_damping(25.0, &p, &p), 25.0);
    }

    #[test]
    fn every_loop_keeps_its_bandwidth_and_damping_ratio() {
        // gravity's roll stiffness falls faster than I_bx (0.116 x): the inertia rule wins
        let (from, to) = (Plants::paper(), other(0.05));
        let (a, b) = (Gains::DEFAULT, scaled_gains(&Gains::DEFAULT, &from, &to));
        let loops = |g: &Gains, p: &Plants| {
            [
                bandwidth_and_damping(g.kp_z, g.kd_z, p.torso_mass_kg),
                bandwidth_and_damping(g.kp_pitch, g.kd_pitch, p.torso_pitch_kgm2),
                bandwidth_and_damping(g.kp_roll, g.kd_roll, p.torso_roll_kgm2),
                bandwidth_and_damping(g.kp_yaw, g.kd_yaw, p.yaw_kgm2),
                bandwidth_and_damping(g.ki_yaw, g.kd_yaw, p.yaw_kgm2),
                // the speed loop: c-hat and its rate as accelerations
                (g.c_max / p.torso_mass_kg, g.adapt_rate / p.torso_mass_kg),
            ]
        };
        for (i, (x, y)) in loops(&a, &from).iter().zip(loops(&b, &to)).enumerate() {
            // the same to rounding (a product and a quotient of doubles)
            assert!((x.0 - y.0).abs() <= 1e-12 * x.0, "loop {i}: {x:?} vs {y:?}");
            assert!((x.1 - y.1).abs() <= 1e-12 * x.1, "loop {i}: {x:?} vs {y:?}");
        }
        // what depends on no mass is kept
        assert_eq!(
            (b.lambda, b.boundary_layer, b.adapt_dead_zone, b.k_g),
            (a.lambda, a.boundary_layer, a.adapt_dead_zone, a.k_g)
        );
        // and the gains did move: the test would pass vacuously on the paper's plants
        assert!(b.kp_z < 0.2 * a.kp_z && b.kp_pitch < 0.1 * a.kp_pitch);
    }

    #[test]
    fn the_roll_stiffness_keeps_its_margin_over_gravity() {
        let from = Plants::paper();
        let a = Gains::DEFAULT;
        let ratio = |g: &Gains, p: &Plants| g.kp_roll / p.roll_gravity_nm_per_rad;
        let zeta = |g: &Gains, p: &Plants| {
            bandwidth_and_damping(g.kp_roll, g.kd_roll, p.torso_roll_kgm2).1
        };
        for roll_g in [0.05, 0.116, 0.3, 1.0, 3.0] {
            let to = other(roll_g);
            let b = scaled_gains(&a, &from, &to);
            // never less than either rule asks
            assert!(
                ratio(&b, &to) >= ratio(&a, &from) * (1.0 - 1e-12),
                "{roll_g}"
            );
            let (w_a, _) = bandwidth_and_damping(a.kp_roll, a.kd_roll, from.torso_roll_kgm2);
            let (w_b, _) = bandwidth_and_damping(b.kp_roll, b.kd_roll, to.torso_roll_kgm2);
            assert!(w_b >= w_a * (1.0 - 1e-12), "{roll_g}");
            // the damping ratio always kept
            assert!((zeta(&b, &to) - zeta(&a, &from)).abs() < 1e-12, "{roll_g}");
        }
        // where gravity's rule wins the bandwidth rises as sqrt(kp ratio / I ratio)
        let to = other(0.3);
        let b = scaled_gains(&a, &from, &to);
        assert!((b.kp_roll - 600.0 * 0.3).abs() < 1e-9);
    }

    /// Each ratio's description (`init` writes it beside each gain) is the formula that gives
    /// its factor: its numbers, read back, multiply out to the factor, whichever rule wins
    /// the roll stiffness (gravity's at 0.3, the inertia's at 0.05).
    #[test]
    fn each_ratio_says_how_its_factor_is_reached() {
        let numbers = |text: &str| -> Vec<f64> {
            text.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                .filter_map(|w| w.parse().ok())
                .collect()
        };
        for roll_g in [0.05, 0.3] {
            let r = Ratios {
                from: Plants::paper(),
                to: other(roll_g),
            };
            for (key, _, ratio) in SCALED_GAINS {
                let text = r.describe(ratio, |x| format!("{x:e}"));
                let n = numbers(&text);
                let from_text = if text.starts_with("x sqrt(") {
                    (n[0] * n[1]).sqrt()
                } else {
                    n[0] / n[1]
                };
                let factor = r.factor(ratio);
                assert!(
                    (from_text - factor).abs() <= 1e-12 * factor,
                    "{key} at {roll_g}: {text} gives {from_text}, the factor is {factor}"
                );
            }
            let kp = r.describe(Ratio::RollStiffness, |x| format!("{x}"));
            assert_eq!(kp.contains("G_x"), roll_g == 0.3, "{kp}");
        }
    }

    #[test]
    fn the_paper_robots_plants_are_its_urdfs() {
        let p = Plants::paper();
        assert_eq!(p.torso_mass_kg, 40.0);
        assert_eq!(p.torso_pitch_kgm2, 0.43333333333333335);
        assert_eq!(p.torso_roll_kgm2, 0.2666666666666667);
        // G_x: the torso's CoM at 0.15 + 0.8 + 0.1 m, the legs' 8 kg halfway to the hips at 0.95
        let g = 9.81 * (40.0 * 1.05 + 8.0 * 0.95 / 2.0);
        assert!((p.roll_gravity_nm_per_rad - g).abs() < 1e-9);
        // I_z by hand: the torso's 0.43333 + per side the thigh's and crus' own 0.00045 and
        // 1 kg at 0.15 m, the wheel's 0.01151667 and 2 kg at 0.2 m (0.15 + 0.05)
        let side = 2.0 * (0.00045 + 0.0225) + 0.011516666666666666 + 2.0 * 0.04;
        assert!((p.yaw_kgm2 - (0.43333333333333335 + 2.0 * side)).abs() < 1e-12);
    }
}
