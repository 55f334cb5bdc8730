//! Torso controller, Eq. 12-21: W_d = W_aux + W_c.
//!
//! Reads: the torso's estimated forward speed and acceleration, height and its rate, pitch
//! and its rate; the reference speed, acceleration and height; the gains; c-hat (memory).
//! Emits: the desired wrench W_d = (f_x, f_z, n_y) that both legs together apply to the torso,
//! in the inertial x-z plane (N, N, N m; n_y about +y, positive nose-down), and the sliding
//! variable and adaptive gain for the trace.
//!
//! Departure from the paper: Eq. 17, 20 and 21 are printed as f_x = s + sat(s) c,
//! f_z = k_pz (z - z_d) + ..., n_y = k_py beta + ...: with W the wrench the legs apply to the
//! torso and positive gains, that is positive feedback (the prototype fell in 0.1 s). They are
//! written here with a minus sign so that positive gains stabilise.

use super::params::Gains;
use crate::model::TorsoParams;

/// The torso's state as the estimator sees it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TorsoState {
    pub speed_mps: f64,
    pub accel_mps2: f64,
    pub height_m: f64,
    pub height_rate_mps: f64,
    pub pitch_rad: f64,
    pub pitch_rate_radps: f64,
    /// Roll about +x (rad, positive: left side up) and its rate, from the IMU.
    pub roll_rad: f64,
    pub roll_rate_radps: f64,
}

/// What the torso should do.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TorsoReference {
    pub speed_mps: f64,
    pub accel_mps2: f64,
    pub height_m: f64,
}

/// A planar wrench in the inertial x-z plane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Wrench {
    pub fx_n: f64,
    pub fz_n: f64,
    pub ny_nm: f64,
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    fn add(self, o: Wrench) -> Wrench {
        Wrench {
            fx_n: self.fx_n + o.fx_n,
            fz_n: self.fz_n + o.fz_n,
            ny_nm: self.ny_nm + o.ny_nm,
        }
    }
}

/// Everything the torso controller computed in one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TorsoOutput {
    /// W_d (Eq. 12).
    pub w_d: Wrench,
    /// W_aux: feedback (Eq. 17, 20, 21).
    pub w_aux: Wrench,
    /// W_c: feedforward (Eq. 13, plus the optional terms beyond the paper).
    pub w_c: Wrench,
    /// e (Eq. 14, m/s) and e' (Eq. 15, m/s^2).
    pub e_mps: f64,
    pub e_dot_mps2: f64,
    /// s (Eq. 16, m/s^2).
    pub s: f64,
    /// c-hat used this tick (N).
    pub c_hat: f64,
}

/// Eq. 16: s = e' + lambda e.
pub fn sliding_variable(e_mps: f64, e_dot_mps2: f64, lambda: f64) -> f64 {
    e_dot_mps2 + lambda * e_mps
}

/// Eq. 18: sat(s) = sign(s) outside the boundary layer Delta, s / Delta inside.
pub fn sat(s: f64, boundary_layer: f64) -> f64 {
    if s.abs() > boundary_layer {
        s.signum()
    } else {
        s / boundary_layer
    }
}

/// Eq. 19, the adaptive gain, one explicit Euler step of length `dt_s`:
/// c-hat' = p max(|s| - delta, 0) - sigma c-hat, projected onto [0, M].
///
/// Departure from the paper: the printed law is garbled (docs/paper-notes.md, Eq. 19). Its
/// readable part, c-hat' = p |s| while c-hat < M, is the standard projection onto [0, M]
/// (Ioannou & Sun, *Robust Adaptive Control*, 1996, Sec. 4.11.3 and 8.5.2). Two standard
/// robust modifications are added, each 0 for the paper's law:
/// - a dead zone delta (`gains.adapt_dead_zone`): c-hat adapts only on the part of |s| above
///   delta, as in Slotine & Coetsee's adaptation on the distance to the boundary layer
///   (*Int. J. Control* 43(6), 1986; Slotine & Li, *Applied Nonlinear Control*, 1991, Ch. 8)
///   and Ioannou & Sun's dead-zone modification (Sec. 8.5.4): with noisy sensors |s| is
///   never 0, and p |s| alone integrates the noise until c-hat sits at M whatever the
///   disturbance needs;
/// - leakage sigma (`gains.c_leak`, the sigma-modification of Ioannou & Kokotovic, 1983;
///   Ioannou & Sun Sec. 8.5.3): c-hat decays when |s| stays inside the dead zone, so it
///   follows a disturbance down as well as up.
pub fn adapt_c_hat(c_hat: f64, s: f64, gains: &Gains, dt_s: f64) -> f64 {
    let outside = (s.abs() - gains.adapt_dead_zone).max(0.0);
    let rate = gains.adapt_rate * outside - gains.c_leak * c_hat;
    (c_hat + rate * dt_s).clamp(0.0, gains.c_max)
}

