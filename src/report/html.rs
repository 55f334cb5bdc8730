//! The report as one self-contained HTML page: the tables, the plots as `data:` URIs, the
//! departures from the paper (docs/departures.md, embedded), the machine and versions.

use super::figures::{figures_ice, figures_velocity, plots};
use super::machine::{built_version, utc, Machine};
use super::verdicts::{table, tally, verdicts, Tally};
use super::{Run, Runs};
use crate::metrics::PaperRun;
use crate::plot::PlotError;
use crate::scenario::Scenario;

/// The list of departures from the paper (between the `departures` markers).
const DEPARTURES: &str = include_str!("../../docs/departures.md");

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

/// The items of the list between `<!-- departures` and `<!-- departures end -->` in `text`
/// (docs/departures.md), each as one line of markdown.
pub fn departures_from(text: &str) -> Vec<String> {
    let mut items: Vec<String> = Vec::new();
    let mut inside = false;
    for line in text.lines() {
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

/// The departures from the paper, as docs/departures.md lists them.
pub fn departures() -> Vec<String> {
    departures_from(DEPARTURES)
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
.pass,.fail,.info{display:inline-block;color:#fff;border-radius:3px;padding:0 6px;font-size:12px;\
font-weight:600;margin-left:4px}.pass{background:#25804a}.fail{background:#b8332a}.info{background:#7a8290}\
.plots{display:grid;grid-template-columns:repeat(2,580px);gap:12px 16px;justify-content:center}\
.plots img{border:1px solid #e2e5ea;border-radius:4px}\
.tally{font-size:16px;margin:6px 0}.note{color:#4a5262;font-size:14px}\
code{font:13px 'DejaVu Sans Mono',monospace;background:#f1f3f6;padding:0 3px;border-radius:3px}\
ul.departures li{margin:4px 0}\
";

/// The tally line: the real comparisons met, for the defaults and the tuned preset.
fn tally_line(defaults: Tally, tuned: Option<(&str, Tally)>) -> String {
    let mut t = format!(
        "<p class=\"tally\">Defaults: <strong>{} of {}</strong> of the paper's figures met",
        defaults.met, defaults.compared
    );
    if let Some((name, tally)) = tuned {
        t.push_str(&format!(
            "; tuned (<code>{}</code>): <strong>{} of {}</strong>",
            escape(name),
            tally.met,
            tally.compared
        ));
    }
    t.push_str(
        ". Only the figures with a bound are counted; the others are shown beside ours, with \
         the reason no comparison is made.</p>",
    );
    t
}

/// The machine, the versions and each run's steps per second, as table rows.
fn machine_rows(runs: &Runs, machine: &Machine, date: &str) -> String {
    let version = env!("CARGO_PKG_VERSION");
    let mut rates = vec![("A, defaults", &runs.velocity), ("B, defaults", &runs.ice)];
    if let Some((_, ta, tb)) = &runs.tuned {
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
                escape(&built_version(c))
            )
        })
        .collect();
    format!(
        "<tr><td>wlr-studio</td><td>{version}</td></tr><tr><td>date of the run</td><td>{date}</td></tr>\
<tr><td>OS</td><td>{os} (kernel {kernel})</td></tr><tr><td>CPU</td><td>{cpu}</td></tr>\
<tr><td>cores</td><td>{cores}</td></tr>{versions}{rates}",
        cpu = escape(&machine.cpu),
        cores = machine.cores,
        os = escape(&machine.os),
        kernel = escape(&machine.kernel),
    )
}

/// A scenario's section body: its table (defaults and tuned) and its tally.
fn scenario_table(
    id: &str,
    run: PaperRun,
    ours: &Run,
    tuned: Option<(&str, &Run)>,
) -> (String, Tally, Option<Tally>) {
    let v = verdicts(run, &ours.result.metrics);
    let t = tuned.map(|(name, r)| (name, verdicts(run, &r.result.metrics)));
    let html = table(id, &v, t.as_ref().map(|(n, v)| (*n, v.as_slice())));
    (html, tally(&v), t.map(|(_, v)| tally(&v)))
}

/// The report as one HTML page, every image inline.
pub fn html(runs: &Runs, machine: &Machine, now_unix_s: u64) -> Result<String, PlotError> {
    let tuned = runs.tuned.as_ref();
    let (a, b) = (&runs.velocity, &runs.ice);
    let (table_a, ta, tuned_ta) = scenario_table(
        "scenario-a",
        PaperRun::A,
        a,
        tuned.map(|(n, ta, _)| (n.as_str(), ta)),
    );
    let (table_b, tb, tuned_tb) = scenario_table(
        "scenario-b",
        PaperRun::B,
        b,
        tuned.map(|(n, _, tb)| (n.as_str(), tb)),
    );
    let tuned_tally = match (tuned, tuned_ta, tuned_tb) {
        (Some((name, _, _)), Some(x), Some(y)) => Some((name.as_str(), x + y)),
        _ => None,
    };
    let tally = tally_line(ta + tb, tuned_tally);
    let plots_a = plots(
        figures_velocity(a, tuned.map(|t| &t.1)),
        a.scenario.settings.duration_s,
    )?;
    let plots_b = plots(
        figures_ice(b, tuned.map(|t| &t.2)),
        b.scenario.settings.duration_s,
    )?;
    let departures: String = departures()
        .iter()
        .map(|d| format!("<li class=\"departure\">{}</li>", inline_markdown(d)))
        .collect();
    let date = utc(now_unix_s);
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
does not give its nominal ramp for B, so its event times cannot be reproduced: they are shown \
beside ours without a verdict.</p>{table_b}{plots_b}</section>\
<section><h2>Where the code departs from the paper</h2><ul class=\"departures\">{departures}\
</ul></section>\
<section><h2>Machine and versions</h2><table><tbody>{machine}</tbody></table></section>\
</main></body></html>\n",
        tuned_sub = tuned.map_or(String::new(), |(n, _, _)| format!(
            " and the tuned preset <code>{}</code>",
            escape(n)
        )),
        version = env!("CARGO_PKG_VERSION"),
        cpu = escape(&machine.cpu),
        cores = machine.cores,
        plan_a = plan(&a.scenario),
        plan_b = plan(&b.scenario),
        machine = machine_rows(runs, machine, &date),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn docs_departures_lists_them_between_its_markers() {
        let d = departures();
        // docs/departures.md lists twenty-odd departures; each starts with its bold name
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
}
