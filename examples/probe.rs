use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sets: Vec<String> = args[2..].to_vec();
    let sc = Scenario::load(std::path::Path::new(&args[1]), &sets).unwrap();
    let dur = sc.duration_s;
    let mut s = Session::new(sc);
    let n = (dur / 0.001) as usize;
    let mut emax: f64 = 0.0; let mut zmin: f64 = 0.0; let mut zmax: f64 = 0.0; let mut pmin: f64=0.0; let mut pmax: f64=0.0;
    let mut slipmax: f64 = 0.0; let mut rmax: f64 = 0.0; let mut nerr=0.0f64; let mut nn=0;
    for k in 0..n {
        let r = match s.step() { Ok(r) => r, Err(e) => { println!("fault {e}"); break; } };
        if let Err(e) = s.sim.fall_check() { println!("fell {e}"); break; }
        let c = &r.control;
        let ev = r.truth.torso_vel_mps.x - c.reference.speed_mps;
        let ez = r.truth.torso_com_m.z - c.reference.height_m;
        let ep = r.truth.pitch_rad;
        emax = emax.max(ev.abs()); zmin = zmin.min(ez); zmax = zmax.max(ez); pmin = pmin.min(ep); pmax = pmax.max(ep);
        for w in 0..2 { if r.truth.slip_speed_mps[w].abs() > 0.03 && std::env::var("SLIPDBG").is_ok() { println!("slip t={:.3} w={} {:.4} flag={} ph={} ratio={:.4}", r.t_s, w, r.truth.slip_speed_mps[w], c.slip_flag, c.phase, r.truth.contacts[w].friction_n/r.truth.contacts[w].normal_n); } slipmax = slipmax.max(r.truth.slip_speed_mps[w].abs());
            let ct = r.truth.contacts[w]; if ct.in_contact && ct.normal_n > 1.0 { rmax = rmax.max(ct.friction_n.abs()/ct.normal_n); nerr += (ct.normal_n - c.contact_est[w].normal_n).powi(2); nn+=1; } }
        if k % 250 == 0 || c.replanned || c.decel_started || (k >= std::env::var("K0").map(|v| v.parse().unwrap()).unwrap_or(usize::MAX) && k < std::env::var("K1").map(|v| v.parse().unwrap()).unwrap_or(0)) {
            println!("t={:.3} vref={:.3} v={:.3} vest={:.3} z={:.4} zest={:.4} p={:.4} s={:.2} c={:.1} fx={:.1} fz={:.1} ny={:.2} tau=[{:.1},{:.1},{:.1}] N={:.1}/{:.1} F={:.1}/{:.1} flag={} ph={} slip={:.3}",
              r.t_s, c.reference.speed_mps, r.truth.torso_vel_mps.x, c.estimate.torso.speed_mps, r.truth.torso_com_m.z, c.estimate.torso.height_m, ep, c.torso.s, c.torso.c_hat, c.torso.w_d.fx_n, c.torso.w_d.fz_n, c.torso.w_d.ny_nm,
              c.torques_nm[0], c.torques_nm[1], c.torques_nm[2], r.truth.contacts[0].normal_n, c.contact_est[0].normal_n, r.truth.contacts[0].friction_n, c.contact_est[0].friction_n, c.slip_flag, c.phase, r.truth.slip_speed_mps[0]);
        }
    }
    println!("emax={emax:.4} ({:.3}%) z=[{zmin:.5},{zmax:.5}] p=[{pmin:.5},{pmax:.5}] slip={slipmax:.4} ratio={rmax:.4} Nrms={:.3}", emax/5.0*100.0, (nerr/nn.max(1) as f64).sqrt());
}
