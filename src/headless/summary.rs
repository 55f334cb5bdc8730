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
