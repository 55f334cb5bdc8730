//! The signal catalogue: every traced signal defined once.
//!
//! One line per signal: its id ([`Sig`]), its `trace.csv` column, its Rerun entity path, its
//! unit, a label, and how it is read from a tick's record. `trace.csv` (`headless`), the Rerun
//! stream (`telemetry`), the window's plots (`ui`, through [`Sample`]) and the metrics
//! (`headless::MetricsBuilder`) all read this table; nothing looks a signal up by name at run
//! time. Errors are the engine's true state minus the reference; "est" is the controller's
//! estimate from its sensors; l and r the left and right leg.

use crate::control::heading::yaw_of;
use crate::model::leg::ContactForce;
use crate::model::wrap_angle;
use crate::sensors::{joint_index, HIP, KNEE, LEFT, RIGHT, WHEEL};
use crate::session::TickRecord;

/// One traced signal.
pub struct Signal {
    pub sig: Sig,
    /// The `trace.csv` column (units in the name).
    pub csv: &'static str,
    /// The Rerun entity path.
    pub path: &'static str,
    pub unit: &'static str,
    /// For people: plots' legends, docs/reference.md.
    pub label: &'static str,
    pub read: fn(&TickRecord) -> f64,
}

fn b(v: bool) -> f64 {
    if v {
        1.0
    } else {
        0.0
    }
}

/// |F|/N of a contact force, NaN while the wheel bears no load.
fn ratio(f: ContactForce) -> f64 {
    f.friction_ratio().unwrap_or(f64::NAN)
}

fn tau(r: &TickRecord, leg: usize, joint: usize) -> f64 {
    r.control.torques_nm[joint_index(leg, joint)]
}

fn rate(r: &TickRecord, leg: usize, joint: usize) -> f64 {
    r.joint_rates_radps[joint_index(leg, joint)]
}

fn power(r: &TickRecord, leg: usize, joint: usize) -> f64 {
    tau(r, leg, joint) * rate(r, leg, joint)
}

/// The torso's forward direction, horizontal, along its heading: the speeds and accelerations
/// are along it (world x until the robot turns).
fn forward(r: &TickRecord) -> glam::DVec3 {
    let yaw = yaw_of(r.truth.world_from_torso);
    glam::DVec3::new(yaw.cos(), yaw.sin(), 0.0)
}

/// The engine's yaw, unwrapped next to the heading reference (which is unwrapped): the
/// reference plus the wrapped difference.
fn yaw_true(r: &TickRecord) -> f64 {
    let yaw_ref = r.control.heading.yaw_ref_rad;
    yaw_ref + wrap_angle(yaw_of(r.truth.world_from_torso) - yaw_ref)
}

macro_rules! catalogue {
    ($( $name:ident : $csv:literal, $path:literal, $unit:literal, $label:literal, $read:expr; )*) => {
        /// A signal's id: its index in [`SIGNALS`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Sig { $( $name ),* }

        /// Every signal, in `trace.csv` column order (after `t_s`).
        pub static SIGNALS: &[Signal] = &[
            $( Signal { sig: Sig::$name, csv: $csv, path: $path, unit: $unit, label: $label, read: $read } ),*
        ];

        /// The number of signals.
        pub const SIG_COUNT: usize = [$( stringify!($name) ),*].len();
    };
}

