//! Online trajectory generator, Eq. 27-30, over a quintic speed reference.
//!
//! Reads: time, the predictor's flag from the previous tick, the torso's measured forward
//! acceleration, T_para. Emits: the speed and acceleration reference and its phase, and the
//! replanning events.
//!
//! The nominal reference is a list of segments, each a quintic in position from the current
//! speed v0 to `to_mps` over `over_s` with position, speed and acceleration fixed at both ends:
//! speed v0 + (v1 - v0)(3 u^2 - 2 u^3), u = t / T, peak acceleration 1.5 (v1 - v0) / T.
//!
//! Replanning (Eq. 28-29): when the flag is set, x_bmax'' := the measured acceleration and the
//! reference accelerates at x_bmax'' until 2 (v_target - v_ref) / T_para <= x_bmax'' (Eq. 28),
//! then ramps the acceleration down to zero over T_para (Eq. 29) and the segment ends at its
//! target; the next segment starts from there. Choices where the paper is silent, documented:
//! - Eq. 28 uses the reference speed, and the ramp starts from 2 (v_target - v_ref) / T_para
//!   (at most x_bmax''), so the reference lands exactly on v_target.
//! - x_bmax'' is the measured acceleration clamped to [A_FLOOR, |current reference
//!   acceleration|] in the direction of travel: a measured acceleration of the wrong sign
//!   (a transient) would otherwise stop the robot short of its target forever.
//! - While the flag stays set in the max-acceleration phase, x_bmax'' only decreases (to the
//!   measured acceleration); a replanning event is logged on each rising edge of the flag.
//!   Flags during the deceleration ramp are ignored: its acceleration already falls.

/// One nominal segment: reach `to_mps` in `over_s`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub to_mps: f64,
    pub over_s: f64,
}

/// Lowest x_bmax'' a replanning may set (m/s^2).
pub const A_FLOOR_MPS2: f64 = 0.1;

/// Where the generator is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Following the quintic segment.
    Nominal,
    /// Replanned: constant acceleration x_bmax'' (Eq. 28 not yet met).
    MaxAccel,
    /// Replanned: acceleration ramping down over T_para (Eq. 29).
    Decel,
    /// Past the last segment: holding its speed.
    Done,
}

impl Phase {
    /// A number for the trace: 0 nominal, 1 max-acceleration, 2 deceleration, 3 done.
    pub fn code(self) -> u8 {
        match self {
            Phase::Nominal => 0,
            Phase::MaxAccel => 1,
            Phase::Decel => 2,
            Phase::Done => 3,
        }
    }
}

/// The reference for one tick and what happened in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedReference {
    pub speed_mps: f64,
    pub accel_mps2: f64,
    pub phase: Phase,
    /// A replanning started this tick (Eq. 28's max-acceleration phase).
    pub replanned: bool,
    /// The deceleration phase started this tick (Eq. 28 met).
    pub decel_started: bool,
    /// x_bmax'' (m/s^2), 0 when not replanned.
    pub a_max_mps2: f64,
}

/// The generator's state (explicit memory).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryGenerator {
    segments: Vec<Segment>,
    index: usize,
    segment_start_s: f64,
    segment_v0_mps: f64,
    phase: Phase,
    v_ref_mps: f64,
    a_ref_mps2: f64,
    a_max_mps2: f64,
    decel_a0_mps2: f64,
    decel_start_s: f64,
    decel_v0_mps: f64,
    prev_flag: bool,
}

/// The quintic speed profile from `v0` to `v1` over `t_total_s`, at `t_s` from its start:
/// (speed, acceleration).
pub fn quintic_speed(v0: f64, v1: f64, t_total_s: f64, t_s: f64) -> (f64, f64) {
    let u = (t_s / t_total_s).clamp(0.0, 1.0);
    let dv = v1 - v0;
    (
        v0 + dv * (3.0 * u * u - 2.0 * u * u * u),
        dv * (6.0 * u - 6.0 * u * u) / t_total_s,
    )
}

