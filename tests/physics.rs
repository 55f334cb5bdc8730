//! Physics checks of the simulation itself, with the robot held upright (torso rotation
//! locked, hips and knees held by a stiff PD at the standing posture) and a constant torque on
//! both wheels. They protect the contact representation (cylinder wheel on a half-space,
//! Coulomb friction, impulse joints) against the pitfalls in docs/tech-notes.md (section 3).

use std::path::Path;
use wlr_studio::model::RobotDescription;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;
use wlr_studio::sim::{Ground, Sim, SimParams};

const DT: f64 = 0.001;

/// Runs the held robot with wheel torque `tau_nm` on each wheel for `secs` after a 0.3 s
/// settle; returns (torso speed samples every tick, the sim).
fn held_run(mu: f64, tau_nm: f64, secs: f64) -> (Vec<f64>, Sim) {
    let d = RobotDescription::paper();
    let mut sim = Sim::standing(
        &d,
        Ground {
            mu,
            patches: vec![],
        },
        1.14,
        SimParams::default(),
    );
    sim.hold_torso_upright(true);
    let q0 = sim.sensors();
    let mut speeds = Vec::new();
    let settle = 300;
    let total = settle + (secs / DT) as usize;
    for k in 0..total {
        let s = sim.sensors();
        let mut tau = [0.0; 6];
        for j in [0, 1, 3, 4] {
            tau[j] = 1000.0 * (q0.encoders[j].angle_rad - s.encoders[j].angle_rad)
                - 50.0 * s.encoders[j].rate_radps;
        }
        if k >= settle {
            tau[2] = tau_nm;
            tau[5] = tau_nm;
        }
        sim.set_torques(tau);
        sim.step().expect("finite");
        if k >= settle {
            speeds.push(sim.truth().torso_vel_mps.x);
        }
    }
    (speeds, sim)
}

/// Mean acceleration between two sample indices (m/s^2).
fn accel(speeds: &[f64], from: usize, to: usize) -> f64 {
    (speeds[to] - speeds[from]) / ((to - from) as f64 * DT)
}

#[test]
fn rolling_without_slip_matches_the_analytic_acceleration() {
    let d = RobotDescription::paper();
    let m = d.total_mass_kg();
    let r = d.legs[0].wheel_radius_m();
    let i_w = d.legs[0].wheel.inertia_kgm2.y_axis.y;
    let tau = 5.0;
    // a = 2 tau / (M r + 2 I_wheel / r): two wheels, each tau, rolling without slip
    let expect = 2.0 * tau / (m * r + 2.0 * i_w / r);
    let (v, sim) = held_run(1.0, tau, 1.5);
    let a = accel(&v, 200, 1400);
    // the margins, printed for docs/testing.md's table (`-- --nocapture`)
    eprintln!(
        "rolling: a = {a:.4} m/s^2, analytic {expect:.4} ({:+.2} %), slip {:?} m/s",
        100.0 * (a - expect) / expect,
        sim.truth().slip_speed_mps
    );
    // Tolerance 1 %: the bound. The held legs add nothing (rigid posture) and the
    // slip at mu = 1 is far from saturation (F/N = a / g ~ 0.14).
    assert!(
        (a - expect).abs() / expect < 0.01,
        "a = {a:.4}, analytic {expect:.4}"
    );
    let slip = sim.truth().slip_speed_mps;
    assert!(
        slip[0].abs() < 0.01 && slip[1].abs() < 0.01,
        "slip {slip:?}"
    );
}

#[test]
fn sliding_on_ice_gives_mu_g() {
    let mu = 0.15;
    // 30 N m per wheel asks for far more than mu N: the wheels spin and slide
    let (v, sim) = held_run(mu, 30.0, 1.5);
    let a = accel(&v, 300, 1400);
    let expect = mu * 9.81;
    eprintln!(
        "sliding: a = {a:.4} m/s^2, mu g {expect:.4} ({:+.2} %)",
        100.0 * (a - expect) / expect
    );
    // Tolerance 2 %: the bound for kinetic friction.
    assert!(
        (a - expect).abs() / expect < 0.02,
        "a = {a:.4}, mu g = {expect:.4}"
    );
    assert!(
        sim.truth().slip_speed_mps[0] < -0.5,
        "the wheels spin faster than they roll"
    );
}