catalogue! {
    VRef: "v_ref_mps", "tracking/speed/reference", "m/s", "speed reference", |r| r.control.reference.speed_mps;
    VEst: "v_est_mps", "tracking/speed/estimate", "m/s", "speed estimate", |r| r.control.estimate.torso.speed_mps;
    VTrue: "v_true_mps", "tracking/speed/actual", "m/s", "speed", |r| r.truth.torso_vel_mps.dot(forward(r));
    ARef: "a_ref_mps2", "tracking/accel/reference", "m/s^2", "acceleration reference", |r| r.control.reference.accel_mps2;
    AEst: "a_est_mps2", "tracking/accel/estimate", "m/s^2", "acceleration estimate", |r| r.control.estimate.torso.accel_mps2;
    ATrue: "a_true_mps2", "tracking/accel/actual", "m/s^2", "acceleration", |r| r.truth.torso_accel_mps2.dot(forward(r));
    AMax: "a_max_mps2", "tracking/accel/a_max", "m/s^2", "x_bmax''", |r| r.control.a_max_mps2;
    ABound: "a_bound_mps2", "tracking/accel/bound", "m/s^2", "cap on x_bmax'' (cone and reach)", |r| r.control.a_bound_mps2;
    ZRef: "z_ref_m", "tracking/height/reference", "m", "height reference", |r| r.control.reference.height_m;
    ZEst: "z_est_m", "tracking/height/estimate", "m", "height estimate", |r| r.control.estimate.torso.height_m;
    ZTrue: "z_true_m", "tracking/height/actual", "m", "height", |r| r.truth.torso_com_m.z;
    PitchRef: "pitch_ref_rad", "tracking/pitch/reference", "rad", "pitch reference", |_| 0.0;
    PitchEst: "pitch_est_rad", "tracking/pitch/estimate", "rad", "pitch estimate", |r| r.control.estimate.torso.pitch_rad;
    PitchTrue: "pitch_true_rad", "tracking/pitch/actual", "rad", "pitch", |r| r.truth.pitch_rad;
    ESpeed: "e_v_mps", "tracking/error/speed", "m/s", "speed error", |r| r.truth.torso_vel_mps.dot(forward(r)) - r.control.reference.speed_mps;
    EHeight: "e_z_m", "tracking/error/height", "m", "height error", |r| r.truth.torso_com_m.z - r.control.reference.height_m;
    EPitch: "e_pitch_rad", "tracking/error/pitch", "rad", "pitch error", |r| r.truth.pitch_rad;
    S: "s_mps2", "smc/s", "m/s^2", "sliding variable s", |r| r.control.torso.s;
    CHat: "c_hat_n", "smc/c_hat", "N", "c-hat", |r| r.control.torso.c_hat;
    DeltaUpper: "delta_upper_mps2", "smc/boundary_layer/upper", "m/s^2", "+Delta", |r| r.control.boundary_layer_mps2;
    DeltaLower: "delta_lower_mps2", "smc/boundary_layer/lower", "m/s^2", "-Delta", |r| -r.control.boundary_layer_mps2;
    WdFx: "wd_fx_n", "wrench/total/fx", "N", "W_d f_x", |r| r.control.torso.w_d.fx_n;
    WdFz: "wd_fz_n", "wrench/total/fz", "N", "W_d f_z", |r| r.control.torso.w_d.fz_n;
    WdNy: "wd_ny_nm", "wrench/total/ny", "N m", "W_d n_y", |r| r.control.torso.w_d.ny_nm;
    WauxFx: "waux_fx_n", "wrench/feedback/fx", "N", "W_aux f_x", |r| r.control.torso.w_aux.fx_n;
    WauxFz: "waux_fz_n", "wrench/feedback/fz", "N", "W_aux f_z", |r| r.control.torso.w_aux.fz_n;
    WauxNy: "waux_ny_nm", "wrench/feedback/ny", "N m", "W_aux n_y", |r| r.control.torso.w_aux.ny_nm;
    WcFx: "wc_fx_n", "wrench/feedforward/fx", "N", "W_c f_x", |r| r.control.torso.w_c.fx_n;
    WcFz: "wc_fz_n", "wrench/feedforward/fz", "N", "W_c f_z", |r| r.control.torso.w_c.fz_n;
    WcNy: "wc_ny_nm", "wrench/feedforward/ny", "N m", "W_c n_y", |r| r.control.torso.w_c.ny_nm;
    TauHipL: "tau_hip_l_nm", "joints/hip_l/torque", "N m", "hip torque left", |r| tau(r, LEFT, HIP);
    TauKneeL: "tau_knee_l_nm", "joints/knee_l/torque", "N m", "knee torque left", |r| tau(r, LEFT, KNEE);
    TauWheelL: "tau_wheel_l_nm", "joints/wheel_l/torque", "N m", "wheel torque left", |r| tau(r, LEFT, WHEEL);
    TauHipR: "tau_hip_r_nm", "joints/hip_r/torque", "N m", "hip torque right", |r| tau(r, RIGHT, HIP);
    TauKneeR: "tau_knee_r_nm", "joints/knee_r/torque", "N m", "knee torque right", |r| tau(r, RIGHT, KNEE);
    TauWheelR: "tau_wheel_r_nm", "joints/wheel_r/torque", "N m", "wheel torque right", |r| tau(r, RIGHT, WHEEL);
    RateHipL: "w_hip_l_radps", "joints/hip_l/speed", "rad/s", "hip rate left", |r| rate(r, LEFT, HIP);
    RateKneeL: "w_knee_l_radps", "joints/knee_l/speed", "rad/s", "knee rate left", |r| rate(r, LEFT, KNEE);
    RateWheelL: "w_wheel_l_radps", "joints/wheel_l/speed", "rad/s", "wheel rate left", |r| rate(r, LEFT, WHEEL);
    RateHipR: "w_hip_r_radps", "joints/hip_r/speed", "rad/s", "hip rate right", |r| rate(r, RIGHT, HIP);
    RateKneeR: "w_knee_r_radps", "joints/knee_r/speed", "rad/s", "knee rate right", |r| rate(r, RIGHT, KNEE);
    RateWheelR: "w_wheel_r_radps", "joints/wheel_r/speed", "rad/s", "wheel rate right", |r| rate(r, RIGHT, WHEEL);
    PowHipL: "p_hip_l_w", "joints/hip_l/power", "W", "hip power left", |r| power(r, LEFT, HIP);
    PowKneeL: "p_knee_l_w", "joints/knee_l/power", "W", "knee power left", |r| power(r, LEFT, KNEE);
    PowWheelL: "p_wheel_l_w", "joints/wheel_l/power", "W", "wheel power left", |r| power(r, LEFT, WHEEL);
    PowHipR: "p_hip_r_w", "joints/hip_r/power", "W", "hip power right", |r| power(r, RIGHT, HIP);
    PowKneeR: "p_knee_r_w", "joints/knee_r/power", "W", "knee power right", |r| power(r, RIGHT, KNEE);
    PowWheelR: "p_wheel_r_w", "joints/wheel_r/power", "W", "wheel power right", |r| power(r, RIGHT, WHEEL);
    FEstL: "f_est_l_n", "contact/left/F_est", "N", "F estimate left (Eq. 11)", |r| r.control.contact_est[LEFT].friction_n;
    NEstL: "n_est_l_n", "contact/left/N_est", "N", "N estimate left (Eq. 11)", |r| r.control.contact_est[LEFT].normal_n;
    FEstR: "f_est_r_n", "contact/right/F_est", "N", "F estimate right (Eq. 11)", |r| r.control.contact_est[RIGHT].friction_n;
    NEstR: "n_est_r_n", "contact/right/N_est", "N", "N estimate right (Eq. 11)", |r| r.control.contact_est[RIGHT].normal_n;
    FTrueL: "f_true_l_n", "contact/left/F_true", "N", "F left (engine)", |r| r.truth.contacts[LEFT].friction_n;
    NTrueL: "n_true_l_n", "contact/left/N_true", "N", "N left (engine)", |r| r.truth.contacts[LEFT].normal_n;
    FTrueR: "f_true_r_n", "contact/right/F_true", "N", "F right (engine)", |r| r.truth.contacts[RIGHT].friction_n;
    NTrueR: "n_true_r_n", "contact/right/N_true", "N", "N right (engine)", |r| r.truth.contacts[RIGHT].normal_n;
    RatioEstL: "ratio_est_l", "contact/left/ratio_est", "1", "|F|/N left (demanded)", |r| ratio(r.control.contact_est[LEFT]);
    RatioEstR: "ratio_est_r", "contact/right/ratio_est", "1", "|F|/N right (demanded)", |r| ratio(r.control.contact_est[RIGHT]);
    RatioTrueL: "ratio_true_l", "contact/left/ratio_true", "1", "|F|/N left (engine)", |r| ratio(r.truth.contacts[LEFT].force());
    RatioTrueR: "ratio_true_r", "contact/right/ratio_true", "1", "|F|/N right (engine)", |r| ratio(r.truth.contacts[RIGHT].force());
    MuAssumed: "mu_assumed", "contact/limits/mu", "1", "mu (assumed)", |r| r.control.mu_assumed;
    MuMinusEps: "mu_minus_eps", "contact/limits/mu_minus_eps", "1", "mu - eps", |r| r.control.mu_assumed - r.control.eps;
    SlipFlag: "slip_flag", "slip/flag", "", "predictor's flag", |r| b(r.control.slip_flag);
    Phase: "phase", "slip/phase", "", "generator phase (0 nominal, 1 max-accel, 2 decel, 3 done)", |r| r.control.phase.code() as f64;
    ReplanEvent: "replan_event", "slip/replan_event", "", "replanning event", |r| b(r.control.replanned);
    DecelEvent: "decel_event", "slip/decel_event", "", "deceleration starts", |r| b(r.control.decel_started);
    HeightReplanned: "height_replanned", "slip/height_replanned", "", "height replanned (Eq. 30)", |r| b(r.control.height_replanned);
    LeanDamping: "lean_damping_n", "slip/lean_damping", "N", "traction control: lean damping on f_x", |r| r.control.lean_damping_n;
    SlipSpeedL: "slip_speed_l_mps", "slip/speed_left", "m/s", "slip speed left", |r| r.truth.slip_speed_mps[LEFT];
    SlipSpeedR: "slip_speed_r_mps", "slip/speed_right", "m/s", "slip speed right", |r| r.truth.slip_speed_mps[RIGHT];
    YawRef: "yaw_ref_rad", "tracking/yaw/reference", "rad", "heading reference", |r| r.control.heading.yaw_ref_rad;
    Yaw: "yaw_true_rad", "tracking/yaw/actual", "rad", "heading (yaw)", yaw_true;
    YawRateRef: "yaw_rate_ref_radps", "tracking/yaw_rate/reference", "rad/s", "yaw-rate reference", |r| r.control.heading.yaw_rate_ref_radps;
    YawRate: "yaw_rate_est_radps", "tracking/yaw_rate/estimate", "rad/s", "yaw rate (IMU)", |r| r.control.heading.yaw_rate_radps;
    EHeading: "e_heading_rad", "tracking/error/heading", "rad", "heading error", |r| yaw_true(r) - r.control.heading.yaw_ref_rad;
    ComX: "com_x_m", "world/com_x", "m", "whole robot's CoM x", |r| r.truth.com_m.x;
    SupportX: "support_x_m", "world/support_x", "m", "support point x (mean of the axles)", |r| 0.5 * (r.truth.axle_m(LEFT).x + r.truth.axle_m(RIGHT).x);
}

