//! Tunable values: the gains of the torso controller and torque solver, the slippage
//! predictor's settings and the reference. Data that the UI edits and the controller reads.
//!
//! Every value has a documented range; [`Gains::validate`] and friends reject anything
//! outside it with a message naming the field and the range, so the controller never sees a
//! value it cannot use.

use serde::{Deserialize, Serialize};

/// A value outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range: allowed {range}")]
pub struct RangeError {
    pub field: String,
    pub value: String,
    pub range: String,
}

/// An allowed range for one field: the single source for validation, the README and the
/// UI's sliders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub min_exclusive: bool,
}

impl Range {
    pub const fn closed(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_exclusive: false,
        }
    }
    pub const fn open_min(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_exclusive: true,
        }
    }
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && v <= self.max
            && if self.min_exclusive {
                v > self.min
            } else {
                v >= self.min
            }
    }
    pub fn describe(&self) -> String {
        format!(
            "{}{}, {}]",
            if self.min_exclusive { "(" } else { "[" },
            self.min,
            self.max
        )
    }
    /// Checks `v` against the range, naming `field` on failure.
    pub fn check(&self, field: &str, v: f64) -> Result<(), RangeError> {
        if self.contains(v) {
            Ok(())
        } else {
            Err(RangeError {
                field: field.to_string(),
                value: format!("{v}"),
                range: self.describe(),
            })
        }
    }
}

/// Gains of the torso controller (Eq. 12-21) and the torque solvers (Eq. 22).
///
/// The paper gives none of these values; the defaults were tuned on this simulation (see the
/// README's "Gains" section) starting from the MuJoCo prototype's values in NOTES.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gains {
    /// lambda of Eq. 16 (1/s): weight of the speed error in s = e' + lambda e.
    pub lambda: f64,
    /// Delta of Eq. 18 (m/s^2): boundary layer of sat(s).
    pub boundary_layer: f64,
    /// p of Eq. 19 (N s^2/m^2 per s): adaptation rate of c-hat.
    pub adapt_rate: f64,
    /// M of Eq. 19 (N): the bound of c-hat.
    pub c_max: f64,
    /// Initial c-hat (N), in [0, c_max].
    pub c0: f64,
    /// k_pz of Eq. 20 (N/m).
    pub kp_z: f64,
    /// k_dz of Eq. 20 (N s/m).
    pub kd_z: f64,
    /// k_py of Eq. 21 (N m/rad).
    pub kp_pitch: f64,
    /// k_dy of Eq. 21 (N m s/rad).
    pub kd_pitch: f64,
    /// K_g of Eq. 22 (1): weight of G-hat's gravity part.
    pub k_g: f64,
    /// Beyond the paper (which is planar): roll stiffness (N m/rad). The legs' vertical
    /// forces differ by (k_roll roll + d_roll roll') / track so the torso stays level
    /// side to side; without it the difference between the two legs' postures is a neutral
    /// mode that drifts until one leg folds (seen: a fall after 23 s of standing).
    pub kp_roll: f64,
    /// Roll damping (N m s/rad).
    pub kd_roll: f64,
    /// Beyond the paper: add m_b x_ref'' to f_x (acceleration feedforward). Off reproduces the
    /// paper, whose speed error grows with acceleration.
    pub accel_feedforward: bool,
    /// Beyond the paper: cancel the pitch moment z_1 f_x of the forward hip force in n_y. Off
    /// reproduces the paper's pitch error during acceleration.
    pub moment_feedforward: bool,
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            lambda: 75.0,
            boundary_layer: 12.0,
            adapt_rate: 50.0,
            c_max: 120.0,
            // c-hat starts at its bound. Eq. 19 only grows c-hat (|s| >= 0), so adaptation is
            // a start-up transient: from 0 it takes 0.5 s, during which the rising gain makes
            // the robot catch up on its lag faster than the reference asks, and on ice that
            // extra friction slipped the wheels. `c0 = 0` shows the adaptation.
            c0: 120.0,
            kp_z: 4000.0,
            kd_z: 400.0,
            kp_pitch: 550.0,
            kd_pitch: 45.0,
            k_g: 1.0,
            kp_roll: 600.0,
            kd_roll: 40.0,
            accel_feedforward: false,
            moment_feedforward: false,
        }
    }
}

