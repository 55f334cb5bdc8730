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
//! - Departure from Eq. 28, whose wording takes the measured acceleration whatever it is:
//!   x_bmax'' never exceeds [`X_BMAX_SHARE`] of [`accel_bound`], the acceleration the shrunken
//!   cone allows the whole robot, (mu - eps) g (Eq. 26-27), or the leg's reach (Eq. 30). The
//!   predictor fires when the demand has already left the cone, and at the rising edge the
//!   robot can measure more than the cone allows (seen: 2.2 m/s^2 on mu = 0.25, whose
//!   (mu - eps) g is 2.0): replanning at that acceleration spun the wheel out. When the bound
//!   falls below x_bmax'' (the assumed mu lowered live) x_bmax'' follows it down.
//! - x_bmax'' is set on the flag's rising edge; a later rising edge in the max-acceleration
//!   phase may lower it (never raise it), each logged as a replanning event. (Following the
//!   measured acceleration on every flagged tick made a_ref equal the measured acceleration,
//!   which cancels e' in Eq. 16 and removed the speed loop's damping.) Flags during the
//!   deceleration ramp are ignored: its acceleration already falls.
//! - The switch to x_bmax'' is blended over `blend_s` (a cubic Hermite in acceleration from
//!   the quintic's acceleration and jerk to x_bmax'' with zero jerk). The robot's lean (the
//!   hip's offset ahead of the wheel, which must grow with acceleration) is a lightly damped
//!   2-3 Hz mode driven by f_x; the paper's instant switch is a jerk step that rang it hard
//!   enough to slip on ice. `blend_s = 0` is the paper's switch.

/// One nominal segment: reach `to_mps` in `over_s`, turning at `yaw_rate_radps` meanwhile.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub to_mps: f64,
    pub over_s: f64,
    /// Beyond the paper: the yaw-rate reference held while this segment runs (rad/s, +z: to
    /// the left; `control::heading`), until its end, replanned or not.
    #[serde(default)]
    pub yaw_rate_radps: f64,
}

/// Default blend from the quintic into x_bmax'' (s); about one period of the lean mode.
pub const DEFAULT_BLEND_S: f64 = 0.3;

/// Cubic Hermite from value `a0` with slope `j0` to `a1` with slope 0 over `t_total_s`, at
/// `t_s` (clamped to the end).
pub fn hermite_blend(a0: f64, j0: f64, a1: f64, t_total_s: f64, t_s: f64) -> f64 {
    if t_total_s <= 0.0 || t_s >= t_total_s {
        return a1;
    }
    let u = (t_s / t_total_s).max(0.0);
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * a0
        + (u3 - 2.0 * u2 + u) * t_total_s * j0
        + (3.0 * u2 - 2.0 * u3) * a1
}

/// The quintic speed profile's jerk (m/s^3), see [`quintic_speed`].
pub fn quintic_jerk(v0: f64, v1: f64, t_total_s: f64, t_s: f64) -> f64 {
    if !(0.0..t_total_s).contains(&t_s) {
        return 0.0;
    }
    let u = t_s / t_total_s;
    (v1 - v0) * (6.0 - 12.0 * u) / (t_total_s * t_total_s)
}

/// The most jerk a nominal segment may ask (m/s^3), and the shortest time it may take to
/// reach the acceleration bound (s). Beyond the paper: a quintic's peak jerk is 6 dv / T^2,
/// and a robot that must first lean (its wheels run back under a CoM that moves ahead: the
/// 2-3 Hz lean mode) cannot follow a steep one: on high friction 3.5 m/s in 1 s (21 m/s^3)
/// lifted a wheel and fell, 3.5 m/s in 1.4 s (10.7 m/s^3) held; on ice the lean's transient
/// overshoots the demanded F/N by more than eps unless the acceleration builds up over about
/// one period of the lean mode. A segment that asks more is stretched (see
/// [`stretched_duration_s`]); the paper's scenarios ask 3.3 and 2.0 m/s^3 and are unchanged.
pub const MAX_JERK_MPS3: f64 = 5.0;
pub const LEAN_S: f64 = 0.5;

/// A segment's duration as run from `v0_mps`: its own, or longer where its quintic's peak jerk
/// would exceed [`MAX_JERK_MPS3`] or `a_bound_mps2 / LEAN_S`.
pub fn stretched_duration_s(v0_mps: f64, seg: &Segment, a_bound_mps2: f64) -> f64 {
    let jerk = MAX_JERK_MPS3.min(a_bound_mps2 / LEAN_S);
    seg.over_s
        .max((6.0 * (seg.to_mps - v0_mps).abs() / jerk).sqrt())
}

