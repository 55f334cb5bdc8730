//! The live plots, from the panel catalogue (`crate::panels`): rolling over the last seconds or
//! frozen to inspect, A dashed beside B while settings are pinned, axes with a number every
//! second or two and on each value axis, the legend clear of the newest data.

use super::{History, UiState};
use crate::panels::{Curve, Draw, Panel, PANELS, REPLAN_COLOUR};
use crate::signals::Sample;
use egui::{Color32, RichText, Ui};
use egui_plot::{
    uniform_grid_spacer, AxisHints, GridInput, GridMark, HLine, Line, LineStyle, Plot, PlotPoints,
    PlotUi, VLine,
};
use std::collections::VecDeque;

/// The least distance (points) between two numbered ticks: on the time axis, room for a
/// number like "12" and the gap a glance needs to tell them apart (a second is about 35 to 45
/// points in the window's 12 s at 1280 x 720); on a value axis, a line of text (about 14
/// points) and a little air, so that a plot of 60 points carries two or three numbers.
const X_LABEL_PT: f64 = 32.0;
const Y_LABEL_PT: f64 = 18.0;
/// The grid's finest lines are at least this far apart (points); egui_plot's own default, set
/// here because the step below is computed from it.
const GRID_MIN_PT: f32 = 8.0;

/// The step between numbered ticks: the smallest of 1, 2 and 5 times a power of ten that puts
/// them at least `min_pt` points apart, at `units_per_pt` plot units per point.
pub fn label_step(units_per_pt: f64, min_pt: f64) -> f64 {
    let want = units_per_pt * min_pt;
    if !(want.is_finite() && want > 0.0) {
        return 1.0;
    }
    let decade = 10f64.powf(want.log10().floor());
    // a relative slack so that a `want` of exactly 2 x 10^k is not rounded up to 5 x 10^k
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&step| step >= want * (1.0 - 1e-9))
        .unwrap_or(10.0 * decade)
}

/// The grid of an axis whose numbers are at least `min_pt` apart: lines at the numbered step,
/// fainter ones at a fifth (a quarter for a step of 2 x 10^k) of it, stronger ones at ten times
/// (five for 2 x 10^k). The finer lines are closer than `min_pt`, so they carry no number.
fn grid(min_pt: f64) -> impl Fn(GridInput) -> Vec<GridMark> {
    uniform_grid_spacer(move |input: GridInput| {
        let step = label_step(input.base_step_size / f64::from(GRID_MIN_PT), min_pt);
        let twos = (step / 10f64.powf(step.log10().floor()) - 2.0).abs() < 1e-6;
        let (fine, strong) = if twos { (4.0, 5.0) } else { (5.0, 10.0) };
        [step / fine, step, step * strong]
    })
}

/// An axis whose numbers show from `min_pt` apart (fully from 1.25 times that), each with the
/// decimals its step needs ([`tick_label`]).
fn axis<'a>(hints: AxisHints<'a>, min_pt: f64) -> AxisHints<'a> {
    let min = min_pt as f32 - 0.5;
    hints
        .label_spacing(min..=min * 1.25)
        .formatter(|mark, _| tick_label(mark.value, mark.step_size))
}

/// A tick's number with the decimals its step needs: 0.5 s steps read 0.5, 1.0, 1.5 (egui_plot
/// rounds the decimals of a 5 x 10^k step down: 0, 0, 1, 2, 2), 120.05 N beside 120.00; a
/// zero never shows a sign.
pub fn tick_label(value: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step.is_finite() {
        // the slack keeps 0.1's decimals at one although log10(0.1) may not be exactly -1
        (-step.log10() - 1e-9).ceil().max(0.0) as usize
    } else {
        0
    };
    let v = if value.abs() < step.abs() * 1e-6 {
        0.0
    } else {
        value
    };
    format!("{v:.decimals$}")
}

