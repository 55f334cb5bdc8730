//! `wlr-studio report`: the paper's two scenarios (and a tuned preset's runs of them) against
//! the paper's figures, as one self-contained HTML page: tables with each figure's bound and a
//! pass or fail, plots in the paper's style (PNG as `data:` URIs), the departures from the
//! paper (README's list, embedded), and the machine and versions.
//!
//! Reads the traces through the signal catalogue; draws with [`crate::plot::Canvas`].

use crate::headless::{self, Metrics, RunResult};
use crate::plot::{Canvas, PlotError, FONT};
use crate::presets::Preset;
use crate::scenario::{Scenario, ScenarioError};
use crate::session::TickRecord;
use crate::signals::Sig;
use base64::Engine as _;
use plotters::prelude::*;
use std::path::Path;

/// Scenario A (Section IV-A), embedded so the command works from any folder.
pub const VELOCITY_TOML: &str = include_str!("../assets/scenarios/paper_velocity.toml");
/// Scenario B (Section IV-B).
pub const ICE_TOML: &str = include_str!("../assets/scenarios/paper_ice.toml");
const VELOCITY_PATH: &str = "assets/scenarios/paper_velocity.toml";
const ICE_PATH: &str = "assets/scenarios/paper_ice.toml";
/// The README, for its list of departures from the paper (between the `departures` markers).
const README: &str = include_str!("../README.md");
/// The crates' versions as built.
const CARGO_LOCK: &str = include_str!("../Cargo.lock");

/// The paper's figures (Xin et al. 2019, Section IV; docs/paper-notes.md).
pub mod paper {
    /// Scenario A: the speed error's maximum, of the 5 m/s peak (%).
    pub const SPEED_ERROR_MAX_PCT: f64 = 2.656;
    /// Scenario A: the speed error at 1.5 s and at 4.5 s (m/s).
    pub const SPEED_ERROR_AT_1_5_S_MPS: f64 = -0.1204;
    pub const SPEED_ERROR_AT_4_5_S_MPS: f64 = 0.1328;
    /// Scenario A: the height error's range (m).
    pub const HEIGHT_ERROR_M: (f64, f64) = (-2.573e-3, 4.84e-3);
    /// Scenario A: the pitch error's range (rad).
    pub const PITCH_ERROR_RAD: (f64, f64) = (-0.0184, 0.0169);
    /// Scenario A: the standing knee torque, "about 45 N m".
    pub const KNEE_TORQUE_NM: f64 = 45.0;
    /// Scenario A: the motors' powers, hip, knee, wheel (W).
    pub const MOTOR_POWER_W: [f64; 3] = [10.0, 100.0, 300.0];
    /// Scenario B: the friction cone first broken and replanning starts (s).
    pub const FIRST_REPLAN_S: f64 = 1.115;
    /// Scenario B: the deceleration phase starts (Eq. 28, s).
    pub const DECEL_START_S: f64 = 1.719;
    /// Scenario B: the reference reaches 3 m/s (s).
    pub const REFERENCE_AT_TARGET_S: f64 = 3.522;
    /// Scenario B: the ground's mu; the demanded F/N stays within it.
    pub const MU_ICE: f64 = 0.15;
}

/// The standing knee torque's tolerance about the paper's 45 N m (N m): "about" in the paper;
/// 4 N m is the bent-knee stance's spread (tests/scenarios.rs uses the same).
const KNEE_TOLERANCE_NM: f64 = 4.0;
/// How closely the reference reaches its target T_para after the deceleration starts (s): the
/// generator's phases switch on 1 ms ticks; the paper's own figures give 1.803 s for 1.8 s.
const T_PARA_TOLERANCE_S: f64 = 0.01;

/// The four runs' scenarios, parsed before anything runs.
pub struct Inputs {
    pub velocity: Scenario,
    pub ice: Scenario,
    /// The tuned preset's name and both scenarios with it applied.
    pub tuned: Option<(String, Scenario, Scenario)>,
}

/// Parses the embedded scenarios, and again with `preset` applied (as `--set`s) when given.
pub fn inputs(preset: Option<(&str, &Preset)>) -> Result<Inputs, ScenarioError> {
    let parse =
        |text: &str, path: &str, sets: &[String]| Scenario::from_str(text, Path::new(path), sets);
    let tuned = match preset {
        Some((name, p)) => {
            let sets = p.to_sets();
            Some((
                name.to_string(),
                parse(VELOCITY_TOML, VELOCITY_PATH, &sets)?,
                parse(ICE_TOML, ICE_PATH, &sets)?,
            ))
        }
        None => None,
    };
    Ok(Inputs {
        velocity: parse(VELOCITY_TOML, VELOCITY_PATH, &[])?,
        ice: parse(ICE_TOML, ICE_PATH, &[])?,
        tuned,
    })
}

/// One scenario's run, with the scenario it ran.
pub struct Run {
    pub scenario: Scenario,
    pub result: RunResult,
}

/// The report's runs: A and B with the defaults, and with the tuned preset.
pub struct Runs {
    pub velocity: Run,
    pub ice: Run,
    pub tuned: Option<(String, Run, Run)>,
}

/// Runs every scenario of `inputs`, one after the other (so each step rate is one core's).
pub fn run(inputs: Inputs) -> Runs {
    let one = |scenario: Scenario| Run {
        result: headless::simulate(scenario.clone(), |_, _| {}),
        scenario,
    };
    Runs {
        velocity: one(inputs.velocity),
        ice: one(inputs.ice),
        tuned: inputs.tuned.map(|(n, a, b)| (n, one(a), one(b))),
    }
}