#[test]
fn zero_torque_does_not_drift() {
    // 1 s for the held posture to settle into its PD sag (the torso drops 13 mm and rocks
    // the robot by up to 3 mm/s), then 2 s of zero wheel torque.
    let (v, _) = held_run(1.0, 0.0, 3.0);
    let drift = v[v.len() - 1] - v[1000];
    eprintln!("drift: {:.3} mm/s in 2 s", drift * 1e3);
    // 1 mm/s: the bound; a cylinder on a cuboid reached 0.7 m/s in 10 s here. What
    // remains is a creep of about 0.4 mm/s^2 (0.02 N of contact friction), measured and
    // reported in docs/testing.md.
    assert!(drift.abs() < 0.001, "drifted by {drift} m/s in 2 s");
}

/// The engine-measured contact forces (the metrics' "true" F and N) satisfy Newton's law for
/// the whole robot while it balances and accelerates under the controller: the two wheels'
/// forces equal the total mass times the CoM's acceleration plus its weight.
#[test]
fn measured_contact_forces_balance_the_robots_momentum() {
    let scenario = Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &[]).unwrap();
    let m = scenario.description.total_mass_kg();
    let mut session = Session::new(scenario);
    let mut com = Vec::new();
    let mut forces = Vec::new();
    for _ in 0..2000 {
        let r = session.step().unwrap();
        com.push(r.truth.com_m);
        let c = &r.truth.contacts;
        forces.push((
            c[0].friction_n + c[1].friction_n,
            c[0].normal_n + c[1].normal_n,
        ));
    }
    let mut worst: f64 = 0.0;
    for k in (100..1990).step_by(50) {
        // 10 ticks of force against the CoM's second difference over the same ticks
        let (mut ax, mut az, mut fx, mut fz) = (0.0, 0.0, 0.0, 0.0);
        for j in k - 5..k + 5 {
            let a = (com[j + 1] - 2.0 * com[j] + com[j - 1]) / (DT * DT);
            ax += a.x / 10.0;
            az += a.z / 10.0;
            fx += forces[j].0 / 10.0;
            fz += forces[j].1 / 10.0;
        }
        worst = worst
            .max((fx - m * ax).abs())
            .max((fz - m * (az + 9.81)).abs());
    }
    eprintln!("momentum: worst Newton residual {worst:.3} N");
    // 1 % of the weight (4.7 N): the CoM is computed from body poses, which the joints'
    // compliance moves by fractions of a millimetre; seen here within about 1 N.
    assert!(worst < 0.01 * m * 9.81, "Newton residual {worst} N");
}

/// The hip and knee torques that hold `d` still at its rest pose for hips at 0.8 (L1 + L2)
/// above the axles (torso rotation locked, hips and knees on a stiff PD, wheels free), the
/// left leg's means over the last 0.5 s of 2 s; and the joint angles they hold.
fn holding_torques(d: &RobotDescription, stiffness: f64, damping: f64) -> ([f64; 2], [f64; 2]) {
    let leg = &d.legs[0];
    let reach = leg.crus_length_m() + leg.thigh_length_m();
    let height = leg.wheel_radius_m() + 0.8 * reach - d.z1_m();
    let ground = Ground {
        mu: 1.0,
        patches: vec![],
    };
    let mut sim = Sim::standing(d, ground, height, SimParams::default());
    sim.hold_torso_upright(true);
    let q0 = sim.sensors();
    let (mut sum, mut n) = ([0.0; 2], 0.0);
    for k in 0..2000 {
        let s = sim.sensors();
        let mut tau = [0.0; 6];
        for j in [0, 1, 3, 4] {
            tau[j] = stiffness * (q0.encoders[j].angle_rad - s.encoders[j].angle_rad)
                - damping * s.encoders[j].rate_radps;
        }
        sim.set_torques(tau);
        sim.step().expect("finite");
        if k >= 1500 {
            sum[0] += tau[0];
            sum[1] += tau[1];
            n += 1.0;
        }
    }
    let s = sim.sensors();
    (
        [sum[0] / n, sum[1] / n],
        [s.encoders[0].angle_rad, s.encoders[1].angle_rad],
    )
}

