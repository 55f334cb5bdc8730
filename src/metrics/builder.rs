//! The metrics' computation: a run's tick records, one by one, into [`Metrics`], reading the
//! signal catalogue.

use super::pushes::Pushes;
use super::{HighPass, Metrics};
use crate::control::trajectory::Phase;
use crate::events::push_times_s;
use crate::scenario::Scenario;
use crate::sensors::{joint_index, LEFT, RIGHT, WHEEL};
use crate::session::TickRecord;
use crate::signals::Sig;
use crate::sim::SimFault;
use glam::DVec2;

/// A slip faster than this counts toward [`Metrics::slip_longest_s`] (m/s): the estimator's
/// slip gate, below which a wheel's odometry is still believed.
pub const SLIP_STRETCH_MPS: f64 = 0.05;

/// The high-pass cut-off of [`Metrics::chatter_wheel_hf_power`] (Hz): above the speed, height
/// and pitch loops' bandwidths (a few Hz) and below the 500 Hz Nyquist rate of the 1 kHz
/// control tick, so what passes is the switching of sat(s), not the manoeuvre.
pub const CHATTER_CUTOFF_HZ: f64 = 20.0;

/// Accumulates the metrics tick by tick.
#[derive(Debug, Clone)]
pub struct MetricsBuilder {
    m: Metrics,
    peak_ref_speed: f64,
    n_err_sq: f64,
    n_err_count: u64,
    final_target: f64,
    knee_sum: f64,
    knee_count: u64,
    /// The reference path's point (world x, y, m) and the time it is at (s).
    path_m: Option<(DVec2, f64)>,
    chatter: Chatter,
    dt_s: f64,
    /// Ticks of the slip stretch going on.
    slip_ticks: u64,
    /// The predictor's mu - eps, and the earliest replanning not yet back inside it (s).
    cone_limit: f64,
    out_of_cone_since_s: Option<f64>,
    /// The scripted pushes' windows (disturbance rejection).
    pushes: Pushes,
}

/// The chattering sums, tick by tick.
#[derive(Debug, Clone, Default)]
struct Chatter {
    last_tau_nm: Option<[f64; 6]>,
    tv_nm: f64,
    wheel_hp: [HighPass; 2],
    hf_sq_sum: f64,
    s_outside: u64,
    torque_limited: u64,
}

impl MetricsBuilder {
    pub fn new(scenario: &Scenario) -> Self {
        let s = &scenario.settings;
        MetricsBuilder {
            m: Metrics {
                scenario: scenario.name.clone(),
                duration_s: s.duration_s,
                back_in_cone_max_s: Some(0.0),
                ..Default::default()
            },
            peak_ref_speed: 0.0,
            n_err_sq: 0.0,
            n_err_count: 0,
            final_target: scenario.final_target_mps(),
            knee_sum: 0.0,
            knee_count: 0,
            path_m: None,
            chatter: Chatter {
                wheel_hp: [HighPass::new(CHATTER_CUTOFF_HZ, s.sim.dt_s); 2],
                ..Default::default()
            },
            dt_s: s.sim.dt_s,
            slip_ticks: 0,
            cone_limit: s.controller.slip.mu - s.controller.slip.eps,
            out_of_cone_since_s: None,
            pushes: Pushes::new(&push_times_s(&s.events), s.duration_s, s.sim.dt_s),
        }
    }

    /// One tick's record.
    pub fn add(&mut self, r: &TickRecord) {
        self.tracking(r);
        self.contacts(r);
        self.events(r);
        self.torques(r);
        self.pushes.add(r);
        self.m.steps += 1;
    }

    /// The speed, height, pitch and heading errors and the lateral drift.
    fn tracking(&mut self, r: &TickRecord) {
        let drift = self.lateral_drift(r);
        let m = &mut self.m;
        let ev = Sig::ESpeed.read(r);
        let ez = Sig::EHeight.read(r);
        let ep = Sig::EPitch.read(r);
        m.speed_error_max_abs_mps = m.speed_error_max_abs_mps.max(ev.abs());
        self.peak_ref_speed = self.peak_ref_speed.max(Sig::VRef.read(r).abs());
        if (r.t_s - 1.5).abs() < 1e-9 {
            m.speed_error_at_1_5_s_mps = Some(ev);
        }
        if (r.t_s - 4.5).abs() < 1e-9 {
            m.speed_error_at_4_5_s_mps = Some(ev);
        }
        if m.steps == 0 {
            // start from the first sample (0 would hide an error that never changes sign)
            (m.height_error_min_m, m.height_error_max_m) = (ez, ez);
            (m.pitch_error_min_rad, m.pitch_error_max_rad) = (ep, ep);
        }
        m.height_error_min_m = m.height_error_min_m.min(ez);
        m.height_error_max_m = m.height_error_max_m.max(ez);
        m.pitch_error_min_rad = m.pitch_error_min_rad.min(ep);
        m.pitch_error_max_rad = m.pitch_error_max_rad.max(ep);
        m.heading_error_max_rad = m.heading_error_max_rad.max(Sig::EHeading.read(r).abs());
        m.lateral_drift_max_m = m.lateral_drift_max_m.max(drift.abs());
    }

