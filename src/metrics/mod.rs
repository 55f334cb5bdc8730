//! The metric catalogue: every metric of a run defined once.
//!
//! One row per metric: its id ([`Metric`]), its field in [`Metrics`] (and its type), its name
//! in `metrics.json`, `sweep.csv` and the cost expressions, its unit and how it is shown, its
//! class (a result of the run, or a fact of the machine that ran it), its meaning, how it is
//! computed from the tick records, and, where the paper gives one, the paper's figure and the
//! bound ours is held to ([`PaperFigure`]). `metrics.json` (the [`Metrics`] serializer),
//! `sweep.csv` and the tuner's history ([`columns`]), the cost expressions' names
//! ([`lookup`]), the run's summary (`headless::summary`), the report's verdicts (`report`) and
//! the metric table of docs/reference.md ([`markdown_table`]) all read this table. A new
//! metric is one row here and its computation in [`builder::MetricsBuilder`].
//!
//! Errors are the engine's true state minus the reference of the same instant.

pub mod builder;
mod filter;
pub mod paper;
pub mod pushes;

pub use builder::{MetricsBuilder, CHATTER_CUTOFF_HZ, SLIP_STRETCH_MPS};
pub use filter::HighPass;
pub use paper::{Check, PaperFigure, PaperRun};

/// A metric's value as the workbench sees it: a CSV cell, or a number for maps and costs.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Number(f64),
    Flag(bool),
    Text(String),
    /// A list of times (replanning events): `;`-separated in one cell.
    List(Vec<f64>),
    /// No value: an event that did not happen, a number that is not finite.
    Missing,
}

impl Value {
    /// The value as a number: a number, a flag as 0/1, a list's length; None otherwise.
    pub fn number(&self) -> Option<f64> {
        match self {
            Value::Number(v) => Some(*v),
            Value::Flag(b) => Some(f64::from(u8::from(*b))),
            Value::List(l) => Some(l.len() as f64),
            _ => None,
        }
    }

    /// The value a paper figure is compared with: a number, a list's first element.
    pub fn scalar(&self) -> Option<f64> {
        match self {
            Value::Number(v) => Some(*v),
            Value::List(l) => l.first().copied(),
            _ => None,
        }
    }

    pub fn csv(&self) -> String {
        match self {
            Value::Number(v) => format!("{v}"),
            Value::Flag(b) => format!("{b}"),
            Value::Text(t) => format!("\"{}\"", t.replace('"', "\"\"")),
            Value::List(l) => l
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(";"),
            Value::Missing => String::new(),
        }
    }
}

/// A field of [`Metrics`] as a [`Value`]. A number that is not finite is missing, as
/// `metrics.json` writes it (`null`).
pub trait ToValue {
    fn to_value(&self) -> Value;
}
impl ToValue for f64 {
    fn to_value(&self) -> Value {
        if self.is_finite() {
            Value::Number(*self)
        } else {
            Value::Missing
        }
    }
}
impl ToValue for u64 {
    fn to_value(&self) -> Value {
        Value::Number(*self as f64)
    }
}
impl ToValue for bool {
    fn to_value(&self) -> Value {
        Value::Flag(*self)
    }
}
impl ToValue for String {
    fn to_value(&self) -> Value {
        Value::Text(self.clone())
    }
}
impl ToValue for Vec<f64> {
    fn to_value(&self) -> Value {
        Value::List(self.iter().copied().filter(|v| v.is_finite()).collect())
    }
}
impl<T: ToValue> ToValue for Option<T> {
    fn to_value(&self) -> Value {
        self.as_ref().map_or(Value::Missing, ToValue::to_value)
    }
}
impl ToValue for serde_json::Value {
    fn to_value(&self) -> Value {
        Value::Text(self.to_string())
    }
}

/// What a metric is a fact of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// A result of the run: the same on every machine and thread count (`sweep.csv`, the cost
    /// expressions, the tuner's history).
    Run,
    /// The run's name (`metrics.json` only).
    Label,
    /// A fact of the machine that ran it: wall-clock time, step rate, graphics adapter
    /// (`metrics.json` only).
    Machine,
}

/// How a metric is shown to people: its value times `scale`, with `decimals`, in `unit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Show {
    pub scale: f64,
    pub decimals: usize,
    pub unit: &'static str,
}

