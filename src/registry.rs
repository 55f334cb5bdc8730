//! The parameter registry: every tunable value of a run, defined once.
//!
//! One [`Param`] per value (every gain, the slippage settings, the ground's mu, the reference
//! values, the switches beyond the paper, the simulation's settings), with its stable id (the
//! scenario key, `gains.boundary_layer`), label, symbol, unit, allowed range, default, when it
//! applies (live or on reset), the paper's equation, a tooltip and a group. Everything that
//! names a parameter reads this table: scenario files and `--set` ([`Settings::from_table`]),
//! validation ([`validate`]), the window's sliders (`ui`), presets (`presets`), Rerun's gain
//! table and change events (`telemetry`) and docs/reference.md's scenario table
//! ([`markdown_table`], checked by a test). A new gain is one entry in [`PARAMS`] and one field
//! in the struct it lives in.
//!
//! Rules between values ("the predictor's mu follows the ground's", "c0 <= M") live here too,
//! in [`set`], so the window, the live simulation and the command line share them.

use crate::control::params::{Gains, SlipParams, DEFAULT_EPS_FRACTION_OF_MU};
pub use crate::control::params::{Range, RangeError};
use crate::control::trajectory::{Segment, DEFAULT_BLEND_S};
use crate::control::{ControllerConfig, ReferenceParams};
use crate::model::description::RobotDescription;
use crate::world::{Ground, MotorParams, Profile, SensorParams, SimParams};

/// Everything tunable about one run: what the registry's ids name.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Simulated time (s).
    pub duration_s: f64,
    pub controller: ControllerConfig,
    pub ground: Ground,
    pub sim: SimParams,
    /// Beyond the paper: the simulated sensors' and motors' imperfections (`hardware`).
    pub sensors: SensorParams,
    pub motors: MotorParams,
    /// The scripted disturbances (`[[events]]`), in the file's order.
    pub events: Vec<crate::events::Event>,
}

/// The leg reach L_max of Eq. 30 as a fraction of L1 + L2, when not given.
pub const DEFAULT_LEG_REACH_FRACTION: f64 = 0.95;

impl Settings {
    /// Every value at its registry default for `robot` (a plan of one segment to rest).
    pub fn defaults(robot: &RobotDescription) -> Settings {
        let mut s = Settings {
            duration_s: 0.0,
            controller: ControllerConfig {
                gains: Gains::default(),
                slip: SlipParams::with_mu(1.0),
                reference: ReferenceParams {
                    height_m: 0.0,
                    segments: vec![REST_SEGMENT],
                    leg_reach_m: 0.0,
                },
            },
            ground: Ground {
                mu: 1.0,
                patches: Vec::new(),
            },
            sim: SimParams::default(),
            sensors: SensorParams::default(),
            motors: MotorParams::default(),
            events: Vec::new(),
        };
        for p in PARAMS {
            if let Default::Value(v) | Default::Required(v) = p.default {
                (p.set)(&mut s, v);
            }
        }
        for p in PARAMS {
            if let Default::Rule { of, .. } = p.default {
                let v = of(&s, robot);
                (p.set)(&mut s, v);
            }
        }
        s
    }

    /// The value of `id`.
    pub fn get(&self, id: ParamId) -> f64 {
        (id.param().get)(self)
    }

    /// Reads every registry value from `table` (removing it), starting from the defaults for
    /// `robot`. Keys of the registry's own tables (`gains`, `slip`, `sim`) that it does not
    /// know are errors; what is left of the table belongs to the caller (name, segments, ...).
    pub fn from_table(
        table: &mut toml::Table,
        robot: &RobotDescription,
    ) -> Result<Settings, FieldError> {
        Settings::from_table_with_plan(table, robot, vec![REST_SEGMENT])
    }

    /// [`Settings::from_table`] over a scenario's speed plan, in place before the values are
    /// read, so the plan's own keys (`reference.target_mps`, `reference.ramp_s`: its first
    /// segment) apply to it.
    pub fn from_table_with_plan(
        table: &mut toml::Table,
        robot: &RobotDescription,
        plan: Vec<Segment>,
    ) -> Result<Settings, FieldError> {
        check_unknown_keys(table)?;
        let mut s = Settings::defaults(robot);
        s.controller.reference.segments = plan;
        let mut given = [false; PARAM_COUNT];
        for (i, p) in PARAMS.iter().enumerate() {
            if let Some(v) = take(table, p.id)? {
                (p.set)(&mut s, p.parse(&v)?);
                given[i] = true;
            } else if let Default::Required(_) = p.default {
                return Err(FieldError::Missing {
                    field: p.id.to_string(),
                });
            }
        }
        // rule defaults from the values given (slip.mu follows ground.mu, then eps slip.mu)
        for (i, p) in PARAMS.iter().enumerate() {
            if let (false, Default::Rule { of, .. }) = (given[i], p.default) {
                let v = of(&s, robot);
                (p.set)(&mut s, v);
            }
        }
        for t in OWNED_TABLES {
            if table
                .get(*t)
                .and_then(|v| v.as_table())
                .is_some_and(|t| t.is_empty())
            {
                table.remove(*t);
            }
        }
        Ok(s)
    }
}

/// What kind of value a parameter holds (all are carried as f64).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Real,
    /// A whole number (iterations).
    Count,
    /// On or off (1 or 0).
    Switch,
    /// One of these names (carried as its index).
    Choice(&'static [&'static str]),
}

/// Where a change takes effect in a running simulation (the live runner dispatches on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Apply {
    /// The controller's settings, at its next tick.
    Controller,
    /// The speed plan: it restarts from the current reference with the new first segment.
    Plan,
    /// The world's ground, at the next step.
    Ground,
    /// The sensor and motor models, at the next tick.
    Hardware,
    /// At the next reset (the world and the controller are rebuilt).
    Reset,
}

impl Apply {
    /// In words, for the reference table.
    pub fn describe(self) -> &'static str {
        match self {
            Apply::Controller => "live: controller",
            Apply::Plan => "live: plan restarts",
            Apply::Ground => "live: ground",
            Apply::Hardware => "live: sensors and motors",
            Apply::Reset => "on reset",
        }
    }
}

/// The window's panel sections, in display order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    Speed,
    HeightPitch,
    Roll,
    Heading,
    Solver,
    Slip,
    Ground,
    Reference,
    Sim,
    Hardware,
}

impl Group {
    pub const ALL: [Group; 10] = [
        Group::Speed,
        Group::HeightPitch,
        Group::Roll,
        Group::Heading,
        Group::Solver,
        Group::Slip,
        Group::Ground,
        Group::Reference,
        Group::Sim,
        Group::Hardware,
    ];
    pub fn title(self) -> &'static str {
        match self {
            Group::Speed => "Speed: adaptive sliding mode (Eq. 14-19)",
            Group::HeightPitch => "Height and pitch: PD (Eq. 20-21)",
            Group::Roll => "Roll (beyond the planar paper)",
            Group::Heading => "Heading (beyond the planar paper)",
            Group::Solver => "Torque solver (Eq. 22)",
            Group::Slip => "Slippage and replanning (Eq. 23-30)",
            Group::Ground => "Ground",
            Group::Reference => "Reference",
            Group::Sim => "Simulation (applies on reset)",
            Group::Hardware => "Sensors and motors (beyond the paper)",
        }
    }
}