/// How long the predictor's flag must stay off before a new firing counts (s).
pub const FLAG_REARM_S: f64 = 0.05;

/// Lowest x_bmax'' a replanning may set (m/s^2).
pub const A_FLOOR_MPS2: f64 = 0.1;

/// Where the generator is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Phase {
    /// Following the quintic segment.
    #[default]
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

/// What the generator reads from the controller's settings, passed to every
/// [`TrajectoryGenerator::update`], so that its memory holds only its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneratorSettings {
    /// The bound on the reference's acceleration (m/s^2): [`accel_bound`] for the current mu,
    /// eps and height; x_bmax'' takes at most `x_bmax_share` of it. Floored at
    /// [`A_FLOOR_MPS2`].
    pub a_bound_mps2: f64,
    /// The share of the bound that x_bmax'' may take, clamped into [1e-3, 1] (the paper: 1).
    pub x_bmax_share: f64,
    /// Whether a nominal segment is replanned before it asks more than that (the paper: no).
    pub proactive: bool,
    /// The blend into x_bmax'' (s); 0 switches at once, as the paper does.
    pub blend_s: f64,
    /// T_para (s): Eq. 28's switching condition and Eq. 29's ramp.
    pub t_para_s: f64,
    /// Off: the predictor's flag is ignored and nothing is replanned (the nominal plan alone).
    pub replanning: bool,
}

impl Default for GeneratorSettings {
    /// No bound, the defaults' share, proactive replanning, [`DEFAULT_BLEND_S`], T_para 1.8 s.
    fn default() -> Self {
        GeneratorSettings {
            a_bound_mps2: f64::INFINITY,
            x_bmax_share: X_BMAX_SHARE,
            proactive: true,
            blend_s: DEFAULT_BLEND_S,
            t_para_s: 1.8,
            replanning: true,
        }
    }
}

impl GeneratorSettings {
    /// The settings with each value in its range (idempotent).
    fn normalised(&self) -> Self {
        GeneratorSettings {
            a_bound_mps2: self.a_bound_mps2.max(A_FLOOR_MPS2),
            x_bmax_share: self.x_bmax_share.clamp(1e-3, 1.0),
            blend_s: self.blend_s.max(0.0),
            ..*self
        }
    }

    /// The most x_bmax'' may be (m/s^2).
    fn x_bmax_cap(&self) -> f64 {
        (self.x_bmax_share * self.a_bound_mps2).max(A_FLOOR_MPS2)
    }
}

/// What a tick's phase step did: ran, or moved into a new nominal segment, whose first tick
/// is then run at the same time.
enum Advance {
    Ran { decel_started: bool },
    NextSegment,
}

/// The generator's state (explicit memory).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryGenerator {
    segments: Vec<Segment>,
    index: usize,
    segment_start_s: f64,
    segment_v0_mps: f64,
    /// The current segment's duration as run ([`stretched_duration_s`]), fixed at its first
    /// tick (when the bound is known).
    segment_t_s: f64,
    segment_timed: bool,
    phase: Phase,
    v_ref_mps: f64,
    a_ref_mps2: f64,
    a_max_mps2: f64,
    decel_a0_mps2: f64,
    decel_start_s: f64,
    decel_v0_mps: f64,
    prev_flag: bool,
    flag_off_since_s: f64,
    blend_start_s: f64,
    blend_a0_mps2: f64,
    blend_j0_mps3: f64,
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

/// The share of [`accel_bound`] that x_bmax'' may take. The robot's lean is built by a
/// transient in which the demanded F/N overshoots a / g: entering a constant acceleration on
/// mu = 0.1 at 0.075 g the estimate's F/N peaked at 0.107, 1.4 a / g, past mu itself. At 0.8
/// of the bound the peak stays under (mu - eps) 1.4 * 0.8 = 0.9 mu. A nominal segment is
/// replanned when it would exceed the whole bound, so the paper's scenarios, which the
/// predictor replans first, are unchanged.
pub const X_BMAX_SHARE: f64 = 0.8;

