//! `wlr-studio init` as an engineer meets it: a URDF in, a scenario out that `run` takes with
//! no hand edits and that stands, drives its plan, holds on low friction and keeps its heading;
//! for the CAD-style fixture and for a family of the paper's robot scaled in lengths and masses.
//! Bad requests are refused with exit 2 and nothing written.
//!
//! `cargo test --release --test init -- --nocapture` prints each robot's metrics (the README's
//! table of them).

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");

mod tempdir;
use tempdir::TmpDir;

/// The paper's robot (`assets/wlr.urdf`) with every length times `kl` and every mass times
/// `km`: the shapes' solid-body tensors follow (times km kl^2), the motors' torques scale
/// with the gravity torques (km kl), their speeds are kept.
fn paper_scaled(kl: f64, km: f64) -> String {
    let boxi = |m: f64, x: f64, y: f64, z: f64| {
        format!(
            r#"<inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/>"#,
            m * (y * y + z * z) / 12.0,
            m * (x * x + z * z) / 12.0,
            m * (x * x + y * y) / 12.0
        )
    };
    // a cylinder along z (rods) or y (wheels): (across, across, along)
    let cyl = |m: f64, r: f64, l: f64, along_y: bool| {
        let (a, b) = (m * (3.0 * r * r + l * l) / 12.0, m * r * r / 2.0);
        let (ixx, iyy, izz) = if along_y { (a, b, a) } else { (a, a, b) };
        format!(r#"<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/>"#)
    };
    let (t, mt) = ([0.3 * kl, 0.2 * kl, 0.2 * kl], 40.0 * km);
    let (rr, lr, mr) = (0.03 * kl, 0.5 * kl, 1.0 * km);
    let (rw, ww, mw) = (0.15 * kl, 0.04 * kl, 2.0 * km);
    let effort = 300.0 * km * kl;
    let rod = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0 0 {c}"/><mass value="{mr}"/>{i}</inertial>
  <collision><origin xyz="0 0 {c}"/><geometry><cylinder radius="{rr}" length="{lr}"/></geometry></collision></link>"#,
            c = -lr / 2.0,
            i = cyl(mr, rr, lr, false)
        )
    };
    let wheel = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><mass value="{mw}"/>{i}</inertial>
  <collision><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="{rw}" length="{ww}"/></geometry></collision></link>"#,
            i = cyl(mw, rw, ww, true)
        )
    };
    let mut s = format!(
        r#"<?xml version="1.0"?><robot name="wlr_{kl}x_{km}x">
<link name="torso"><inertial><mass value="{mt}"/>{}</inertial>
  <collision><geometry><box size="{} {} {}"/></geometry></collision></link>
"#,
        boxi(mt, t[0], t[1], t[2]),
        t[0],
        t[1],
        t[2]
    );
    for (side, y) in [("l", 1.0), ("r", -1.0)] {
        s += &rod(&format!("thigh_{side}"));
        s += &rod(&format!("crus_{side}"));
        s += &wheel(&format!("wheel_{side}"));
        s += &format!(
            r#"
<joint name="hip_{side}" type="revolute"><parent link="torso"/><child link="thigh_{side}"/>
  <origin xyz="0 {hy} {hz}"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="{effort}" velocity="30"/></joint>
<joint name="knee_{side}" type="revolute"><parent link="thigh_{side}"/><child link="crus_{side}"/>
  <origin xyz="0 0 {kz}"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="{effort}" velocity="30"/></joint>
<joint name="wheel_{side}" type="continuous"><parent link="crus_{side}"/><child link="wheel_{side}"/>
  <origin xyz="0 {wy} {kz}"/><axis xyz="0 1 0"/><limit effort="{effort}" velocity="60"/></joint>
"#,
            hy = y * 0.15 * kl,
            hz = -0.1 * kl,
            kz = -lr,
            wy = y * 0.05 * kl,
        );
    }
    s + "</robot>\n"
}

type Args = Vec<std::ffi::OsString>;

/// `args` as an argument list: `args!["run", &path]`.
macro_rules! args {
    ($($a:expr),* $(,)?) => { vec![$(std::ffi::OsString::from($a)),*] as Args };
}

