//! `wlr-studio report`: the paper's two scenarios (and a tuned preset's runs of them) against
//! the paper's figures, as one self-contained HTML page.
//!
//! - [`verdicts`]: each figure the metric catalogue gives for a scenario, with its bound and a
//!   verdict, or shown without one where no comparison can be made;
//! - [`figures`]: the plots in the paper's style;
//! - [`mod@html`]: the page (tables, plots as `data:` URIs, the departures from the paper);
//! - [`machine`]: the machine and the versions it was built with.

pub mod figures;
pub mod html;
pub mod machine;
pub mod verdicts;

pub use html::html;
pub use machine::Machine;

use crate::headless::{self, RunResult};
use crate::metrics::PaperRun;
use crate::presets::Preset;
use crate::scenario::{Scenario, ScenarioError};
use std::path::Path;

/// Scenario A (Section IV-A), embedded so the command works from any folder.
pub const VELOCITY_TOML: &str = include_str!("../../assets/scenarios/paper_velocity.toml");
/// Scenario B (Section IV-B).
pub const ICE_TOML: &str = include_str!("../../assets/scenarios/paper_ice.toml");
const VELOCITY_PATH: &str = "assets/scenarios/paper_velocity.toml";
const ICE_PATH: &str = "assets/scenarios/paper_ice.toml";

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

/// One line per run for the terminal: the paper's figures met, of those compared.
pub fn summary(runs: &Runs) -> String {
    let count = |run: PaperRun, r: &Run| {
        let t = verdicts::tally(&verdicts::verdicts(run, &r.result.metrics));
        format!("{}/{}", t.met, t.compared)
    };
    let mut s = format!(
        "defaults: A {}, B {} of the paper's figures met\n",
        count(PaperRun::A, &runs.velocity),
        count(PaperRun::B, &runs.ice)
    );
    if let Some((name, a, b)) = &runs.tuned {
        s.push_str(&format!(
            "tuned ({name}): A {}, B {}\n",
            count(PaperRun::A, a),
            count(PaperRun::B, b)
        ));
    }
    s
}