/// Eq. 28: whether the deceleration phase starts (direction-aware: `a_max` carries the sign of
/// the motion).
pub fn deceleration_due(v_target: f64, v_now: f64, t_para_s: f64, a_max: f64) -> bool {
    let need = 2.0 * (v_target - v_now) / t_para_s;
    if a_max >= 0.0 {
        need <= a_max
    } else {
        need >= a_max
    }
}

/// Eq. 29: the reference acceleration t_dece into the deceleration phase.
pub fn deceleration_accel(a_max: f64, t_para_s: f64, t_dece_s: f64) -> f64 {
    if t_dece_s >= t_para_s {
        0.0
    } else {
        a_max - a_max * t_dece_s / t_para_s
    }
}

/// Eq. 30: the torso height reference, lowered when the leg cannot reach.
/// `hip_height_nominal_m` is the hip's nominal height above the wheel axle (the paper's y_b;
/// see the README), `l_max_m` the leg's reach. Returns the hip height to use and whether it
/// was lowered.
pub fn replan_height(hip_height_nominal_m: f64, accel_mps2: f64, g_mps2: f64, l_max_m: f64) -> (f64, bool) {
    let k = accel_mps2 / g_mps2;
    let y = hip_height_nominal_m;
    if ((k * y).powi(2) + y * y).sqrt() <= l_max_m {
        (y, false)
    } else {
        (l_max_m / (1.0 + k * k).sqrt(), true)
    }
}

impl TrajectoryGenerator {
    pub fn new(segments: Vec<Segment>, v0_mps: f64) -> Self {
        TrajectoryGenerator {
            phase: if segments.is_empty() {
                Phase::Done
            } else {
                Phase::Nominal
            },
            segments,
            index: 0,
            segment_start_s: 0.0,
            segment_v0_mps: v0_mps,
            v_ref_mps: v0_mps,
            a_ref_mps2: 0.0,
            a_max_mps2: 0.0,
            decel_a0_mps2: 0.0,
            decel_start_s: 0.0,
            decel_v0_mps: 0.0,
            prev_flag: false,
        }
    }

    /// The segments still to come (for the UI and the trace).
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Replaces the remaining plan with `segments`, starting from the current reference.
    pub fn set_segments(&mut self, segments: Vec<Segment>, t_s: f64) {
        *self = TrajectoryGenerator {
            segment_start_s: t_s,
            ..TrajectoryGenerator::new(segments, self.v_ref_mps)
        };
    }

    fn target(&self) -> f64 {
        self.segments
            .get(self.index)
            .map_or(self.v_ref_mps, |s| s.to_mps)
    }

    fn next_segment(&mut self, t_s: f64) {
        self.segment_v0_mps = self.target();
        self.v_ref_mps = self.segment_v0_mps;
        self.index += 1;
        self.segment_start_s = t_s;
        self.phase = if self.index < self.segments.len() {
            Phase::Nominal
        } else {
            Phase::Done
        };
    }

