//! The summary a run prints: its metrics beside the paper's figures, from the catalogue.

use crate::metrics::{Class, Metrics, METRICS};

/// One line per metric the catalogue marks for the summary: its value as shown, and the
/// paper's figures for it with their scenario.
pub fn summary(m: &Metrics) -> String {
    let mut s = format!(
        "{:<34} {:<28} {}\n",
        "metric", "this run", "paper (Xin et al. 2019)"
    );
    for d in METRICS.iter().filter(|d| d.summary) {
        let paper: Vec<String> = d
            .paper
            .iter()
            .map(|f| format!("{} ({})", f.figure, f.run.name()))
            .collect();
        let paper = if paper.is_empty() {
            "-".to_string()
        } else {
            paper.join(", ")
        };
        let value = d.show.value(&(d.value)(m));
        s.push_str(&format!("{:<34} {value:<28} {paper}\n", d.name));
    }
    let rate = METRICS
        .iter()
        .filter(|d| d.class == Class::Machine && d.name != "adapter")
        .map(|d| d.show.value(&(d.value)(m)))
        .collect::<Vec<_>>()
        .join(", ");
    s.push_str(&format!("{:<34} {} steps in {rate}\n", "speed", m.steps));
    if let Some(f) = &m.fault {
        s.push_str(&format!("fault: {f}\n"));
    }
    s
}

/// The summary of `run --ab`: the settings that differ (A, B), then A against B over the
/// score's metrics (`ab::SCORED`), the better value of each marked with `*`.
pub fn ab_summary(a: &Metrics, b: &Metrics, differences: &[crate::ab::Difference]) -> String {
    use crate::ab::Side;
    let mut s = format!("{:<34} {:<20} {}\n", "setting", "A", "B");
    for d in differences {
        let p = d.id.param();
        s.push_str(&format!(
            "{:<34} {:<20} {}\n",
            p.id,
            p.format(d.a),
            p.format(d.b)
        ));
    }
    if differences.is_empty() {
        s.push_str("(the same settings)\n");
    }
    s.push_str(&format!("\n{:<34} {:<20} {}\n", "metric", "A", "B"));
    for row in crate::ab::score(a, b) {
        let def = row.metric.def();
        let mark = |side| if row.better == Some(side) { " *" } else { "" };
        let va = format!("{}{}", def.show.value(&row.a), mark(Side::A));
        let vb = format!("{}{}", def.show.value(&row.b), mark(Side::B));
        s.push_str(&format!("{:<34} {va:<20} {vb}\n", def.name));
    }
    s.push_str("(* the better of the two)\n");
    for (side, m) in [("A", a), ("B", b)] {
        if let Some(f) = &m.fault {
            s.push_str(&format!("{side}: {f}\n"));
        }
    }
    s
}