    /// The friction ratios, the slip, the normal force estimate's error, back in the cone.
    fn contacts(&mut self, r: &TickRecord) {
        let m = &mut self.m;
        let c = &r.control;
        let slip_speed = [Sig::SlipSpeedL, Sig::SlipSpeedR];
        let mut slipping = false;
        for w in [LEFT, RIGHT] {
            let truth = r.truth.contacts[w].force();
            if let Some(ratio) = truth.friction_ratio() {
                m.friction_ratio_max = m.friction_ratio_max.max(ratio);
                let slip = slip_speed[w].read(r).abs();
                m.slip_speed_max_mps = m.slip_speed_max_mps.max(slip);
                slipping |= slip > SLIP_STRETCH_MPS;
                self.n_err_sq += (c.contact_raw[w].normal_n - truth.normal_n).powi(2);
                self.n_err_count += 1;
            }
            if let Some(ratio) = c.contact_est[w].friction_ratio() {
                m.friction_ratio_est_max = m.friction_ratio_est_max.max(ratio);
            }
        }
        self.slip_ticks = if slipping { self.slip_ticks + 1 } else { 0 };
        m.slip_longest_s = m.slip_longest_s.max(self.slip_ticks as f64 * self.dt_s);
        // back in the cone: both demanded ratios at most mu - eps (none, off the ground, is in)
        let in_cone = [Sig::RatioEstL, Sig::RatioEstR].iter().all(|s| {
            let ratio = s.read(r);
            ratio.is_nan() || ratio <= self.cone_limit
        });
        if let (Some(t0), true) = (self.out_of_cone_since_s, in_cone) {
            if let Some(back) = &mut m.back_in_cone_max_s {
                *back = back.max(r.t_s - t0);
            }
            self.out_of_cone_since_s = None;
        }
    }

    /// The generator's events and the target reached.
    fn events(&mut self, r: &TickRecord) {
        let m = &mut self.m;
        let c = &r.control;
        if c.replanned {
            m.replan_times_s.push(r.t_s);
            self.out_of_cone_since_s.get_or_insert(r.t_s);
        }
        if c.decel_started {
            m.decel_start_times_s.push(r.t_s);
        }
        if m.reference_done_s.is_none() && c.phase == Phase::Done {
            m.reference_done_s = Some(r.t_s);
        }
        let tol = (0.02 * self.final_target.abs()).max(0.02);
        if (Sig::VTrue.read(r) - self.final_target).abs() > tol || c.phase != Phase::Done {
            m.target_reached_s = None;
        } else if m.target_reached_s.is_none() {
            m.target_reached_s = Some(r.t_s);
        }
    }

    /// The standing knee torque, the chattering, the limits met, the peak powers.
    fn torques(&mut self, r: &TickRecord) {
        let c = &r.control;
        if r.t_s < 0.2 {
            self.knee_sum += 0.5 * (Sig::TauKneeL.read(r) + Sig::TauKneeR.read(r));
            self.knee_count += 1;
        }
        let tau = c.torques_nm;
        let ch = &mut self.chatter;
        if let Some(last) = ch.last_tau_nm {
            ch.tv_nm += tau
                .iter()
                .zip(last)
                .map(|(t, l)| (t - l).abs())
                .sum::<f64>();
        }
        ch.last_tau_nm = Some(tau);
        for (hp, w) in ch.wheel_hp.iter_mut().zip([LEFT, RIGHT]) {
            ch.hf_sq_sum += 0.5 * hp.filter(tau[joint_index(w, WHEEL)]).powi(2);
        }
        if Sig::S.read(r).abs() > c.boundary_layer_mps2 {
            ch.s_outside += 1;
        }
        ch.torque_limited += u64::from(c.torque_limited);
        let peak = |sigs: [Sig; 2]| sigs.iter().map(|s| s.read(r).abs()).fold(0.0, f64::max);
        let m = &mut self.m;
        m.peak_power_hip_w = m.peak_power_hip_w.max(peak([Sig::PowHipL, Sig::PowHipR]));
        m.peak_power_knee_w = m
            .peak_power_knee_w
            .max(peak([Sig::PowKneeL, Sig::PowKneeR]));
        m.peak_power_wheel_w = m
            .peak_power_wheel_w
            .max(peak([Sig::PowWheelL, Sig::PowWheelR]));
    }