/// A parameter's default: a number, or a rule on the other values and the robot.
#[derive(Clone, Copy)]
pub enum Default {
    Value(f64),
    /// A scenario must give it; the value stands in where there is no scenario.
    Required(f64),
    Rule {
        /// The rule in words, for docs/reference.md and tooltips: "ground.mu".
        doc: &'static str,
        of: fn(&Settings, &RobotDescription) -> f64,
    },
}

/// A range that depends on other values (c0 <= M, eps < mu).
#[derive(Clone, Copy)]
pub struct Bound {
    /// In words: "[0, gains.c_max]".
    pub doc: &'static str,
    pub of: fn(&Settings) -> Range,
}

/// One tunable value.
pub struct Param {
    /// Stable id and scenario key: `table.field`, or `field` at the top level.
    pub id: &'static str,
    /// The window's label (also the slider's accessible name).
    pub label: &'static str,
    /// The paper's symbol, or "" where it has none.
    pub symbol: &'static str,
    /// SI unit ("1" for a pure number, "" for a switch).
    pub unit: &'static str,
    pub kind: Kind,
    /// Allowed values: validation, `--set`, the number fields.
    pub range: Range,
    /// A tighter range given the other values, if any.
    pub bound: Option<Bound>,
    /// The part of the range a slider sweeps (exact values beyond it are typed).
    pub slider: (f64, f64),
    /// Whether the slider (and a tuner) should move in log scale.
    pub log: bool,
    pub default: Default,
    pub apply: Apply,
    /// The paper's equation, or "beyond the paper".
    pub equation: &'static str,
    /// One line: what it does.
    pub tip: &'static str,
    pub group: Group,
    /// Whether a gain preset carries it (the controller's tuning, not the world's facts).
    pub preset: bool,
    pub get: fn(&Settings) -> f64,
    pub set: fn(&mut Settings, f64),
}

/// A value stored in a settings struct, carried as f64 by the registry.
trait Field: Copy {
    fn to_f64(self) -> f64;
    fn from_f64(v: f64) -> Self;
}
impl Field for f64 {
    fn to_f64(self) -> f64 {
        self
    }
    fn from_f64(v: f64) -> Self {
        v
    }
}
impl Field for bool {
    fn to_f64(self) -> f64 {
        if self {
            1.0
        } else {
            0.0
        }
    }
    fn from_f64(v: f64) -> Self {
        v != 0.0
    }
}
impl Field for Profile {
    fn to_f64(self) -> f64 {
        match self {
            Profile::Ideal => 0.0,
            Profile::Realistic => 1.0,
        }
    }
    fn from_f64(v: f64) -> Self {
        if v >= 0.5 {
            Profile::Realistic
        } else {
            Profile::Ideal
        }
    }
}
impl Field for usize {
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn from_f64(v: f64) -> Self {
        v.round().max(0.0) as usize
    }
}

/// One registry entry; the field path after the options is where the value lives in
/// [`Settings`] (or `via GET, SET` for a value that is not one field).
macro_rules! param {
    ($id:literal, $kind:ident $(($choices:expr))?, $group:ident, $apply:ident,
     label $label:literal, symbol $symbol:literal, unit $unit:literal,
     range $range:expr, bound $bound:expr, slider ($lo:expr, $hi:expr), log $log:literal,
     default $default:expr, eq $eq:literal, preset $preset:literal, tip $tip:literal,
     $($path:ident).+) => {
        param!($id, $kind $(($choices))?, $group, $apply,
            label $label, symbol $symbol, unit $unit,
            range $range, bound $bound, slider ($lo, $hi), log $log,
            default $default, eq $eq, preset $preset, tip $tip,
            via |s| Field::to_f64(s.$($path).+), |s, v| s.$($path).+ = Field::from_f64(v))
    };
    // a value that is not one field: read and written by these two functions
    ($id:literal, $kind:ident $(($choices:expr))?, $group:ident, $apply:ident,
     label $label:literal, symbol $symbol:literal, unit $unit:literal,
     range $range:expr, bound $bound:expr, slider ($lo:expr, $hi:expr), log $log:literal,
     default $default:expr, eq $eq:literal, preset $preset:literal, tip $tip:literal,
     via $get:expr, $set:expr) => {
        Param {
            id: $id,
            label: $label,
            symbol: $symbol,
            unit: $unit,
            kind: Kind::$kind $(($choices))?,
            range: $range,
            bound: $bound,
            slider: ($lo, $hi),
            log: $log,
            default: $default,
            apply: Apply::$apply,
            equation: $eq,
            tip: $tip,
            group: Group::$group,
            preset: $preset,
            get: $get,
            set: $set,
        }
    };
}

const fn value(v: f64) -> Default {
    Default::Value(v)
}
/// A sensor's or a motor's value defaults to its profile's.
macro_rules! profile_rule {
    ($doc:literal, $table:ident, $params:ident, $field:ident) => {
        Default::Rule {
            doc: $doc,
            of: |s, _| Field::to_f64($params::of(s.$table.profile).$field),
        }
    };
}
const fn flag(on: bool) -> Default {
    Default::Value(if on { 1.0 } else { 0.0 })
}
const ON_OFF: Range = Range::closed(0.0, 1.0);
const G: Gains = Gains::DEFAULT;