/// `points` (in increasing x) cut to at most two per column of `columns` equal columns
/// over their x span: each column's minimum and maximum, in their order, so a spike or a
/// chattering band looks as it would drawn in full. Fewer points than two per column are
/// returned as they are.
pub fn decimate_min_max(points: &[[f64; 2]], columns: usize) -> Vec<[f64; 2]> {
    let columns = columns.max(1);
    if points.len() <= 2 * columns {
        return points.to_vec();
    }
    let (x0, x1) = (points[0][0], points[points.len() - 1][0]);
    let span = (x1 - x0).max(f64::MIN_POSITIVE);
    let column_of = |x: f64| (((x - x0) / span * columns as f64) as usize).min(columns - 1);
    let mut out = Vec::with_capacity(2 * columns);
    let mut k = 0;
    while k < points.len() {
        let col = column_of(points[k][0]);
        let (mut lo, mut hi) = (k, k);
        let mut j = k + 1;
        while j < points.len() && column_of(points[j][0]) == col {
            if points[j][1] < points[lo][1] {
                lo = j;
            }
            if points[j][1] > points[hi][1] {
                hi = j;
            }
            j += 1;
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(points[a]);
        if b != a {
            out.push(points[b]);
        }
        k = j;
    }
    out
}

/// The colour of a plot's `k`-th line: egui_plot's own choice for its `k`-th item (hues a
/// golden ratio apart), given explicitly: the legend's line above the plot shows it, and A's
/// dashed line takes B's.
fn line_colour(k: usize) -> Color32 {
    let h = k as f32 * (std::f32::consts::GOLDEN_RATIO - 1.0);
    egui::ecolor::Hsva::new(h, 0.85, 0.5, 1.0).into()
}

/// The live plots: speed, height, pitch and heading errors, s with its band, c-hat, |F|/N
/// against the cone with the replannings (the predictor's and the proactive ones), joint
/// torques. The last seconds, rolling; freeze to inspect (then drag and zoom). Each plot's
/// legend is a line above it, so no legend covers the data.
/// While A is pinned, each line is B's (solid) with A's beside it (dashed, the same colour).
pub fn plots(ui: &mut Ui, st: &mut UiState) {
    let pinned = !st.history.samples_a.is_empty();
    ui.horizontal(|ui| {
        let mut frozen = st.frozen.is_some();
        if ui
            .checkbox(&mut frozen, "freeze")
            .on_hover_text("stop the plots to inspect them (drag, zoom)")
            .changed()
        {
            st.frozen = frozen.then(|| st.history.clone());
        }
        if pinned {
            ui.label(RichText::new("solid: B (the sliders), dashed: A (pinned)").small());
        }
    });
    let frozen = st.frozen.is_some();
    let history = st.frozen.as_ref().unwrap_or(&st.history);
    let panels: Vec<&Panel> = PANELS.iter().filter(|p| p.window).collect();
    // each plot's share, less its legend's line
    let share = (ui.available_height() - 30.0) / panels.len() as f32;
    let h = (share - LEGEND_ROW_PT).max(50.0);
    let link = egui::Id::unique("wlr-time-axis");
    // below the A/B table the plots may not fit their least height: they scroll
    egui::ScrollArea::vertical()
        .id_salt("plots")
        .show(ui, |ui| {
            for (i, panel) in panels.iter().enumerate() {
                plot(ui, panel, history, frozen, h, link, i + 1 == panels.len());
            }
        });
}

/// The width (points) of every plot's value axis, so that their time axes line up: room for
/// "120.05" or "-0.04".
const Y_AXIS_PT: f32 = 44.0;

/// One panel: its legend's line, then the plot (the time axis named under the last only).
fn plot(
    ui: &mut Ui,
    panel: &Panel,
    history: &History,
    frozen: bool,
    h: f32,
    link: egui::Id,
    last_plot: bool,
) {
    legend_row(ui, panel, !history.replans.is_empty());
    let x_axis = AxisHints::new_x().label(if last_plot { "t (s)" } else { "" });
    Plot::new(panel.key)
        .height(h)
        .link_axis(link, [true, false])
        .grid_spacing(GRID_MIN_PT..=300.0)
        .x_grid_spacer(grid(X_LABEL_PT))
        .y_grid_spacer(grid(Y_LABEL_PT))
        .custom_x_axes(vec![axis(x_axis, X_LABEL_PT)])
        .custom_y_axes(vec![axis(AxisHints::new_y(), Y_LABEL_PT)])
        .allow_drag(frozen)
        .allow_zoom(frozen)
        .allow_scroll(frozen)
        .y_axis_min_width(Y_AXIS_PT)
        .show(ui, |p| draw_panel(p, panel, history, frozen));
}

/// The height (points) of a plot's legend line.
const LEGEND_ROW_PT: f32 = 16.0;

/// A level's colour, or grey.
fn level_colour(c: &Curve) -> Color32 {
    let [r, g, b] = c.colour.unwrap_or([160, 160, 160]);
    Color32::from_rgb(r, g, b)
}

/// A plot's legend as one line above it: a short stroke in each line's colour and its name,
/// then the levels', and the replannings' where there are any.
fn legend_row(ui: &mut Ui, panel: &Panel, replans: bool) {
    let lines = panel.curves.iter().filter(|c| c.draw == Draw::Line);
    let mut entries: Vec<(String, Color32)> = lines
        .enumerate()
        .map(|(k, c)| (c.name(), line_colour(k)))
        .collect();
    let levels = panel.curves.iter().filter(|c| c.draw == Draw::Level);
    entries.extend(levels.map(|c| (c.name(), level_colour(c))));
    if panel.replans && replans {
        let [r, g, b] = REPLAN_COLOUR;
        entries.push(("replanned".into(), Color32::from_rgb(r, g, b)));
    }
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        for (name, colour) in entries {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 10.0), egui::Sense::hover());
            let stroke = egui::Stroke::new(2.0, colour);
            ui.painter().hline(rect.x_range(), rect.center().y, stroke);
            ui.label(RichText::new(name).small());
            ui.add_space(6.0);
        }
    });
}