impl Show {
    /// `v` (in the metric's unit) as shown: `-2.06 mm`.
    pub fn number(&self, v: f64) -> String {
        let d = self.decimals;
        let x = v * self.scale;
        let text = format!("{x:.d$}");
        if self.unit.is_empty() {
            text
        } else {
            format!("{text} {}", self.unit)
        }
    }

    /// A value as shown: a number, a list by its first element and its count, `none`.
    pub fn value(&self, v: &Value) -> String {
        match v {
            Value::Number(x) => self.number(*x),
            Value::Flag(b) => if *b { "yes" } else { "no" }.to_string(),
            Value::Text(t) => t.clone(),
            Value::List(l) => match l.first() {
                None => "none".to_string(),
                Some(&first) if l.len() == 1 => self.number(first),
                Some(&first) => format!("{} (first of {})", self.number(first), l.len()),
            },
            Value::Missing => "none".to_string(),
        }
    }
}

const fn show(scale: f64, decimals: usize, unit: &'static str) -> Show {
    Show {
        scale,
        decimals,
        unit,
    }
}

/// One metric of the catalogue.
pub struct MetricDef {
    pub metric: Metric,
    /// The name in `metrics.json` (a dotted name is a field of a nested object there),
    /// `sweep.csv` and the cost expressions.
    pub name: &'static str,
    /// SI unit ("1" for a ratio, "" for a flag, text or count).
    pub unit: &'static str,
    pub show: Show,
    pub class: Class,
    /// Whether the run's summary on the terminal shows it.
    pub summary: bool,
    /// What it measures.
    pub meaning: &'static str,
    /// How it is computed from the tick records.
    pub computed: &'static str,
    /// The paper's figures for it, and the bound ours is held to.
    pub paper: &'static [PaperFigure],
    pub value: fn(&Metrics) -> Value,
}

macro_rules! catalogue {
    ($( $id:ident $field:ident : $ty:ty, $name:literal, unit $unit:literal, show $show:expr,
        $class:ident, summary $summary:literal, paper $paper:expr,
        meaning $meaning:literal, computed $computed:literal; )*) => {
        /// A metric's id: its index in [`METRICS`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Metric { $( $id ),* }

        /// What a run measured: one field per row of [`METRICS`], in its order.
        #[derive(Debug, Clone, PartialEq, Default)]
        pub struct Metrics {
            $( #[doc = $meaning] pub $field: $ty, )*
        }

        /// Every metric, in `metrics.json` order.
        pub static METRICS: &[MetricDef] = &[
            $( MetricDef {
                metric: Metric::$id,
                name: $name,
                unit: $unit,
                show: $show,
                class: Class::$class,
                summary: $summary,
                meaning: $meaning,
                computed: $computed,
                paper: $paper,
                value: |m| ToValue::to_value(&m.$field),
            } ),*
        ];

        /// The number of metrics.
        pub const METRIC_COUNT: usize = [$( stringify!($id) ),*].len();

        impl serde::Serialize for Metrics {
            /// In catalogue order; a run of dotted names (`peak_power_w.hip_w`, ...) as one
            /// nested object.
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let json = |v: serde_json::Result<serde_json::Value>| v.unwrap_or_default();
                serialize_fields(vec![$( ($name, json(serde_json::to_value(&self.$field))) ),*], s)
            }
        }
    };
}

use paper::{Check::*, PaperRun::*};

/// A paper figure of scenario A or B: as printed, as a number in the metric's unit (for the
/// plots), and the bound ours is held to.
const fn fig(run: PaperRun, figure: &'static str, value: Option<f64>, check: Check) -> PaperFigure {
    PaperFigure {
        run,
        figure,
        value,
        check,
    }
}

const S: Show = show(1.0, 3, "s");
const MPS: Show = show(1.0, 4, "m/s");
const MM: Show = show(1e3, 2, "mm");
const RAD: Show = show(1.0, 4, "rad");
const RATIO: Show = show(1.0, 4, "");
const PCT_OF_TICKS: Show = show(100.0, 1, "% of ticks");
const W: Show = show(1.0, 1, "W");
const PLAIN: Show = show(1.0, 0, "");
/// The Coulomb bound on the engine's |F|/N: no verdict.
const COULOMB: &str = "the engine's Coulomb friction keeps it within mu by construction";
/// Scenario B's event times: no verdict.
const NO_RAMP: &str =
    "the paper gives no nominal ramp for B, so its event times cannot be reproduced";

