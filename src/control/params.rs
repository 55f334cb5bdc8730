//! Tunable values as plain data: the gains of the torso controller and torque solver and the
//! slippage predictor's settings, which the UI edits and the controller reads between ticks.
//! Their ids, units, ranges, defaults and meanings are kept once, in [`crate::registry`];
//! `Range` and `RangeError` are the registry's vocabulary.

/// A value outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range: allowed {range}")]
pub struct RangeError {
    pub field: String,
    pub value: String,
    pub range: String,
}

/// An allowed range for one value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub min_exclusive: bool,
    /// Whether `max` itself is excluded.
    pub max_exclusive: bool,
}

impl Range {
    /// [min, max]
    pub const fn closed(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_exclusive: false,
            max_exclusive: false,
        }
    }
    /// (min, max]
    pub const fn open_min(min: f64, max: f64) -> Self {
        Range {
            min_exclusive: true,
            ..Range::closed(min, max)
        }
    }
    /// [min, max)
    pub const fn open_max(min: f64, max: f64) -> Self {
        Range {
            max_exclusive: true,
            ..Range::closed(min, max)
        }
    }
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.min_exclusive {
            v > self.min
        } else {
            v >= self.min
        };
        let below = if self.max_exclusive {
            v < self.max
        } else {
            v <= self.max
        };
        v.is_finite() && above && below
    }
    /// Interval notation: `(0, 1000]`.
    pub fn describe(&self) -> String {
        format!(
            "{}{}, {}{}",
            if self.min_exclusive { "(" } else { "[" },
            self.min,
            self.max,
            if self.max_exclusive { ")" } else { "]" },
        )
    }
    /// The nearest value inside the range (an excluded end is approached within 1e-6 of the
    /// range's width).
    pub fn clamp(&self, v: f64) -> f64 {
        let eps = 1e-6 * (self.max - self.min).abs().max(1e-9);
        let lo = if self.min_exclusive {
            self.min + eps
        } else {
            self.min
        };
        let hi = if self.max_exclusive {
            self.max - eps
        } else {
            self.max
        };
        if v.is_nan() {
            lo
        } else {
            v.clamp(lo, hi.max(lo))
        }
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
/// The paper gives none of these values; the defaults were tuned on this simulation starting
/// from the MuJoCo prototype's values (docs/paper-notes.md). Their documentation for users is
/// the registry's (`crate::registry`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// lambda of Eq. 16 (1/s): weight of the speed error in s = e' + lambda e.
    pub lambda: f64,
    /// Delta of Eq. 18 (m/s^2): boundary layer of sat(s).
    pub boundary_layer: f64,
    /// p of Eq. 19 (N s/m): adaptation rate of c-hat, per m/s^2 of |s| outside the dead zone.
    pub adapt_rate: f64,
    /// Beyond the paper: the dead zone of Eq. 19 (m/s^2): c-hat adapts only on the part of |s|
    /// above it, so that sensor noise on s does not pump c-hat up to M (`torso::adapt_c_hat`).
    /// 0 is the paper's law.
    pub adapt_dead_zone: f64,
    /// Beyond the paper: leakage of c-hat (1/s), sigma in c-hat' = ... - sigma c-hat: c-hat
    /// falls back when the disturbance that raised it is gone. 0 (the default) is the paper's
    /// law, under which c-hat never falls.
    pub c_leak: f64,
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
    /// Beyond the paper: clamp the commanded joint torques to the motors' torque-speed limits
    /// (the URDF's), as a controller that knows its motors does; off commands whatever Eq. 22
    /// gives, as to the paper's ideal torque sources.
    pub torque_limits: bool,
    /// Beyond the paper (which is planar): roll stiffness (N m/rad). The legs' vertical
    /// forces differ by (k_roll roll + d_roll roll') / track so the torso stays level
    /// side to side; without it the difference between the two legs' postures is a neutral
    /// mode that drifts until one leg folds (seen: a fall after 23 s of standing).
    pub kp_roll: f64,
    /// Roll damping (N m s/rad).
    pub kd_roll: f64,
    /// Beyond the paper (which sees the legs as one): the scissor mode damped (N s/m), one hip
    /// swinging ahead of its axle while the other swings back (the torso still, the wheels
    /// rolling opposite ways). Each leg's f_x gets -this times its hip's rate ahead of the axle
    /// less the two legs' mean (`traction::scissor_damping_n`); the mean, the lean mode, is
    /// traction control's. Nothing else acts on the mode: standing, it grows (6 Hz on the
    /// paper robot scaled to 0.3 of its lengths, doubling every 5 s; on the paper robot
    /// itself doubling in about 30 s). 0 (the default, which the published figures were
    /// measured with) is the paper's; `init` writes [`super::traction::SCISSOR_DAMPING_NS_PER_M`]
    /// scaled to the robot.
    pub scissor_damping_ns_per_m: f64,
    /// Beyond the paper (which is planar): heading stiffness (N m/rad), the differential
    /// wheel torque per radian of heading error (`control::heading`); without it nothing holds
    /// the yaw and the robot wanders off its line. 0 with `kd_yaw` 0 is the paper's.
    pub kp_yaw: f64,
    /// Heading damping (N m s/rad), per rad/s of yaw-rate error.
    pub kd_yaw: f64,
    /// Heading integral gain (N m per rad s): removes the steady error of a steady yaw
    /// disturbance, which at speed is a steady drift.
    pub ki_yaw: f64,
    /// Beyond the paper: while turning, the legs' vertical forces cancel the moment of the
    /// centripetal friction (`control::heading::turn_lift_n`). Off is the paper's.
    pub turn_feedforward: bool,
    /// Beyond the paper: add m_b x_ref'' to f_x (acceleration feedforward). Off reproduces the
    /// paper, whose speed error grows with acceleration.
    pub accel_feedforward: bool,
    /// Beyond the paper: cancel the pitch moment z_1 f_x of the forward hip force in n_y. Off
    /// reproduces the paper's pitch error during acceleration.
    pub moment_feedforward: bool,
}