/// Name, unit, range and paper equation of each numeric gain, in display order.
pub const GAIN_FIELDS: &[(&str, &str, Range, &str)] = &[
    ("lambda", "1/s", Range::open_min(0.0, 1000.0), "Eq. 16"),
    (
        "boundary_layer",
        "m/s^2",
        Range::open_min(0.0, 1000.0),
        "Eq. 18",
    ),
    ("adapt_rate", "N s/m", Range::closed(0.0, 10000.0), "Eq. 19"),
    ("c_max", "N", Range::closed(0.0, 10000.0), "Eq. 19"),
    ("c0", "N", Range::closed(0.0, 10000.0), "Eq. 19"),
    ("kp_z", "N/m", Range::closed(0.0, 100000.0), "Eq. 20"),
    ("kd_z", "N s/m", Range::closed(0.0, 10000.0), "Eq. 20"),
    (
        "kp_pitch",
        "N m/rad",
        Range::closed(0.0, 100000.0),
        "Eq. 21",
    ),
    (
        "kd_pitch",
        "N m s/rad",
        Range::closed(0.0, 10000.0),
        "Eq. 21",
    ),
    ("k_g", "1", Range::closed(0.0, 2.0), "Eq. 22"),
    (
        "kp_roll",
        "N m/rad",
        Range::closed(0.0, 100000.0),
        "beyond the paper: roll",
    ),
    (
        "kd_roll",
        "N m s/rad",
        Range::closed(0.0, 10000.0),
        "beyond the paper: roll",
    ),
];

impl Gains {
    /// The numeric gain called `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "lambda" => self.lambda,
            "boundary_layer" => self.boundary_layer,
            "adapt_rate" => self.adapt_rate,
            "c_max" => self.c_max,
            "c0" => self.c0,
            "kp_z" => self.kp_z,
            "kd_z" => self.kd_z,
            "kp_pitch" => self.kp_pitch,
            "kd_pitch" => self.kd_pitch,
            "k_g" => self.k_g,
            "kp_roll" => self.kp_roll,
            "kd_roll" => self.kd_roll,
            _ => return None,
        })
    }

    /// A mutable reference to the numeric gain called `name`.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "lambda" => &mut self.lambda,
            "boundary_layer" => &mut self.boundary_layer,
            "adapt_rate" => &mut self.adapt_rate,
            "c_max" => &mut self.c_max,
            "c0" => &mut self.c0,
            "kp_z" => &mut self.kp_z,
            "kd_z" => &mut self.kd_z,
            "kp_pitch" => &mut self.kp_pitch,
            "kd_pitch" => &mut self.kd_pitch,
            "k_g" => &mut self.k_g,
            "kp_roll" => &mut self.kp_roll,
            "kd_roll" => &mut self.kd_roll,
            _ => return None,
        })
    }

    /// Checks every gain against its range (`prefix` names the table, e.g. "gains").
    pub fn validate(&self, prefix: &str) -> Result<(), RangeError> {
        for (name, _, range, _) in GAIN_FIELDS {
            range.check(
                &format!("{prefix}.{name}"),
                self.get(name).unwrap_or(f64::NAN),
            )?;
        }
        Range::closed(0.0, self.c_max).check(&format!("{prefix}.c0 (<= c_max)"), self.c0)
    }
}

/// The slippage predictor (Eq. 23-26) and the online trajectory generator (Eq. 27-30).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipParams {
    /// Whether the predictor's flag replans the reference.
    pub enabled: bool,
    /// The friction coefficient the predictor assumes, mu of Eq. 25-26.
    pub mu: f64,
    /// eps of Eq. 26: the margin, in [0, mu).
    pub eps: f64,
    /// T_para of Eq. 28-29 (s): duration of the deceleration phase.
    pub t_para_s: f64,
    /// Beyond the paper: time to blend the reference's acceleration into x_bmax'' (s);
    /// 0 switches at once as the paper does (see `trajectory`).
    pub blend_s: f64,
}

/// Default eps as a fraction of mu.
///
/// Departure from the paper: Section IV-B says eps is 80 % of mu, which read literally leaves
/// mu - eps = 0.03 on ice and the robot never reaches 3 m/s. Transients make the demanded F/N
/// overshoot a/g, so a margin of 20 % of mu is used (NOTES.md); eps stays one slider away.
pub const DEFAULT_EPS_FRACTION_OF_MU: f64 = 0.2;

/// Default T_para (s): the paper's Fig. 17 timeline (1.719 s to 3.522 s) gives about 1.8 s.
pub const DEFAULT_T_PARA_S: f64 = 1.8;

impl SlipParams {
    pub fn with_mu(mu: f64) -> Self {
        SlipParams {
            enabled: true,
            mu,
            eps: DEFAULT_EPS_FRACTION_OF_MU * mu,
            t_para_s: DEFAULT_T_PARA_S,
            blend_s: super::trajectory::DEFAULT_BLEND_S,
        }
    }

    pub fn validate(&self, prefix: &str) -> Result<(), RangeError> {
        Range::open_min(0.0, 10.0).check(&format!("{prefix}.mu"), self.mu)?;
        if !(self.eps.is_finite() && self.eps >= 0.0 && self.eps < self.mu) {
            return Err(RangeError {
                field: format!("{prefix}.eps"),
                value: format!("{}", self.eps),
                range: format!("[0, mu) = [0, {})", self.mu),
            });
        }
        Range::open_min(0.0, 60.0).check(&format!("{prefix}.t_para"), self.t_para_s)?;
        Range::closed(0.0, 5.0).check(&format!("{prefix}.blend_s"), self.blend_s)
    }
}
