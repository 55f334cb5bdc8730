//! The window's A/B: the pin and unpin controls, the ghost's offset toggle, and the table of
//! A against B (the score over the run so far, the better value of each metric marked, and the
//! settings that differ).

use super::{Keys, UiState};
use crate::ab::{ScoreRow, Side};
use crate::live::{AbView, Command, Snapshot};
use egui::{Color32, RichText, Ui};

/// The better value's colour in the score table.
const BETTER: Color32 = Color32::from_rgb(40, 150, 70);

/// Pin A (A), unpin (U), the ghost beside B or over it (G).
pub(super) fn controls(
    ui: &mut Ui,
    st: &mut UiState,
    keys: Keys,
    view: &Snapshot,
    out: &mut Vec<Command>,
) {
    let pinned = view.ab.is_some();
    let pin_tip = "A: pin the current settings as A; both robots start again from the start, \
                   A keeps these settings, B follows the sliders";
    if ui
        .button(if pinned { "re-pin A" } else { "pin A" })
        .on_hover_text(pin_tip)
        .clicked()
        || keys.pressed(ui, egui::Key::A)
    {
        out.push(Command::PinA);
    }
    if pinned
        && (ui
            .button("unpin")
            .on_hover_text("U: back to one robot (B, as it is)")
            .clicked()
            || keys.pressed(ui, egui::Key::U))
    {
        out.push(Command::Unpin);
    }
    if pinned {
        ui.checkbox(&mut st.ghost_beside, "ghost beside")
            .on_hover_text("G: draw A beside B rather than over it");
        if keys.pressed(ui, egui::Key::G) {
            st.ghost_beside = !st.ghost_beside;
        }
    }
}

/// The table of A against B while pinned, at the top of the plots' panel, collapsible. Not a
/// floating window: one over the panels cost the window more than half its frame rate on
/// lavapipe (12.5 to 5.5 frames/s with the plots hidden; its fill and shadow are blended over
/// a quarter of the screen, docs/benchmarks.md).
pub fn score_table(ui: &mut Ui, view: &Snapshot) {
    let Some(ab) = &view.ab else {
        return;
    };
    egui::CollapsingHeader::new("A (ghost) against B")
        .id_salt("ab-score")
        .default_open(true)
        .show(ui, |ui| {
            // at most two fifths of the panel, scrolled: the plots keep the rest
            let h = 0.4 * ui.available_height();
            egui::ScrollArea::vertical()
                .max_height(h)
                .show(ui, |ui| table(ui, ab));
        });
}

fn table(ui: &mut Ui, ab: &AbView) {
    if let Some(why) = &ab.fault {
        ui.label(RichText::new(format!("A stopped: {why}")).color(Color32::from_rgb(210, 50, 50)));
    }
    ui.label("over the run so far; the better value in green");
    egui::Grid::new("ab-score-grid")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            header(ui, ["metric", "A (ghost)", "B"]);
            ui.end_row();
            for row in ab.score.iter() {
                score_row(ui, row);
            }
        });
    ui.separator();
    if ab.differences.is_empty() {
        ui.label("the same settings");
        return;
    }
    ui.label("settings that differ");
    egui::Grid::new("ab-differences-grid")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            header(ui, ["parameter", "A (ghost)", "B"]);
            ui.end_row();
            for d in ab.differences.iter() {
                let p = d.id.param();
                ui.label(p.id).on_hover_text(p.label);
                ui.monospace(p.format(d.a));
                ui.monospace(p.format(d.b));
                ui.end_row();
            }
        });
}

/// A grid's header row, underlined.
fn header(ui: &mut Ui, names: [&str; 3]) {
    for n in names {
        ui.label(RichText::new(n).underline());
    }
}

fn score_row(ui: &mut Ui, row: &ScoreRow) {
    let def = row.metric.def();
    ui.label(def.name).on_hover_text(def.meaning);
    for (side, v) in [(Side::A, &row.a), (Side::B, &row.b)] {
        let text = RichText::new(def.show.value(v)).monospace();
        ui.label(if row.better == Some(side) {
            text.color(BETTER).strong()
        } else {
            text
        });
    }
    ui.end_row();
}
