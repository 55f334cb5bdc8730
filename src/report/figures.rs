//! The report's plots in the paper's style: for A the speed reference against the actual speed
//! and the speed, height and pitch errors with the paper's figures drawn in red; for B the speed
//! with the generator's events (ours solid, the paper's dashed) and the estimated |F|/N against
//! mu - eps. The paper's numbers come from the metric catalogue.

use super::Run;
use crate::metrics::{paper, Metric, PaperRun};
use crate::plot::chart::{Chart, ChartAxis, ChartStyle, Mark, Series, Ticks, Vertical};
use crate::plot::PlotError;
use crate::session::TickRecord;
use crate::signals::Sig;
use base64::Engine as _;
use plotters::prelude::*;

/// Line colours: the defaults' run, the tuned one, the reference, the paper's figures.
const OURS: RGBColor = RGBColor(31, 119, 180);
const OURS_2: RGBColor = RGBColor(120, 175, 220);
const TUNED: RGBColor = RGBColor(230, 120, 20);
const REFERENCE: RGBColor = RGBColor(40, 40, 40);
const PAPER: RGBColor = RGBColor(200, 30, 45);
const REPLAN: RGBColor = RGBColor(30, 150, 70);
const DECEL: RGBColor = RGBColor(140, 60, 170);

/// The report's three marks: its lines, its dashed lines (the paper's figures, the bounds),
/// its markers (the paper's points).
const SOLID: Mark = Mark::Line(2);
const DASHED: Mark = Mark::Dashed(2);
const MARKERS: Mark = Mark::Crosses(6, 3);

