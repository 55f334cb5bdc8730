//! Property tests (proptest) of every input the studio reads: scenario and preset TOML, the
//! `--set` strings, scripted events, the sweep's `--param` and the tune's `--cost`
//! expressions, the Rerun sink argument and the URDF loader. Each input is built from a valid
//! one with random keys, types and values (huge, tiny, NaN, infinities, negative zero, very
//! long strings, deep nesting), deleted, duplicated and reordered parts, or cut off mid-file.
//! The property: never a panic (nor a stack overflow, which would kill the test binary), and
//! either something that runs (an accepted scenario, preset or robot is stepped) or an error
//! that names the field, key or position at fault.
//!
//! The cases per input (`CASES`, docs/reliability.md's table) and the seed are fixed, so CI runs the
//! same cases every time; `WLR_PROPTEST_CASES=N` and `WLR_PROPTEST_SEED=S` run others (the
//! table there was filled with 4096 cases a property at seeds 1 to 4). Failure
//! persistence is off: a failure found is kept as a named regression test at the end of
//! this file.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::path::Path;
use wlr_studio::model::description::RobotDescription;
use wlr_studio::presets::Preset;
use wlr_studio::registry::PARAMS;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;
use wlr_studio::telemetry::Sink;
use wlr_studio::workbench::cost::CostExpr;
use wlr_studio::workbench::sweep::parse_range;

/// Cases per property in CI.
const CASES: u32 = 256;
const VELOCITY: &str = "assets/scenarios/paper_velocity.toml";
const URDF: &str = "assets/wlr.urdf";

fn config() -> Config {
    let env = |name: &str| std::env::var(name).ok().and_then(|v| v.parse().ok());
    Config {
        cases: env("WLR_PROPTEST_CASES").map_or(CASES, |c: u64| c as u32),
        rng_seed: RngSeed::Fixed(env("WLR_PROPTEST_SEED").unwrap_or(1)),
        failure_persistence: None,
        ..Config::default()
    }
}

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap()
}

/// Every key a scenario knows (the registry's ids and the file's own), and some it does not.
fn keys() -> Vec<String> {
    let mut k: Vec<String> = PARAMS.iter().map(|p| p.id.to_string()).collect();
    for own in [
        "name",
        "urdf",
        "events",
        "ground",
        "ground.patch",
        "reference",
        "reference.segments",
        "robot",
        "robot.torso_mass_kg",
        "robot.wheel_radius_m",
        "robot.crus_length_m",
        "gains",
        "slip",
        "x",
        "gains.lamda",
        "",
        "a.b.c.d.e.f",
    ] {
        k.push(own.to_string());
    }
    k
}

/// A TOML value as text, from the kinds that break parsers and range checks.
fn nasty_value() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "nan",
            "+nan",
            "-nan",
            "inf",
            "-inf",
            "-0.0",
            "0",
            "0.0",
            "1e308",
            "-1.7976931348623157e308",
            "5e-324",
            "-5e-324",
            "9223372036854775807",
            "-9223372036854775808",
            "true",
            "\"\"",
            "\"nan\"",
            "[]",
            "{}",
            "[1, \"a\", true]",
            "1979-05-27T07:32:00Z",
            "[{at_s = 1.0}]",
        ])
        .prop_map(str::to_string),
        any::<f64>().prop_map(toml_float),
        (-1e4..1e4f64).prop_map(toml_float),
        any::<i64>().prop_map(|i| i.to_string()),
        (0usize..20_000).prop_map(|n| format!("\"{}\"", "é".repeat(n))),
        (1usize..2_000).prop_map(|d| format!("{}1{}", "[".repeat(d), "]".repeat(d))),
        (1usize..2_000).prop_map(|d| format!("{}1{}", "{a=".repeat(d), "}".repeat(d))),
    ]
}

/// `v` as a TOML float.
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:?}")
    }
}

/// A file's text changed by `edits`: each either `key = value` (a new top-level dotted key,
/// which may clash with a table the file has), a line deleted, a line duplicated, two lines
/// swapped, or the file cut at a byte.
#[derive(Debug, Clone)]
enum Edit {
    Insert(String, String),
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
    Cut(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let keys = keys();
    prop_oneof![
        4 => (prop::sample::select(keys), nasty_value()).prop_map(|(k, v)| Edit::Insert(k, v)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Duplicate),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::Swap(a, b)),
        1 => any::<usize>().prop_map(Edit::Cut),
    ]
}