/// Every tunable value, in the window's display order within each group. The ids are the
/// scenario keys; rules that default from other values come after those values.
pub static PARAMS: &[Param] = &[
    // speed: the adaptive sliding mode
    param!("gains.lambda", Real, Speed, Controller,
        label "lambda", symbol "lambda", unit "1/s",
        range Range::open_min(0.0, 1000.0), bound None, slider (1.0, 300.0), log true,
        default value(G.lambda), eq "Eq. 16", preset true,
        tip "weight of the speed error in s = e' + lambda e",
        controller.gains.lambda),
    param!("gains.boundary_layer", Real, Speed, Controller,
        label "boundary layer", symbol "Delta", unit "m/s^2",
        range Range::open_min(0.0, 1000.0), bound None, slider (0.5, 60.0), log true,
        default value(G.boundary_layer), eq "Eq. 18", preset true,
        tip "sat(s) is linear inside |s| < Delta: wider is smoother, narrower tracks tighter",
        controller.gains.boundary_layer),
    param!("gains.adapt_rate", Real, Speed, Controller,
        label "adaptation rate", symbol "p", unit "N s/m", // c-hat' = p (|s| - delta)
        range Range::closed(0.0, 100000.0), bound None, slider (1.0, 20000.0), log true,
        default value(G.adapt_rate), eq "Eq. 19", preset true,
        tip "c-hat grows by p (|s| - delta) per second while |s| is above the dead zone",
        controller.gains.adapt_rate),
    param!("gains.adapt_dead_zone", Real, Speed, Controller,
        label "adaptation dead zone", symbol "delta", unit "m/s^2",
        range Range::closed(0.0, 1000.0), bound None, slider (0.0, 12.0), log false,
        default value(G.adapt_dead_zone), eq "Eq. 19, beyond the paper", preset true,
        tip "c-hat adapts only while |s| is above it: keeps sensor noise from pumping c-hat up; 0 is the paper's",
        controller.gains.adapt_dead_zone),
    param!("gains.c_leak", Real, Speed, Controller,
        label "c-hat leakage", symbol "sigma", unit "1/s",
        range Range::closed(0.0, 1000.0), bound None, slider (0.0, 10.0), log false,
        default value(G.c_leak), eq "Eq. 19, beyond the paper", preset true,
        tip "c-hat decays by sigma c-hat per second, so it falls when the disturbance does; 0 is the paper's",
        controller.gains.c_leak),
    param!("gains.c_max", Real, Speed, Controller,
        label "c-hat bound", symbol "M", unit "N",
        range Range::closed(0.0, 10000.0), bound None, slider (0.0, 600.0), log false,
        default value(G.c_max), eq "Eq. 19", preset true,
        tip "the bound of the adaptive gain c-hat",
        controller.gains.c_max),
    param!("gains.c0", Real, Speed, Reset,
        label "initial c-hat", symbol "c-hat(0)", unit "N",
        range Range::closed(0.0, 10000.0),
        bound Some(Bound { doc: "[0, gains.c_max]", of: |s| Range::closed(0.0, s.controller.gains.c_max) }),
        slider (0.0, 600.0), log false,
        default value(G.c0), eq "Eq. 19", preset true,
        tip "c-hat at the start (applies on reset); 0 shows the adaptation",
        controller.gains.c0),
    param!("gains.accel_feedforward", Switch, Speed, Controller,
        label "acceleration feedforward", symbol "m_b x_ref''", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(G.accel_feedforward), eq "beyond the paper", preset true,
        tip "adds m_b x_ref'' to f_x: cuts the speed error tenfold",
        controller.gains.accel_feedforward),
    // height and pitch
    param!("gains.kp_z", Real, HeightPitch, Controller,
        label "height stiffness", symbol "k_pz", unit "N/m",
        range Range::closed(0.0, 100000.0), bound None, slider (0.0, 20000.0), log false,
        default value(G.kp_z), eq "Eq. 20", preset true,
        tip "height error to vertical force",
        controller.gains.kp_z),
    param!("gains.kd_z", Real, HeightPitch, Controller,
        label "height damping", symbol "k_dz", unit "N s/m",
        range Range::closed(0.0, 10000.0), bound None, slider (0.0, 2000.0), log false,
        default value(G.kd_z), eq "Eq. 20", preset true,
        tip "vertical speed to vertical force",
        controller.gains.kd_z),
    param!("gains.kp_pitch", Real, HeightPitch, Controller,
        label "pitch stiffness", symbol "k_py", unit "N m/rad",
        range Range::closed(0.0, 100000.0), bound None, slider (0.0, 3000.0), log false,
        default value(G.kp_pitch), eq "Eq. 21", preset true,
        tip "pitch to pitch moment",
        controller.gains.kp_pitch),
    param!("gains.kd_pitch", Real, HeightPitch, Controller,
        label "pitch damping", symbol "k_dy", unit "N m s/rad",
        range Range::closed(0.0, 10000.0), bound None, slider (0.0, 300.0), log false,
        default value(G.kd_pitch), eq "Eq. 21", preset true,
        tip "pitch rate to pitch moment",
        controller.gains.kd_pitch),
    param!("gains.moment_feedforward", Switch, HeightPitch, Controller,
        label "hip moment feedforward", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(G.moment_feedforward), eq "beyond the paper", preset true,
        tip "cancels the pitch moment z_1 f_x of the forward hip force in n_y",
        controller.gains.moment_feedforward),
    // roll
    param!("gains.kp_roll", Real, Roll, Controller,
        label "roll stiffness", symbol "k_roll", unit "N m/rad",
        range Range::closed(0.0, 100000.0), bound None, slider (0.0, 3000.0), log false,
        default value(G.kp_roll), eq "beyond the paper", preset true,
        tip "roll to a difference of the legs' vertical forces; 0 with k_droll 0 is the paper's planar split",
        controller.gains.kp_roll),
    param!("gains.kd_roll", Real, Roll, Controller,
        label "roll damping", symbol "k_droll", unit "N m s/rad",
        range Range::closed(0.0, 10000.0), bound None, slider (0.0, 300.0), log false,
        default value(G.kd_roll), eq "beyond the paper", preset true,
        tip "roll rate to a difference of the legs' vertical forces",
        controller.gains.kd_roll),
    param!("gains.scissor_damping_ns_per_m", Real, Roll, Controller,
        label "scissor damping", symbol "k_dsc", unit "N s/m",
        range Range::closed(0.0, 10000.0), bound None, slider (0.0, 100.0), log false,
        default value(G.scissor_damping_ns_per_m), eq "beyond the paper", preset true,
        tip "one hip swinging ahead of its axle while the other swings back, damped through each leg's f_x; 0 is the paper's (the mode then grows slowly while standing)",
        controller.gains.scissor_damping_ns_per_m),
    // heading
    param!("gains.kp_yaw", Real, Heading, Controller,
        label "heading stiffness", symbol "k_pyaw", unit "N m/rad",
        range Range::closed(0.0, 10000.0), bound None, slider (0.0, 500.0), log false,
        default value(G.kp_yaw), eq "beyond the paper", preset true,
        tip "heading error to a differential wheel torque; 0 with k_dyaw 0 is the paper's (no yaw control)",
        controller.gains.kp_yaw),
    param!("gains.kd_yaw", Real, Heading, Controller,
        label "heading damping", symbol "k_dyaw", unit "N m s/rad",
        range Range::closed(0.0, 1000.0), bound None, slider (0.0, 100.0), log false,
        default value(G.kd_yaw), eq "beyond the paper", preset true,
        tip "yaw-rate error to a differential wheel torque",
        controller.gains.kd_yaw),
    param!("gains.ki_yaw", Real, Heading, Controller,
        label "heading integral", symbol "k_iyaw", unit "N m/(rad s)",
        range Range::closed(0.0, 10000.0), bound None, slider (0.0, 1000.0), log false,
        default value(G.ki_yaw), eq "beyond the paper", preset true,
        tip "integral of the heading error to the yaw moment (within 10 N m): no steady drift",
        controller.gains.ki_yaw),
    param!("gains.turn_feedforward", Switch, Heading, Controller,
        label "turn feedforward", symbol "m v psi' h", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(G.turn_feedforward), eq "beyond the paper", preset true,
        tip "while turning, the outer leg pushes more, cancelling the centripetal friction's tipping moment",
        controller.gains.turn_feedforward),
    // torque solver
    param!("gains.k_g", Real, Solver, Controller,
        label "gravity weight", symbol "K_g", unit "1",
        range Range::closed(0.0, 2.0), bound None, slider (0.0, 2.0), log false,
        default value(G.k_g), eq "Eq. 22", preset true,
        tip "weight of G-hat's gravity part in the leg torques",
        controller.gains.k_g),
    param!("gains.torque_limits", Switch, Solver, Controller,
        label "respect the motors' limits", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(G.torque_limits), eq "beyond the paper", preset true,
        tip "commanded torques are clamped to each motor's torque-speed curve (the URDF's <limit effort velocity>); off commands whatever Eq. 22 gives",
        controller.gains.torque_limits),
    // slippage predictor and trajectory generator
    param!("slip.enabled", Switch, Slip, Controller,
        label "predictor replans", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(true), eq "Eq. 23-30", preset true,
        tip "the predictor's flag replans the speed reference",
        controller.slip.enabled),
    param!("slip.mu", Real, Slip, Controller,
        label "assumed mu", symbol "mu", unit "1",
        range Range::open_min(0.0, 10.0), bound None, slider (0.02, 1.5), log false,
        default Default::Rule { doc: "ground.mu", of: |s, _| s.ground.mu }, eq "Eq. 25-26", preset false,
        tip "the friction the predictor assumes; follows the ground's mu while they are equal",
        controller.slip.mu),
    param!("slip.eps", Real, Slip, Controller,
        label "margin eps", symbol "eps", unit "1",
        range Range::open_max(0.0, 10.0),
        bound Some(Bound { doc: "[0, slip.mu)", of: |s| Range::open_max(0.0, s.controller.slip.mu) }),
        slider (0.0, 1.0), log false,
        default Default::Rule { doc: "0.2 slip.mu", of: |s, _| DEFAULT_EPS_FRACTION_OF_MU * s.controller.slip.mu },
        eq "Eq. 26", preset false,
        tip "the cone's margin: the predictor fires at |F| > (mu - eps) N",
        controller.slip.eps),
    param!("slip.filter_hz", Real, Slip, Controller,
        label "predictor filter", symbol "", unit "Hz",
        range Range::closed(0.0, 500.0), bound None, slider (0.0, 100.0), log false,
        default value(crate::control::slip::DEFAULT_FILTER_HZ), eq "Eq. 23-26, beyond the paper", preset true,
        tip "the contact forces the predictor compares with the cone are low-passed at this cut-off, so sensor noise does not fire it; 0 is the paper's (unfiltered)",
        controller.slip.filter_hz),
    param!("slip.t_para_s", Real, Slip, Controller,
        label "T_para", symbol "T_para", unit "s",
        range Range::open_min(0.0, 60.0), bound None, slider (0.1, 5.0), log false,
        default value(crate::control::params::DEFAULT_T_PARA_S), eq "Eq. 28-29", preset true,
        tip "duration of the deceleration phase",
        controller.slip.t_para_s),
    param!("slip.blend_s", Real, Slip, Controller,
        label "blend into x_bmax''", symbol "", unit "s",
        range Range::closed(0.0, 5.0), bound None, slider (0.0, 1.0), log false,
        default value(DEFAULT_BLEND_S), eq "beyond the paper", preset true,
        tip "time to blend the reference's acceleration into x_bmax''; 0 is the paper's switch",
        controller.slip.blend_s),
    param!("slip.x_bmax_share", Real, Slip, Controller,
        label "x_bmax'' share of the cone", symbol "", unit "1",
        range Range::open_min(0.0, 1.0), bound None, slider (0.3, 1.0), log false,
        default value(crate::control::trajectory::X_BMAX_SHARE), eq "beyond the paper", preset true,
        tip "x_bmax'' is at most this share of (mu - eps) g and of the leg's reach; 1 is the whole cone",
        controller.slip.x_bmax_share),
    param!("slip.proactive", Switch, Slip, Controller,
        label "replan before the cone", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(true), eq "beyond the paper", preset true,
        tip "replans a nominal segment before it asks more than that share; off waits for the predictor, as the paper does",
        controller.slip.proactive),
    param!("slip.traction", Switch, Slip, Controller,
        label "traction control", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(true), eq "beyond the paper", preset true,
        tip "damps the lean mode that a slip kicks, so a ground more slippery than assumed does not spin a wheel out (docs/results.md, section Friction envelope); off is the paper's",
        controller.slip.traction),
    param!("slip.lean_damping_ns_per_m", Real, Slip, Controller,
        label "lean damping", symbol "", unit "N s/m",
        range Range::closed(0.0, 1000.0), bound None, slider (0.0, 60.0), log false,
        default value(crate::control::traction::DEFAULT_LEAN_DAMPING_NS_PER_M), eq "beyond the paper", preset true,
        tip "traction control's force on f_x per m/s of the hips' swing ahead of the axles; 15 to 30 hold both envelope grids (docs/results.md, section Friction envelope); used while traction control is on",
        controller.slip.lean_damping_ns_per_m),
    // the world
    param!("ground.mu", Real, Ground, Ground,
        label "ground mu", symbol "mu", unit "1",
        range Range::open_min(0.0, 10.0), bound None, slider (0.02, 1.5), log false,
        default Default::Required(1.0), eq "", preset false,
        tip "the ground's Coulomb friction outside the patches",
        ground.mu),
    // the reference
    param!("reference.height_m", Real, Reference, Controller,
        label "height", symbol "z_d", unit "m",
        range Range::open_min(0.0, 10.0), bound None, slider (0.7, 1.2), log false,
        default Default::Required(1.14), eq "Eq. 20", preset false,
        tip "nominal torso CoM height; must be reachable by the legs",
        controller.reference.height_m),
    param!("reference.leg_reach_m", Real, Reference, Controller,
        label "leg reach", symbol "L_max", unit "m",
        range Range::open_min(0.0, 10.0), bound None, slider (0.5, 1.0), log false,
        default Default::Rule { doc: "0.95 (L1 + L2)", of: |_, robot| {
            let leg = &robot.legs[0];
            DEFAULT_LEG_REACH_FRACTION * (leg.thigh_length_m() + leg.crus_length_m())
        } },
        eq "Eq. 30", preset false,
        tip "the leg's reach, hip to axle, that bounds the height while accelerating",
        controller.reference.leg_reach_m),
    param!("reference.target_mps", Real, Reference, Plan,
        label "target speed", symbol "", unit "m/s",
        range Range::closed(-20.0, 20.0), bound None, slider (-5.0, 8.0), log false,
        default Default::Rule { doc: "the plan's first segment", of: |s, _| first_segment(s).to_mps },
        eq "", preset false,
        tip "the first segment's target speed (the rest of the plan is kept); changed live, the plan restarts from the current reference",
        via |s| first_segment(s).to_mps, |s, v| first_segment_mut(s).to_mps = v),
    param!("reference.ramp_s", Real, Reference, Plan,
        label "ramp time", symbol "", unit "s",
        range Range::open_min(0.0, 3600.0), bound None, slider (0.5, 10.0), log false,
        default Default::Rule { doc: "the plan's first segment", of: |s, _| first_segment(s).over_s },
        eq "", preset false,
        tip "the first segment's duration: its quintic's time to the target",
        via |s| first_segment(s).over_s, |s, v| first_segment_mut(s).over_s = v),
    // the run and the engine
    param!("duration_s", Real, Sim, Reset,
        label "duration", symbol "", unit "s",
        range Range::open_min(0.0, 3600.0), bound None, slider (1.0, 60.0), log false,
        default Default::Required(10.0), eq "", preset false,
        tip "simulated time of a headless run",
        duration_s),
    param!("sim.dt_s", Real, Sim, Reset,
        label "time step", symbol "dt", unit "s",
        range Range::closed(1e-4, 0.01), bound None, slider (1e-4, 0.005), log true,
        default value(0.001), eq "", preset false,
        tip "physics and control step",
        sim.dt_s),
    param!("sim.solver_iterations", Count, Sim, Reset,
        label "solver iterations", symbol "", unit "1",
        range Range::closed(1.0, 64.0), bound None, slider (1.0, 16.0), log false,
        default value(2.0), eq "", preset false,
        tip "rapier's substeps per step: 2 is the fewest that passes every physics check (with friction in the bias pass and warm-started joints)",
        sim.solver_iterations),
    param!("sim.pgs_iterations", Count, Sim, Reset,
        label "PGS iterations", symbol "", unit "1",
        range Range::closed(1.0, 64.0), bound None, slider (1.0, 16.0), log false,
        default value(1.0), eq "", preset false,
        tip "rapier's PGS iterations inside each substep",
        sim.pgs_iterations),
    param!("sim.stabilization_iterations", Count, Sim, Reset,
        label "stabilization iterations", symbol "", unit "1",
        range Range::closed(0.0, 16.0), bound None, slider (0.0, 4.0), log false,
        default value(1.0), eq "", preset false,
        tip "rapier's unbiased passes after each substep; 0 is 1.15 times faster but leaves the corrections' velocities in the bodies (the wheels' numerical slip two to three times larger)",
        sim.stabilization_iterations),
    param!("sim.friction_in_bias_pass", Switch, Sim, Reset,
        label "friction in bias pass", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(true), eq "", preset false,
        tip "solve friction in rapier's biased pass too (its default: the stabilization pass alone, which at 2 substeps let the resting robot creep 1.15 mm/s in 2 s)",
        sim.friction_in_bias_pass),
    param!("sim.warmstart_joints", Switch, Sim, Reset,
        label "warm-start joints", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default flag(true), eq "", preset false,
        tip "warm-start rapier's joint impulses from the last step",
        sim.warmstart_joints),
    // beyond the paper: the sensors' and motors' imperfections (`hardware`); each value
    // defaults to its profile's
    param!("sensors.profile", Choice(Profile::NAMES), Hardware, Hardware,
        label "sensors", symbol "", unit "",
        range Range::closed(0.0, 1.0), bound None, slider (0.0, 1.0), log false,
        default value(0.0), eq "beyond the paper", preset false,
        tip "ideal: exact readings every tick (the paper); realistic: a BMI088 IMU and 14-bit encoders",
        sensors.profile),
    param!("sensors.gyro_noise", Real, Hardware, Hardware,
        label "gyro noise", symbol "", unit "rad/s/sqrt(Hz)",
        range Range::closed(0.0, 0.1), bound None, slider (0.0, 0.002), log false,
        default profile_rule!("the profile's: 0, or 2.44e-4 (0.014 deg/s/sqrt(Hz))", sensors, SensorParams, gyro_noise),
        eq "beyond the paper", preset false,
        tip "the gyro's white noise density",
        sensors.gyro_noise),
    param!("sensors.gyro_bias_walk", Real, Hardware, Hardware,
        label "gyro bias walk", symbol "", unit "rad/s/sqrt(s)",
        range Range::closed(0.0, 0.01), bound None, slider (0.0, 1e-5), log false,
        default profile_rule!("the profile's: 0, or 9.7e-7", sensors, SensorParams, gyro_bias_walk),
        eq "beyond the paper", preset false,
        tip "the gyro bias's random walk",
        sensors.gyro_bias_walk),
    param!("sensors.accel_noise", Real, Hardware, Hardware,
        label "accelerometer noise", symbol "", unit "m/s^2/sqrt(Hz)",
        range Range::closed(0.0, 1.0), bound None, slider (0.0, 0.01), log false,
        default profile_rule!("the profile's: 0, or 1.72e-3 (175 ug/sqrt(Hz))", sensors, SensorParams, accel_noise),
        eq "beyond the paper", preset false,
        tip "the accelerometers' white noise density (the IMU's and the calves')",
        sensors.accel_noise),
    param!("sensors.accel_bias_walk", Real, Hardware, Hardware,
        label "accelerometer bias walk", symbol "", unit "m/s^2/sqrt(s)",
        range Range::closed(0.0, 0.1), bound None, slider (0.0, 1e-3), log false,
        default profile_rule!("the profile's: 0, or 3.9e-5", sensors, SensorParams, accel_bias_walk),
        eq "beyond the paper", preset false,
        tip "the accelerometers' bias random walk",
        sensors.accel_bias_walk),
    param!("sensors.encoder_cpr", Count, Hardware, Hardware,
        label "encoder counts", symbol "", unit "1",
        range Range::closed(0.0, 1e9), bound None, slider (0.0, 65536.0), log false,
        default profile_rule!("the profile's: 0 (exact), or 16384 (14 bits)", sensors, SensorParams, encoder_cpr),
        eq "beyond the paper", preset false,
        tip "the joint encoders' counts per revolution; 0: exact angles",
        sensors.encoder_cpr),
    param!("sensors.imu_rate_hz", Real, Hardware, Hardware,
        label "IMU rate", symbol "", unit "Hz",
        range Range::closed(0.0, 1e5), bound None, slider (0.0, 1000.0), log false,
        default profile_rule!("the profile's: 0 (every tick), or 400", sensors, SensorParams, imu_rate_hz),
        eq "beyond the paper", preset false,
        tip "the IMU's output data rate, held between samples; 0: every control tick",
        sensors.imu_rate_hz),
    param!("sensors.encoder_rate_hz", Real, Hardware, Hardware,
        label "encoder rate", symbol "", unit "Hz",
        range Range::closed(0.0, 1e5), bound None, slider (0.0, 1000.0), log false,
        default profile_rule!("the profile's: 0 (every tick), or 500", sensors, SensorParams, encoder_rate_hz),
        eq "beyond the paper", preset false,
        tip "the encoders' sample rate, held between samples; 0: every control tick",
        sensors.encoder_rate_hz),
    param!("sensors.delay_ticks", Count, Hardware, Hardware,
        label "sensor delay", symbol "", unit "1",
        range Range::closed(0.0, 1e4),
        bound Some(Bound { doc: "[0, 1 s / sim.dt_s]", of: |s| Range::closed(0.0, (1.0 / s.sim.dt_s).floor()) }),
        slider (0.0, 20.0), log false,
        default profile_rule!("the profile's: 0, or 2", sensors, SensorParams, delay_ticks),
        eq "beyond the paper", preset false,
        tip "control ticks from measurement to torque (at most a second)",
        sensors.delay_ticks),
    param!("sensors.seed", Count, Hardware, Hardware,
        label "noise seed", symbol "", unit "1",
        range Range::closed(0.0, 4294967295.0), bound None, slider (0.0, 100.0), log false,
        default value(1.0), eq "beyond the paper", preset false,
        tip "the seed of the sensors' noise: same seed, same run",
        sensors.seed),
    param!("motors.profile", Choice(Profile::NAMES), Hardware, Hardware,
        label "motors", symbol "", unit "",
        range Range::closed(0.0, 1.0), bound None, slider (0.0, 1.0), log false,
        default value(0.0), eq "beyond the paper", preset false,
        tip "ideal: torque sources (the paper); realistic: limits, 100 Hz bandwidth, friction",
        motors.profile),
    param!("motors.limits", Switch, Hardware, Hardware,
        label "torque-speed limits", symbol "", unit "",
        range ON_OFF, bound None, slider (0.0, 1.0), log false,
        default profile_rule!("the profile's: false, or true", motors, MotorParams, limits),
        eq "beyond the paper", preset false,
        tip "the URDF's effort and velocity limits: torque falling linearly to 0 at the no-load speed",
        motors.limits),
    param!("motors.bandwidth_hz", Real, Hardware, Hardware,
        label "torque bandwidth", symbol "", unit "Hz",
        range Range::closed(0.0, 1e5), bound None, slider (0.0, 500.0), log false,
        default profile_rule!("the profile's: 0 (instantaneous), or 100", motors, MotorParams, bandwidth_hz),
        eq "beyond the paper", preset false,
        tip "first-order lag from commanded to applied torque; 0: none",
        motors.bandwidth_hz),
    param!("motors.viscous_nm_s_per_rad", Real, Hardware, Hardware,
        label "viscous friction", symbol "", unit "N m s/rad",
        range Range::closed(0.0, 100.0), bound None, slider (0.0, 1.0), log false,
        default profile_rule!("the profile's: 0, or 0.1", motors, MotorParams, viscous_nm_s_per_rad),
        eq "beyond the paper", preset false,
        tip "each joint's viscous friction",
        motors.viscous_nm_s_per_rad),
    param!("motors.coulomb_nm", Real, Hardware, Hardware,
        label "Coulomb friction", symbol "", unit "N m",
        range Range::closed(0.0, 100.0), bound None, slider (0.0, 5.0), log false,
        default profile_rule!("the profile's: 0, or 0.5", motors, MotorParams, coulomb_nm),
        eq "beyond the paper", preset false,
        tip "each joint's Coulomb friction",
        motors.coulomb_nm),
];