/// One panel's lines (A's dashed beside B's while pinned), levels and replanning markers.
fn draw_panel(p: &mut PlotUi, panel: &Panel, history: &History, frozen: bool) {
    // rolling, each line is cut to two points (its min and max) per pixel column before it is
    // tessellated: what a column can show, with fewer triangles (frozen, the user zooms, so
    // every sample is kept)
    let columns = (p.response().rect.width() * p.ctx().pixels_per_point()).round() as usize;
    let curves = |draw: Draw| panel.curves.iter().filter(move |c| c.draw == draw);
    let pinned = !history.samples_a.is_empty();
    for (k, c) in curves(Draw::Line).enumerate() {
        let points = |samples: &VecDeque<Sample>| -> PlotPoints<'static> {
            let all: Vec<[f64; 2]> = samples
                .iter()
                .map(|s| [s.t_s, s.get(c.sig) * c.scale])
                .filter(|p| p[1].is_finite())
                .collect();
            if frozen {
                all.into()
            } else {
                decimate_min_max(&all, columns).into()
            }
        };
        let colour = line_colour(k);
        p.line(Line::new(c.name(), points(&history.samples)).color(colour));
        if pinned {
            p.line(
                Line::new(c.name(), points(&history.samples_a))
                    .color(colour)
                    .style(LineStyle::dashed_dense()),
            );
        }
    }
    let Some(last) = history.samples.back() else {
        return;
    };
    for c in curves(Draw::Level) {
        p.hline(HLine::new(c.name(), last.get(c.sig) * c.scale).color(level_colour(c)));
    }
    if panel.replans {
        let [r, g, b] = REPLAN_COLOUR;
        for &t in &history.replans {
            p.vline(VLine::new("replanned", t).color(Color32::from_rgb(r, g, b)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The window's time axis: 12 s across a plot of 450 points (the plots' panel at 1280 x
    /// 720) numbers every second; a narrower panel (250 points) every 2 s; a frozen plot
    /// zoomed to 1 s, every 0.1 s. A value axis of 60 points (the smallest plot) over 1 m/s
    /// numbers every 0.5 m/s: three numbers, not one.
    #[test]
    fn ticks_are_numbered_every_second_or_two() {
        assert_eq!(label_step(12.0 / 450.0, X_LABEL_PT), 1.0);
        assert_eq!(label_step(12.0 / 250.0, X_LABEL_PT), 2.0);
        assert!((label_step(1.0 / 450.0, X_LABEL_PT) - 0.1).abs() < 1e-12);
        assert_eq!(label_step(1.0 / 60.0, Y_LABEL_PT), 0.5);
        // exactly on a step: kept, not rounded up
        assert_eq!(label_step(2.0 / X_LABEL_PT, X_LABEL_PT), 2.0);
        // 40 mm over 60 points: every 20 mm
        assert_eq!(label_step(40.0 / 60.0, Y_LABEL_PT), 20.0);
        // a plot with no extent yet
        assert_eq!(label_step(0.0, Y_LABEL_PT), 1.0);
        assert_eq!(label_step(f64::NAN, Y_LABEL_PT), 1.0);
    }

    /// The grid's numbered lines are the step's, its finer lines closer than the numbers'
    /// spacing (so unnumbered), for every width from a narrow plot to a wide one.
    #[test]
    fn finer_grid_lines_carry_no_number() {
        for width_pt in [120.0, 250.0, 450.0, 900.0, 2000.0] {
            let per_pt = 12.0 / width_pt;
            let input = GridInput {
                bounds: (0.0, 12.0),
                base_step_size: per_pt * f64::from(GRID_MIN_PT),
            };
            let marks = grid(X_LABEL_PT)(input);
            let step = label_step(per_pt, X_LABEL_PT);
            let sizes: Vec<f64> = marks.iter().map(|m| m.step_size).collect();
            let finest = sizes.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(
                sizes.iter().any(|&s| (s - step).abs() < 1e-12),
                "{width_pt}: {sizes:?}"
            );
            assert!(
                finest / per_pt < X_LABEL_PT - 0.5,
                "{width_pt}: finest {finest}"
            );
            assert!(step / per_pt >= X_LABEL_PT - 1e-9 && step / per_pt < 2.5 * X_LABEL_PT);
        }
    }

    #[test]
    fn tick_labels_carry_their_steps_decimals() {
        assert_eq!(tick_label(1.5, 0.5), "1.5");
        assert_eq!(tick_label(1.0, 0.5), "1.0");
        assert_eq!(tick_label(2.0, 1.0), "2");
        assert_eq!(tick_label(10.0, 2.0), "10");
        assert_eq!(tick_label(0.3, 0.1), "0.3");
        assert_eq!(tick_label(120.05, 0.05), "120.05");
        assert_eq!(tick_label(-1e-17, 0.02), "0.00");
        assert_eq!(tick_label(-0.04, 0.02), "-0.04");
    }

    #[test]
    fn decimation_keeps_each_columns_extremes_in_order() {
        // 1200 samples of a signal that chatters +-1 each sample around a ramp, with one spike
        let pts: Vec<[f64; 2]> = (0..1200)
            .map(|k| {
                let t = k as f64 * 0.01;
                let chatter = if k % 2 == 0 { 1.0 } else { -1.0 };
                let spike = if k == 777 { 50.0 } else { 0.0 };
                [t, 0.1 * t + chatter + spike]
            })
            .collect();
        let out = decimate_min_max(&pts, 300);
        assert!(out.len() <= 600, "{} points", out.len());
        // in time order, a subset of the input
        assert!(out.windows(2).all(|w| w[0][0] < w[1][0]));
        assert!(out.iter().all(|p| pts.contains(p)));
        // the spike and both edges of the chattering band survive
        assert!(out.iter().any(|p| p[1] > 49.0));
        let head = &out[..20];
        assert!(head.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min) < -0.9);
        assert!(head.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max) > 0.9);
        // few points: untouched
        assert_eq!(decimate_min_max(&pts[..500], 300), pts[..500].to_vec());
        assert!(decimate_min_max(&[], 300).is_empty());
    }
}
