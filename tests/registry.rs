//! The parameter registry and the signal catalogue against their consumers: every registry
//! entry is validated and reachable by `--set` with its own id and range, and docs/reference.md's
//! tables are the generated ones (`UPDATE_README=1 cargo test --test registry` rewrites
//! them). The sliders are checked in `tests/window.rs`, presets and Rerun's table in the unit
//! tests of `presets` and `telemetry`.

use std::path::Path;
use wlr_studio::registry::{self, Kind, ParamId, PARAMS};
use wlr_studio::scenario::Scenario;
use wlr_studio::signals;

const GOOD: &str = "name = \"t\"\nduration_s = 1.0\n[ground]\nmu = 1.0\n[reference]\nheight_m = 1.14\nsegments = [ { to_mps = 1.0, over_s = 1.0 } ]\n";

fn load(sets: &[String]) -> Result<Scenario, String> {
    Scenario::from_str(GOOD, Path::new("t.toml"), sets).map_err(|e| e.to_string())
}

fn toml_value(kind: Kind, v: f64) -> String {
    match kind {
        Kind::Switch => (v != 0.0).to_string(),
        Kind::Count => format!("{}", v.round() as i64),
        Kind::Real => format!("{v:?}"),
        Kind::Choice(names) => format!("\"{}\"", names[v.round() as usize]),
    }
}

/// Each parameter: `--set id=value` inside its range reads back; outside, the error names the
/// id and the allowed range; a wrong type names the id.
#[test]
fn every_parameter_is_set_and_validated_by_its_id() {
    let base = load(&[]).unwrap();
    for id in ParamId::all() {
        let p = id.param();
        // inside: the slider's end that differs from the default, if the plan allows it
        let inside = if base.settings.get(id) == p.slider.1 {
            p.slider.0
        } else {
            p.slider.1
        };
        let mut sets = vec![format!("{}={}", p.id, toml_value(p.kind, inside))];
        if p.id == "slip.eps" {
            sets.push("slip.mu=2.0".into());
        }
        if p.id == "gains.c0" {
            sets.push("gains.c_max=1000.0".into());
        }
        if p.id.starts_with("reference.") {
            // the legs' reach bounds these: a value the robot can do
            let v = if p.id == "reference.height_m" {
                1.0
            } else {
                0.8
            };
            sets = vec![format!("{}={v:?}", p.id)];
        }
        let s = load(&sets).unwrap_or_else(|e| panic!("{}: {e}", p.id));
        let want = if p.id.starts_with("reference.") {
            sets[0].split('=').nth(1).unwrap().parse().unwrap()
        } else {
            inside
        };
        assert_eq!(s.settings.get(id), want, "{}", p.id);
        if p.kind == Kind::Switch {
            let e = load(&[format!("{}=2", p.id)]).unwrap_err();
            assert!(e.contains(p.id) && e.contains("true or false"), "{e}");
            continue;
        }
        if let Kind::Choice(names) = p.kind {
            let e = load(&[format!("{}=\"x\"", p.id)]).unwrap_err();
            assert!(e.contains(p.id) && e.contains(&names.join(", ")), "{e}");
            let e = load(&[format!("{}=1", p.id)]).unwrap_err();
            assert!(e.contains(p.id) && e.contains("expected one of"), "{e}");
            continue;
        }
        let outside = p.range.max + (p.range.max - p.range.min).abs().max(1.0);
        let e = load(&[format!("{}={}", p.id, toml_value(p.kind, outside))]).unwrap_err();
        assert!(e.contains(p.id) && e.contains("allowed"), "{}: {e}", p.id);
        let e = load(&[format!("{}=\"x\"", p.id)]).unwrap_err();
        assert!(
            e.contains(p.id) && e.contains("invalid type"),
            "{}: {e}",
            p.id
        );
    }
}

/// The generated tables' file.
const REFERENCE: &str = "docs/reference.md";