/// The number of entries in [`PARAMS`].
pub const PARAM_COUNT: usize = PARAMS.len();

/// The speed plan's first segment, which `reference.target_mps` and `reference.ramp_s` name (a
/// plan has at least one: [`Settings::defaults`] starts with one, a scenario must give one).
fn first_segment(s: &Settings) -> Segment {
    s.controller
        .reference
        .segments
        .first()
        .copied()
        .unwrap_or(REST_SEGMENT)
}

fn first_segment_mut(s: &mut Settings) -> &mut Segment {
    let segments = &mut s.controller.reference.segments;
    if segments.is_empty() {
        segments.push(REST_SEGMENT);
    }
    &mut segments[0]
}

/// The plan where there is no scenario: one second to rest.
const REST_SEGMENT: Segment = Segment {
    to_mps: 0.0,
    over_s: 1.0,
    yaw_rate_radps: 0.0,
};

/// The tables whose every key is a registry id.
const OWNED_TABLES: &[&str] = &["gains", "slip", "sim", "sensors", "motors"];

/// A parameter, by its index in [`PARAMS`]: what commands and presets carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParamId(u16);

impl ParamId {
    pub fn param(self) -> &'static Param {
        &PARAMS[self.0 as usize]
    }
    /// Every parameter, in order.
    pub fn all() -> impl Iterator<Item = ParamId> {
        (0..PARAMS.len()).map(|i| ParamId(i as u16))
    }
}