/// The model's statics (Eq. 8-10's G and J, generalised to CoMs off the links' axes) give
/// the torques with which the simulated robot holds itself, for the paper's robot and for a
/// robot imported from a CAD-style URDF (tests/fixtures/cad-biped.urdf: z axes in turned
/// frames, a bent zero pose, CoMs off the links' axes, merged bodies): with the torso's
/// weight shared by the legs (f_y = m_b g / 2, f_x = 0: no wheel torque), the wheel joint's
/// balance gives the hip's n_z = -(G_1 + J_21 f_y) and the knee's G_2 + J_22 f_y + n_z.
#[test]
fn the_models_statics_hold_the_simulated_robot() {
    use wlr_studio::model::leg::{self, LegJoints, LinkMass};
    use wlr_studio::model::RobotModel;
    let cad = RobotDescription::from_urdf_file(Path::new("tests/fixtures/cad-biped.urdf"))
        .expect("the fixture imports");
    for (name, d, stiffness, damping) in [
        ("paper", RobotDescription::paper(), 1000.0, 50.0),
        ("cad", cad, 150.0, 1.5),
    ] {
        let (measured, [q_hip, q_knee]) = holding_torques(&d, stiffness, damping);
        let model = RobotModel::from_description(&d);
        let predict = |p: &leg::LegParams| {
            let q = LegJoints {
                th01_rad: std::f64::consts::FRAC_PI_2 - q_hip - q_knee,
                th2_rad: q_knee,
                ..Default::default()
            };
            let fy = d.torso.mass_kg * 9.81 / 2.0;
            let (j, g) = (leg::jacobian(p, &q), leg::g_hat(p, &q, 0.0, 0.0).gravity);
            let n_z = -(g[0] + j[1][0] * fy);
            [n_z, g[1] + j[1][1] * fy + n_z]
        };
        let p = model.legs[0];
        let [hip, knee] = predict(&p);
        // The scale of the torques: the robot's weight over its leg's length. Within 2e-4 of
        // it: rapier's f32 statics and the PD's residual motion (measured: 1.4e-5 for the
        // paper's robot, 3.5e-5 for the cad one); the rods in place of the cad robot's own
        // links miss by 2.4e-3 of it (checked below).
        let scale = d.total_mass_kg() * 9.81 * (p.l1_m + p.l2_m);
        let tol = 2e-4 * scale;
        assert!(
            (measured[0] - hip).abs() < tol && (measured[1] - knee).abs() < tol,
            "{name}: measured hip {:.4} knee {:.4}, model {hip:.4} {knee:.4} (tol {tol:.4})",
            measured[0],
            measured[1]
        );
        if name == "cad" {
            // the paper's rods in place of the links' own mass distribution miss the mark
            let rods = leg::LegParams {
                crus: LinkMass::rod(p.l1_m, p.m1_kg),
                thigh: LinkMass::rod(p.l2_m, p.m2_kg),
                ..p
            };
            let [hip_r, knee_r] = predict(&rods);
            let miss = (measured[0] - hip_r)
                .abs()
                .max((measured[1] - knee_r).abs());
            assert!(
                miss > tol,
                "{name}: rods miss by only {miss:.4} (tol {tol:.4})"
            );
        }
    }
}