/// A figure of the paper against a run: its value as text and whether it meets the bound.
type Judge = fn(&Run) -> (String, bool);

/// One row of a table: what, the paper's figure, the bound ours is held to, and the judge.
struct Row {
    quantity: &'static str,
    paper: String,
    bound: String,
    judge: Judge,
}

/// A speed error that may be missing (the run ended before it), shown and judged against
/// `range`.
fn speed_error_within(e: Option<f64>, range: std::ops::RangeInclusive<f64>) -> (String, bool) {
    (
        e.map_or("none".into(), |e| format!("{e:+.4} m/s")),
        e.is_some_and(|e| range.contains(&e)),
    )
}

fn pct_of_peak(m: &Metrics) -> String {
    format!(
        "{:.3} % ({:.4} m/s)",
        m.speed_error_max_pct, m.speed_error_max_abs_mps
    )
}

fn opt_s(t: Option<f64>) -> String {
    t.map_or("none".into(), |t| format!("{t:.3} s"))
}

/// The first row of both tables: the robot did not fall.
fn falls_row() -> Row {
    Row {
        quantity: "falls",
        paper: "no".into(),
        bound: "no fall, no fault".into(),
        judge: |r| {
            let m = &r.result.metrics;
            (
                m.fault.clone().unwrap_or("no".into()),
                !m.fell && m.fault.is_none(),
            )
        },
    }
}

fn rows_velocity() -> Vec<Row> {
    use paper::*;
    vec![
        falls_row(),
        Row {
            quantity: "speed error, max (of the 5 m/s peak)",
            paper: format!("{SPEED_ERROR_MAX_PCT} %"),
            bound: format!("at most {SPEED_ERROR_MAX_PCT} %"),
            judge: |r| {
                let m = &r.result.metrics;
                (pct_of_peak(m), m.speed_error_max_pct <= SPEED_ERROR_MAX_PCT)
            },
        },
        Row {
            quantity: "speed error at 1.5 s (accelerating)",
            paper: format!("{SPEED_ERROR_AT_1_5_S_MPS:+} m/s"),
            bound: format!("behind, by at most the paper's: [{SPEED_ERROR_AT_1_5_S_MPS}, 0] m/s"),
            judge: |r| {
                speed_error_within(
                    r.result.metrics.speed_error_at_1_5_s_mps,
                    SPEED_ERROR_AT_1_5_S_MPS..=0.0,
                )
            },
        },
        Row {
            quantity: "speed error at 4.5 s (braking)",
            paper: format!("{SPEED_ERROR_AT_4_5_S_MPS:+} m/s"),
            bound: format!("ahead, by at most the paper's: [0, {SPEED_ERROR_AT_4_5_S_MPS}] m/s"),
            judge: |r| {
                speed_error_within(
                    r.result.metrics.speed_error_at_4_5_s_mps,
                    0.0..=SPEED_ERROR_AT_4_5_S_MPS,
                )
            },
        },
        Row {
            quantity: "height error",
            paper: format!(
                "{:+.3} .. {:+.2} mm",
                HEIGHT_ERROR_M.0 * 1e3,
                HEIGHT_ERROR_M.1 * 1e3
            ),
            bound: "inside the paper's range".into(),
            judge: |r| {
                let m = &r.result.metrics;
                (
                    format!(
                        "{:+.2} .. {:+.2} mm",
                        m.height_error_min_m * 1e3,
                        m.height_error_max_m * 1e3
                    ),
                    m.height_error_min_m >= HEIGHT_ERROR_M.0
                        && m.height_error_max_m <= HEIGHT_ERROR_M.1,
                )
            },
        },
        Row {
            quantity: "pitch error",
            paper: format!("{:+.4} .. {:+.4} rad", PITCH_ERROR_RAD.0, PITCH_ERROR_RAD.1),
            bound: "inside the paper's range".into(),
            judge: |r| {
                let m = &r.result.metrics;
                (
                    format!(
                        "{:+.4} .. {:+.4} rad",
                        m.pitch_error_min_rad, m.pitch_error_max_rad
                    ),
                    m.pitch_error_min_rad >= PITCH_ERROR_RAD.0
                        && m.pitch_error_max_rad <= PITCH_ERROR_RAD.1,
                )
            },
        },
        Row {
            quantity: "standing knee torque (first 0.2 s)",
            paper: format!("about {KNEE_TORQUE_NM} N m"),
            bound: format!("{KNEE_TORQUE_NM} +- {KNEE_TOLERANCE_NM} N m"),
            judge: |r| {
                let k = r.result.metrics.knee_torque_mean_first_0_2_s_nm.abs();
                (
                    format!("{k:.1} N m"),
                    (k - KNEE_TORQUE_NM).abs() <= KNEE_TOLERANCE_NM,
                )
            },
        },
        Row {
            quantity: "peak power hip / knee / wheel",
            paper: format!(
                "motors of {} / {} / {} W",
                MOTOR_POWER_W[0], MOTOR_POWER_W[1], MOTOR_POWER_W[2]
            ),
            bound: "each within its motor".into(),
            judge: |r| {
                let p = r.result.metrics.peak_power_w;
                let w = [p.hip_w, p.knee_w, p.wheel_w];
                (
                    format!("{:.1} / {:.1} / {:.0} W", w[0], w[1], w[2]),
                    w.iter().zip(MOTOR_POWER_W).all(|(w, max)| *w <= max),
                )
            },
        },
    ]
}

