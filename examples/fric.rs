use wlr_studio::model::RobotDescription;
use wlr_studio::sim::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mu: f64 = args[1].parse().unwrap();
    let rate: f64 = args[2].parse().unwrap(); // N m per s ramp of each wheel torque
    let iters: usize = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(4);
    let d = RobotDescription::paper();
    let mut sim = Sim::standing(&d, Ground { mu, patches: vec![] }, 1.14, SimParams { solver_iterations: iters, ..Default::default() });
    sim.hold_torso_upright(true);
    let q0 = sim.sensors();
    for k in 0..6000 {
        let s = sim.sensors();
        let mut tau = [0.0; 6];
        for j in [0, 1, 3, 4] { tau[j] = 1000.0 * (q0.encoders[j].angle_rad - s.encoders[j].angle_rad) - 50.0 * s.encoders[j].rate_radps; }
        let tw = if k > 500 { rate * (k - 500) as f64 * 0.001 } else { 0.0 };
        tau[2] = tw; tau[5] = tw;
        sim.set_torques(tau);
        sim.step().unwrap();
        let t = sim.truth();
        let c = t.contacts[0];
        if k % 100 == 0 || t.slip_speed_mps[0].abs() > 0.01 {
            println!("t={:.3} tau={:.2} F={:.2} N={:.2} ratio={:.4} slip={:.4} v={:.3}", sim.time_s(), tw, c.friction_n, c.normal_n, c.friction_n / c.normal_n, t.slip_speed_mps[0], t.torso_vel_mps.x);
            if t.slip_speed_mps[0].abs() > 0.01 { break; }
        }
    }
}