catalogue! {
    Scenario scenario: String, "scenario", unit "", show PLAIN, Label, summary false, paper &[],
        meaning "The scenario's name.",
        computed "the scenario file's `name`";
    Fell fell: bool, "fell", unit "", show PLAIN, Run, summary true,
        paper &[fig(A, "no fall", None, IsFalse), fig(B, "no fall", None, IsFalse)],
        meaning "Whether the run ended in a fall or a fault (a NaN or a blow-up anywhere in the tick).",
        computed "set by `Sim::fall_check` after a tick, or a step's fault";
    FallTime fall_time_s: Option<f64>, "fall_time_s", unit "s", show S, Run, summary false, paper &[],
        meaning "When the fall or fault happened.",
        computed "the simulated time of the fault";
    Fault fault: Option<String>, "fault", unit "", show PLAIN, Run, summary false, paper &[],
        meaning "Why the run stopped early: the fall's reason, the divergence (its stage, quantity, value and tick), or an interruption.",
        computed "the fault's message";
    DivergedIn diverged_in: Option<String>, "diverged_in", unit "", show PLAIN, Run, summary false, paper &[],
        meaning "Where a NaN or a blow-up first appeared, when the run diverged: one of the tick's stages (sensors, estimator, reference, torso, heading, legs, limits, predictor, motors, physics).",
        computed "the stage of the first bad output, checked stage by stage as the tick runs (`fault`)";
    Interrupted interrupted: bool, "interrupted", unit "", show PLAIN, Run, summary false, paper &[],
        meaning "Whether Ctrl-C stopped the run before its end.",
        computed "set when the stop flag is seen between ticks";
    Duration duration_s: f64, "duration_s", unit "s", show S, Run, summary false, paper &[],
        meaning "The scenario's simulated time.",
        computed "the scenario's `duration_s`";
    SpeedErrorMaxAbs speed_error_max_abs_mps: f64, "speed_error_max_abs_mps", unit "m/s", show MPS,
        Run, summary true, paper &[],
        meaning "The largest speed error.",
        computed "max over the ticks of |e_v_mps|";
    SpeedErrorMaxPct speed_error_max_pct: f64, "speed_error_max_pct", unit "%", show show(1.0, 3, "%"),
        Run, summary true, paper &[fig(A, "2.656 %", Some(2.656), AtMost(2.656))],
        meaning "The largest speed error, as a share of the peak reference speed.",
        computed "100 speed_error_max_abs_mps / max over the ticks of |v_ref_mps| (0 with no motion)";
    SpeedErrorAt1_5 speed_error_at_1_5_s_mps: Option<f64>, "speed_error_at_1_5_s_mps", unit "m/s",
        show MPS, Run, summary true,
        paper &[fig(A, "-0.1204 m/s", Some(-0.1204), Within(-0.1204, 0.0))],
        meaning "The speed error at 1.5 s (scenario A's peak acceleration): behind, by at most the paper's.",
        computed "e_v_mps of the tick at t = 1.5 s";
    SpeedErrorAt4_5 speed_error_at_4_5_s_mps: Option<f64>, "speed_error_at_4_5_s_mps", unit "m/s",
        show MPS, Run, summary true,
        paper &[fig(A, "+0.1328 m/s", Some(0.1328), Within(0.0, 0.1328))],
        meaning "The speed error at 4.5 s (scenario A's peak braking): ahead, by at most the paper's.",
        computed "e_v_mps of the tick at t = 4.5 s";
    HeightErrorMin height_error_min_m: f64, "height_error_min_m", unit "m", show MM, Run, summary true,
        paper &[fig(A, "-2.573 mm", Some(-2.573e-3), AtLeast(-2.573e-3))],
        meaning "The lowest height error.",
        computed "min over the ticks of e_z_m";
    HeightErrorMax height_error_max_m: f64, "height_error_max_m", unit "m", show MM, Run, summary true,
        paper &[fig(A, "+4.84 mm", Some(4.84e-3), AtMost(4.84e-3))],
        meaning "The highest height error.",
        computed "max over the ticks of e_z_m";
    PitchErrorMin pitch_error_min_rad: f64, "pitch_error_min_rad", unit "rad", show RAD, Run,
        summary true, paper &[fig(A, "-0.0184 rad", Some(-0.0184), AtLeast(-0.0184))],
        meaning "The lowest pitch error.",
        computed "min over the ticks of e_pitch_rad";
    PitchErrorMax pitch_error_max_rad: f64, "pitch_error_max_rad", unit "rad", show RAD, Run,
        summary true, paper &[fig(A, "+0.0169 rad", Some(0.0169), AtMost(0.0169))],
        meaning "The highest pitch error.",
        computed "max over the ticks of e_pitch_rad";
    HeadingErrorMax heading_error_max_rad: f64, "heading_error_max_rad", unit "rad",
        show show(57.295_779_513_082_32, 4, "deg"), Run, summary true, paper &[],
        meaning "The largest heading error (beyond the planar paper).",
        computed "max over the ticks of |e_heading_rad|";
    LateralDriftMax lateral_drift_max_m: f64, "lateral_drift_max_m", unit "m", show show(1.0, 3, "m"),
        Run, summary true, paper &[],
        meaning "The torso CoM's largest distance across the reference heading from the reference path, which starts at the torso's start and advances at the true forward speed along the reference heading.",
        computed "integrated tick by tick from the torso's velocity along its true heading and yaw_ref_rad";
    FrictionRatioMax friction_ratio_max: f64, "friction_ratio_max", unit "1", show RATIO, Run,
        summary true, paper &[fig(B, "within mu = 0.15", Some(0.15), Info(COULOMB))],
        meaning "The engine-measured |F|/N, either wheel, while in contact.",
        computed "max over the ticks and wheels bearing load of ratio_true";
    FrictionRatioEstMax friction_ratio_est_max: f64, "friction_ratio_est_max", unit "1", show RATIO,
        Run, summary true, paper &[fig(B, "within mu = 0.15", Some(0.15), AtMost(0.15))],
        meaning "The demanded |F|/N of Eq. 11, as the predictor reads it (the paper's Fig. 19).",
        computed "max over the ticks and wheels of ratio_est";
    SlipSpeedMax slip_speed_max_mps: f64, "slip_speed_max_mps", unit "m/s", show MPS, Run, summary true,
        paper &[fig(B, "no slip", None, AtMost(crate::control::estimator::SLIP_GATE_MPS))],
        meaning "The largest slip speed of a wheel bearing load; the bound is the estimator's slip gate, below which a wheel's odometry is believed.",
        computed "max over the ticks and wheels bearing load of |wheel centre speed - omega r|";
    SlipLongest slip_longest_s: f64, "slip_longest_s", unit "s", show S, Run, summary false, paper &[],
        meaning "The longest stretch in which a wheel bearing load slips faster than 0.05 m/s: how long a slip took to recover (the friction envelope's check).",
        computed "the longest run of consecutive ticks with a slipping wheel, times dt";
    BackInConeMax back_in_cone_max_s: Option<f64>, "back_in_cone_max_s", unit "s", show S, Run,
        summary false, paper &[],
        meaning "The longest time from a replanning until the demanded |F|/N of both wheels is back under the predictor's mu - eps; 0 with no replanning, none if one never came back.",
        computed "from each replan_event to the first tick with both ratio_est <= mu - eps";
    PushPitchDev push_pitch_dev_max_rad: Option<f64>, "push_pitch_dev_max_rad", unit "rad",
        show RAD, Run, summary false, paper &[],
        meaning "Disturbance rejection: the largest move of the pitch error after a scripted push from where it was before it; none without pushes.",
        computed "per push, max |e_pitch_rad - its mean over the 0.5 s before the push| from the push's start to the next push (at most 10 s); the largest over the pushes";
    PushSpeedDev push_speed_dev_max_mps: Option<f64>, "push_speed_dev_max_mps", unit "m/s",
        show MPS, Run, summary false, paper &[],
        meaning "Disturbance rejection: the largest move of the speed error after a scripted push from where it was before it; none without pushes.",
        computed "as push_pitch_dev_max_rad, of e_v_mps";
    PushSettle push_settle_max_s: Option<f64>, "push_settle_max_s", unit "s", show S, Run,
        summary false, paper &[],
        meaning "Disturbance rejection: the longest time a push's pitch and speed errors took to come back into their band before it; none without pushes, or when one did not come back before the next push (or the run's end, or 10 s).",
        computed "per push and error, the band is its range over the 0.5 s before, widened by a tenth of the push's deviation (at least 1 mrad, 5 mm/s); the time from the push to the last tick outside it, plus one tick";
    PushFell push_fell: bool, "push_fell", unit "", show PLAIN, Run, summary false, paper &[],
        meaning "Whether the robot fell (or faulted) after a scripted push had started.",
        computed "fell, with the fall at or after the first push's start";
    ContactForceEstErrorRms contact_force_est_error_rms_n: f64, "contact_force_est_error_rms_n",
        unit "N", show show(1.0, 2, "N"), Run, summary true, paper &[],
        meaning "The RMS of Eq. 11's estimated (unfiltered) minus the engine-measured normal force, both wheels, in contact.",
        computed "sqrt of the mean over the ticks and wheels bearing load of (N_est - N_true)^2";
    ReplanTimes replan_times_s: Vec<f64>, "replan_times_s", unit "s", show S, Run, summary true,
        paper &[fig(B, "1.115 s", Some(1.115), Info(NO_RAMP))],
        meaning "When the generator replanned (Eq. 28's max-acceleration phase started); the paper's figure is the first.",
        computed "the ticks with replan_event";
    DecelStartTimes decel_start_times_s: Vec<f64>, "decel_start_times_s", unit "s", show S, Run,
        summary true, paper &[fig(B, "1.719 s", Some(1.719), Info(NO_RAMP))],
        meaning "When the deceleration phase started (Eq. 28 met); the paper's figure is the first.",
        computed "the ticks with decel_event";
    ReferenceDone reference_done_s: Option<f64>, "reference_done_s", unit "s", show S, Run,
        summary true, paper &[fig(B, "3.522 s", Some(3.522), Info(NO_RAMP))],
        meaning "When the reference's plan ended at its last target.",
        computed "the first tick in the generator's phase 3 (done)";
    TargetReached target_reached_s: Option<f64>, "target_reached_s", unit "s", show S, Run,
        summary true, paper &[fig(B, "reaches 3 m/s", None, IsSome)],
        meaning "The first time the true speed is within 2 % (at least 0.02 m/s) of the final target and stays there, the plan done, to the end.",
        computed "the start of the last stretch of ticks with |v_true_mps - target| within the tolerance in phase 3; none after a fall";
    KneeTorqueStanding knee_torque_mean_first_0_2_s_nm: f64, "knee_torque_mean_first_0_2_s_nm",
        unit "N m", show show(1.0, 1, "N m"), Run, summary true,
        paper &[fig(A, "about 45 N m", Some(45.0), AbsWithin(41.0, 49.0))],
        meaning "The standing knee torque: the mean of both knees over the first 0.2 s. The paper says about 45 N m; 4 N m either side is the bent-knee stance's spread.",
        computed "mean over the ticks with t < 0.2 s of (tau_knee_l_nm + tau_knee_r_nm) / 2";
    ChatterTv chatter_torque_tv_nm_per_s: f64, "chatter_torque_tv_nm_per_s", unit "N m/s",
        show show(1.0, 0, "N m/s"), Run, summary true, paper &[],
        meaning "Chattering: the total variation of the six commanded joint torques per simulated second, summed over the joints. A smooth torque profile gives a few N m/s per joint; a torque that switches sign every tick gives thousands.",
        computed "sum over the joints and ticks of |tau_k - tau_k-1|, over the run's simulated time";
    ChatterWheelHf chatter_wheel_hf_power: f64, "chatter_wheel_hf_power", unit "(N m)^2",
        show show(1.0, 3, "(N m)^2"), Run, summary true, paper &[],
        meaning "Chattering: the mean square of the wheel torques above 20 Hz, the two wheels averaged.",
        computed "each commanded wheel torque through a second-order Butterworth high-pass at 20 Hz, squared and averaged over the ticks";
    TorqueLimitedFrac torque_limited_frac: f64, "torque_limited_frac", unit "1", show PCT_OF_TICKS,
        Run, summary false, paper &[],
        meaning "The share of ticks in which a commanded torque met its motor's limit (`gains.torque_limits`).",
        computed "ticks with a clamped torque over all ticks";
    SOutsideBoundary s_outside_boundary_frac: f64, "s_outside_boundary_frac", unit "1",
        show PCT_OF_TICKS, Run, summary true, paper &[],
        meaning "The share of ticks in which the sliding variable is outside the boundary layer, |s| > Delta (Eq. 18: where sat(s) switches as sign(s) rather than s / Delta).",
        computed "ticks with |s_mps2| > delta_upper_mps2 over all ticks";
    PeakPowerHip peak_power_hip_w: f64, "peak_power_w.hip_w", unit "W", show W, Run, summary true,
        paper &[fig(A, "motors of 10 W", Some(10.0), AtMost(10.0))],
        meaning "The peak mechanical power of a hip over the run.",
        computed "max over the ticks and legs of |p_hip_w|";
    PeakPowerKnee peak_power_knee_w: f64, "peak_power_w.knee_w", unit "W", show W, Run, summary true,
        paper &[fig(A, "motors of 100 W", Some(100.0), AtMost(100.0))],
        meaning "The peak mechanical power of a knee over the run.",
        computed "max over the ticks and legs of |p_knee_w|";
    PeakPowerWheel peak_power_wheel_w: f64, "peak_power_w.wheel_w", unit "W", show W, Run,
        summary true, paper &[fig(A, "motors of 300 W", Some(300.0), AtMost(300.0))],
        meaning "The peak mechanical power of a wheel over the run.",
        computed "max over the ticks and legs of |p_wheel_w|";
    Steps steps: u64, "steps", unit "", show PLAIN, Run, summary false, paper &[],
        meaning "The control ticks run (fewer than the scenario's after a fall or Ctrl-C).",
        computed "the ticks recorded";
    Wall wall_s: f64, "wall_s", unit "s", show show(1.0, 2, "s"), Machine, summary false, paper &[],
        meaning "The wall-clock time of the run.",
        computed "timed around the run's loop";
    StepsPerS steps_per_s: f64, "steps_per_s", unit "1/s", show show(1.0, 0, "steps/s"), Machine,
        summary false, paper &[],
        meaning "The run's control ticks per wall-clock second (the physics, the controller, the record and the metrics).",
        computed "steps / wall_s";
    Adapter adapter: Option<serde_json::Value>, "adapter", unit "", show PLAIN, Machine,
        summary false, paper &[],
        meaning "The renderer's graphics adapter (name, backend, device type), when frames were rendered.",
        computed "from the off-screen renderer";
}