/// A line chart over the run's time.
pub(super) struct Figure {
    title: String,
    y_label: String,
    series: Vec<Series>,
    events: Vec<Vertical>,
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

fn line(label: &str, colour: RGBColor, mark: Mark, points: Vec<(f64, f64)>) -> Series {
    Series {
        label: label.into(),
        colour,
        mark,
        points,
    }
}

/// A horizontal line at `y` across `[0, t_end_s]`.
fn level(label: &str, colour: RGBColor, y: f64, t_end_s: f64) -> Series {
    line(label, colour, DASHED, vec![(0.0, y), (t_end_s, y)])
}

/// The figure as a chart over `[0, t_end_s]`: its y range fixed, or the data's with room for
/// the legend above or below it.
fn draw(fig: Figure, t_end_s: f64) -> Result<Vec<u8>, PlotError> {
    let (lo, hi) = fig.y_range.unwrap_or_else(|| {
        let ys = fig.series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
        let span = if hi > lo { hi - lo } else { 1.0 };
        let (below, above) = match fig.legend {
            SeriesLabelPosition::LowerLeft | SeriesLabelPosition::LowerRight => (0.5, 0.08),
            _ => (0.08, 0.45),
        };
        (lo - below * span, hi + above * span)
    });
    Chart {
        title: fig.title,
        size: PLOT_SIZE,
        style: ChartStyle::REPORT,
        x: ChartAxis {
            label: "time (s)".into(),
            range: (0.0, t_end_s),
            log: false,
            ticks: Ticks::Default,
        },
        y: ChartAxis {
            label: fig.y_label,
            range: (lo, hi),
            log: false,
            ticks: Ticks::Span,
        },
        verticals: fig.events,
        series: fig.series,
        legend: Some(fig.legend),
    }
    .png()
}

/// The tuned run beside the defaults', when there is one.
fn tuned_series(
    tuned: Option<&Run>,
    sig: Sig,
    scale: f64,
    label: &str,
) -> impl Iterator<Item = Series> {
    tuned
        .map(|r| line(label, TUNED, SOLID, signal(&r.result.trace, sig, scale)))
        .into_iter()
}

/// The speed reference (dashed) and the engine's speed, the first lines of both speed plots.
fn speed_lines(tr: &[TickRecord]) -> Vec<Series> {
    vec![
        line("reference", REFERENCE, DASHED, signal(tr, Sig::VRef, 1.0)),
        line("wlr-studio", OURS, SOLID, signal(tr, Sig::VTrue, 1.0)),
    ]
}

/// The paper's figure for `metric` in scenario A (the catalogue gives every one the plots use).
fn paper_a(metric: Metric) -> f64 {
    paper::value(metric, PaperRun::A).unwrap_or(f64::NAN)
}

/// Scenario A's speed error against the paper's bound (its percentage of the peak reference
/// speed) and its two published points.
fn speed_error_lines(a: &Run, tuned: Option<&Run>, peak_mps: f64) -> Vec<Series> {
    let t_end = a.scenario.settings.duration_s;
    let bound_pct = paper_a(Metric::SpeedErrorMaxPct);
    let bound_mps = bound_pct / 100.0 * peak_mps;
    let mut v = vec![
        level(
            &format!("paper's bound +-{bound_pct} %"),
            PAPER,
            bound_mps,
            t_end,
        ),
        level("", PAPER, -bound_mps, t_end),
        line(
            "paper at 1.5 / 4.5 s",
            PAPER,
            MARKERS,
            vec![
                (1.5, paper_a(Metric::SpeedErrorAt1_5)),
                (4.5, paper_a(Metric::SpeedErrorAt4_5)),
            ],
        ),
        line(
            "wlr-studio",
            OURS,
            SOLID,
            signal(&a.result.trace, Sig::ESpeed, 1.0),
        ),
    ];
    v.extend(tuned_series(tuned, Sig::ESpeed, 1.0, "tuned"));
    v
}

/// Scenario A's figures: speed reference vs actual, the speed, height and pitch errors.
pub(super) fn figures_velocity(a: &Run, tuned: Option<&Run>) -> Vec<Figure> {
    let t_end = a.scenario.settings.duration_s;
    let tr = &a.result.trace;
    let peak = a.scenario.peak_reference_speed_mps();
    let mut speed = speed_lines(tr);
    speed.extend(tuned_series(tuned, Sig::VTrue, 1.0, "tuned"));
    let e_speed = speed_error_lines(a, tuned, peak);
    let range = |sig: Sig, scale: f64, lo: Metric, hi: Metric| {
        let mut v = vec![
            level("paper's range", PAPER, paper_a(lo) * scale, t_end),
            level("", PAPER, paper_a(hi) * scale, t_end),
            line("wlr-studio", OURS, SOLID, signal(tr, sig, scale)),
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
            range(
                Sig::EHeight,
                1e3,
                Metric::HeightErrorMin,
                Metric::HeightErrorMax,
            ),
            SeriesLabelPosition::UpperRight,
        ),
        fig(
            "A: pitch error",
            "pitch error (rad)",
            range(
                Sig::EPitch,
                1.0,
                Metric::PitchErrorMin,
                Metric::PitchErrorMax,
            ),
            SeriesLabelPosition::UpperRight,
        ),
    ]
}

/// The replanning and deceleration events of a run, and the paper's as dashed lines.
fn events(b: &Run, with_paper: bool) -> Vec<Vertical> {
    let tr = &b.result.trace;
    let ev = |x, label: &str, colour, dashed| Vertical {
        x,
        label: label.into(),
        colour,
        dashed,
    };
    let mut v: Vec<Vertical> = events_of(tr, Sig::ReplanEvent)
        .into_iter()
        .map(|t| ev(t, "replanning", REPLAN, false))
        .collect();
    v.extend(
        events_of(tr, Sig::DecelEvent)
            .into_iter()
            .map(|t| ev(t, "deceleration starts", DECEL, false)),
    );
    if with_paper {
        let b = |m| paper::value(m, PaperRun::B).unwrap_or(f64::NAN);
        v.push(ev(
            b(Metric::ReplanTimes),
            "paper: replanning",
            REPLAN,
            true,
        ));
        v.push(ev(
            b(Metric::DecelStartTimes),
            "paper: deceleration",
            DECEL,
            true,
        ));
    }
    v
}

/// Scenario B's figures: the speed with the generator's events, |F|/N against mu - eps.
pub(super) fn figures_ice(b: &Run, tuned: Option<&Run>) -> Vec<Figure> {
    let tr = &b.result.trace;
    let t_end = b.scenario.settings.duration_s;
    let mut speed = speed_lines(tr);
    if let Some(t) = tuned {
        speed.push(line(
            "tuned reference",
            TUNED,
            DASHED,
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
            SOLID,
            signal(tr, Sig::RatioEstL, 1.0),
        ),
        line(
            "|F|/N right (Eq. 11)",
            OURS_2,
            SOLID,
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
pub(super) fn img(png: &[u8], alt: &str) -> String {
    format!(
        "<img alt=\"{}\" width=\"{}\" height=\"{}\" src=\"data:image/png;base64,{}\">",
        super::html::escape(alt),
        PLOT_SIZE.0,
        PLOT_SIZE.1,
        base64::engine::general_purpose::STANDARD.encode(png)
    )
}

pub(super) fn plots(figs: Vec<Figure>, t_end_s: f64) -> Result<String, PlotError> {
    let mut h = String::from("<div class=\"plots\">");
    for f in figs {
        let title = f.title.clone();
        h.push_str(&img(&draw(f, t_end_s)?, &title));
    }
    h.push_str("</div>");
    Ok(h)
}