fn apply_edits(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for e in edits {
        let n = lines.len().max(1);
        match e {
            // at the top, before any table header: a top-level key
            Edit::Insert(k, v) => lines.insert(0, format!("{k} = {v}")),
            Edit::Delete(i) if !lines.is_empty() => {
                lines.remove(i % n);
            }
            Edit::Duplicate(i) if !lines.is_empty() => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Edit::Swap(a, b) if !lines.is_empty() => lines.swap(a % n, b % n),
            Edit::Cut(at) => {
                let whole = lines.join("\n");
                let mut cut = at % (whole.len() + 1);
                while !whole.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = whole[..cut].lines().map(str::to_string).collect();
            }
            _ => {}
        }
    }
    lines.join("\n")
}

/// Whether an error message names what is wrong: a field or key (backticked, a registry id,
/// an `events[i]` path, a key the edits touched), a position in the text, or a file.
fn names_a_field(msg: &str, touched: &[&str]) -> bool {
    msg.contains('`')
        || msg.contains("line ")
        || msg.contains("field")
        || msg.contains("events[")
        || msg.contains("cannot read")
        || PARAMS.iter().any(|p| msg.contains(p.id))
        || touched.iter().any(|k| !k.is_empty() && msg.contains(*k))
}

fn touched(edits: &[Edit]) -> Vec<&str> {
    edits
        .iter()
        .filter_map(|e| match e {
            Edit::Insert(k, _) => k.rsplit('.').next(),
            _ => None,
        })
        .collect()
}

/// An accepted scenario runs: built, settled and stepped 20 ticks without a panic (a fault
/// is an answer).
fn runs(s: Scenario) {
    let mut session = Session::new(s);
    for _ in 0..20 {
        if session.step().is_err() {
            break;
        }
    }
}