impl Default for Gains {
    fn default() -> Self {
        Gains::DEFAULT
    }
}

impl Gains {
    /// The defaults (the registry's, `crate::registry`).
    pub const DEFAULT: Gains = Gains {
        lambda: 75.0,
        boundary_layer: 12.0,
        // Fast: at the prototype's p = 50, c-hat took 0.5 s to rise from 0 on a ramp, the lag
        // that built up meanwhile was caught up faster than the reference asked, and on ice
        // that extra friction spun a wheel (slip 4.1 m/s). At 5000, c-hat reaches what the
        // disturbance needs within tens of ms of |s| leaving the dead zone.
        adapt_rate: 5000.0,
        // Above the noise on s with the realistic sensors (rms 0.7-0.8 m/s^2, peaks 1.5 m/s^2
        // at constant speed on ice): with no dead zone that noise alone raises c-hat from 0
        // to 117 N in 5 s of standing.
        adapt_dead_zone: 1.5,
        c_leak: 0.0,
        c_max: 120.0,
        // c-hat starts at its bound, where the paper's figures were reproduced: the ramps
        // without acceleration feedforward need all of M (the speed error is
        // m_b x'' / ((1 + M/Delta) lambda)). `c0 = 0` shows the adaptation.
        c0: 120.0,
        kp_z: 4000.0,
        kd_z: 400.0,
        kp_pitch: 550.0,
        kd_pitch: 45.0,
        k_g: 1.0,
        torque_limits: true,
        kp_roll: 600.0,
        kd_roll: 40.0,
        scissor_damping_ns_per_m: 0.0,
        kp_yaw: 400.0,
        kd_yaw: 80.0,
        ki_yaw: 200.0,
        turn_feedforward: true,
        accel_feedforward: false,
        moment_feedforward: false,
    };
}

/// The slippage predictor (Eq. 23-26) and the online trajectory generator (Eq. 27-30): the
/// one struct for these settings, in the scenario's `[slip]` table, presets and the UI alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipParams {
    /// Whether the predictor's flag replans the reference.
    pub enabled: bool,
    /// The friction coefficient the predictor assumes, mu of Eq. 25-26.
    pub mu: f64,
    /// eps of Eq. 26: the margin, in [0, mu).
    pub eps: f64,
    /// Beyond the paper: the cut-off (Hz) of the low-pass on the contact forces the predictor
    /// reads (`slip::ContactFilter`); 0 reads them unfiltered, as the paper does.
    pub filter_hz: f64,
    /// T_para of Eq. 28-29 (s): duration of the deceleration phase.
    pub t_para_s: f64,
    /// Beyond the paper: time to blend the reference's acceleration into x_bmax'' (s);
    /// 0 switches at once as the paper does (see `trajectory`).
    pub blend_s: f64,
    /// Beyond the paper: traction control (`traction`): the lean mode damped through f_x.
    /// Off is the paper's.
    pub traction: bool,
    /// Beyond the paper: traction control's lean damping (N s/m): W_d's f_x per m/s of the
    /// hips' mean rate ahead of the axles (`traction`). Used while `traction` is on.
    pub lean_damping_ns_per_m: f64,
    /// Beyond the paper: the share of the cone's (and the reach's) acceleration that x_bmax''
    /// may take (`trajectory::X_BMAX_SHARE`); 1 is the whole cone.
    pub x_bmax_share: f64,
    /// Beyond the paper: replan a nominal segment before it asks more than that, rather than
    /// wait for the predictor (`trajectory`).
    pub proactive: bool,
}

/// Default eps as a fraction of mu.
///
/// Departure from the paper: Section IV-B says eps is 80 % of mu, which read literally leaves
/// mu - eps = 0.03 on ice and the robot never reaches 3 m/s. Transients make the demanded F/N
/// overshoot a/g, so a margin of 20 % of mu is used (docs/paper-notes.md); eps stays one
/// slider away.
pub const DEFAULT_EPS_FRACTION_OF_MU: f64 = 0.2;

/// Default T_para (s): the paper's Fig. 17 timeline (1.719 s to 3.522 s) gives about 1.8 s.
pub const DEFAULT_T_PARA_S: f64 = 1.8;

impl SlipParams {
    /// The defaults for a ground of friction `mu`: the predictor assumes it, eps is
    /// [`DEFAULT_EPS_FRACTION_OF_MU`] of it.
    pub fn with_mu(mu: f64) -> Self {
        SlipParams {
            enabled: true,
            mu,
            eps: DEFAULT_EPS_FRACTION_OF_MU * mu,
            filter_hz: super::slip::DEFAULT_FILTER_HZ,
            t_para_s: DEFAULT_T_PARA_S,
            blend_s: super::trajectory::DEFAULT_BLEND_S,
            traction: true,
            lean_damping_ns_per_m: super::traction::DEFAULT_LEAN_DAMPING_NS_PER_M,
            x_bmax_share: super::trajectory::X_BMAX_SHARE,
            proactive: true,
        }
    }
}