/// The most acceleration a replanned reference may ask (m/s^2): the shrunken friction cone,
/// (mu - eps) g for the whole robot on flat ground (Eq. 26 with Eq. 27's F = m a, N = m g),
/// and the leg's reach at the nominal hip height y over the axle (Eq. 30 holds while
/// sqrt((k y)^2 + y^2) <= L_max, k = a / g), whichever is lower; never below [`A_FLOOR_MPS2`].
pub fn accel_bound(mu: f64, eps: f64, g_mps2: f64, hip_height_m: f64, l_max_m: f64) -> f64 {
    let cone = (mu - eps).max(0.0) * g_mps2;
    let reach = g_mps2
        * ((l_max_m / hip_height_m.max(1e-6)).powi(2) - 1.0)
            .max(0.0)
            .sqrt();
    cone.min(reach).max(A_FLOOR_MPS2)
}

/// Eq. 30: the torso height reference, lowered when the leg cannot reach.
/// `hip_height_nominal_m` is the hip's nominal height above the wheel axle (the paper's y_b;
/// see docs/departures.md), `l_max_m` the leg's reach. Returns the hip height to use and whether it
/// was lowered.
pub fn replan_height(
    hip_height_nominal_m: f64,
    accel_mps2: f64,
    g_mps2: f64,
    l_max_m: f64,
) -> (f64, bool) {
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
            index: 0,
            segment_start_s: 0.0,
            segment_v0_mps: v0_mps,
            segment_t_s: segments.first().map_or(0.0, |seg| seg.over_s),
            segment_timed: false,
            v_ref_mps: v0_mps,
            a_ref_mps2: 0.0,
            a_max_mps2: 0.0,
            decel_a0_mps2: 0.0,
            decel_start_s: 0.0,
            decel_v0_mps: 0.0,
            prev_flag: false,
            flag_off_since_s: f64::NEG_INFINITY,
            blend_start_s: 0.0,
            blend_a0_mps2: 0.0,
            blend_j0_mps3: 0.0,
            segments,
        }
    }

    /// The segments still to come (for the UI and the trace).
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The segment running now, `None` once the plan is done.
    pub fn current(&self) -> Option<&Segment> {
        match self.phase {
            Phase::Done => None,
            _ => self.segments.get(self.index),
        }
    }

    /// Replaces the remaining plan with `segments`, starting from the current reference.
    pub fn set_segments(&mut self, segments: Vec<Segment>, t_s: f64) {
        *self = TrajectoryGenerator {
            segment_start_s: t_s,
            ..TrajectoryGenerator::new(segments, self.v_ref_mps)
        };
    }

    /// The current nominal segment's acceleration at `t_s` (0 past its end).
    fn nominal_accel(&self, t_s: f64) -> f64 {
        match self.segments.get(self.index) {
            Some(seg) if t_s - self.segment_start_s < self.segment_t_s => {
                quintic_speed(
                    self.segment_v0_mps,
                    seg.to_mps,
                    self.segment_t_s,
                    t_s - self.segment_start_s,
                )
                .1
            }
            _ => 0.0,
        }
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
        self.segment_timed = false;
        self.segment_start_s = t_s;
        self.phase = if self.index < self.segments.len() {
            Phase::Nominal
        } else {
            Phase::Done
        };
    }

    /// The reference at time `t_s` (ticks of `dt_s`), given the predictor's flag from the last
    /// tick, the torso's measured acceleration and the settings.
    pub fn update(
        &mut self,
        t_s: f64,
        dt_s: f64,
        flag: bool,
        measured_accel_mps2: f64,
        settings: &GeneratorSettings,
    ) -> SpeedReference {
        let s = settings.normalised();
        let rising = self.rising_edge(t_s, flag);
        if self.phase == Phase::Nominal && !self.segment_timed {
            let seg = self.segments[self.index];
            self.segment_t_s = stretched_duration_s(self.segment_v0_mps, &seg, s.a_bound_mps2);
            self.segment_timed = true;
        }
        let replanned = self.replan(t_s, dt_s, flag, rising, measured_accel_mps2, &s);
        // a bound that fell below x_bmax'' (the assumed mu lowered) takes it down with it
        if self.phase == Phase::MaxAccel && self.a_max_mps2.abs() > s.x_bmax_cap() {
            self.restart_blend(t_s, dt_s, 0.0);
            self.a_max_mps2 = self.a_max_mps2.signum() * s.x_bmax_cap();
        }
        let decel_started = match self.advance(t_s, dt_s, &s) {
            Advance::Ran { decel_started } => decel_started,
            // the new segment's first tick, with no flag: it is not replanned in this tick
            Advance::NextSegment => {
                let quiet = GeneratorSettings {
                    replanning: false,
                    ..s
                };
                return self.update(t_s, dt_s, false, measured_accel_mps2, &quiet);
            }
        };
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

    /// Whether the flag rose this tick. A firing is a new event only after the flag was off
    /// for [`FLAG_REARM_S`]: the predictor's flag flickers for a few ticks at the cone's edge.
    fn rising_edge(&mut self, t_s: f64, flag: bool) -> bool {
        let rising = flag && !self.prev_flag && t_s - self.flag_off_since_s >= FLAG_REARM_S;
        if !flag && self.prev_flag {
            self.flag_off_since_s = t_s;
        }
        self.prev_flag = flag;
        rising
    }

    /// The blend into x_bmax'' restarts from last tick's acceleration (`a_ref_mps2` still
    /// holds it), with slope `j0_mps3`.
    fn restart_blend(&mut self, t_s: f64, dt_s: f64, j0_mps3: f64) {
        self.blend_start_s = t_s - dt_s;
        self.blend_a0_mps2 = self.a_ref_mps2;
        self.blend_j0_mps3 = j0_mps3;
    }

    /// Eq. 28's replanning: the flag (or, beyond the paper, a nominal quintic asking more than
    /// the bound) moves a nominal segment into the max-acceleration phase; a later rising
    /// edge may lower x_bmax''. Whether it replanned.
    fn replan(
        &mut self,
        t_s: f64,
        dt_s: f64,
        flag: bool,
        rising: bool,
        measured_accel_mps2: f64,
        s: &GeneratorSettings,
    ) -> bool {
        let target = self.target();
        let dir = (target - self.v_ref_mps).signum();
        let remaining = (target - self.v_ref_mps).abs();
        // Beyond the paper: a nominal quintic that would ask more than the bound is replanned
        // before the predictor has to fire, at the bound, from where it is (no jerk carried
        // over: the acceleration levels off). A user's steep ramp on ice, or one beyond the
        // leg's reach, otherwise leaves the cone first and recovers after.
        let over_bound = s.replanning
            && s.proactive
            && self.phase == Phase::Nominal
            && remaining > 1e-6
            && self.nominal_accel(t_s).abs() > s.x_bmax_cap();
        if !(s.replanning && (flag || over_bound) && remaining > 1e-6) {
            return false;
        }
        let measured_along = (measured_accel_mps2 * dir).max(0.0);
        match self.phase {
            Phase::Nominal => {
                let cap = (self.a_ref_mps2 * dir)
                    .min(s.x_bmax_cap())
                    .max(A_FLOOR_MPS2);
                self.a_max_mps2 = if flag {
                    dir * measured_along.clamp(A_FLOOR_MPS2, cap)
                } else {
                    dir * s.x_bmax_cap()
                };
                self.phase = Phase::MaxAccel;
                let seg = self.segments[self.index];
                let j0 = if flag {
                    quintic_jerk(
                        self.segment_v0_mps,
                        seg.to_mps,
                        self.segment_t_s,
                        t_s - dt_s - self.segment_start_s,
                    )
                } else {
                    0.0
                };
                self.restart_blend(t_s, dt_s, j0);
                true
            }
            Phase::MaxAccel if rising => {
                let cap = self.a_max_mps2.abs().min(s.x_bmax_cap());
                let lowered = measured_along.clamp(A_FLOOR_MPS2, cap);
                if lowered < self.a_max_mps2.abs() {
                    self.restart_blend(t_s, dt_s, 0.0);
                    self.a_max_mps2 = dir * lowered;
                }
                true
            }
            Phase::MaxAccel | Phase::Decel | Phase::Done => false,
        }
    }

    /// One tick of the current phase: the quintic, x_bmax'' (blended in) until Eq. 28 holds,
    /// Eq. 29's ramp, or holding the last target.
    fn advance(&mut self, t_s: f64, dt_s: f64, s: &GeneratorSettings) -> Advance {
        let target = self.target();
        let t_para_s = s.t_para_s;
        match self.phase {
            Phase::Nominal => {
                let seg = self.segments[self.index];
                let local = t_s - self.segment_start_s;
                if local >= self.segment_t_s {
                    self.next_segment(self.segment_start_s + self.segment_t_s);
                    return Advance::NextSegment;
                }
                let (v, a) =
                    quintic_speed(self.segment_v0_mps, seg.to_mps, self.segment_t_s, local);
                self.v_ref_mps = v;
                self.a_ref_mps2 = a;
            }
            Phase::MaxAccel => {
                let a_now = hermite_blend(
                    self.blend_a0_mps2,
                    self.blend_j0_mps3,
                    self.a_max_mps2,
                    s.blend_s,
                    t_s - self.blend_start_s,
                );
                if deceleration_due(target, self.v_ref_mps, t_para_s, a_now) {
                    self.phase = Phase::Decel;
                    self.decel_start_s = t_s;
                    self.decel_v0_mps = self.v_ref_mps;
                    self.decel_a0_mps2 = 2.0 * (target - self.v_ref_mps) / t_para_s;
                    self.a_ref_mps2 = self.decel_a0_mps2;
                    return Advance::Ran {
                        decel_started: true,
                    };
                }
                self.a_ref_mps2 = a_now;
                self.v_ref_mps += a_now * dt_s;
            }
            Phase::Decel => {
                let td = t_s - self.decel_start_s;
                if td >= t_para_s {
                    self.next_segment(t_s);
                    self.a_ref_mps2 = 0.0;
                    if self.phase == Phase::Nominal {
                        return Advance::NextSegment;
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
        Advance::Ran {
            decel_started: false,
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
                Segment {
                    to_mps: 5.0,
                    over_s: 3.0,
                    yaw_rate_radps: 0.0,
                },
                Segment {
                    to_mps: 0.0,
                    over_s: 3.0,
                    yaw_rate_radps: 0.0,
                },
            ],
            0.0,
        );
        let dt = 0.001;
        let s = GeneratorSettings::default();
        let mut at = |t: f64| g.update(t, dt, false, 0.0, &s);
        let r = at(1.5);
        assert!((r.accel_mps2 - 2.5).abs() < 1e-9);
        let r = at(4.5);
        assert!((r.speed_mps - 2.5).abs() < 1e-9 && (r.accel_mps2 + 2.5).abs() < 1e-9);
        let r = at(6.5);
        assert_eq!(
            (r.speed_mps, r.accel_mps2, r.phase),
            (0.0, 0.0, Phase::Done)
        );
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
        let mut g = TrajectoryGenerator::new(
            vec![Segment {
                to_mps: 3.0,
                over_s: 2.0,
                yaw_rate_radps: 0.0,
            }],
            0.0,
        );
        let s = GeneratorSettings {
            blend_s: 0.0, // the paper's instant switch
            t_para_s: t_para,
            ..GeneratorSettings::default()
        };
        let mut fired_at = None;
        let mut decel_at = None;
        let mut last = None;
        for k in 0..8000 {
            let t = k as f64 * dt;
            // the predictor fires once, at 0.5 s, with the robot accelerating at 1.0 m/s^2
            let flag = (500..503).contains(&k);
            let r = g.update(t, dt, flag, 1.0, &s);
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

    /// x_bmax'' never exceeds the cone's bound, whatever was measured, and follows a bound
    /// lowered while it accelerates.
    #[test]
    fn x_bmax_stays_within_the_cone() {
        // (mu - eps) g at mu 0.25, eps 0.05: 1.962 m/s^2; a tall leg's reach does not bind
        let bound = accel_bound(0.25, 0.05, 9.81, 0.9, 0.95);
        assert!((bound - 0.2 * 9.81).abs() < 1e-12);
        // the reach binds: sqrt((0.95 / 0.9)^2 - 1) g = 3.32 m/s^2 < (1.0 - 0.2) g
        let reach = accel_bound(1.0, 0.2, 9.81, 0.9, 0.95);
        assert!((reach - 9.81 * ((0.95f64 / 0.9).powi(2) - 1.0).sqrt()).abs() < 1e-12);
        let dt = 0.001;
        let run = |bound: f64, flag_at: Option<usize>, lower_at: usize| {
            let mut g = TrajectoryGenerator::new(
                vec![Segment {
                    to_mps: 4.0,
                    over_s: 2.0,
                    yaw_rate_radps: 0.0,
                }],
                0.0,
            );
            let mut s = GeneratorSettings {
                blend_s: 0.0,
                a_bound_mps2: bound,
                ..GeneratorSettings::default()
            };
            (0..12000)
                .map(|k| {
                    if k == lower_at {
                        s.a_bound_mps2 = 1.0; // the assumed mu dragged down
                    }
                    let flag = flag_at.is_some_and(|f| (f..f + 3).contains(&k));
                    // the robot measured at 2.2 m/s^2, above the cone
                    g.update(k as f64 * dt, dt, flag, 2.2, &s)
                })
                .collect::<Vec<_>>()
        };
        // the predictor fires at 0.5 s: x_bmax'' is capped at its share of the bound, then
        // follows the bound down
        let r = run(bound, Some(500), 900);
        assert!(r[600].a_max_mps2 <= X_BMAX_SHARE * bound && r[600].a_max_mps2 > 1.0);
        let lowered = X_BMAX_SHARE * 1.0;
        assert!(
            (r[1000].a_max_mps2 - lowered).abs() < 1e-12,
            "{}",
            r[1000].a_max_mps2
        );
        assert!(r.iter().all(|x| x.accel_mps2 <= bound + 1e-9));
        // no firing: the quintic is replanned before it asks more than the bound, and lands
        let r = run(1.0, None, usize::MAX);
        assert!(r.iter().all(|x| x.accel_mps2 <= 1.0 + 1e-9));
        assert!(r
            .iter()
            .any(|x| (x.a_max_mps2 - X_BMAX_SHARE).abs() < 1e-12));
        assert!(r.iter().any(|x| x.replanned));
        let last = r.last().unwrap();
        assert!(last.phase == Phase::Done && (last.speed_mps - 4.0).abs() < 1e-9);
    }

    /// A steep segment is stretched to the jerk the lean can follow; a gentle one is not.
    #[test]
    fn steep_segments_are_stretched() {
        let seg = |to_mps, over_s| Segment {
            to_mps,
            over_s,
            yaw_rate_radps: 0.0,
        };
        // 3.5 m/s in 1 s: 21 m/s^3 > 5 -> sqrt(6 * 3.5 / 5) = 2.05 s
        let t = stretched_duration_s(0.0, &seg(3.5, 1.0), 10.0);
        assert!((t - (21.0f64 / 5.0).sqrt()).abs() < 1e-12, "{t}");
        // on ice the bound sets the jerk: 1.0 m/s^2 / LEAN_S = 2 m/s^3
        let t = stretched_duration_s(0.0, &seg(1.0, 1.0), 1.0);
        assert!((t - 3f64.sqrt()).abs() < 1e-12, "{t}");
        // the paper's scenarios: unchanged
        assert_eq!(stretched_duration_s(0.0, &seg(5.0, 3.0), 3.66), 3.0);
        assert_eq!(stretched_duration_s(0.0, &seg(3.0, 3.0), 1.18), 3.0);
    }

    /// With a blend, the acceleration leaves the quintic with its value and jerk and reaches
    /// x_bmax'' after blend_s with zero jerk: continuous in acceleration and jerk.
    #[test]
    fn the_switch_to_a_max_is_blended_smoothly() {
        let dt = 0.001;
        let mut g = TrajectoryGenerator::new(
            vec![Segment {
                to_mps: 3.0,
                over_s: 2.0,
                yaw_rate_radps: 0.0,
            }],
            0.0,
        );
        let s = GeneratorSettings {
            blend_s: 0.3,
            ..GeneratorSettings::default()
        };
        let mut prev: Option<(f64, f64)> = None; // (accel, jerk)
        let mut max_jerk_step: f64 = 0.0;
        for k in 0..1200 {
            let t = k as f64 * dt;
            let flag = k == 500;
            let r = g.update(t, dt, flag, 0.8, &s);
            if let Some((a_prev, j_prev)) = prev {
                let j = (r.accel_mps2 - a_prev) / dt;
                if k > 1 {
                    max_jerk_step = max_jerk_step.max((j - j_prev).abs());
                }
                prev = Some((r.accel_mps2, j));
            } else {
                prev = Some((r.accel_mps2, 0.0));
            }
            if k == 500 + 300 {
                assert!(
                    (r.accel_mps2 - 0.8).abs() < 1e-9,
                    "at x_bmax after the blend"
                );
            }
        }
        // Quintic jerk changes by 36 dv / T^3 * dt per tick = 1.35e-2; the Hermite's jerk
        // changes by at most ~6 |a1 - a0| / T_b^2 * dt ~ 0.06 per tick here: no step.
        assert!(max_jerk_step < 0.1, "jerk step {max_jerk_step}");
    }

    #[test]
    fn without_replanning_the_flag_is_ignored() {
        let mut g = TrajectoryGenerator::new(
            vec![Segment {
                to_mps: 3.0,
                over_s: 2.0,
                yaw_rate_radps: 0.0,
            }],
            0.0,
        );
        let s = GeneratorSettings {
            replanning: false,
            ..GeneratorSettings::default()
        };
        for k in 0..1000 {
            let r = g.update(k as f64 * 0.001, 0.001, true, 1.0, &s);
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