impl Metric {
    pub fn def(self) -> &'static MetricDef {
        &METRICS[self as usize]
    }
    pub fn name(self) -> &'static str {
        self.def().name
    }
    /// The metric's value in `m`.
    pub fn of(self, m: &Metrics) -> Value {
        (self.def().value)(m)
    }
    /// Every metric, in catalogue order.
    pub fn all() -> impl Iterator<Item = Metric> {
        METRICS.iter().map(|d| d.metric)
    }
}

/// Where the workbench reads a run's metrics: a run's [`Metrics`] here, or the results another
/// process sent back (`workbench::tasks::RunValues`).
pub trait MetricSource {
    fn metric(&self, k: Metric) -> Value;
}

impl MetricSource for Metrics {
    fn metric(&self, k: Metric) -> Value {
        k.of(self)
    }
}

/// The metric named `name` (as in `sweep.csv` and the cost expressions).
pub fn lookup(name: &str) -> Option<Metric> {
    METRICS.iter().find(|d| d.name == name).map(|d| d.metric)
}

/// The run's results that are the same on any machine and thread count ([`Class::Run`]),
/// sorted by name: `sweep.csv`'s columns and what the cost expressions may name.
pub fn run_metrics() -> Vec<Metric> {
    let mut v: Vec<&MetricDef> = METRICS.iter().filter(|d| d.class == Class::Run).collect();
    v.sort_by_key(|d| d.name);
    v.into_iter().map(|d| d.metric).collect()
}