/// The parameter with id `id` (a scenario key).
pub fn lookup(id: &str) -> Option<ParamId> {
    PARAMS
        .iter()
        .position(|p| p.id == id)
        .map(|i| ParamId(i as u16))
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The parameter with id `id`, for ids written in the code. In a `const` (as [`ids`]) a typo
/// fails the build; elsewhere it panics, which the tests catch.
pub const fn id(id: &str) -> ParamId {
    let mut i = 0;
    while i < PARAMS.len() {
        if str_eq(PARAMS[i].id, id) {
            return ParamId(i as u16);
        }
        i += 1;
    }
    panic!("not a registry id")
}

/// The parameters that code names (the rules, the live simulation), checked when compiled.
pub mod ids {
    use super::{id, ParamId};
    pub const GROUND_MU: ParamId = id("ground.mu");
    pub const SLIP_MU: ParamId = id("slip.mu");
    pub const SLIP_EPS: ParamId = id("slip.eps");
    pub const C_MAX: ParamId = id("gains.c_max");
    pub const C0: ParamId = id("gains.c0");
    pub const SENSORS_PROFILE: ParamId = id("sensors.profile");
    pub const MOTORS_PROFILE: ParamId = id("motors.profile");
    pub const TARGET_MPS: ParamId = id("reference.target_mps");
    pub const RAMP_S: ParamId = id("reference.ramp_s");
}

/// A value of the wrong type, or a key the registry does not know.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FieldError {
    #[error("field `{field}`: {message}")]
    Type { field: String, message: String },
    #[error("missing field `{field}`")]
    Missing { field: String },
    #[error("unknown field `{field}`, expected one of: {expected}")]
    Unknown { field: String, expected: String },
    #[error(transparent)]
    Range(#[from] RangeError),
}

impl Param {
    /// The range `v` must lie in, given the other values.
    pub fn allowed(&self, s: &Settings) -> Range {
        match self.bound {
            Some(b) => {
                let r = (b.of)(s);
                // the tighter of the two
                Range {
                    min: r.min.max(self.range.min),
                    max: r.max.min(self.range.max),
                    min_exclusive: r.min_exclusive || self.range.min_exclusive,
                    max_exclusive: r.max_exclusive || self.range.max_exclusive,
                }
            }
            None => self.range,
        }
    }

    /// The allowed range in words, for errors: `[0, gains.c_max] = [0, 120]`.
    pub fn describe_allowed(&self, s: &Settings) -> String {
        match self.bound {
            Some(b) => format!("{} = {}", b.doc, self.allowed(s).describe()),
            None => self.range.describe(),
        }
    }

    /// Checks `v` for this parameter given the other values in `s`.
    pub fn check(&self, s: &Settings, v: f64) -> Result<(), RangeError> {
        let whole = !matches!(self.kind, Kind::Count | Kind::Choice(_)) || v.fract() == 0.0;
        if self.allowed(s).contains(v) && whole {
            Ok(())
        } else {
            Err(RangeError {
                field: self.id.to_string(),
                value: format!("{v}"),
                range: match self.kind {
                    Kind::Count => format!("a whole number in {}", self.describe_allowed(s)),
                    Kind::Choice(names) => format!("one of {}", names.join(", ")),
                    _ => self.describe_allowed(s),
                },
            })
        }
    }

    /// A TOML value of this parameter's kind as f64 (range unchecked).
    pub fn parse(&self, v: &toml::Value) -> Result<f64, FieldError> {
        let bad = |expected: &str| FieldError::Type {
            field: self.id.to_string(),
            message: format!("invalid type: {}, expected {expected}", v.type_str()),
        };
        match (self.kind, v) {
            (Kind::Real, toml::Value::Float(x)) => Ok(*x),
            (Kind::Real, toml::Value::Integer(i)) => Ok(*i as f64),
            (Kind::Real, _) => Err(bad("a number")),
            (Kind::Count, toml::Value::Integer(i)) => Ok(*i as f64),
            (Kind::Count, _) => Err(bad("a whole number")),
            (Kind::Switch, toml::Value::Boolean(b)) => Ok(Field::to_f64(*b)),
            (Kind::Switch, _) => Err(bad("true or false")),
            (Kind::Choice(names), toml::Value::String(name)) => names
                .iter()
                .position(|n| n == name)
                .map(|i| i as f64)
                .ok_or_else(|| FieldError::Type {
                    field: self.id.to_string(),
                    message: format!("`{name}` is not one of {}", names.join(", ")),
                }),
            (Kind::Choice(names), _) => Err(bad(&format!("one of \"{}\"", names.join("\", \"")))),
        }
    }

    /// The value as TOML (booleans for switches, integers for counts).
    pub fn to_toml(&self, v: f64) -> toml::Value {
        match self.kind {
            Kind::Real => toml::Value::Float(v),
            Kind::Count => toml::Value::Integer(v.round() as i64),
            Kind::Switch => toml::Value::Boolean(v != 0.0),
            Kind::Choice(names) => toml::Value::String(choice_name(names, v).to_string()),
        }
    }

    /// The value for people: `75 1/s`, `on`, `3`.
    pub fn format(&self, v: f64) -> String {
        match self.kind {
            Kind::Switch => if v != 0.0 { "on" } else { "off" }.to_string(),
            Kind::Choice(names) => choice_name(names, v).to_string(),
            Kind::Count => format!("{}", v.round() as i64),
            Kind::Real if self.unit.is_empty() || self.unit == "1" => format!("{v}"),
            Kind::Real => format!("{v} {}", self.unit),
        }
    }

    /// The default in words, for docs/reference.md: `75`, `ground.mu`.
    pub fn describe_default(&self) -> String {
        match self.default {
            Default::Required(_) => "required".to_string(),
            Default::Value(v) => match self.kind {
                Kind::Switch => if v != 0.0 { "true" } else { "false" }.to_string(),
                Kind::Choice(names) => format!("\"{}\"", choice_name(names, v)),
                _ => format!("{v}"),
            },
            Default::Rule { doc, .. } => doc.to_string(),
        }
    }

    /// The table and key of the id: ("gains", "lambda"), ("", "duration_s").
    pub fn table_key(&self) -> (&'static str, &'static str) {
        self.id.rsplit_once('.').unwrap_or(("", self.id))
    }
}

/// The name of a choice's value (its index), the first for anything out of range.
fn choice_name(names: &'static [&'static str], v: f64) -> &'static str {
    names
        .get(v.round().max(0.0) as usize)
        .copied()
        .unwrap_or(names[0])
}