fn studio(args: &Args) -> (i32, String, String) {
    let o = Command::new(BIN).args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `init URDF --out DIR/robot.toml`: the scenario's path.
fn init(urdf: &Path, dir: &Path, extra: &[&str]) -> PathBuf {
    let out = dir.join("robot.toml");
    let mut args = args!["init", urdf];
    args.extend(extra.iter().map(|a| a.into()));
    args.extend(args!["--out", &out]);
    let (code, said, err) = studio(&args);
    assert_eq!(code, 0, "init failed: {err}");
    assert!(said.contains("wrote"), "{said}");
    out
}

/// `run SCENARIO --set ...`: its metrics.json.
fn run(scenario: &Path, dir: &Path, name: &str, sets: &[String]) -> serde_json::Value {
    let out = dir.join(name);
    let mut args = args!["run", scenario];
    for s in sets {
        args.extend(args!["--set", s]);
    }
    args.extend(args!["--out", &out]);
    let (code, _, err) = studio(&args);
    assert_eq!(code, 0, "run {name}: {err}");
    let text = std::fs::read_to_string(out.join("metrics.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn num(m: &serde_json::Value, key: &str) -> f64 {
    m[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} not a number: {}", m[key]))
}

/// The issue's must-shows for the robot at `urdf`, from `init` with no hand edits: it stands
/// 60 s; drives the plan without falling, the speed error within 5 % of the peak; on mu = 0.3
/// with the predictor on, no wheel slip above 0.05 m/s; the heading held (within 0.5 degree,
/// and 5 cm of lateral drift, about the wheel's width). Prints one line of the README's table.
fn must_show(label: &str, urdf: &Path, dir: &Path) {
    let scenario = init(urdf, dir, &[]);
    let plan = run(&scenario, dir, "plan", &[]);
    let icy = run(
        &scenario,
        dir,
        "mu03",
        &[
            "ground.mu=0.3".into(),
            "slip.mu=0.3".into(),
            "slip.eps=0.06".into(),
        ],
    );
    let stand = run(
        &scenario,
        dir,
        "stand",
        &[
            "duration_s=60.0".into(),
            "reference.segments=[{to_mps=0.0,over_s=1.0}]".into(),
        ],
    );
    for (what, m) in [("plan", &plan), ("mu 0.3", &icy), ("60 s", &stand)] {
        assert_eq!(m["fell"], false, "{label} fell ({what}): {m}");
        assert_eq!(m["fault"], serde_json::Value::Null, "{label} ({what}): {m}");
        assert!(
            num(m, "heading_error_max_rad") < 0.5f64.to_radians(),
            "{label} ({what}) heading: {m}"
        );
        assert!(
            num(m, "lateral_drift_max_m") < 0.05,
            "{label} ({what}) drift: {m}"
        );
    }
    assert!(num(&plan, "speed_error_max_pct") < 5.0, "{label}: {plan}");
    assert!(
        num(&icy, "speed_error_max_pct") < 5.0,
        "{label} on mu 0.3: {icy}"
    );
    assert!(
        num(&icy, "slip_speed_max_mps") < 0.05,
        "{label} slipped: {icy}"
    );
    // standing: the height within 1 cm and the pitch within 0.05 rad all minute
    let h = num(&stand, "height_error_max_m").max(-num(&stand, "height_error_min_m"));
    let p = num(&stand, "pitch_error_max_rad").max(-num(&stand, "pitch_error_min_rad"));
    assert!(h < 0.01 && p < 0.05, "{label} standing: {stand}");
    eprintln!(
        "| {label} | {:.1} | {:.2} | {:.2} | {:.2} | {:.4} | {:.4} | {:.1} |",
        total_mass(&scenario),
        peak(&scenario),
        num(&plan, "speed_error_max_pct"),
        num(&icy, "speed_error_max_pct"),
        num(&icy, "slip_speed_max_mps"),
        num(&plan, "heading_error_max_rad").to_degrees(),
        h * 1000.0,
    );
}

/// The total mass of the scenario's robot, as `run` loads it.
fn total_mass(scenario: &Path) -> f64 {
    wlr_studio::scenario::Scenario::load(scenario, &[])
        .unwrap()
        .description
        .total_mass_kg()
}

/// The plan's peak speed, from the scenario's segments.
fn peak(scenario: &Path) -> f64 {
    let t: toml::Table = std::fs::read_to_string(scenario).unwrap().parse().unwrap();
    t["reference"]["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["to_mps"].as_float().unwrap())
        .fold(0.0, f64::max)
}

#[test]
fn the_cad_fixture_stands_drives_and_holds_from_init() {
    let dir = TmpDir::new("init", "cad");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cad-biped.urdf");
    must_show("CAD fixture", &urdf, &dir);
}

/// The CAD fixture with ball wheels: each tire's collision cylinder (r 8 cm) replaced by a
/// sphere of the same radius on the axle, as some wheel bipeds' collision models give them;
/// the hub's smaller cylinder stays, and the outermost shape, the ball, is the contact.
#[test]
fn the_cad_fixture_on_ball_wheels_stands_drives_and_holds_from_init() {
    let dir = TmpDir::new("init", "cad-ball");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cad-biped.urdf"),
    )
    .unwrap();
    let tire = r#"<cylinder radius="0.08" length="0.035"/>"#;
    assert_eq!(text.matches(tire).count(), 2);
    let urdf = dir.join("cad-ball.urdf");
    std::fs::write(&urdf, text.replace(tire, r#"<sphere radius="0.08"/>"#)).unwrap();
    let (code, said, err) = studio(&args!["robot", &urdf]);
    assert_eq!(code, 0, "{err}");
    assert!(
        said.contains("r 0.0800 m (ball wheels: a collision sphere)"),
        "{said}"
    );
    must_show("CAD fixture, ball wheels", &urdf, &dir);
    let d = wlr_studio::scenario::Scenario::load(&dir.join("robot.toml"), &[])
        .unwrap()
        .description;
    for leg in &d.legs {
        assert!(
            matches!(
                leg.wheel.shape,
                wlr_studio::model::description::Shape::Sphere { radius_m } if radius_m == 0.08
            ),
            "{:?}",
            leg.wheel.shape
        );
    }
}

/// wren, the second robot (assets/robots/wren_description: a CAD-style export with STL
/// meshes, 8.9 kg, 8 cm wheels, 3 N m wheel motors).
#[test]
fn wren_stands_drives_and_holds_from_init() {
    let dir = TmpDir::new("init", "wren");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join(WREN);
    must_show("wren", &urdf, &dir);
}

const WREN: &str = "assets/robots/wren_description/urdf/wren.urdf";

/// `assets/scenarios/wren.toml` is what `init` writes for wren, unedited: the same robot and
/// the same settings (`wlr-studio init assets/robots/wren_description/urdf/wren.urdf --out
/// assets/scenarios/wren.toml --force` writes it again).
#[test]
fn the_shipped_wren_scenario_is_inits() {
    use wlr_studio::scenario::Scenario;
    let dir = TmpDir::new("init", "wren-shipped");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join(WREN);
    let made = Scenario::load(&init(&urdf, &dir, &[]), &[]).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/wren.toml");
    let shipped = Scenario::load(&shipped, &[]).unwrap();
    assert_eq!(made.description, shipped.description);
    assert!(made.settings == shipped.settings, "the settings differ");
}

/// The paper's robot scaled: lengths 0.3x to 2x, masses 0.1x to 3x (the issue's range), the
/// corners and the middles of each side.
#[test]
fn the_scaled_family_stands_drives_and_holds_from_init() {
    let cases = [
        (0.3, 0.1),
        (0.3, 1.0),
        (0.3, 3.0),
        (1.0, 0.1),
        (1.0, 1.0),
        (1.0, 3.0),
        (2.0, 0.1),
        (2.0, 1.0),
        (2.0, 3.0),
    ];
    std::thread::scope(|scope| {
        for (kl, km) in cases {
            scope.spawn(move || {
                let dir = TmpDir::new("init", &format!("family-{kl}-{km}"));
                let urdf = dir.join("robot.urdf");
                std::fs::write(&urdf, paper_scaled(kl, km)).unwrap();
                must_show(&format!("paper x{kl} lengths, x{km} masses"), &urdf, &dir);
            });
        }
    });
}

#[test]
fn the_unscaled_family_member_is_the_papers_robot() {
    // the generator's x1 robot reads as assets/wlr.urdf does: the family's scaling is the
    // only difference between its members and the paper's robot
    let dir = TmpDir::new("init", "x1");
    let urdf = dir.join("robot.urdf");
    std::fs::write(&urdf, paper_scaled(1.0, 1.0)).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/wlr.urdf");
    let strip = |s: String| {
        s.lines()
            .skip(2)
            .map(|l| l.to_string() + "\n")
            .collect::<String>()
    };
    let (_, a, _) = studio(&args!["robot", &urdf]);
    let (_, b, _) = studio(&args!["robot", &shipped]);
    // past the body list (the names of the merged bodies' frames match too)
    assert_eq!(strip(a), strip(b));
}

#[test]
fn init_refuses_what_it_cannot_write() {
    let dir = TmpDir::new("init", "refusals");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cad-biped.urdf");
    let out = dir.join("s.toml");
    let call = |extra: &[&str]| {
        let mut a = args!["init", &urdf, "--out", &out];
        a.extend(extra.iter().map(|s| s.into()));
        studio(&a)
    };
    // beyond 0.8 of the wheels' top speed (40 rad/s x 0.08 m = 3.2 m/s)
    let (code, _, err) = call(&["--peak-mps", "2.6"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--peak-mps = 2.6") && err.contains("(0, 2.560]"),
        "{err}"
    );
    assert!(!out.exists());
    // a folder that does not exist
    let nowhere = dir.join("no/such/folder/s.toml");
    let (code, _, err) = studio(&args!["init", &urdf, "--out", &nowhere]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("does not exist"), "{err}");
    // an unusable robot: exit 2, its element named, nothing written
    let bad = dir.join("bad.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    std::fs::write(
        &bad,
        text.replace(
            r#"name="l_knee_joint" type="revolute""#,
            r#"name="l_knee_joint" type="prismatic""#,
        ),
    )
    .unwrap();
    let (code, _, err) = studio(&args!["init", &bad, "--out", &out]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("l_knee_joint"), "{err}");
    assert!(!out.exists() && !dir.join("s.toml.part").exists());
    // written once; a second time only with --force
    let (code, _, err) = call(&["--peak-mps", "1.0"]);
    assert_eq!(code, 0, "{err}");
    let first = std::fs::read_to_string(&out).unwrap();
    assert!(first.contains("to_mps = 1.000"), "{first}");
    let (code, _, err) = call(&[]);
    assert_eq!(code, 2);
    assert!(err.contains("exists") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), first);
    let (code, _, err) = call(&["--force"]);
    assert_eq!(code, 0, "{err}");
    assert_ne!(std::fs::read_to_string(&out).unwrap(), first);
}

/// What `init` writes is a scenario like any other: `sweep` and `tune` take it unchanged (the
/// issue's "sweep and tune work on the robot's scenario"), each finding what it finds on the
/// paper's: a sweep row per cell with its metrics, a tune whose best beats its start.
#[test]
fn sweep_and_tune_take_an_init_scenario_unchanged() {
    let dir = TmpDir::new("init", "workbench");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cad-biped.urdf");
    let scenario = init(&urdf, &dir, &[]);
    // the plan's first 3 s: the ramp up (a sweep cell of the whole plan takes 0.3 s)
    let (code, _, err) = studio(&args![
        "sweep",
        &scenario,
        "--param",
        "gains.lambda=40..120:3",
        "--set",
        "duration_s=3.0",
        "--out",
        dir.join("sweep")
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(dir.join("sweep/sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let fell = header.iter().position(|h| *h == "fell").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert!(rows.iter().all(|r| r[fell] == "false"), "{csv}");
    // a tune of lambda from a start 3 times too low
    let (code, said, err) = studio(&args![
        "tune",
        &scenario,
        "--params",
        "gains.lambda",
        "--set",
        "duration_s=3.0",
        "--set",
        "gains.lambda=25",
        "--budget",
        "8",
        "--seed",
        "1",
        "--out",
        dir.join("tune")
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(said.contains("best cost"), "{said}");
    let history = std::fs::read_to_string(dir.join("tune/history.csv")).unwrap();
    let mut lines = history.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cost = header.iter().position(|h| *h == "cost").unwrap();
    let costs: Vec<f64> = lines
        .map(|l| l.split(',').nth(cost).unwrap().parse().unwrap())
        .collect();
    assert_eq!(costs.len(), 8, "{history}");
    let best = costs[1..].iter().copied().fold(f64::INFINITY, f64::min);
    assert!(best < costs[0], "no evaluation beat the start: {costs:?}");
    assert!(dir.join("tune/best.toml").exists());
}

/// A run on an imported robot saved as a scenario elsewhere (the window's "save run as
/// scenario", the soak's replays) names the same robot from its new folder: `urdf` rewritten
/// relative to where it is written, and `run` takes it. (Saved into another folder with the
/// path as the source had it, `../robots/...` named nothing from there.)
#[test]
fn a_saved_run_of_an_imported_robot_finds_its_robot() {
    use wlr_studio::recording::Recording;
    use wlr_studio::scenario::Scenario;
    let dir = TmpDir::new("init", "saved");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cad-biped.urdf");
    let made = dir.join("made");
    std::fs::create_dir_all(&made).unwrap();
    let scenario_path = init(&urdf, &made, &[]);
    let scenario = Scenario::load(&scenario_path, &[]).unwrap();
    let saved = dir.join("elsewhere/deeper/saved.toml");
    Recording::start(&scenario.settings, vec![])
        .save(&scenario, 0.5, &saved)
        .unwrap();
    let text = std::fs::read_to_string(&saved).unwrap();
    let table: toml::Table = text.parse().unwrap();
    let named = table["urdf"].as_str().unwrap();
    assert!(named.starts_with("../../"), "{named}");
    let again = Scenario::load(&saved, &[]).unwrap();
    assert_eq!(again.description, scenario.description);
    let m = run(&saved, &dir, "saved-run", &[]);
    assert_eq!(m["fell"], serde_json::Value::Bool(false), "{m}");
}