/// The end of the nominal plan's first segment (s): the predictor must fire before it.
fn first_ramp_end_s(s: &Scenario) -> f64 {
    s.settings
        .controller
        .reference
        .segments
        .first()
        .map_or(0.0, |seg| seg.over_s)
}

fn rows_ice() -> Vec<Row> {
    use paper::*;
    vec![
        falls_row(),
        Row {
            quantity: "first replanning (Eq. 26)",
            paper: format!("{FIRST_REPLAN_S} s"),
            bound: "replans while the nominal ramp accelerates".into(),
            judge: |r| {
                let t = r.result.metrics.replan_times_s.first().copied();
                (
                    opt_s(t),
                    t.is_some_and(|t| t < first_ramp_end_s(&r.scenario)),
                )
            },
        },
        Row {
            quantity: "deceleration starts (Eq. 28)",
            paper: format!("{DECEL_START_S} s"),
            bound: "after the first replanning".into(),
            judge: |r| {
                let m = &r.result.metrics;
                let (replan, decel) = (m.replan_times_s.first(), m.decel_start_times_s.first());
                (
                    opt_s(decel.copied()),
                    matches!((replan, decel), (Some(a), Some(d)) if d > a),
                )
            },
        },
        Row {
            quantity: "reference at target (3 m/s)",
            paper: format!(
                "{REFERENCE_AT_TARGET_S} s ({:.3} s after the deceleration)",
                REFERENCE_AT_TARGET_S - DECEL_START_S
            ),
            bound: format!("T_para after the deceleration, +- {T_PARA_TOLERANCE_S} s"),
            judge: |r| {
                let m = &r.result.metrics;
                let t_para = r.scenario.settings.controller.slip.t_para_s;
                match (m.reference_done_s, m.decel_start_times_s.first()) {
                    (Some(done), Some(decel)) => (
                        format!("{done:.3} s ({:.3} s after)", done - decel),
                        (done - decel - t_para).abs() <= T_PARA_TOLERANCE_S,
                    ),
                    (done, _) => (opt_s(done), false),
                }
            },
        },
        Row {
            quantity: "|F|/N max: demanded (Eq. 11) / engine",
            paper: format!("within mu = {MU_ICE}"),
            bound: "both within the ground's mu".into(),
            judge: |r| {
                let m = &r.result.metrics;
                let mu = r.scenario.settings.ground.mu;
                (
                    format!(
                        "{:.3} / {:.3}",
                        m.friction_ratio_est_max, m.friction_ratio_max
                    ),
                    m.friction_ratio_est_max <= mu && m.friction_ratio_max <= mu,
                )
            },
        },
        Row {
            quantity: "wheel slip speed, max",
            paper: "no slip".into(),
            bound: format!(
                "at most {} m/s (the estimator's slip gate)",
                crate::control::estimator::SLIP_GATE_MPS
            ),
            judge: |r| {
                let v = r.result.metrics.slip_speed_max_mps;
                (
                    format!("{v:.4} m/s"),
                    v <= crate::control::estimator::SLIP_GATE_MPS,
                )
            },
        },
        Row {
            quantity: "speed at target and held",
            paper: "3 m/s".into(),
            bound: "within 2 % of 3 m/s to the end".into(),
            judge: |r| {
                let t = r.result.metrics.target_reached_s;
                (
                    t.map_or("not held".into(), |t| format!("from {t:.3} s")),
                    t.is_some(),
                )
            },
        },
    ]
}

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Markdown's inline `**bold**` and `` `code` `` as HTML, the rest escaped.
pub fn inline_markdown(md: &str) -> String {
    let mut out = String::new();
    let mut bold = false;
    for (i, part) in md.split('`').enumerate() {
        if i % 2 == 1 {
            out.push_str(&format!("<code>{}</code>", escape(part)));
            continue;
        }
        for (j, piece) in part.split("**").enumerate() {
            if j > 0 {
                out.push_str(if bold { "</strong>" } else { "<strong>" });
                bold = !bold;
            }
            out.push_str(&escape(piece));
        }
    }
    if bold {
        out.push_str("</strong>");
    }
    out
}

/// The items of the list between `<!-- departures` and `<!-- departures end -->` in `readme`,
/// each as one line of markdown.
pub fn departures_from(readme: &str) -> Vec<String> {
    let mut items: Vec<String> = Vec::new();
    let mut inside = false;
    for line in readme.lines() {
        if line.starts_with("<!-- departures end") {
            break;
        }
        if line.starts_with("<!-- departures") {
            inside = true;
            continue;
        }
        if !inside {
            continue;
        }
        if let Some(item) = line.strip_prefix("- ") {
            items.push(item.trim().to_string());
        } else if let Some(last) = items.last_mut() {
            if !line.trim().is_empty() {
                last.push(' ');
                last.push_str(line.trim());
            }
        }
    }
    items
}

/// The departures from the paper, as the README lists them.
pub fn departures() -> Vec<String> {
    departures_from(README)
}

/// The machine a report ran on.
#[derive(Debug, Clone)]
pub struct Machine {
    pub os: String,
    pub kernel: String,
    pub cpu: String,
    pub cores: usize,
}