/// Checks every value against its range, in registry order with the values that default by a
/// rule last (so `ground.mu = 20` is reported as itself, not as the `slip.mu` that follows it).
pub fn validate(s: &Settings) -> Result<(), RangeError> {
    let ruled = |p: &&Param| matches!(p.default, Default::Rule { .. });
    for p in PARAMS
        .iter()
        .filter(|p| !ruled(p))
        .chain(PARAMS.iter().filter(ruled))
    {
        p.check(s, (p.get)(s))?;
    }
    crate::events::validate(s)
}

/// Sets `id` to `v` in `s` with the rules between values, and returns every parameter that
/// changed (`id` first). `v` is checked against the parameter's own range and its bound given
/// the other values (`gains.c0` at most `gains.c_max`, `slip.eps` below `slip.mu`,
/// `sensors.delay_ticks` within a second). The rules:
/// - the predictor's mu follows the ground's while the two are equal, eps keeping its share
///   of it (a user who sets `slip.mu` apart studies a mismatch, and it stays apart);
/// - changing the predictor's mu keeps eps's share of it (so eps < mu holds);
/// - lowering M below c0 lowers c0 with it;
/// - a sensor's or motor's value follows its profile while it is the old profile's.
pub fn set(s: &mut Settings, id: ParamId, v: f64) -> Result<Vec<ParamId>, RangeError> {
    use ids::{C0, C_MAX, GROUND_MU, SLIP_EPS, SLIP_MU};
    let p = id.param();
    let mut changed = vec![id];
    p.check(s, v)?;
    let before = s.clone();
    (p.set)(s, v);
    let mut follow = |s: &mut Settings, target: ParamId, value: f64| {
        if s.get(target) != value {
            (target.param().set)(s, value);
            changed.push(target);
        }
    };
    if id == GROUND_MU && before.get(SLIP_MU) == before.get(GROUND_MU) {
        follow(s, SLIP_MU, v);
    }
    if before.get(SLIP_MU) != s.get(SLIP_MU) {
        let share = before.get(SLIP_EPS) / before.get(SLIP_MU);
        let mu = s.get(SLIP_MU);
        follow(
            s,
            SLIP_EPS,
            (share * mu).min(SLIP_EPS.param().allowed(s).clamp(mu)),
        );
    }
    if s.get(C0) > s.get(C_MAX) {
        let m = s.get(C_MAX);
        follow(s, C0, m);
    }
    // a sensor's or motor's value follows its profile while it is the old profile's
    for (table, profile) in [
        ("sensors", ids::SENSORS_PROFILE),
        ("motors", ids::MOTORS_PROFILE),
    ] {
        if before.get(profile) == s.get(profile) {
            continue;
        }
        let of = |p: Profile| {
            let mut t = s.clone();
            t.sensors = SensorParams::of(p);
            t.motors = MotorParams::of(p);
            t
        };
        let (old, new) = (
            of(Field::from_f64(before.get(profile))),
            of(Field::from_f64(s.get(profile))),
        );
        for pid in ParamId::all() {
            let q = pid.param();
            if q.table_key().0 == table
                && matches!(q.default, Default::Rule { .. })
                && before.get(pid) == old.get(pid)
            {
                follow(s, pid, new.get(pid));
            }
        }
    }
    Ok(changed)
}

