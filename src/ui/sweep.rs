//! The sweep view: a `sweep.csv` (what `wlr-studio sweep` writes) opened in the window and shown
//! as a heat map of one of its metrics over its first two parameters (the others held at a
//! value picked from theirs), each cell a button with its value; a click applies that run's
//! values as B beside the current settings pinned as A. The panel edits its form and returns
//! requests; the app reads the file.

use super::{AppRequest, UiState};
use crate::plot;
use crate::workbench::sweep::SweepTable;
use egui::{Color32, RichText, Ui};
use std::sync::Arc;

/// The sweep view's state: the file's path, the table read from it, the metric shown and the
/// values the parameters beyond the first two are held at.
#[derive(Debug, Clone, Default)]
pub struct SweepView {
    pub path: String,
    pub table: Option<Arc<SweepTable>>,
    /// The metric column shown.
    pub metric: usize,
    /// Per parameter after the first two: the index of its level shown.
    pub held: Vec<usize>,
}

impl SweepView {
    /// The view of a table just read: the largest speed error shown where the file has it.
    pub fn open(&mut self, table: SweepTable) {
        self.metric = table
            .metrics
            .iter()
            .position(|m| m == "speed_error_max_abs_mps")
            .unwrap_or(0);
        self.held = vec![0; table.params.len().saturating_sub(2)];
        self.table = Some(Arc::new(table));
    }
}

/// The panel: the file's row, then its map.
pub fn sweep_rows(ui: &mut Ui, st: &mut UiState, out: &mut Vec<AppRequest>) {
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut st.sweep.path).desired_width(260.0))
            .on_hover_text("a sweep.csv, as wlr-studio sweep --out DIR writes it");
        if ui.button("open sweep").clicked() {
            out.push(AppRequest::OpenSweep(st.sweep.path.clone()));
        }
    });
    let Some(table) = st.sweep.table.clone() else {
        return;
    };
    pickers(ui, &mut st.sweep, &table);
    map(ui, &st.sweep, &table, out);
}

/// The metric shown and the values the further parameters are held at.
fn pickers(ui: &mut Ui, view: &mut SweepView, table: &SweepTable) {
    let metric = table.metrics.get(view.metric).map_or("", String::as_str);
    egui::ComboBox::from_id_salt("sweep-metric")
        .selected_text(metric)
        .show_ui(ui, |ui| {
            for (k, m) in table.metrics.iter().enumerate() {
                ui.selectable_value(&mut view.metric, k, m);
            }
        });
    for (k, held) in view.held.iter_mut().enumerate() {
        let p = table.params[k + 2];
        let levels = table.levels(k + 2);
        let shown = levels
            .get(*held)
            .map_or(String::new(), |v| p.param().format(*v));
        egui::ComboBox::from_id_salt(("sweep-held", k))
            .selected_text(format!("{} = {shown}", p.param().id))
            .show_ui(ui, |ui| {
                for (i, v) in levels.iter().enumerate() {
                    ui.selectable_value(held, i, p.param().format(*v));
                }
            });
    }
}

/// One cell: the run it shows (its parameters' values) and its metric's value.
type CellRun<'a> = (&'a [f64], Option<f64>);

/// The cells of the map: for each level of the second parameter (top: its largest) and of the
/// first, the run there with the further parameters at their held levels.
fn cells<'a>(view: &SweepView, table: &'a SweepTable) -> Vec<Vec<Option<CellRun<'a>>>> {
    let xs = table.levels(0);
    let ys = if table.params.len() > 1 {
        table.levels(1)
    } else {
        vec![f64::NAN]
    };
    let held: Vec<f64> = view
        .held
        .iter()
        .enumerate()
        .map(|(k, &i)| table.levels(k + 2).get(i).copied().unwrap_or(f64::NAN))
        .collect();
    let at = |x: f64, y: f64| {
        table.rows.iter().find(|(v, _)| {
            v[0] == x && (v.len() < 2 || v[1] == y) && v[2.min(v.len())..] == held[..]
        })
    };
    ys.iter()
        .rev()
        .map(|&y| {
            xs.iter()
                .map(|&x| {
                    at(x, y).map(|(v, m)| (v.as_slice(), m.get(view.metric).copied().flatten()))
                })
                .collect()
        })
        .collect()
}

/// The heat map: a grid of buttons coloured on the viridis scale of the shown cells' values
/// (the report's colour map), a run that fell grey; a click applies the cell's run.
fn map(ui: &mut Ui, view: &SweepView, table: &SweepTable, out: &mut Vec<AppRequest>) {
    let grid = cells(view, table);
    let shown: Vec<f64> = grid
        .iter()
        .flatten()
        .flatten()
        .filter_map(|c| c.1)
        .collect();
    let lo = shown.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = shown.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let fell = table.metrics.iter().position(|m| m == "fell");
    let nx = grid.first().map_or(1, Vec::len).max(1);
    let w = ((ui.available_width() - 70.0) / nx as f32).clamp(14.0, 64.0);
    let ys = table.levels(1.min(table.params.len() - 1));
    egui::Grid::new("sweep-map").spacing([1.0, 1.0]).show(ui, |ui| {
        for (row, cells) in grid.iter().enumerate() {
            let y = ys.get(ys.len().saturating_sub(row + 1)).copied();
            let label = match (table.params.get(1), y) {
                (Some(p), Some(y)) => p.param().format(y),
                _ => String::new(),
            };
            ui.label(RichText::new(label).small());
            for cell in cells {
                let Some((values, v)) = cell else {
                    ui.label("");
                    continue;
                };
                let run = table.rows.iter().find(|r| r.0.as_slice() == *values);
                let fallen = fell.and_then(|k| run.and_then(|r| r.1[k])) == Some(1.0);
                let (fill, text) = match v {
                    _ if fallen => (Color32::GRAY, "fell".to_string()),
                    Some(v) => {
                        let c = plot::colour(*v, lo, hi);
                        (Color32::from_rgb(c.0, c.1, c.2), plot::tick(*v))
                    }
                    None => (Color32::DARK_GRAY, "-".to_string()),
                };
                let ink = if fill.intensity() > 0.5 { Color32::BLACK } else { Color32::WHITE };
                let button = egui::Button::new(RichText::new(text).small().color(ink))
                    .fill(fill)
                    .min_size(egui::vec2(w, 18.0));
                let values_text = super::tune::describe_values(&table.params, values);
                let clicked = ui
                    .add(button)
                    .on_hover_text(format!("{values_text}\nclick: run these as B beside the current settings pinned as A"))
                    .clicked();
                if clicked {
                    out.push(AppRequest::ApplyValues(
                        table.params.iter().copied().zip(values.iter().copied()).collect(),
                    ));
                }
            }
            ui.end_row();
        }
        ui.label("");
        for x in table.levels(0) {
            ui.label(RichText::new(table.params[0].param().format(x)).small());
        }
        ui.end_row();
    });
    let names: Vec<&str> = table.params.iter().take(2).map(|p| p.param().id).collect();
    ui.label(
        RichText::new(format!(
            "across: {}; up: {}",
            names[0],
            names.get(1).unwrap_or(&"-")
        ))
        .small(),
    );
}