impl Machine {
    /// Reads /etc/os-release and /proc where present.
    pub fn this() -> Self {
        let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
        let field = |text: &str, key: &str| {
            text.lines().find_map(|l| {
                let (k, v) = l.split_once([':', '='])?;
                (k.trim() == key).then(|| v.trim().trim_matches('"').to_string())
            })
        };
        let cpuinfo = read("/proc/cpuinfo");
        Machine {
            os: field(&read("/etc/os-release"), "PRETTY_NAME")
                .unwrap_or_else(|| std::env::consts::OS.to_string()),
            kernel: read("/proc/sys/kernel/osrelease").trim().to_string(),
            cpu: field(&cpuinfo, "model name")
                .unwrap_or_else(|| std::env::consts::ARCH.to_string()),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// The versions of `name` in Cargo.lock (several when more than one is built), e.g. "0.36.0".
pub fn locked_version(lock: &str, name: &str) -> String {
    let table: toml::Table = lock.parse().unwrap_or_default();
    let mut versions: Vec<String> = table
        .get("package")
        .and_then(|p| p.as_array())
        .into_iter()
        .flatten()
        .filter(|p| p.get("name").and_then(|n| n.as_str()) == Some(name))
        .filter_map(|p| p.get("version")?.as_str().map(str::to_string))
        .collect();
    versions.sort();
    if versions.is_empty() {
        "not in Cargo.lock".into()
    } else {
        versions.join(", ")
    }
}

/// `secs` since the Unix epoch as a UTC date and time, "2026-12-16 17:05 UTC".
pub fn utc(secs: u64) -> String {
    // days to a civil date (H. Hinnant's algorithm)
    let days = (secs / 86_400) as i64;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let s = secs % 86_400;
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        s / 3600,
        s % 3600 / 60
    )
}

// ---- plots ----

/// Line colours: the defaults' run, the tuned one, the reference, the paper's figures.
const OURS: RGBColor = RGBColor(31, 119, 180);
const OURS_2: RGBColor = RGBColor(120, 175, 220);
const TUNED: RGBColor = RGBColor(230, 120, 20);
const REFERENCE: RGBColor = RGBColor(40, 40, 40);
const PAPER: RGBColor = RGBColor(200, 30, 45);
const REPLAN: RGBColor = RGBColor(30, 150, 70);
const DECEL: RGBColor = RGBColor(140, 60, 170);

#[derive(Clone, Copy, PartialEq)]
enum Stroke {
    Solid,
    Dashed,
    Markers,
}

/// A line (or markers) of a chart.
struct Series {
    label: String,
    colour: RGBColor,
    stroke: Stroke,
    points: Vec<(f64, f64)>,
}

/// A vertical line at an event's time; its label goes into the legend once.
struct Event {
    t_s: f64,
    label: String,
    colour: RGBColor,
    dashed: bool,
}

/// A line chart over the run's time.
struct Figure {
    title: String,
    y_label: String,
    series: Vec<Series>,
    events: Vec<Event>,
    legend: SeriesLabelPosition,
    /// The y range when fixed, else from the data.
    y_range: Option<(f64, f64)>,
}

/// The plots' size in pixels: two side by side on a 1280 px wide page.
pub const PLOT_SIZE: (u32, u32) = (580, 340);

/// `sig` over the trace as (t, value), scaled, finite values only.
fn signal(trace: &[TickRecord], sig: Sig, scale: f64) -> Vec<(f64, f64)> {
    trace
        .iter()
        .map(|r| (r.t_s, scale * sig.read(r)))
        .filter(|p| p.1.is_finite())
        .collect()
}

/// The times a flag signal is set (the replanning or deceleration events).
fn events_of(trace: &[TickRecord], sig: Sig) -> Vec<f64> {
    trace
        .iter()
        .filter(|r| sig.read(r) > 0.5)
        .map(|r| r.t_s)
        .collect()
}

fn line(label: &str, colour: RGBColor, stroke: Stroke, points: Vec<(f64, f64)>) -> Series {
    Series {
        label: label.into(),
        colour,
        stroke,
        points,
    }
}

/// A horizontal line at `y` across `[0, t_end_s]`.
fn level(label: &str, colour: RGBColor, y: f64, t_end_s: f64) -> Series {
    line(label, colour, Stroke::Dashed, vec![(0.0, y), (t_end_s, y)])
}

fn draw(fig: &Figure, t_end_s: f64) -> Result<Vec<u8>, PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let (lo, hi) = fig.y_range.unwrap_or_else(|| {
        let ys = fig.series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
        let span = if hi > lo { hi - lo } else { 1.0 };
        // room for the legend above or below the data
        let (below, above) = match fig.legend {
            SeriesLabelPosition::LowerLeft | SeriesLabelPosition::LowerRight => (0.5, 0.08),
            _ => (0.08, 0.45),
        };
        (lo - below * span, hi + above * span)
    });
    let mut canvas = Canvas::new(PLOT_SIZE.0, PLOT_SIZE.1);
    canvas.draw(|root| {
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(root)
            .caption(&fig.title, (FONT, 19))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..t_end_s, lo..hi)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(fig.y_label.as_str())
            .y_label_formatter(&|v| tick_label(*v, hi - lo))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(|e| err(&e))?;
        let mut labelled = std::collections::BTreeSet::new();
        for ev in &fig.events {
            let style = ev.colour.stroke_width(1);
            let pts = vec![(ev.t_s, lo), (ev.t_s, hi)];
            let drawn = if ev.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 5, 4, style))
            } else {
                chart.draw_series(LineSeries::new(pts, style))
            }
            .map_err(|e| err(&e))?;
            if labelled.insert(ev.label.clone()) {
                let (c, dashed) = (ev.colour, ev.dashed);
                drawn
                    .label(ev.label.as_str())
                    .legend(move |(x, y)| legend_line(x, y, c, dashed, 1));
            }
        }
        for s in &fig.series {
            let c = s.colour;
            let drawn = match s.stroke {
                Stroke::Solid => {
                    chart.draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                }
                Stroke::Dashed => chart.draw_series(DashedLineSeries::new(
                    s.points.iter().copied(),
                    7,
                    5,
                    c.stroke_width(2),
                )),
                Stroke::Markers => chart.draw_series(
                    s.points
                        .iter()
                        .map(|&p| Cross::new(p, 6, c.stroke_width(3)).into_dyn()),
                ),
            }
            .map_err(|e| err(&e))?;
            let stroke = s.stroke;
            if s.label.is_empty() {
                continue;
            }
            drawn
                .label(s.label.as_str())
                .legend(move |(x, y)| match stroke {
                    Stroke::Markers => Cross::new((x + 10, y), 5, c.stroke_width(3)).into_dyn(),
                    _ => legend_line(x, y, c, stroke == Stroke::Dashed, 2),
                });
        }
        chart
            .configure_series_labels()
            .position(fig.legend.clone())
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(200, 200, 200))
            .label_font((FONT, 13))
            .draw()
            .map_err(|e| err(&e))?;
        Ok(())
    })?;
    canvas.png()
}

