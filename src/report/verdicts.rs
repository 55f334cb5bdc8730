//! The report's tables: each of the paper's figures (from the metric catalogue) beside ours,
//! with the bound ours is held to and a verdict, or shown without one where no comparison can
//! be made (the catalogue says why).

use super::html::escape;
use crate::metrics::{Metric, Metrics, PaperFigure, PaperRun, METRICS};

/// One of the paper's figures against a run.
#[derive(Debug, Clone)]
pub struct Verdict {
    pub metric: Metric,
    pub figure: &'static PaperFigure,
    /// Our value, as the catalogue shows it.
    pub value: String,
    /// Whether it meets the bound; `None` where the figure is shown without a verdict.
    pub pass: Option<bool>,
}

/// Every figure the paper gives for scenario `run`, judged against `m`, in catalogue order.
pub fn verdicts(run: PaperRun, m: &Metrics) -> Vec<Verdict> {
    METRICS
        .iter()
        .flat_map(|d| d.paper.iter().map(move |f| (d, f)))
        .filter(|(_, f)| f.run == run)
        .map(|(d, f)| {
            let v = (d.value)(m);
            Verdict {
                metric: d.metric,
                figure: f,
                value: d.show.value(&v),
                pass: f.check.verdict(&v),
            }
        })
        .collect()
}

/// How many real comparisons a run met, of how many.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tally {
    pub met: usize,
    pub compared: usize,
}

impl std::ops::Add for Tally {
    type Output = Tally;
    fn add(self, o: Tally) -> Tally {
        Tally {
            met: self.met + o.met,
            compared: self.compared + o.compared,
        }
    }
}

/// The comparisons among `v` (the figures with a verdict) and how many passed.
pub fn tally(v: &[Verdict]) -> Tally {
    Tally {
        met: v.iter().filter(|x| x.pass == Some(true)).count(),
        compared: v.iter().filter(|x| x.pass.is_some()).count(),
    }
}

fn badge(pass: Option<bool>) -> &'static str {
    match pass {
        Some(true) => "<span class=\"pass\">pass</span>",
        Some(false) => "<span class=\"fail\">fail</span>",
        None => "<span class=\"info\">info</span>",
    }
}

/// A scenario's table: the defaults' verdicts, and the tuned run's beside them when given.
pub fn table(id: &str, ours: &[Verdict], tuned: Option<(&str, &[Verdict])>) -> String {
    let mut h = format!(
        "<table id=\"{id}\"><thead><tr><th>metric</th><th class=\"paper\">paper (Xin et al. \
         2019)</th><th>bound</th><th class=\"ours\">wlr-studio, defaults</th>"
    );
    if let Some((name, _)) = tuned {
        h.push_str(&format!(
            "<th class=\"tuned\">tuned: <code>{}</code></th>",
            escape(name)
        ));
    }
    h.push_str("</tr></thead><tbody>");
    for (k, v) in ours.iter().enumerate() {
        let d = v.metric.def();
        h.push_str(&format!(
            "<tr><td title=\"{}\"><code>{}</code></td><td class=\"paper\">{}</td><td \
             class=\"bound\">{}</td><td class=\"ours\">{} {}</td>",
            escape(d.meaning),
            escape(d.name),
            escape(v.figure.figure),
            escape(&v.figure.check.describe(d.show)),
            escape(&v.value),
            badge(v.pass)
        ));
        if let Some((_, t)) = tuned {
            let t = &t[k];
            h.push_str(&format!(
                "<td class=\"tuned\">{} {}</td>",
                escape(&t.value),
                badge(t.pass)
            ));
        }
        h.push_str("</tr>");
    }
    h.push_str("</tbody></table>");
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metrics;

    /// A run that meets every figure of scenario A.
    fn meeting_a() -> Metrics {
        Metrics {
            speed_error_max_pct: 2.5,
            speed_error_at_1_5_s_mps: Some(-0.12),
            speed_error_at_4_5_s_mps: Some(0.12),
            height_error_min_m: -2e-3,
            height_error_max_m: 1e-3,
            pitch_error_min_rad: -0.01,
            pitch_error_max_rad: 0.01,
            knee_torque_mean_first_0_2_s_nm: -46.0,
            peak_power_hip_w: 2.0,
            peak_power_knee_w: 12.0,
            peak_power_wheel_w: 220.0,
            ..Default::default()
        }
    }

    #[test]
    fn a_run_that_misses_a_figure_fails_it_and_the_tally_counts_comparisons_only() {
        let good = verdicts(PaperRun::A, &meeting_a());
        assert_eq!(
            tally(&good),
            Tally {
                met: 12,
                compared: 12
            }
        );
        // the speed error over the paper's 2.656 %, and a fall
        let mut bad = meeting_a();
        bad.speed_error_max_pct = 3.0;
        bad.fell = true;
        let v = verdicts(PaperRun::A, &bad);
        let failed: Vec<&str> = v
            .iter()
            .filter(|x| x.pass == Some(false))
            .map(|x| x.metric.name())
            .collect();
        assert_eq!(failed, ["fell", "speed_error_max_pct"]);
        assert_eq!(
            tally(&v),
            Tally {
                met: 10,
                compared: 12
            }
        );
        let html = table("a", &v, None);
        assert_eq!(html.matches("class=\"fail\"").count(), 2);
        // B: the event times and the engine's |F|/N are shown, not counted
        let b = verdicts(PaperRun::B, &Metrics::default());
        assert_eq!(b.iter().filter(|x| x.pass.is_none()).count(), 4);
        assert_eq!(tally(&b).compared, 4);
        // no target reached: a fail, not a pass by default
        assert_eq!(
            b.iter()
                .find(|x| x.metric == Metric::TargetReached)
                .and_then(|x| x.pass),
            Some(false)
        );
    }
}
