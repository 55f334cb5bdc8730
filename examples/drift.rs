use wlr_studio::model::RobotDescription;
use wlr_studio::sim::{Ground, Sim, SimParams};
fn main() {
    let d = RobotDescription::paper();
    let mut sim = Sim::standing(&d, Ground { mu: 1.0, patches: vec![] }, 1.14, SimParams { solver_iterations: std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(4), ..SimParams::default() });
    sim.hold_torso_upright(true);
    let q0 = sim.sensors();
    for k in 0..5300 {
        let s = sim.sensors();
        let mut tau = [0.0; 6];
        for j in [0, 1, 3, 4] { tau[j] = 1000.0 * (q0.encoders[j].angle_rad - s.encoders[j].angle_rad) - 50.0 * s.encoders[j].rate_radps; }
        sim.set_torques(tau);
        sim.step().unwrap();
        if k % 250 == 0 { let t = sim.truth(); println!("t={:.2} v={:.5} z={:.5} slip={:.5} F={:.2}", sim.time_s(), t.torso_vel_mps.x, t.torso_com_m.z, t.slip_speed_mps[0], t.contacts[0].friction_n); }
    }
}