/// A tick's label with the decimals a twentieth of `span` needs, and no "-0".
fn tick_label(v: f64, span: f64) -> String {
    let decimals = (-(span / 20.0).log10()).ceil().clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// A legend's sample line, 20 pixels long.
fn legend_line<DB: DrawingBackend>(
    x: i32,
    y: i32,
    c: RGBColor,
    dashed: bool,
    width: u32,
) -> DynElement<'static, DB, (i32, i32)> {
    let pts = vec![(x, y), (x + 20, y)];
    if dashed {
        plotters::element::DashedPathElement::new(pts, 4, 3, c.stroke_width(width)).into_dyn()
    } else {
        PathElement::new(pts, c.stroke_width(width)).into_dyn()
    }
}

/// The tuned run beside the defaults', when there is one.
fn tuned_series(
    tuned: Option<&Run>,
    sig: Sig,
    scale: f64,
    label: &str,
) -> impl Iterator<Item = Series> {
    tuned
        .map(|r| {
            line(
                label,
                TUNED,
                Stroke::Solid,
                signal(&r.result.trace, sig, scale),
            )
        })
        .into_iter()
}

/// The speed reference (dashed) and the engine's speed, the first lines of both speed plots.
fn speed_lines(tr: &[TickRecord]) -> Vec<Series> {
    vec![
        line(
            "reference",
            REFERENCE,
            Stroke::Dashed,
            signal(tr, Sig::VRef, 1.0),
        ),
        line(
            "wlr-studio",
            OURS,
            Stroke::Solid,
            signal(tr, Sig::VTrue, 1.0),
        ),
    ]
}

/// Scenario A's figures: speed reference vs actual, the speed, height and pitch errors.
fn figures_velocity(a: &Run, tuned: Option<&Run>) -> Vec<Figure> {
    use paper::*;
    let t_end = a.scenario.settings.duration_s;
    let tr = &a.result.trace;
    let peak = a.scenario.peak_reference_speed_mps();
    let bound_mps = SPEED_ERROR_MAX_PCT / 100.0 * peak;
    let mut speed = speed_lines(tr);
    speed.extend(tuned_series(tuned, Sig::VTrue, 1.0, "tuned"));
    let mut e_speed = vec![
        level("paper's bound +-2.656 %", PAPER, bound_mps, t_end),
        level("", PAPER, -bound_mps, t_end),
        line(
            "paper at 1.5 / 4.5 s",
            PAPER,
            Stroke::Markers,
            vec![
                (1.5, SPEED_ERROR_AT_1_5_S_MPS),
                (4.5, SPEED_ERROR_AT_4_5_S_MPS),
            ],
        ),
        line(
            "wlr-studio",
            OURS,
            Stroke::Solid,
            signal(tr, Sig::ESpeed, 1.0),
        ),
    ];
    e_speed.extend(tuned_series(tuned, Sig::ESpeed, 1.0, "tuned"));
    let range = |label: &str, sig: Sig, scale: f64, (lo, hi): (f64, f64)| {
        let mut v = vec![
            level("paper's range", PAPER, lo * scale, t_end),
            level("", PAPER, hi * scale, t_end),
            line(label, OURS, Stroke::Solid, signal(tr, sig, scale)),
        ];
        v.extend(tuned_series(tuned, sig, scale, "tuned"));
        v
    };
    let fig = |title: &str, y_label: &str, series, legend| Figure {
        title: title.into(),
        y_label: y_label.into(),
        series,
        events: vec![],
        legend,
        y_range: None,
    };
    vec![
        fig(
            "A: speed, reference and actual",
            "speed (m/s)",
            speed,
            SeriesLabelPosition::UpperRight,
        ),
        fig(
            "A: speed error",
            "speed error (m/s)",
            e_speed,
            SeriesLabelPosition::LowerRight,
        ),
        fig(
            "A: height error",
            "height error (mm)",
            range("wlr-studio", Sig::EHeight, 1e3, HEIGHT_ERROR_M),
            SeriesLabelPosition::UpperRight,
        ),
        fig(
            "A: pitch error",
            "pitch error (rad)",
            range("wlr-studio", Sig::EPitch, 1.0, PITCH_ERROR_RAD),
            SeriesLabelPosition::UpperRight,
        ),
    ]
}

