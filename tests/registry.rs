//! The parameter registry and the signal catalogue against their consumers: every registry
//! entry is validated and reachable by `--set` with its own id and range, and the README's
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

fn check_block(readme: &mut String, name: &str, table: &str) -> bool {
    let begin =
        format!("<!-- {name}: generated, `UPDATE_README=1 cargo test --test registry` -->\n");
    let end = format!("<!-- {name} end -->");
    let (Some(a), Some(b)) = (readme.find(&begin), readme.find(&end)) else {
        panic!("README.md has no `{}` ... `{end}` block", begin.trim());
    };
    let current = &readme[a + begin.len()..b];
    if current == table {
        return true;
    }
    readme.replace_range(a + begin.len()..b, table);
    false
}

#[test]
fn the_readme_tables_are_the_registry_and_the_catalogue() {
    let mut readme = std::fs::read_to_string("README.md").unwrap();
    let params = check_block(&mut readme, "parameters", &registry::markdown_table());
    let sigs = check_block(&mut readme, "signals", &signals::markdown_table());
    if std::env::var("UPDATE_README").is_ok_and(|v| v == "1") {
        std::fs::write("README.md", &readme).unwrap();
        return;
    }
    assert!(
        params,
        "README's parameter table differs from registry::markdown_table()"
    );
    assert!(
        sigs,
        "README's signal table differs from signals::markdown_table()"
    );
    // every id appears in it (the table is generated from PARAMS, but say so plainly)
    for p in PARAMS {
        assert!(readme.contains(&format!("`{}`", p.id)), "{}", p.id);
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