proptest! {
    #![proptest_config(config())]

    /// Scenario files: random keys and values, lines deleted, duplicated, swapped, the file
    /// cut mid-write.
    #[test]
    fn scenario_files_run_or_name_the_field(edits in prop::collection::vec(edit(), 1..6)) {
        let text = apply_edits(&read(VELOCITY), &edits);
        match Scenario::from_str(&text, Path::new(VELOCITY), &[]) {
            Ok(s) => runs(s),
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(names_a_field(&msg, &touched(&edits)), "{msg}");
            }
        }
    }

    /// `--set KEY=VALUE` strings, well-formed or not, on the paper's scenario.
    #[test]
    fn set_strings_run_or_name_the_field(
        sets in prop::collection::vec(
            prop_oneof![
                (prop::sample::select(keys()), nasty_value()).prop_map(|(k, v)| format!("{k}={v}")),
                prop::sample::select(vec!["", "=", "==", "gains.lambda", "=1", "gains.lambda==1",
                    "gains.lambda = 1", " gains.lambda=1 ", "é=é", "events=[{at_s=1e400}]"])
                    .prop_map(str::to_string),
            ],
            1..4,
        )
    ) {
        let text = read(VELOCITY);
        match Scenario::from_str(&text, Path::new(VELOCITY), &sets) {
            Ok(s) => runs(s),
            Err(e) => {
                let msg = e.to_string();
                let keys: Vec<&str> = sets.iter().map(|s| s.split('=').next().unwrap_or("")).collect();
                prop_assert!(names_a_field(&msg, &keys) || msg.contains("--set"), "{msg}");
            }
        }
    }

    /// Scripted events: random times, actions (none, one, two), fields and values.
    #[test]
    fn events_run_or_name_the_field(
        events in prop::collection::vec(
            (
                nasty_value(),
                prop::collection::vec(
                    prop_oneof![
                        (nasty_value(), nasty_value()).prop_map(|(f, t)| format!("push={{force_n=[{f},0.0,0.0],for_s={t}}}")),
                        (nasty_value(), nasty_value()).prop_map(|(to, o)| format!("ground_mu={{to={to},over_s={o}}}")),
                        (prop::sample::select(keys()), nasty_value()).prop_map(|(k, v)| format!("set={{id=\"{k}\",to={v}}}")),
                        prop::sample::select(vec!["sensors", "estimator", "torso", "motors", "physics", "limits", ""])
                            .prop_map(|s| format!("inject=\"{s}\"")),
                        (nasty_value(), nasty_value(), nasty_value()).prop_map(|(v, o, y)| format!("plan=[{{to_mps={v},over_s={o},yaw_rate_radps={y}}}]")),
                        Just("plan=[]".to_string()),
                        (nasty_value(), nasty_value(), nasty_value()).prop_map(|(a, b, m)| format!("patches=[{{from_m={a},to_m={b},mu={m}}}]")),
                        (nasty_value(), nasty_value()).prop_map(|(x, y)| format!("drag=[{x},{y},0.0]")),
                        nasty_value().prop_map(|r| format!("steer={r}")),
                        nasty_value().prop_map(|v| format!("bogus={v}")),
                    ],
                    0..3,
                ),
            ),
            1..4,
        )
    ) {
        let list: Vec<String> = events
            .iter()
            .map(|(at, actions)| {
                let mut fields = vec![format!("at_s={at}")];
                fields.extend(actions.iter().cloned());
                format!("{{{}}}", fields.join(","))
            })
            .collect();
        let sets = vec!["duration_s=0.05".to_string(), format!("events=[{}]", list.join(","))];
        match Scenario::from_str(&read(VELOCITY), Path::new(VELOCITY), &sets) {
            Ok(s) => runs(s),
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(names_a_field(&msg, &["events"]), "{msg}");
            }
        }
    }

    /// Preset files: the same edits as the scenarios'; an accepted preset is applied.
    #[test]
    fn presets_apply_or_name_the_field(edits in prop::collection::vec(edit(), 1..6)) {
        let base = Scenario::load(Path::new(VELOCITY), &[]).unwrap();
        let text = apply_edits(&Preset::of(&base.settings).to_toml(), &edits);
        match Preset::from_toml(&text, Path::new("p.toml")) {
            Ok(p) => {
                let mut s = base.settings.clone();
                if let Err(e) = p.apply(&mut s) {
                    let msg = e.to_string();
                    prop_assert!(names_a_field(&msg, &touched(&edits)), "{msg}");
                }
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(names_a_field(&msg, &touched(&edits)), "{msg}");
            }
        }
    }

    /// The sweep's `--param ID=LO..HI[:N]`.
    #[test]
    fn sweep_params_parse_or_name_the_parameter(
        id in prop::sample::select(keys()),
        lo in nasty_value(),
        hi in nasty_value(),
        n in prop_oneof![Just(String::new()), any::<i64>().prop_map(|n| format!(":{n}")), Just(":x".to_string())],
        junk in prop::sample::select(vec!["", "..", "=", ":", " "]),
    ) {
        let arg = format!("{id}={lo}..{hi}{n}{junk}");
        if let Err(e) = parse_range(&arg) {
            let msg = e.to_string();
            prop_assert!(msg.contains("--param") || msg.contains(&id) || msg.contains('`'), "{msg}");
        }
    }

    /// The tune's `--cost`: random token soup, deep parentheses and long chains of unary
    /// minus (a recursive parser's stack); an accepted expression is evaluated.
    #[test]
    fn cost_expressions_parse_or_name_the_position(
        tokens in prop::collection::vec(
            prop_oneof![
                prop::sample::select(vec!["speed_error_rms_mps", "fell", "chattering_nm_per_s",
                    "max", "min", "abs", "(", ")", ",", "+", "-", "*", "/", "1", "0", "1e400",
                    "nan", "é", "speed_error_rms", " "]).prop_map(str::to_string),
                (1usize..100_000).prop_map(|d| format!("{}1{}", "(".repeat(d), ")".repeat(d))),
                (1usize..100_000).prop_map(|d| format!("{}1", "-".repeat(d))),
                (1usize..50_000).prop_map(|d| format!("{}1{}", "abs(".repeat(d), ")".repeat(d))),
                (1usize..100_000).prop_map(|n| vec!["fell"; n].join("+")),
            ],
            1..8,
        )
    ) {
        let text = tokens.concat();
        match CostExpr::parse(&text) {
            Ok(c) => {
                let _ = c.value(&wlr_studio::metrics::Metrics::default());
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains(" at ") || msg.contains('`') || msg.contains("empty"), "{msg}");
            }
        }
    }

    /// The Rerun sink argument (`--rerun`).
    #[test]
    fn rerun_sinks_parse_or_say_the_forms(
        head in prop::sample::select(vec!["spawn", "connect", "save", "connect=", "save=", "", "view", "SAVE"]),
        tail in prop_oneof![Just(String::new()), nasty_value().prop_map(|v| format!("={v}"))],
    ) {
        let arg = format!("{head}{tail}");
        if let Err(msg) = Sink::parse(&arg) {
            prop_assert!(msg.contains("spawn, connect, connect=URL, save=FILE.rrd"), "{msg}");
        }
    }

    /// The URDF loader: lines of the shipped robot deleted, duplicated and swapped, numbers
    /// replaced by bad ones, the file cut; an accepted robot is simulated.
    #[test]
    fn urdfs_load_and_run_or_name_the_element(
        edits in prop::collection::vec(
            prop_oneof![
                3 => (any::<usize>(), nasty_value()).prop_map(|(i, v)| UrdfEdit::Number(i, v)),
                1 => edit().prop_map(UrdfEdit::Line),
            ],
            1..5,
        )
    ) {
        let mut text = read(URDF);
        for e in &edits {
            text = match e {
                UrdfEdit::Number(i, v) => replace_number(&text, *i, v),
                UrdfEdit::Line(l) => apply_edits(&text, std::slice::from_ref(l)),
            };
        }
        match RobotDescription::from_urdf_str(&text) {
            Ok(d) => {
                let mut s = Scenario::load(Path::new(VELOCITY), &[]).unwrap();
                s.description = d;
                runs(s);
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(
                    ["link", "joint", "XML", "urdf", "URDF", "`", "attribute", "element"]
                        .iter()
                        .any(|w| msg.contains(w)),
                    "{msg}"
                );
            }
        }
    }
}