impl Sig {
    pub fn signal(self) -> &'static Signal {
        &SIGNALS[self as usize]
    }
    /// The signal's value in `r`.
    pub fn read(self, r: &TickRecord) -> f64 {
        (self.signal().read)(r)
    }
}

/// Every signal of one tick, for the window's plots (decimated and sent by the live
/// simulation's thread).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    pub values: [f64; SIG_COUNT],
}

impl Sample {
    pub fn of(r: &TickRecord) -> Self {
        Sample {
            t_s: r.t_s,
            values: std::array::from_fn(|i| (SIGNALS[i].read)(r)),
        }
    }
    pub fn get(&self, sig: Sig) -> f64 {
        self.values[sig as usize]
    }
}

/// docs/reference.md's table of the signals (generated; a test checks the file holds it).
pub fn markdown_table() -> String {
    let mut md =
        String::from("| `trace.csv` column | Rerun entity | unit | what |\n|---|---|---|---|\n");
    md.push_str("| `t_s` | timeline `sim_time` | s | the time the controller ran |\n");
    for s in SIGNALS {
        md.push_str(&format!(
            "| `{}` | `{}` | {} | {} |\n",
            s.csv, s.path, s.unit, s.label
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_index_the_table_and_names_are_unique() {
        assert_eq!(SIGNALS.len(), SIG_COUNT);
        for (i, s) in SIGNALS.iter().enumerate() {
            assert_eq!(s.sig as usize, i, "{}", s.csv);
        }
        for names in [
            SIGNALS.iter().map(|s| s.csv).collect::<Vec<_>>(),
            SIGNALS.iter().map(|s| s.path).collect::<Vec<_>>(),
        ] {
            let mut sorted = names.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), names.len(), "unique");
        }
        // no entity is both a leaf and a parent (Rerun would nest one series in another)
        for a in SIGNALS {
            for b in SIGNALS {
                assert!(
                    !b.path.starts_with(&format!("{}/", a.path)),
                    "{} {}",
                    a.path,
                    b.path
                );
            }
        }
    }
}

/// A trace's fingerprint: its ticks and a hash (FNV-1a) of every `trace.csv` cell's bits, the
/// time and each signal of the catalogue, so that two runs can be compared column for column
/// without keeping either trace (the soak's replays).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Digest {
    pub ticks: u64,
    pub hash: u64,
}

impl Default for Digest {
    fn default() -> Self {
        Digest {
            ticks: 0,
            hash: 0xcbf2_9ce4_8422_2325,
        }
    }
}

impl Digest {
    /// Adds one tick's row.
    pub fn add(&mut self, r: &TickRecord) {
        self.ticks += 1;
        let mut h = self.hash;
        for v in std::iter::once(r.t_s).chain(SIGNALS.iter().map(|s| (s.read)(r))) {
            for byte in v.to_bits().to_le_bytes() {
                h = (h ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        }
        self.hash = h;
    }
}
