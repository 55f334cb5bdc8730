use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sc = Scenario::load(std::path::Path::new(&args[1]), &args[2..].to_vec()).unwrap();
    let n = (sc.duration_s / 0.001) as usize;
    let mut s = Session::new(sc);
    let mut f = vec![];
    for _ in 0..n { match s.step() { Ok(r) => f.push(r.truth.contacts[0].friction_n), Err(_) => break } }
    // oscillation: rms of F - 400-tick moving average, over windows
    let w = 200;
    let mut out = String::new();
    for start in (400..f.len().saturating_sub(400)).step_by(500) {
        let mut acc = 0.0; let mut cnt = 0.0;
        for k in start..start+500 { if k + w >= f.len() { break; } let m: f64 = f[k-w..k+w].iter().sum::<f64>() / (2*w) as f64; acc += (f[k]-m).powi(2); cnt += 1.0; }
        out += &format!("{:.1} ", (acc/cnt).sqrt());
    }
    println!("{out}");
}