/// The replanning and deceleration events of a run, and the paper's as dashed lines.
fn events(b: &Run, with_paper: bool) -> Vec<Event> {
    let tr = &b.result.trace;
    let ev = |t_s, label: &str, colour, dashed| Event {
        t_s,
        label: label.into(),
        colour,
        dashed,
    };
    let mut v: Vec<Event> = events_of(tr, Sig::ReplanEvent)
        .into_iter()
        .map(|t| ev(t, "replanning", REPLAN, false))
        .collect();
    v.extend(
        events_of(tr, Sig::DecelEvent)
            .into_iter()
            .map(|t| ev(t, "deceleration starts", DECEL, false)),
    );
    if with_paper {
        v.push(ev(paper::FIRST_REPLAN_S, "paper: replanning", REPLAN, true));
        v.push(ev(paper::DECEL_START_S, "paper: deceleration", DECEL, true));
    }
    v
}

/// Scenario B's figures: the speed with the generator's events, |F|/N against mu - eps.
fn figures_ice(b: &Run, tuned: Option<&Run>) -> Vec<Figure> {
    let tr = &b.result.trace;
    let t_end = b.scenario.settings.duration_s;
    let mut speed = speed_lines(tr);
    if let Some(t) = tuned {
        speed.push(line(
            "tuned reference",
            TUNED,
            Stroke::Dashed,
            signal(&t.result.trace, Sig::VRef, 1.0),
        ));
    }
    speed.extend(tuned_series(tuned, Sig::VTrue, 1.0, "tuned"));
    let slip = &b.scenario.settings.controller.slip;
    let mut ratio = vec![
        level("mu", REFERENCE, slip.mu, t_end),
        level("mu - eps", PAPER, slip.mu - slip.eps, t_end),
        line(
            "|F|/N left (Eq. 11)",
            OURS,
            Stroke::Solid,
            signal(tr, Sig::RatioEstL, 1.0),
        ),
        line(
            "|F|/N right (Eq. 11)",
            OURS_2,
            Stroke::Solid,
            signal(tr, Sig::RatioEstR, 1.0),
        ),
    ];
    ratio.extend(tuned_series(tuned, Sig::RatioEstL, 1.0, "tuned, left"));
    vec![
        Figure {
            title: "B: speed on ice, with the generator's events".into(),
            y_label: "speed (m/s)".into(),
            series: speed,
            events: events(b, true),
            legend: SeriesLabelPosition::LowerRight,
            // the legend sits below the cruise at 3 m/s
            y_range: Some((-0.1, 1.3 * b.scenario.peak_reference_speed_mps())),
        },
        Figure {
            title: "B: estimated |F|/N against mu - eps".into(),
            y_label: "|F|/N".into(),
            series: ratio,
            events: events(b, false),
            legend: SeriesLabelPosition::UpperRight,
            y_range: Some((0.0, 1.75 * slip.mu)),
        },
    ]
}

/// A PNG as an `<img>` with a `data:` URI.
fn img(png: &[u8], alt: &str) -> String {
    format!(
        "<img alt=\"{}\" width=\"{}\" height=\"{}\" src=\"data:image/png;base64,{}\">",
        escape(alt),
        PLOT_SIZE.0,
        PLOT_SIZE.1,
        base64::engine::general_purpose::STANDARD.encode(png)
    )
}

fn badge(pass: bool) -> &'static str {
    if pass {
        "<span class=\"pass\">pass</span>"
    } else {
        "<span class=\"fail\">fail</span>"
    }
}

/// A scenario's table and the count of passes per column (defaults, tuned).
fn table(id: &str, rows: &[Row], ours: &Run, tuned: Option<(&str, &Run)>) -> (String, [usize; 2]) {
    let mut passes = [0, 0];
    let mut h = format!(
        "<table id=\"{id}\"><thead><tr><th>quantity</th><th class=\"paper\">paper (Xin et al. \
         2019)</th><th>bound</th><th class=\"ours\">wlr-studio, defaults</th>"
    );
    if let Some((name, _)) = tuned {
        h.push_str(&format!(
            "<th class=\"tuned\">tuned: <code>{}</code></th>",
            escape(name)
        ));
    }
    h.push_str("</tr></thead><tbody>");
    for row in rows {
        let (value, pass) = (row.judge)(ours);
        passes[0] += usize::from(pass);
        h.push_str(&format!(
            "<tr><td>{}</td><td class=\"paper\">{}</td><td class=\"bound\">{}</td><td \
             class=\"ours\">{} {}</td>",
            escape(row.quantity),
            escape(&row.paper),
            escape(&row.bound),
            escape(&value),
            badge(pass)
        ));
        if let Some((_, t)) = tuned {
            let (value, pass) = (row.judge)(t);
            passes[1] += usize::from(pass);
            h.push_str(&format!(
                "<td class=\"tuned\">{} {}</td>",
                escape(&value),
                badge(pass)
            ));
        }
        h.push_str("</tr>");
    }
    h.push_str("</tbody></table>");
    (h, passes)
}

fn plots(figs: &[Figure], t_end_s: f64) -> Result<String, PlotError> {
    let mut h = String::from("<div class=\"plots\">");
    for f in figs {
        h.push_str(&img(&draw(f, t_end_s)?, &f.title));
    }
    h.push_str("</div>");
    Ok(h)
}

