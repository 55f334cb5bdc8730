use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sc = Scenario::load(std::path::Path::new(&args[1]), &args[2..].to_vec()).unwrap();
    let mut s = Session::new(sc);
    let mut xs = vec![];
    let mut fs = vec![];
    let mut ns = vec![];
    for _ in 0..3000 { let r = s.step().unwrap(); xs.push(r.truth.com_m); fs.push(r.truth.contacts[0].friction_n + r.truth.contacts[1].friction_n); ns.push(r.truth.contacts[0].normal_n + r.truth.contacts[1].normal_n); }
    let m = 48.0; let dt = 0.001;
    for k in (10..2990).step_by(100) {
        // average over +-5 ticks to smooth
        let a = |k: usize| (xs[k+1] - 2.0*xs[k] + xs[k-1]) / (dt*dt);
        let mut ax = 0.0; let mut az = 0.0; let mut f = 0.0; let mut n = 0.0;
        for j in k-5..k+5 { let aa = a(j); ax += aa.x; az += aa.z; f += fs[j]; n += ns[j]; }
        println!("t={:.2} M*ax={:.2} sumF={:.2}  M*(az+g)={:.2} sumN={:.2}", k as f64 * dt, m*ax/10.0, f/10.0, m*(az/10.0+9.81), n/10.0);
    }
}