/// [`run_metrics`]' names and values in `m`.
pub fn columns(m: &Metrics) -> Vec<(&'static str, Value)> {
    run_metrics()
        .into_iter()
        .map(|k| (k.name(), k.of(m)))
        .collect()
}

/// The metric table of docs/reference.md (generated; `tests/registry.rs` checks the file holds
/// it).
pub fn markdown_table() -> String {
    let mut md = String::from(
        "| metric | unit | what | computed from the tick records | paper (bound) | in `sweep.csv` |\n|---|---|---|---|---|---|\n",
    );
    for d in METRICS {
        let paper: Vec<String> = d
            .paper
            .iter()
            .map(|f| {
                format!(
                    "{}: {} ({})",
                    f.run.name(),
                    f.figure,
                    f.check.describe(d.show)
                )
            })
            .collect();
        // a `|` in a cell (an absolute value) would end it
        let cell = |t: &str| t.replace('|', "\\|");
        md.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} |\n",
            d.name,
            d.unit,
            cell(d.meaning),
            cell(d.computed),
            if paper.is_empty() {
                "-".to_string()
            } else {
                paper.join("; ")
            },
            if d.class == Class::Run { "yes" } else { "no" },
        ));
    }
    md
}

/// `Metrics`' serializer: the fields in order, each a JSON value; consecutive `a.b` names as
/// one nested object `a` (its fields in order).
fn serialize_fields<S: serde::Serializer>(
    fields: Vec<(&'static str, serde_json::Value)>,
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    /// A top-level entry: a value, or a nested object's fields in order.
    enum Entry {
        Value(serde_json::Value),
        Nested(Vec<(&'static str, serde_json::Value)>),
    }
    struct Nested<'a>(&'a [(&'static str, serde_json::Value)]);
    impl serde::Serialize for Nested<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut map = s.serialize_map(Some(self.0.len()))?;
            for (k, v) in self.0 {
                map.serialize_entry(k, v)?;
            }
            map.end()
        }
    }
    let mut entries: Vec<(&'static str, Entry)> = Vec::new();
    for (name, value) in fields {
        match name.split_once('.') {
            Some((outer, inner)) => match entries.last_mut() {
                Some((k, Entry::Nested(fields))) if *k == outer => fields.push((inner, value)),
                _ => entries.push((outer, Entry::Nested(vec![(inner, value)]))),
            },
            None => entries.push((name, Entry::Value(value))),
        }
    }
    let mut map = s.serialize_map(Some(entries.len()))?;
    for (k, e) in &entries {
        match e {
            Entry::Value(v) => map.serialize_entry(k, v)?,
            Entry::Nested(fields) => map.serialize_entry(k, &Nested(fields))?,
        }
    }
    map.end()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_index_the_table_and_names_are_unique() {
        assert_eq!(METRICS.len(), METRIC_COUNT);
        for (i, d) in METRICS.iter().enumerate() {
            assert_eq!(d.metric as usize, i, "{}", d.name);
            assert!(
                !d.meaning.is_empty() && !d.computed.is_empty(),
                "{}",
                d.name
            );
        }
        let mut names: Vec<&str> = METRICS.iter().map(|d| d.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), METRICS.len());
        assert_eq!(lookup("peak_power_w.wheel_w"), Some(Metric::PeakPowerWheel));
        assert_eq!(lookup("peak_power_w"), None);
    }

    #[test]
    fn the_json_nests_dotted_names_in_catalogue_order() {
        let m = Metrics {
            peak_power_hip_w: 1.5,
            speed_error_max_abs_mps: f64::NAN,
            ..Default::default()
        };
        let json = serde_json::to_string(&m).unwrap();
        assert!(
            json.contains("\"peak_power_w\":{\"hip_w\":1.5,\"knee_w\":0.0,\"wheel_w\":0.0}"),
            "{json}"
        );
        // a number that is not finite is null, as serde writes it, and missing as a value
        assert!(json.contains("\"speed_error_max_abs_mps\":null"), "{json}");
        assert_eq!(Metric::SpeedErrorMaxAbs.of(&m), Value::Missing);
        let keys: Vec<&str> = json
            .trim_matches(|c| c == '{' || c == '}')
            .split(",\"")
            .filter_map(|kv| kv.trim_start_matches('"').split('"').next())
            .collect();
        assert_eq!(keys[0], "scenario");
        assert_eq!(keys.last().copied(), Some("adapter"));
    }

    #[test]
    fn the_columns_leave_out_what_depends_on_the_machine() {
        let names: Vec<&str> = columns(&Metrics::default())
            .into_iter()
            .map(|c| c.0)
            .collect();
        for k in ["wall_s", "steps_per_s", "adapter", "scenario"] {
            assert!(!names.contains(&k), "{k}");
        }
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted);
        assert!(names.contains(&"peak_power_w.hip_w") && names.contains(&"fell"));
    }

    #[test]
    fn a_text_cell_is_quoted_for_csv() {
        let t = Value::Text("fell at t = 1.0 s, \"x\"".into());
        assert_eq!(t.csv(), "\"fell at t = 1.0 s, \"\"x\"\"\"");
        assert_eq!(Value::List(vec![0.5, 1.25]).csv(), "0.5;1.25");
    }
}