    /// The reference at time `t_s` (ticks of `dt_s`), given the predictor's flag from the last
    /// tick and the torso's measured acceleration. `replanning` off ignores the flag.
    pub fn update(
        &mut self,
        t_s: f64,
        dt_s: f64,
        flag: bool,
        measured_accel_mps2: f64,
        t_para_s: f64,
        replanning: bool,
    ) -> SpeedReference {
        let rising = flag && !self.prev_flag;
        self.prev_flag = flag;
        let mut replanned = false;
        let mut decel_started = false;
        let target = self.target();
        let dir = (target - self.v_ref_mps).signum();
        let remaining = (target - self.v_ref_mps).abs();

        if replanning && flag && remaining > 1e-6 {
            let measured_along = (measured_accel_mps2 * dir).max(0.0);
            match self.phase {
                Phase::Nominal => {
                    let cap = (self.a_ref_mps2 * dir).max(A_FLOOR_MPS2);
                    self.a_max_mps2 = dir * measured_along.clamp(A_FLOOR_MPS2, cap);
                    self.phase = Phase::MaxAccel;
                    replanned = true;
                }
                Phase::MaxAccel => {
                    let lowered = measured_along.clamp(A_FLOOR_MPS2, self.a_max_mps2.abs());
                    self.a_max_mps2 = dir * lowered;
                    replanned = rising;
                }
                Phase::Decel | Phase::Done => {}
            }
        }

        match self.phase {
            Phase::Nominal => {
                let seg = self.segments[self.index];
                let local = t_s - self.segment_start_s;
                if local >= seg.over_s {
                    self.next_segment(self.segment_start_s + seg.over_s);
                    return self.update(t_s, dt_s, false, measured_accel_mps2, t_para_s, false);
                }
                let (v, a) = quintic_speed(self.segment_v0_mps, seg.to_mps, seg.over_s, local);
                self.v_ref_mps = v;
                self.a_ref_mps2 = a;
            }
            Phase::MaxAccel => {
                if deceleration_due(target, self.v_ref_mps, t_para_s, self.a_max_mps2) {
                    self.phase = Phase::Decel;
                    self.decel_start_s = t_s;
                    self.decel_v0_mps = self.v_ref_mps;
                    self.decel_a0_mps2 = 2.0 * (target - self.v_ref_mps) / t_para_s;
                    decel_started = true;
                    self.a_ref_mps2 = self.decel_a0_mps2;
                } else {
                    self.a_ref_mps2 = self.a_max_mps2;
                    self.v_ref_mps += self.a_max_mps2 * dt_s;
                }
            }
            Phase::Decel => {
                let td = t_s - self.decel_start_s;
                if td >= t_para_s {
                    self.next_segment(t_s);
                    self.a_ref_mps2 = 0.0;
                    if self.phase == Phase::Nominal {
                        return self.update(t_s, dt_s, false, measured_accel_mps2, t_para_s, false);
                    }
                } else {
                    // Eq. 29, integrated exactly: v = v0 + a0 (t - t^2 / (2 T_para))
                    self.a_ref_mps2 = deceleration_accel(self.decel_a0_mps2, t_para_s, td);
                    self.v_ref_mps =
                        self.decel_v0_mps + self.decel_a0_mps2 * (td - td * td / (2.0 * t_para_s));
                }
            }
            Phase::Done => {
                self.a_ref_mps2 = 0.0;
            }
        }
        SpeedReference {
            speed_mps: self.v_ref_mps,
            accel_mps2: self.a_ref_mps2,
            phase: self.phase,
            replanned,
            decel_started,
            a_max_mps2: if matches!(self.phase, Phase::MaxAccel | Phase::Decel) {
                self.a_max_mps2
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_has_the_papers_peak_acceleration() {
        // 0 -> 5 m/s in 3 s: 2.5 m/s^2 at 1.5 s (Section IV-A)
        let (v, a) = quintic_speed(0.0, 5.0, 3.0, 1.5);
        assert!((v - 2.5).abs() < 1e-12 && (a - 2.5).abs() < 1e-12);
        assert_eq!(quintic_speed(0.0, 5.0, 3.0, 3.0), (5.0, 0.0));
        assert_eq!(quintic_speed(0.0, 5.0, 3.0, 0.0), (0.0, 0.0));
    }

    #[test]
    fn nominal_reference_follows_the_segments() {
        let mut g = TrajectoryGenerator::new(
            vec![
                Segment { to_mps: 5.0, over_s: 3.0 },
                Segment { to_mps: 0.0, over_s: 3.0 },
            ],
            0.0,
        );
        let dt = 0.001;
        let mut at = |t: f64| g.update(t, dt, false, 0.0, 1.8, true);
        let r = at(1.5);
        assert!((r.accel_mps2 - 2.5).abs() < 1e-9);
        let r = at(4.5);
        assert!((r.speed_mps - 2.5).abs() < 1e-9 && (r.accel_mps2 + 2.5).abs() < 1e-9);
        let r = at(6.5);
        assert_eq!((r.speed_mps, r.accel_mps2, r.phase), (0.0, 0.0, Phase::Done));
    }

    #[test]
    fn eq28_switching_condition() {
        // 2 (3 - 1.8) / 1.8 = 1.333 <= 1.4: decelerate
        assert!(deceleration_due(3.0, 1.8, 1.8, 1.4));
        // 2 (3 - 1.0) / 1.8 = 2.22 > 1.4: keep accelerating
        assert!(!deceleration_due(3.0, 1.0, 1.8, 1.4));
        // slowing down: signs flip
        assert!(deceleration_due(0.0, 1.2, 1.8, -1.4));
        assert!(!deceleration_due(0.0, 2.0, 1.8, -1.4));
    }

    #[test]
    fn eq29_ramps_down_to_zero_over_t_para() {
        assert_eq!(deceleration_accel(1.2, 1.8, 0.0), 1.2);
        assert!((deceleration_accel(1.2, 1.8, 0.9) - 0.6).abs() < 1e-12);
        assert_eq!(deceleration_accel(1.2, 1.8, 1.8), 0.0);
        assert_eq!(deceleration_accel(1.2, 1.8, 5.0), 0.0);
    }

    /// The three phases in order: quintic, constant x_bmax'' from the firing, a linear ramp
    /// over T_para that lands exactly on the target, then holding it.
    #[test]
    fn replanning_runs_the_three_phases_and_lands_on_the_target() {
        let dt = 0.001;
        let t_para = 1.8;
        let mut g = TrajectoryGenerator::new(vec![Segment { to_mps: 3.0, over_s: 2.0 }], 0.0);
        let mut fired_at = None;
        let mut decel_at = None;
        let mut last = None;
        for k in 0..8000 {
            let t = k as f64 * dt;
            // the predictor fires once, at 0.5 s, with the robot accelerating at 1.0 m/s^2
            let flag = (500..503).contains(&k);
            let r = g.update(t, dt, flag, 1.0, t_para, true);
            if r.replanned {
                assert!(fired_at.is_none(), "one rising edge, one event");
                fired_at = Some(t);
                assert_eq!(r.phase, Phase::MaxAccel);
                assert!((r.a_max_mps2 - 1.0).abs() < 1e-12);
            }
            if fired_at.is_some() && decel_at.is_none() && r.phase == Phase::MaxAccel {
                assert!((r.accel_mps2 - 1.0).abs() < 1e-12);
            }
            if r.decel_started {
                decel_at = Some(t);
                // Eq. 28 holds now and did not hold a tick earlier
                assert!(r.accel_mps2 <= 1.0 + 1e-12 && r.accel_mps2 > 0.99);
            }
            if let Some(td) = decel_at {
                if t - td > t_para + dt {
                    assert_eq!(r.accel_mps2, 0.0);
                }
            }
            last = Some(r);
        }
        let (fired, decel) = (fired_at.unwrap(), decel_at.unwrap());
        assert_eq!(fired, 0.5);
        // speed at firing ~ quintic(0.5 s) = 3 (3 * 0.0625 - 2 * 0.015625) = 0.469 m/s, then
        // 1 m/s^2 until 2 (3 - v) / 1.8 <= 1: v >= 2.1 m/s, i.e. about 1.63 s later.
        assert!((decel - fired - 1.63).abs() < 0.01, "decel {decel}");
        let last = last.unwrap();
        assert!((last.speed_mps - 3.0).abs() < 1e-9 && last.accel_mps2 == 0.0);
        assert_eq!(last.phase, Phase::Done);
    }

    #[test]
    fn without_replanning_the_flag_is_ignored() {
        let mut g = TrajectoryGenerator::new(vec![Segment { to_mps: 3.0, over_s: 2.0 }], 0.0);
        for k in 0..1000 {
            let r = g.update(k as f64 * 0.001, 0.001, true, 1.0, 1.8, false);
            assert_eq!(r.phase, Phase::Nominal);
        }
    }

    #[test]
    fn eq30_lowers_the_height_only_when_the_leg_cannot_reach() {
        let (y, lowered) = replan_height(0.89, 2.5, 9.81, 0.95);
        assert!(!lowered && y == 0.89);
        let (y, lowered) = replan_height(0.94, 3.0, 9.81, 0.95);
        assert!(lowered);
        assert!((y - 0.95 / (1.0f64 + (3.0 / 9.81f64).powi(2)).sqrt()).abs() < 1e-12);
        // the lowered height sits exactly on the reach limit
        assert!((((3.0 / 9.81 * y).powi(2) + y * y).sqrt() - 0.95).abs() < 1e-12);
    }
}