    /// The torso's lateral offset from the reference path at `r` (m, + to the left of the
    /// reference heading), the path advanced from the last tick at this tick's speed and
    /// reference heading.
    fn lateral_drift(&mut self, r: &TickRecord) -> f64 {
        let torso = r.truth.torso_com_m.truncate();
        let (path, t_path) = *self.path_m.get_or_insert((torso, r.t_s));
        let dt = r.t_s - t_path;
        let along = |yaw: f64| DVec2::new(yaw.cos(), yaw.sin());
        let yaw_ref = Sig::YawRef.read(r);
        let forward_mps = r
            .truth
            .torso_vel_mps
            .truncate()
            .dot(along(Sig::Yaw.read(r)));
        let path = path + along(yaw_ref) * forward_mps * dt;
        self.path_m = Some((path, r.t_s));
        along(yaw_ref).perp_dot(torso - path)
    }

    /// Makes room for pushes not scripted ahead ([`MetricsBuilder::push_started`]): a live
    /// run's, whose baseline is then kept as the run goes.
    pub fn live(mut self) -> Self {
        self.pushes.keep_recent();
        self
    }

    /// A push not in the scenario's events started at `t0_s` (the window's button): it counts
    /// in the disturbance-rejection metrics as a scripted one would.
    pub fn push_started(&mut self, t0_s: f64) {
        self.pushes.start(t0_s);
    }

    /// The run ended in a fault.
    pub fn fault(&mut self, f: &SimFault) {
        let (SimFault::Fell { t_s, .. } | SimFault::Diverged { t_s, .. }) = f;
        self.m.fell = true;
        self.m.fall_time_s = Some(*t_s);
        self.m.fault = Some(f.to_string());
        if let SimFault::Diverged { at, .. } = f {
            self.m.diverged_in = Some(at.stage.name().to_string());
        }
        self.m.target_reached_s = None;
    }

    /// Ctrl-C stopped the run at `t_s`.
    pub fn interrupted(&mut self, t_s: f64) {
        self.m.interrupted = true;
        self.m.fault = Some(format!("interrupted at t = {t_s:.3} s"));
    }

    /// The metrics of the ticks added, the run having taken `wall_s`.
    pub fn finish(mut self, wall_s: f64) -> Metrics {
        let m = &mut self.m;
        m.speed_error_max_pct = if self.peak_ref_speed > 0.0 {
            100.0 * m.speed_error_max_abs_mps / self.peak_ref_speed
        } else {
            0.0
        };
        let mean = |sum: f64, n: u64| if n > 0 { sum / n as f64 } else { 0.0 };
        m.contact_force_est_error_rms_n = mean(self.n_err_sq, self.n_err_count).sqrt();
        m.knee_torque_mean_first_0_2_s_nm = mean(self.knee_sum, self.knee_count);
        if m.steps > 0 {
            let ch = &self.chatter;
            let sim_s = m.steps as f64 * self.dt_s;
            m.chatter_torque_tv_nm_per_s = ch.tv_nm / sim_s;
            m.chatter_wheel_hf_power = ch.hf_sq_sum / m.steps as f64;
            m.s_outside_boundary_frac = ch.s_outside as f64 / m.steps as f64;
            m.torque_limited_frac = ch.torque_limited as f64 / m.steps as f64;
        }
        if self.out_of_cone_since_s.is_some() {
            m.back_in_cone_max_s = None;
        }
        let p = self.pushes.finish();
        m.push_pitch_dev_max_rad = p.pitch_dev_max_rad;
        m.push_speed_dev_max_mps = p.speed_dev_max_mps;
        m.push_settle_max_s = p.settle_max_s;
        m.push_fell = match (self.pushes.first_s(), m.fall_time_s) {
            (Some(t0), Some(fall)) => m.fell && fall >= t0 - 1e-9,
            _ => false,
        };
        m.wall_s = wall_s;
        m.steps_per_s = if wall_s > 0.0 {
            m.steps as f64 / wall_s
        } else {
            0.0
        };
        self.m
    }
}