/// A scenario's plan in words: "0 -> 5 m/s in 3 s, -> 0 m/s in 3 s; mu 1".
fn plan(s: &Scenario) -> String {
    let segs: Vec<String> = s
        .settings
        .controller
        .reference
        .segments
        .iter()
        .map(|g| format!("to {} m/s over {} s", g.to_mps, g.over_s))
        .collect();
    format!(
        "<code>{}</code>: {}, ground mu {}, {} s simulated",
        escape(&s.name),
        segs.join(", then "),
        s.settings.ground.mu,
        s.settings.duration_s
    )
}

const CSS: &str = "\
body{margin:0;background:#eef0f3;color:#1c2230;font:15px/1.45 'DejaVu Sans','Liberation Sans',\
Arial,sans-serif}\
main{max-width:1216px;margin:0 auto;padding:20px 24px 40px}\
h1{font-size:25px;margin:4px 0 2px}h2{font-size:20px;margin:0 0 6px}\
.sub{color:#566070;margin:0 0 8px}\
section{background:#fff;border-radius:8px;box-shadow:0 1px 3px rgba(0,0,0,.1);\
padding:16px 20px;margin:16px 0}\
table{border-collapse:collapse;width:100%;font-size:14px;margin:8px 0 12px}\
th,td{padding:5px 9px;border-bottom:1px solid #e2e5ea;text-align:left;vertical-align:top}\
th{background:#dde3ea;font-weight:600}\
td.paper,th.paper{background:#fbf3e4}td.ours,th.ours{background:#e7f0fa}\
td.tuned,th.tuned{background:#fcebdc}td.bound{color:#4a5262}\
.pass,.fail{display:inline-block;color:#fff;border-radius:3px;padding:0 6px;font-size:12px;\
font-weight:600;margin-left:4px}.pass{background:#25804a}.fail{background:#b8332a}\
.plots{display:grid;grid-template-columns:repeat(2,580px);gap:12px 16px;justify-content:center}\
.plots img{border:1px solid #e2e5ea;border-radius:4px}\
.tally{font-size:16px;margin:6px 0}.note{color:#4a5262;font-size:14px}\
code{font:13px 'DejaVu Sans Mono',monospace;background:#f1f3f6;padding:0 3px;border-radius:3px}\
ul.departures li{margin:4px 0}\
";

/// The report as one HTML page, every image inline.
pub fn html(runs: &Runs, machine: &Machine, now_unix_s: u64) -> Result<String, PlotError> {
    let tuned = runs.tuned.as_ref();
    let (a, b) = (&runs.velocity, &runs.ice);
    let tuned_a = tuned.map(|(n, ta, _)| (n.as_str(), ta));
    let tuned_b = tuned.map(|(n, _, tb)| (n.as_str(), tb));
    let (table_a, pass_a) = table("scenario-a", &rows_velocity(), a, tuned_a);
    let (table_b, pass_b) = table("scenario-b", &rows_ice(), b, tuned_b);
    let total = rows_velocity().len() + rows_ice().len();
    let mut tally = format!(
        "<p class=\"tally\">Defaults: <strong>{} of {total}</strong> of the paper's figures met",
        pass_a[0] + pass_b[0]
    );
    if let Some((name, _, _)) = tuned {
        tally.push_str(&format!(
            "; tuned (<code>{}</code>): <strong>{} of {total}</strong>",
            escape(name),
            pass_a[1] + pass_b[1]
        ));
    }
    tally.push_str(".</p>");
    let plots_a = plots(
        &figures_velocity(a, tuned.map(|t| &t.1)),
        a.scenario.settings.duration_s,
    )?;
    let plots_b = plots(
        &figures_ice(b, tuned.map(|t| &t.2)),
        b.scenario.settings.duration_s,
    )?;
    let departures: String = departures()
        .iter()
        .map(|d| format!("<li class=\"departure\">{}</li>", inline_markdown(d)))
        .collect();
    let mut rates = vec![("A, defaults", a), ("B, defaults", b)];
    if let Some((_, ta, tb)) = tuned {
        rates.push(("A, tuned", ta));
        rates.push(("B, tuned", tb));
    }
    let rates: String = rates
        .iter()
        .map(|(what, r)| {
            let m = &r.result.metrics;
            format!(
                "<tr><td>{what}</td><td>{} steps in {:.2} s: {:.0} steps/s</td></tr>",
                m.steps, m.wall_s, m.steps_per_s
            )
        })
        .collect();
    let versions: String = ["rapier3d", "wgpu", "egui", "rerun", "plotters"]
        .iter()
        .map(|c| {
            format!(
                "<tr><td><code>{c}</code></td><td>{}</td></tr>",
                escape(&locked_version(CARGO_LOCK, c))
            )
        })
        .collect();
    let date = utc(now_unix_s);
    let version = env!("CARGO_PKG_VERSION");
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<title>wlr-studio report: the paper's figures against ours</title><style>{CSS}</style></head>\
<body><main>\
<h1>wlr-studio against Xin et al. 2019</h1>\
<p class=\"sub\">The paper's two scenarios (Section IV) with the shipped gains{tuned_sub}. \
Run {date}, wlr-studio {version}, on {cpu} ({cores} cores).</p>{tally}\
<section><h2>Scenario A: speed control (Fig. 8-16)</h2><p class=\"note\">{plan_a}. \
Errors are the engine's true state minus the reference of the same instant.</p>{table_a}\
{plots_a}</section>\
<section><h2>Scenario B: slippage on ice (Fig. 17-19)</h2><p class=\"note\">{plan_b}. The paper \
does not give its nominal ramp for B, so its event times cannot be reproduced exactly: the \
bounds check the order of the events and T_para instead.</p>{table_b}{plots_b}</section>\
<section><h2>Where the code departs from the paper</h2><ul class=\"departures\">{departures}\
</ul></section>\
<section><h2>Machine and versions</h2><table><tbody>\
<tr><td>wlr-studio</td><td>{version}</td></tr><tr><td>date of the run</td><td>{date}</td></tr>\
<tr><td>OS</td><td>{os} (kernel {kernel})</td></tr><tr><td>CPU</td><td>{cpu}</td></tr>\
<tr><td>cores</td><td>{cores}</td></tr>{versions}{rates}</tbody></table></section>\
</main></body></html>\n",
        tuned_sub = tuned.map_or(String::new(), |(n, _, _)| format!(
            " and the tuned preset <code>{}</code>",
            escape(n)
        )),
        cpu = escape(&machine.cpu),
        cores = machine.cores,
        os = escape(&machine.os),
        kernel = escape(&machine.kernel),
        plan_a = plan(&a.scenario),
        plan_b = plan(&b.scenario),
    ))
}