/// What [`set_all`] does with a value outside its allowed range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutOfRange {
    /// An error naming the parameter and its range.
    Refuse,
    /// Moved to the nearest allowed value (the tuner's search, whose candidates may step
    /// outside): its range and its bound given the values set before it.
    Clamp,
}

/// Sets every value of `values` in `s` with the rules of [`set`], in an order that lets each
/// be checked against the values it depends on: the parameters without a bound first, then
/// those whose range depends on others (`gains.c0` after `gains.c_max`, `slip.eps` after the
/// mu it must stay under, `sensors.delay_ticks` after `sim.dt_s`), each group in the given
/// order. A value equal to the one in `s` changes nothing. Returns every parameter that
/// changed; on an error `s` holds the values set before it.
pub fn set_all(
    s: &mut Settings,
    values: &[(ParamId, f64)],
    out_of_range: OutOfRange,
) -> Result<Vec<ParamId>, RangeError> {
    let bounded = |id: &ParamId| id.param().bound.is_some();
    let ordered = values
        .iter()
        .filter(|(id, _)| !bounded(id))
        .chain(values.iter().filter(|(id, _)| bounded(id)));
    let mut changed = Vec::new();
    for &(id, v) in ordered {
        let v = match out_of_range {
            OutOfRange::Refuse => v,
            OutOfRange::Clamp => id.param().allowed(s).clamp(v),
        };
        if s.get(id) != v {
            changed.extend(set(s, id, v)?);
        }
    }
    Ok(changed)
}

