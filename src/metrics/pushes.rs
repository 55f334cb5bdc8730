//! The disturbance-rejection metrics: for each scripted push (`crate::events`), how far the
//! torso's pitch and speed errors move from where they were before it, how long they take to
//! come back, and whether the robot fell after it.

use crate::session::TickRecord;
use crate::signals::Sig;

/// The baseline before a push: the errors over this long before it starts (s).
pub const PRE_PUSH_S: f64 = 0.5;
/// A push is settled only within this long of its start (s); later counts as not settled.
pub const SETTLE_WITHIN_S: f64 = 10.0;
/// The settling band's least half-widths beyond the baseline's range: pitch (rad) and speed
/// (m/s). Otherwise a tenth of the push's own deviation (the 10 % of a settling time).
pub const SETTLE_FLOOR: [f64; 2] = [1e-3, 5e-3];

/// One push's window: its baseline before, its samples after.
#[derive(Debug, Clone)]
struct Window {
    t0_s: f64,
    /// Until the next push starts (or the run ends), at most [`SETTLE_WITHIN_S`].
    until_s: f64,
    /// Baseline of pitch and speed error: min, max, sum, count.
    pre: [(f64, f64, f64, u64); 2],
    /// After the push starts: time, pitch error, speed error.
    after: Vec<(f64, [f64; 2])>,
}

/// What the pushes gave.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PushResult {
    pub pitch_dev_max_rad: Option<f64>,
    pub speed_dev_max_mps: Option<f64>,
    /// The longest settling of any push; none when one did not settle.
    pub settle_max_s: Option<f64>,
}

/// The pushes' windows, filled tick by tick.
#[derive(Debug, Clone, Default)]
pub struct Pushes {
    windows: Vec<Window>,
    dt_s: f64,
    /// The run's duration (s): the last window ends there.
    duration_s: f64,
    /// The errors of the last [`PRE_PUSH_S`], kept once [`Pushes::start`] may be called (a
    /// live run, whose pushes are not known ahead): a push's baseline when it comes.
    recent: Option<std::collections::VecDeque<(f64, [f64; 2])>>,
}

impl Pushes {
    /// For pushes starting at `times_s` (in order), in a run of `duration_s` ticked at `dt_s`.
    pub fn new(times_s: &[f64], duration_s: f64, dt_s: f64) -> Self {
        let windows = times_s
            .iter()
            .enumerate()
            .map(|(i, &t0)| Window {
                t0_s: t0,
                until_s: times_s
                    .get(i + 1)
                    .copied()
                    .unwrap_or(duration_s)
                    .min(t0 + SETTLE_WITHIN_S),
                pre: [(f64::INFINITY, f64::NEG_INFINITY, 0.0, 0); 2],
                after: Vec::new(),
            })
            .collect();
        Pushes {
            windows,
            dt_s,
            duration_s,
            recent: None,
        }
    }

    /// Keeps the last [`PRE_PUSH_S`] of errors from now, so that pushes not scripted ahead
    /// (the window's) can be added by [`Pushes::start`] with their baseline; such a run has no
    /// end (the window runs on past the scenario's duration).
    pub fn keep_recent(&mut self) {
        self.recent.get_or_insert_with(Default::default);
        self.duration_s = f64::INFINITY;
    }

    /// A push not scripted ahead, starting at `t0_s` (the window's button): its baseline is
    /// the errors kept over the [`PRE_PUSH_S`] before it ([`Pushes::keep_recent`]; none
    /// kept: the first tick after it, as for a push at the run's start), and it ends the
    /// window of the push before it, as a scripted one does.
    pub fn start(&mut self, t0_s: f64) {
        let eps = 1e-9;
        let mut pre = [(f64::INFINITY, f64::NEG_INFINITY, 0.0, 0); 2];
        for (t, e) in self.recent.iter().flatten() {
            if *t >= t0_s - PRE_PUSH_S - eps && *t < t0_s - eps {
                for (p, v) in pre.iter_mut().zip(e) {
                    *p = (p.0.min(*v), p.1.max(*v), p.2 + v, p.3 + 1);
                }
            }
        }
        let at = self.windows.partition_point(|w| w.t0_s <= t0_s + eps);
        let next_s = self.windows.get(at).map_or(self.duration_s, |w| w.t0_s);
        if at > 0 {
            let before = &mut self.windows[at - 1];
            before.until_s = before.until_s.min(t0_s);
            before.after.retain(|(t, _)| *t < t0_s - eps);
        }
        let w = Window {
            t0_s,
            until_s: next_s.min(t0_s + SETTLE_WITHIN_S),
            pre,
            after: Vec::new(),
        };
        self.windows.insert(at, w);
    }

    pub fn add(&mut self, r: &TickRecord) {
        let t = r.t_s;
        if let Some(recent) = &mut self.recent {
            recent.push_back((t, [Sig::EPitch.read(r), Sig::ESpeed.read(r)]));
            while recent
                .front()
                .is_some_and(|(t0, _)| *t0 < t - PRE_PUSH_S - 1e-9)
            {
                recent.pop_front();
            }
        }
        if self.windows.is_empty() {
            return;
        }
        let e = [Sig::EPitch.read(r), Sig::ESpeed.read(r)];
        // ticks are multiples of dt summed: compare with a tolerance far below dt
        let eps = 1e-9;
        for w in &mut self.windows {
            if t >= w.t0_s - PRE_PUSH_S - eps && t < w.t0_s - eps {
                for (p, v) in w.pre.iter_mut().zip(e) {
                    *p = (p.0.min(v), p.1.max(v), p.2 + v, p.3 + 1);
                }
            } else if t >= w.t0_s - eps && t < w.until_s - eps {
                w.after.push((t, e));
            }
        }
    }

    /// The largest deviations and the longest settling over the pushes that started.
    pub fn finish(&self) -> PushResult {
        let mut out = PushResult::default();
        let mut all_settled = true;
        let mut settle_max: f64 = 0.0;
        for w in self.windows.iter().filter(|w| !w.after.is_empty()) {
            let mut settle_s: f64 = 0.0;
            for k in 0..2 {
                let first = w.after[0].1[k];
                let (lo, hi, sum, n) = w.pre[k];
                let (lo, hi, mean) = if n > 0 {
                    (lo, hi, sum / n as f64)
                } else {
                    (first, first, first)
                };
                let dev = w
                    .after
                    .iter()
                    .map(|(_, e)| (e[k] - mean).abs())
                    .fold(0.0, f64::max);
                let tol = (0.1 * dev).max(SETTLE_FLOOR[k]);
                let outside = |e: f64| e < lo - tol || e > hi + tol;
                let last_out = w.after.iter().rposition(|(_, e)| outside(e[k]));
                match last_out {
                    Some(i) if i + 1 == w.after.len() => all_settled = false,
                    Some(i) => settle_s = settle_s.max(w.after[i].0 - w.t0_s + self.dt_s),
                    None => {}
                }
                let slot = if k == 0 {
                    &mut out.pitch_dev_max_rad
                } else {
                    &mut out.speed_dev_max_mps
                };
                *slot = Some(slot.map_or(dev, |d: f64| d.max(dev)));
            }
            settle_max = settle_max.max(settle_s);
        }
        if out.pitch_dev_max_rad.is_some() && all_settled {
            out.settle_max_s = Some(settle_max);
        }
        out
    }

    /// When the first push started, if there is one.
    pub fn first_s(&self) -> Option<f64> {
        self.windows.first().map(|w| w.t0_s)
    }
}
