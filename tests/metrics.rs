//! The places every metric of the catalogue reaches, with no edit but its catalogue row and its
//! computation: `metrics.json` (a key, nested for a dotted name), `sweep.csv` (a column, for a
//! result of the run), the cost expressions (a name they accept), the generated table of
//! docs/reference.md, the run's summary (if marked for it) and the report's verdicts (if the
//! paper gives a figure). Nothing here names a metric: a new row is checked like the others.

use wlr_studio::metrics::{self, Class, MetricsBuilder, METRICS};
use wlr_studio::report::verdicts::verdicts;
use wlr_studio::scenario::Scenario;
use wlr_studio::workbench::cost::CostExpr;

fn scenario() -> Scenario {
    Scenario::load(
        std::path::Path::new("assets/scenarios/paper_velocity.toml"),
        &[],
    )
    .unwrap()
}

#[test]
fn every_metric_reaches_every_place_it_belongs() {
    let m = MetricsBuilder::new(&scenario()).finish(1.0);
    let json: serde_json::Value = serde_json::to_value(&m).unwrap();
    let columns: Vec<&str> = metrics::columns(&m).into_iter().map(|c| c.0).collect();
    let reference = std::fs::read_to_string("docs/reference.md").unwrap();
    let summary = wlr_studio::headless::summary(&m);
    let mut places = Vec::new();
    for d in METRICS {
        let mut reached = vec!["metrics.json"];
        // metrics.json: the key, nested under its first part for a dotted name
        let found = match d.name.split_once('.') {
            Some((outer, inner)) => json.get(outer).and_then(|o| o.get(inner)),
            None => json.get(d.name),
        };
        assert!(found.is_some(), "metrics.json lacks `{}`: {json}", d.name);
        // the results of a run: a column of sweep.csv and a name of the cost expressions
        let result = d.class == Class::Run;
        assert_eq!(
            columns.contains(&d.name),
            result,
            "sweep.csv and `{}`",
            d.name
        );
        assert_eq!(
            CostExpr::parse(d.name).is_ok(),
            result,
            "--cost `{}`",
            d.name
        );
        if result {
            reached.extend(["sweep.csv", "--cost", "history.csv (by id)"]);
        }
        // the generated table
        assert!(
            reference.contains(&format!("| `{}` |", d.name)),
            "docs/reference.md lacks `{}`",
            d.name
        );
        reached.push("docs/reference.md");
        if d.summary {
            assert!(summary.contains(d.name), "the summary lacks `{}`", d.name);
            reached.push("summary");
        }
        // the report: a row per figure the paper gives
        for f in d.paper {
            let rows = verdicts(f.run, &m);
            assert!(
                rows.iter().any(|v| v.metric == d.metric && v.figure == f),
                "the report's scenario {} lacks `{}`",
                f.run.name(),
                d.name
            );
            reached.push(if f.check.verdict(&(d.value)(&m)).is_some() {
                "report (verdict)"
            } else {
                "report (shown)"
            });
        }
        places.push(format!("{}: {}", d.name, reached.join(", ")));
    }
    println!("{}", places.join("\n"));
    assert_eq!(places.len(), metrics::METRIC_COUNT);
}
