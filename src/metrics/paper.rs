//! The paper's figures (Xin et al. 2019, Section IV; docs/paper-notes.md) beside the metrics
//! they are compared with, and the bound each comparison holds ours to.

use super::{Show, Value};

/// The paper's two published points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PaperRun {
    /// Section IV-A, speed control (Fig. 8-16): `assets/scenarios/paper_velocity.toml`.
    A,
    /// Section IV-B, slippage on ice (Fig. 17-19): `assets/scenarios/paper_ice.toml`.
    B,
}

impl PaperRun {
    pub fn name(self) -> &'static str {
        match self {
            PaperRun::A => "A",
            PaperRun::B => "B",
        }
    }
}

/// The bound a metric is held to against the paper's figure, in the metric's own unit; or no
/// verdict, with the reason.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    AtMost(f64),
    AtLeast(f64),
    /// Inside `[lo, hi]`.
    Within(f64, f64),
    /// Its magnitude inside `[lo, hi]`.
    AbsWithin(f64, f64),
    /// A flag that must be off.
    IsFalse,
    /// An event that must happen.
    IsSome,
    /// Shown beside the paper's figure, without a verdict: why no comparison is made.
    Info(&'static str),
}

impl Check {
    /// Whether `v` meets the bound; `None` for [`Check::Info`]. A missing value fails every
    /// bound but [`Check::IsFalse`]'s.
    pub fn verdict(&self, v: &Value) -> Option<bool> {
        let x = v.scalar();
        let within = |lo: f64, hi: f64, x: Option<f64>| x.is_some_and(|x| lo <= x && x <= hi);
        Some(match *self {
            Check::AtMost(hi) => x.is_some_and(|x| x <= hi),
            Check::AtLeast(lo) => x.is_some_and(|x| x >= lo),
            Check::Within(lo, hi) => within(lo, hi, x),
            Check::AbsWithin(lo, hi) => within(lo, hi, x.map(f64::abs)),
            Check::IsFalse => !matches!(v, Value::Flag(true)),
            Check::IsSome => !matches!(v, Value::Missing | Value::Flag(false)),
            Check::Info(_) => return None,
        })
    }

    /// The bound in words, in the units `show` gives the metric: `at most 4.84 mm`.
    pub fn describe(&self, show: Show) -> String {
        let n = |v: f64| show.number(v);
        match *self {
            Check::AtMost(hi) => format!("at most {}", n(hi)),
            Check::AtLeast(lo) => format!("at least {}", n(lo)),
            Check::Within(lo, hi) => format!("within [{}, {}]", n(lo), n(hi)),
            Check::AbsWithin(lo, hi) => format!("magnitude within [{}, {}]", n(lo), n(hi)),
            Check::IsFalse => "no".to_string(),
            Check::IsSome => "happens".to_string(),
            Check::Info(why) => format!("no verdict: {why}"),
        }
    }
}

/// A figure the paper gives for a metric, and the bound ours is held to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperFigure {
    pub run: PaperRun,
    /// The figure as the paper gives it: `2.656 %`, `-2.573 mm`.
    pub figure: &'static str,
    /// The figure as a number in the metric's unit, where it is one (the plots draw it).
    pub value: Option<f64>,
    pub check: Check,
}

/// The paper's figure for `metric` in scenario `run`, as a number in the metric's unit.
pub fn value(metric: super::Metric, run: PaperRun) -> Option<f64> {
    metric
        .def()
        .paper
        .iter()
        .find(|f| f.run == run)
        .and_then(|f| f.value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_judge_values_and_missing_ones_fail() {
        let mm = Show {
            scale: 1e3,
            decimals: 2,
            unit: "mm",
        };
        assert_eq!(Check::AtMost(4.84e-3).describe(mm), "at most 4.84 mm");
        assert_eq!(Check::AtMost(1.0).verdict(&Value::Number(1.0)), Some(true));
        assert_eq!(
            Check::AtMost(1.0).verdict(&Value::Number(1.01)),
            Some(false)
        );
        assert_eq!(Check::AtMost(1.0).verdict(&Value::Missing), Some(false));
        assert_eq!(
            Check::Within(-0.12, 0.0).verdict(&Value::Number(0.01)),
            Some(false)
        );
        assert_eq!(
            Check::AbsWithin(41.0, 49.0).verdict(&Value::Number(-47.7)),
            Some(true)
        );
        assert_eq!(Check::IsFalse.verdict(&Value::Flag(true)), Some(false));
        assert_eq!(Check::IsSome.verdict(&Value::Missing), Some(false));
        assert_eq!(Check::IsSome.verdict(&Value::Number(4.2)), Some(true));
        // a list is judged by its first element
        assert_eq!(
            Check::AtMost(1.0).verdict(&Value::List(vec![0.5, 3.0])),
            Some(true)
        );
        assert_eq!(Check::Info("why").verdict(&Value::Number(1.0)), None);
    }
}
