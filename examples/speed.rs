use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sc = Scenario::load(std::path::Path::new(&args[1]), &args[2..].to_vec()).unwrap();
    for _ in 0..3 {
        let mut s = Session::new(sc.clone());
        let t = std::time::Instant::now();
        for _ in 0..6000 { s.step_fast().unwrap(); }
        let dt = t.elapsed().as_secs_f64();
        println!("{:.0} steps/s", 6000.0 / dt);
    }
}
