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