/// One line per run for the terminal: the checks met.
pub fn summary(runs: &Runs) -> String {
    let count = |rows: Vec<Row>, r: &Run| rows.iter().filter(|row| (row.judge)(r).1).count();
    let (na, nb) = (rows_velocity().len(), rows_ice().len());
    let mut s = format!(
        "defaults: A {}/{na}, B {}/{nb} of the paper's figures met\n",
        count(rows_velocity(), &runs.velocity),
        count(rows_ice(), &runs.ice)
    );
    if let Some((name, a, b)) = &runs.tuned {
        s.push_str(&format!(
            "tuned ({name}): A {}/{na}, B {}/{nb}\n",
            count(rows_velocity(), a),
            count(rows_ice(), b)
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_readme_lists_the_departures_between_its_markers() {
        let d = departures();
        // the README lists twenty-odd departures; each starts with its bold name
        assert!(d.len() >= 10, "{d:?}");
        assert!(d.iter().all(|i| i.starts_with("**")), "{d:?}");
        assert!(d[0].contains("Eq. 11") && d.last().unwrap().contains("Start"));
    }

    #[test]
    fn inline_markdown_escapes_and_marks_up() {
        assert_eq!(
            inline_markdown("**Eq. 19**: c < M, `a<b` **x `y` z**"),
            "<strong>Eq. 19</strong>: c &lt; M, <code>a&lt;b</code> <strong>x <code>y</code> \
             z</strong>"
        );
    }

    #[test]
    fn tick_labels_have_the_decimals_of_the_range() {
        assert_eq!(tick_label(-0.00001, 0.4), "0.00");
        assert_eq!(tick_label(0.05, 0.4), "0.05");
        assert_eq!(tick_label(0.5, 4.0), "0.5");
        assert_eq!(tick_label(6.0, 12.0), "6.0");
        assert_eq!(tick_label(20.0, 40.0), "20");
    }

    #[test]
    fn dates_and_locked_versions() {
        assert_eq!(utc(0), "1970-01-01 00:00 UTC");
        // 2026-12-16 17:05:00 UTC
        assert_eq!(utc(1_797_440_700), "2026-12-16 17:05 UTC");
        assert_eq!(utc(951_782_400), "2000-02-29 00:00 UTC");
        let lock = "[[package]]\nname = \"a\"\nversion = \"1.0.0\"\n\n[[package]]\nname = \
                    \"a\"\nversion = \"0.9.1\"\n";
        assert_eq!(locked_version(lock, "a"), "0.9.1, 1.0.0");
        assert_eq!(locked_version(lock, "b"), "not in Cargo.lock");
        assert!(locked_version(CARGO_LOCK, "rapier3d").starts_with("0.36"));
    }

    /// The paper's figures here are those of `headless::summary`'s paper column.
    #[test]
    fn the_papers_figures_match_the_summary_column() {
        let s = inputs(None).unwrap().velocity;
        let text = headless::summary(&headless::MetricsBuilder::new(&s).finish(0.0));
        use paper::*;
        for fig in [
            format!("{SPEED_ERROR_MAX_PCT} %"),
            format!("{SPEED_ERROR_AT_1_5_S_MPS:+} / {SPEED_ERROR_AT_4_5_S_MPS:+} m/s"),
            format!(
                "{:+.3} .. {:+.2} mm",
                HEIGHT_ERROR_M.0 * 1e3,
                HEIGHT_ERROR_M.1 * 1e3
            ),
            format!("{:+.4} .. {:+.4} rad", PITCH_ERROR_RAD.0, PITCH_ERROR_RAD.1),
            format!("about {KNEE_TORQUE_NM} N m"),
            format!(
                "{} / {} / {} W",
                MOTOR_POWER_W[0], MOTOR_POWER_W[1], MOTOR_POWER_W[2]
            ),
            format!("mu = {MU_ICE}"),
            format!("{FIRST_REPLAN_S} s"),
            format!("{DECEL_START_S} s"),
            format!("{REFERENCE_AT_TARGET_S} s"),
        ] {
            assert!(text.contains(&fig), "summary lacks `{fig}`:\n{text}");
        }
    }
}