/// The controller's memory: c-hat.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SmcMemory {
    pub c_hat: f64,
}

/// Eq. 12-21 for one tick. Updates `memory.c_hat` by Eq. 19 after using it.
pub fn torso_wrench(
    torso: &TorsoParams,
    gains: &Gains,
    state: &TorsoState,
    reference: &TorsoReference,
    memory: &mut SmcMemory,
    dt_s: f64,
) -> TorsoOutput {
    // Eq. 14-16
    let e = state.speed_mps - reference.speed_mps;
    let e_dot = state.accel_mps2 - reference.accel_mps2;
    let s = sliding_variable(e, e_dot, gains.lambda);
    let c_hat = memory.c_hat;
    // Eq. 17 (sign: see the module docs)
    let fx = -(s + sat(s, gains.boundary_layer) * c_hat);
    // Eq. 20: z_bd' = 0
    let fz =
        -(gains.kp_z * (state.height_m - reference.height_m) + gains.kd_z * state.height_rate_mps);
    // Eq. 21: the pitch reference and its rate are 0
    let ny = -(gains.kp_pitch * state.pitch_rad + gains.kd_pitch * state.pitch_rate_radps);
    let w_aux = Wrench {
        fx_n: fx,
        fz_n: fz,
        ny_nm: ny,
    };
    // Eq. 13. z_1 is the hips' signed height in the torso frame (negative: below the CoM), which
    // gives the gravity-moment term its right sign.
    let z1 = 0.5 * (torso.hips_in_torso_m[0].z + torso.hips_in_torso_m[1].z);
    let m_b = torso.mass_kg;
    let g = torso.g_mps2;
    let mut w_c = Wrench {
        fx_n: 0.0,
        fz_n: g * m_b,
        ny_nm: torso.inertia_kgm2.y_axis.y * state.pitch_rate_radps.powi(2)
            + g * m_b * z1 * state.pitch_rad.sin(),
    };
    if gains.accel_feedforward {
        w_c.fx_n += m_b * reference.accel_mps2;
    }
    if gains.moment_feedforward {
        // The hip force's moment about the CoM is z_1 cos(beta) f_x: cancel it.
        w_c.ny_nm -= z1 * state.pitch_rad.cos() * (fx + w_c.fx_n);
    }
    memory.c_hat = adapt_c_hat(c_hat, s, gains, dt_s);
    TorsoOutput {
        w_d: w_aux + w_c,
        w_aux,
        w_c,
        e_mps: e,
        e_dot_mps2: e_dot,
        s,
        c_hat,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn torso() -> TorsoParams {
        TorsoParams {
            mass_kg: 40.0,
            inertia_kgm2: glam::DMat3::from_diagonal(DVec3::new(0.27, 0.43, 0.43)),
            hips_in_torso_m: [DVec3::new(0.0, 0.15, -0.1), DVec3::new(0.0, -0.15, -0.1)],
            g_mps2: 9.81,
        }
    }

    #[test]
    fn sat_is_linear_inside_and_sign_outside_the_boundary_layer() {
        assert_eq!(sat(3.0, 12.0), 0.25);
        assert_eq!(sat(-6.0, 12.0), -0.5);
        assert_eq!(sat(12.0, 12.0), 1.0);
        assert_eq!(sat(50.0, 12.0), 1.0);
        assert_eq!(sat(-13.0, 12.0), -1.0);
        assert_eq!(sat(0.0, 12.0), 0.0);
    }

    fn law(p: f64, dead_zone: f64, leak: f64, c_max: f64) -> Gains {
        Gains {
            adapt_rate: p,
            adapt_dead_zone: dead_zone,
            c_leak: leak,
            c_max,
            ..Gains::default()
        }
    }

    #[test]
    fn c_hat_grows_with_abs_s_and_is_projected_onto_0_m() {
        let g = law(50.0, 0.0, 0.0, 120.0);
        // grows by p |s| dt whatever the sign of s
        assert!((adapt_c_hat(10.0, -2.0, &g, 0.001) - 10.1).abs() < 1e-12);
        assert!((adapt_c_hat(10.0, 2.0, &g, 0.001) - 10.1).abs() < 1e-12);
        // held at M
        assert_eq!(adapt_c_hat(119.99, 5.0, &g, 0.001), 120.0);
        assert_eq!(adapt_c_hat(120.0, 5.0, &g, 0.001), 120.0);
        // an M lowered below c-hat pulls it down; never negative
        assert_eq!(adapt_c_hat(150.0, 0.0, &g, 0.001), 120.0);
        assert_eq!(adapt_c_hat(0.0, 0.0, &g, 0.001), 0.0);
    }

    #[test]
    fn c_hat_adapts_only_outside_the_dead_zone_and_leaks_back() {
        let g = law(1000.0, 1.5, 0.0, 120.0);
        // |s| inside the dead zone: no change, whatever its sign
        assert_eq!(adapt_c_hat(10.0, 1.4, &g, 0.001), 10.0);
        assert_eq!(adapt_c_hat(10.0, -1.5, &g, 0.001), 10.0);
        // outside: only the part above delta counts, 1000 * (2.5 - 1.5) * 0.001 = 1
        assert!((adapt_c_hat(10.0, -2.5, &g, 0.001) - 11.0).abs() < 1e-12);
        // leakage: c-hat' = -sigma c-hat inside the dead zone, never below 0
        let leaky = law(1000.0, 1.5, 2.0, 120.0);
        assert!(
            (adapt_c_hat(10.0, 0.5, &leaky, 0.001) - (10.0 - 2.0 * 10.0 * 0.001)).abs() < 1e-12
        );
        let mut c = 10.0;
        for _ in 0..100_000 {
            c = adapt_c_hat(c, 0.0, &leaky, 0.001);
        }
        assert!((0.0..1e-6).contains(&c));
        // zero-mean noise inside the dead zone leaves c-hat where it was; the paper's law
        // (no dead zone) integrates it
        let paper = law(1000.0, 0.0, 0.0, 120.0);
        let (mut robust, mut plain) = (0.0, 0.0);
        for k in 0..5000 {
            let noise = if k % 2 == 0 { 0.8 } else { -0.8 };
            robust = adapt_c_hat(robust, noise, &g, 0.001);
            plain = adapt_c_hat(plain, noise, &paper, 0.001);
        }
        assert_eq!(robust, 0.0);
        assert_eq!(plain, 120.0);
    }

    #[test]
    fn the_feedback_opposes_each_error() {
        let gains = Gains::default();
        let reference = TorsoReference {
            speed_mps: 1.0,
            accel_mps2: 0.0,
            height_m: 1.14,
        };
        let mut mem = SmcMemory { c_hat: 60.0 };
        let gains = Gains {
            adapt_rate: 50.0,
            adapt_dead_zone: 0.0,
            ..gains
        };
        // too fast, too high, pitched nose-down
        let state = TorsoState {
            speed_mps: 1.1,
            accel_mps2: 0.0,
            height_m: 1.15,
            height_rate_mps: 0.0,
            pitch_rad: 0.02,
            pitch_rate_radps: 0.0,
            ..Default::default()
        };
        let out = torso_wrench(&torso(), &gains, &state, &reference, &mut mem, 0.001);
        // s = 0 + 75 * 0.1 = 7.5, inside Delta = 12: f_x = -(7.5 + 7.5/12 * 60)
        assert!((out.s - 7.5).abs() < 1e-12);
        assert!((out.w_aux.fx_n + 7.5 + 7.5 / 12.0 * 60.0).abs() < 1e-9);
        assert!((out.w_aux.fz_n + 4000.0 * 0.01).abs() < 1e-9);
        assert!((out.w_aux.ny_nm + 550.0 * 0.02).abs() < 1e-12);
        // Eq. 13: the weight, and the gravity moment at z_1 = -0.1
        assert!((out.w_c.fz_n - 9.81 * 40.0).abs() < 1e-12);
        let expect_ny = 0.43 * 0.0 + 9.81 * 40.0 * -0.1 * 0.02f64.sin();
        assert!((out.w_c.ny_nm - expect_ny).abs() < 1e-12);
        assert_eq!(out.c_hat, 60.0);
        assert!((mem.c_hat - (60.0 + 50.0 * 7.5 * 0.001)).abs() < 1e-12);
    }

    #[test]
    fn accel_feedforward_adds_m_b_times_the_reference_acceleration() {
        let gains = Gains {
            accel_feedforward: true,
            ..Gains::default()
        };
        let reference = TorsoReference {
            speed_mps: 0.0,
            accel_mps2: 2.5,
            height_m: 1.14,
        };
        let state = TorsoState {
            accel_mps2: 2.5,
            height_m: 1.14,
            ..Default::default()
        };
        let out = torso_wrench(
            &torso(),
            &gains,
            &state,
            &reference,
            &mut SmcMemory::default(),
            0.001,
        );
        assert_eq!(out.w_c.fx_n, 100.0);
        assert_eq!(out.w_aux.fx_n, 0.0);
    }
}