fn check_block(doc: &mut String, name: &str, table: &str) -> bool {
    let begin =
        format!("<!-- {name}: generated, `UPDATE_README=1 cargo test --test registry` -->\n");
    let end = format!("<!-- {name} end -->");
    let (Some(a), Some(b)) = (doc.find(&begin), doc.find(&end)) else {
        panic!("{REFERENCE} has no `{}` ... `{end}` block", begin.trim());
    };
    let current = &doc[a + begin.len()..b];
    if current == table {
        return true;
    }
    doc.replace_range(a + begin.len()..b, table);
    false
}

#[test]
fn the_reference_tables_are_the_registry_and_the_catalogues() {
    let mut doc = std::fs::read_to_string(REFERENCE).unwrap();
    let params = check_block(&mut doc, "parameters", &registry::markdown_table());
    let sigs = check_block(&mut doc, "signals", &signals::markdown_table());
    let metrics = check_block(&mut doc, "metrics", &wlr_studio::metrics::markdown_table());
    if std::env::var("UPDATE_README").is_ok_and(|v| v == "1") {
        std::fs::write(REFERENCE, &doc).unwrap();
        return;
    }
    assert!(
        params,
        "{REFERENCE}'s parameter table differs from registry::markdown_table()"
    );
    assert!(
        sigs,
        "{REFERENCE}'s signal table differs from signals::markdown_table()"
    );
    assert!(
        metrics,
        "{REFERENCE}'s metric table differs from metrics::markdown_table()"
    );
    // every id appears in it (the table is generated from PARAMS, but say so plainly)
    for p in PARAMS {
        assert!(doc.contains(&format!("`{}`", p.id)), "{}", p.id);
    }
}

/// The sensors' and motors' values follow their profile unless given; the bad values the
/// hardware issue names are refused with the key and the range.
#[test]
fn hardware_profiles_set_their_values_and_bad_ones_are_refused() {
    let ideal = load(&[]).unwrap().settings;
    assert_eq!(ideal.sensors, wlr_studio::world::SensorParams::IDEAL);
    let real = load(&[
        "sensors.profile=\"realistic\"".into(),
        "motors.profile=\"realistic\"".into(),
        "sensors.delay_ticks=5".into(),
    ])
    .unwrap()
    .settings;
    assert_eq!(
        real.sensors.gyro_noise,
        wlr_studio::world::SensorParams::REALISTIC.gyro_noise
    );
    assert_eq!(
        real.sensors.delay_ticks, 5,
        "a value given wins over its profile's"
    );
    assert_eq!(real.motors, wlr_studio::world::MotorParams::REALISTIC);
    // live: a changed profile carries the values that were the old profile's, not the others
    let mut s = ideal.clone();
    registry::set(&mut s, registry::id("sensors.accel_noise"), 0.01).unwrap();
    registry::set(&mut s, registry::id("sensors.profile"), 1.0).unwrap();
    assert_eq!(
        s.sensors.gyro_noise,
        wlr_studio::world::SensorParams::REALISTIC.gyro_noise
    );
    assert_eq!(s.sensors.accel_noise, 0.01, "the user's own value stays");
    for (set, says) in [
        ("sensors.gyro_noise=-1e-4", "sensors.gyro_noise = -0.0001 is out of range"),
        ("sensors.delay_ticks=1001", "sensors.delay_ticks = 1001 is out of range: allowed a whole number in [0, 1 s / sim.dt_s]"),
        ("sensors.imu_rate_hz=-5.0", "sensors.imu_rate_hz = -5 is out of range"),
        ("motors.bandwidth_hz=-1.0", "motors.bandwidth_hz = -1 is out of range"),
        ("motors.profile=\"perfect\"", "`perfect` is not one of ideal, realistic"),
    ] {
        let e = load(&[set.to_string()]).unwrap_err();
        assert!(e.contains(says), "{set}: {e}");
    }
}

/// `trace.csv`'s header is the catalogue, in order.
#[test]
fn the_trace_header_is_the_catalogue() {
    let csv = wlr_studio::headless::trace_csv(&[]);
    let header: Vec<&str> = csv.trim_end().split(',').collect();
    assert_eq!(header[0], "t_s");
    assert_eq!(header.len(), signals::SIGNALS.len() + 1);
    for (h, s) in header[1..].iter().zip(signals::SIGNALS) {
        assert_eq!(*h, s.csv);
    }
}