/// Removes the value at dotted `id` from `table`.
fn take(table: &mut toml::Table, id: &str) -> Result<Option<toml::Value>, FieldError> {
    match id.split_once('.') {
        None => Ok(table.remove(id)),
        Some((t, key)) => match table.get_mut(t) {
            None => Ok(None),
            Some(toml::Value::Table(inner)) => Ok(inner.remove(key)),
            Some(other) => Err(FieldError::Type {
                field: t.to_string(),
                message: format!("invalid type: {}, expected a table", other.type_str()),
            }),
        },
    }
}

/// Keys of the registry's own tables that are not registry ids.
fn check_unknown_keys(table: &toml::Table) -> Result<(), FieldError> {
    for t in OWNED_TABLES {
        let Some(toml::Value::Table(inner)) = table.get(*t) else {
            continue;
        };
        for key in inner.keys() {
            if lookup(&format!("{t}.{key}")).is_none() {
                let expected: Vec<&str> = PARAMS
                    .iter()
                    .filter(|p| p.table_key().0 == *t)
                    .map(|p| p.table_key().1)
                    .collect();
                return Err(FieldError::Unknown {
                    field: format!("{t}.{key}"),
                    expected: expected.join(", "),
                });
            }
        }
    }
    Ok(())
}

/// docs/reference.md's table of every parameter (generated; `tests/registry.rs` checks the file
/// holds it).
pub fn markdown_table() -> String {
    let mut md = String::from(
        "| key | symbol | meaning | unit | default | allowed | applies | paper |\n|---|---|---|---|---|---|---|---|\n",
    );
    for p in PARAMS {
        let allowed = match (p.kind, p.bound) {
            (Kind::Switch, _) => "true, false".to_string(),
            (Kind::Choice(names), _) => names
                .iter()
                .map(|n| format!("\"{n}\""))
                .collect::<Vec<_>>()
                .join(", "),
            (_, Some(b)) => b.doc.to_string(),
            (Kind::Count, None) => format!("whole, {}", p.range.describe()),
            (Kind::Real, None) => p.range.describe(),
        };
        md.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} | {} | {} |\n",
            p.id,
            p.symbol,
            p.tip,
            p.unit,
            p.describe_default(),
            allowed,
            p.apply.describe(),
            p.equation,
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> RobotDescription {
        RobotDescription::paper()
    }

    #[test]
    fn ids_are_unique_dotted_and_counted() {
        assert_eq!(PARAMS.len(), PARAM_COUNT);
        let mut ids: Vec<&str> = PARAMS.iter().map(|p| p.id).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), PARAMS.len());
        for p in PARAMS {
            assert!(
                p.id.split('.').count() <= 2 && !p.label.is_empty(),
                "{}",
                p.id
            );
            assert!(!p.tip.is_empty(), "{} has a tooltip", p.id);
        }
    }

    #[test]
    fn defaults_are_in_range_and_round_trip_through_get_and_set() {
        let s = Settings::defaults(&robot());
        validate(&s).unwrap();
        assert_eq!(s.controller.gains, Gains::default());
        assert_eq!(s.controller.slip, SlipParams::with_mu(1.0));
        for p in PARAMS {
            let mut t = s.clone();
            let v = p.slider.1;
            (p.set)(&mut t, v);
            assert_eq!((p.get)(&t), v, "{}", p.id);
            assert!(
                p.range.contains(p.slider.0) && p.range.contains(p.slider.1),
                "{}",
                p.id
            );
        }
    }

    #[test]
    fn the_rules_keep_the_values_consistent() {
        let mut s = Settings::defaults(&robot());
        // the predictor follows the ground, eps keeps its share (0.2)
        let changed = set(&mut s, id("ground.mu"), 0.15).unwrap();
        assert_eq!(
            changed,
            vec![id("ground.mu"), id("slip.mu"), id("slip.eps")]
        );
        assert!((s.controller.slip.eps - 0.03).abs() < 1e-12);
        // set apart, it stays apart
        set(&mut s, id("slip.mu"), 0.3).unwrap();
        assert!((s.controller.slip.eps - 0.06).abs() < 1e-12);
        set(&mut s, id("ground.mu"), 0.5).unwrap();
        assert_eq!(s.controller.slip.mu, 0.3);
        // c0 <= M
        set(&mut s, id("gains.c_max"), 50.0).unwrap();
        assert_eq!(s.controller.gains.c0, 50.0);
        // eps < mu is refused, not clamped
        let e = set(&mut s, id("slip.eps"), 0.3).unwrap_err();
        assert!(e.to_string().contains("[0, slip.mu) = [0, 0.3)"), "{e}");
        let e = set(&mut s, id("gains.lambda"), -1.0).unwrap_err();
        assert!(e.to_string().contains("gains.lambda") && e.to_string().contains("(0, 1000]"));
        let e = set(&mut s, id("sim.solver_iterations"), 2.5).unwrap_err();
        assert!(e.to_string().contains("whole"), "{e}");
    }

    #[test]
    fn tables_are_read_with_types_and_rule_defaults() {
        let mut t: toml::Table = "duration_s = 2\n[ground]\nmu = 0.15\n[reference]\nheight_m = 1.1\n[gains]\nlambda = 60\naccel_feedforward = true\n[sim]\nsolver_iterations = 4"
            .parse()
            .unwrap();
        let s = Settings::from_table(&mut t, &robot()).unwrap();
        assert_eq!(s.controller.gains.lambda, 60.0);
        assert!(s.controller.gains.accel_feedforward);
        assert_eq!(s.sim.solver_iterations, 4);
        assert_eq!(s.controller.slip.mu, 0.15);
        assert!((s.controller.slip.eps - 0.03).abs() < 1e-12);
        // what is left belongs to the caller
        assert!(t.get("gains").is_none() && t.get("ground").is_some());
        let base = "duration_s = 2\n[ground]\nmu = 1\n[reference]\nheight_m = 1.1\n";
        let mut t: toml::Table = "duration_s = 2\n[reference]\nheight_m = 1.1"
            .parse()
            .unwrap();
        let e = Settings::from_table(&mut t, &robot())
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing field `ground.mu`"), "{e}");
        let mut t: toml::Table = format!("{base}[gains]\nlambdaa = 1").parse().unwrap();
        let e = Settings::from_table(&mut t, &robot())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("gains.lambdaa") && e.contains("boundary_layer"),
            "{e}"
        );
        let mut t: toml::Table = format!("{base}[sim]\nsolver_iterations = 2.5")
            .parse()
            .unwrap();
        let e = Settings::from_table(&mut t, &robot())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sim.solver_iterations") && e.contains("whole"),
            "{e}"
        );
        let mut t: toml::Table = format!("{base}[slip]\nenabled = 1").parse().unwrap();
        let e = Settings::from_table(&mut t, &robot())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("slip.enabled") && e.contains("true or false"),
            "{e}"
        );
    }
}