#[derive(Debug, Clone)]
enum UrdfEdit {
    Number(usize, String),
    Line(Edit),
}

/// `text` with its `i`-th number (modulo their count) replaced by `v`'s text, quotes dropped.
fn replace_number(text: &str, i: usize, v: &str) -> String {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut k = 0;
    while k < bytes.len() {
        let starts = bytes[k].is_ascii_digit()
            || (bytes[k] == b'-' && k + 1 < bytes.len() && bytes[k + 1].is_ascii_digit());
        if starts && (k == 0 || !bytes[k - 1].is_ascii_alphanumeric() && bytes[k - 1] != b'_') {
            let start = k;
            k += 1;
            while k < bytes.len() && (bytes[k].is_ascii_digit() || b".eE-+".contains(&bytes[k])) {
                k += 1;
            }
            spans.push((start, k));
        } else {
            k += 1;
        }
    }
    let Some(&(a, b)) = spans.get(i % spans.len().max(1)) else {
        return text.to_string();
    };
    format!("{}{}{}", &text[..a], v.replace('"', ""), &text[b..])
}

/// Regression (found by `urdfs_load_and_run_or_name_the_element` at 4096 cases, seed 1): a
/// NaN in the left wheel's `<cylinder length>` (its width) passed the loader, which checked
/// only the legs' lengths between joints and the wheels' radius, and panicked in parry3d's
/// `Cylinder::new` when the simulation was built. Every shape's size is now checked.
#[test]
fn a_nan_shape_size_is_an_error_naming_the_link_not_a_physics_panic() {
    let text = read(URDF);
    let thigh = text.replacen(
        r#"<collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="0.5"/>"#,
        r#"<collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.03" length="-nan"/>"#,
        1,
    );
    assert_ne!(thigh, text, "the thigh's collision cylinder is in the file");
    let e = RobotDescription::from_urdf_str(&thigh)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("<cylinder length>") && e.contains("thigh"),
        "{e}"
    );
    let torso = text.replacen(
        r#"<box size="0.3 0.2 0.2"/></geometry></collision>"#,
        r#"<box size="0.3 nan 0.2"/></geometry></collision>"#,
        1,
    );
    let e = RobotDescription::from_urdf_str(&torso)
        .unwrap_err()
        .to_string();
    assert!(e.contains("<box size> y") && e.contains("torso"), "{e}");
}
