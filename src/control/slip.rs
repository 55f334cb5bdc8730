//! Slippage predictor, Eq. 23-26.
//!
//! Reads: each leg's contact force (F, N) estimated by Eq. 11 from the commanded wrench and
//! the measured motion (there is no force sensor), mu and eps. Emits: one boolean per tick,
//! true when either wheel's demanded force leaves the shrunken cone
//! -(mu - eps) N <= F <= (mu - eps) N, or N <= 0 (Eq. 24). The lateral force S is not
//! considered, as in the paper (Eq. 25).

use crate::model::leg::ContactForce;

/// Default cut-off of the predictor's low-pass (Hz), beyond the paper.
///
/// Eq. 11 estimates F and N from the commanded wrench and the measured motion, so with real
/// sensors they carry the speed loop's noise: with the realistic profiles, F's error was 6 N
/// rms (24 N at worst) and F/N's 0.023 rms, a fifth of mu - eps on ice. Unfiltered, the flag
/// fired on that noise three times in the first 2 s of `paper_ice`, each firing lowered
/// x_bmax'' to a noisy measured acceleration, and the reference never reached 3 m/s; at 10 Hz
/// (a 16 ms lag) it fires when the paper's does and reaches 3 m/s at 4.357 s, as with exact
/// sensors. On exact readings the demanded F/N changes slowly and the ideal paper runs do not
/// change (docs/results.md, "Sensors and motors").
pub const DEFAULT_FILTER_HZ: f64 = 10.0;

/// The predictor's low-pass on both wheels' contact forces: first order, started at the
/// first estimate; a cut-off of 0 passes them through.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactFilter {
    state: Option<[ContactForce; 2]>,
}

impl ContactFilter {
    /// The filtered forces after this tick's estimate `raw`.
    pub fn update(
        &mut self,
        raw: [ContactForce; 2],
        cutoff_hz: f64,
        dt_s: f64,
    ) -> [ContactForce; 2] {
        if cutoff_hz <= 0.0 {
            self.state = Some(raw);
            return raw;
        }
        let a = 1.0 - (-std::f64::consts::TAU * cutoff_hz * dt_s).exp();
        let lp = self.state.get_or_insert(raw);
        for (f, r) in lp.iter_mut().zip(raw) {
            f.friction_n += a * (r.friction_n - f.friction_n);
            f.normal_n += a * (r.normal_n - f.normal_n);
        }
        *lp
    }
}

/// Eq. 24 and 26 for one wheel: true when the force is inside the cone with margin eps.
pub fn inside_cone(f: &ContactForce, mu: f64, eps: f64) -> bool {
    f.normal_n > 0.0 && f.friction_n.abs() <= (mu - eps) * f.normal_n
}

/// The predictor's flag: true when the cone would be broken at either wheel.
pub fn predict_slip(forces: &[ContactForce; 2], mu: f64, eps: f64) -> bool {
    forces.iter().any(|f| !inside_cone(f, mu, eps))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cf(friction_n: f64, normal_n: f64) -> ContactForce {
        ContactForce {
            friction_n,
            normal_n,
        }
    }

    #[test]
    fn cone_edges() {
        // mu - eps = 0.12
        assert!(inside_cone(&cf(11.9, 100.0), 0.15, 0.03));
        assert!(inside_cone(&cf(-11.9, 100.0), 0.15, 0.03));
        assert!(!inside_cone(&cf(12.1, 100.0), 0.15, 0.03));
        assert!(!inside_cone(&cf(-12.1, 100.0), 0.15, 0.03));
        // inside mu but outside mu - eps: the predictor fires before the wheel slips
        assert!(!inside_cone(&cf(14.0, 100.0), 0.15, 0.03));
        // Eq. 24: no support, no friction
        assert!(!inside_cone(&cf(0.0, 0.0), 0.15, 0.03));
        assert!(!inside_cone(&cf(0.0, -5.0), 0.15, 0.03));
    }

    #[test]
    fn the_filter_passes_a_step_at_its_cut_off_and_0_passes_through() {
        let mut f = ContactFilter::default();
        let zero = [cf(0.0, 100.0); 2];
        let step = [cf(20.0, 100.0); 2];
        assert_eq!(
            f.update(zero, 10.0, 0.001),
            zero,
            "starts at the first estimate"
        );
        // first order at 10 Hz: 1 - e^-1 of a step after one time constant, 1 / (2 pi 10) s
        let mut out = zero;
        for _ in 0..16 {
            out = f.update(step, 10.0, 0.001);
        }
        let expect = 20.0 * (1.0 - (-std::f64::consts::TAU * 10.0 * 0.016f64).exp());
        assert!((out[0].friction_n - expect).abs() < 1e-9, "{out:?}");
        assert_eq!(out[1].normal_n, 100.0);
        // +-20 N alternating each tick (noise at 500 Hz) is cut by a / (2 - a) = 0.031 once the
        // step has decayed: +-0.63 N
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let n = if k % 2 == 0 { 20.0 } else { -20.0 };
            let out = f.update([cf(n, 100.0); 2], 10.0, 0.001)[0].friction_n;
            if k >= 1000 {
                worst = worst.max(out.abs());
            }
        }
        assert!(worst < 0.7, "{worst}");
        let mut off = ContactFilter::default();
        assert_eq!(off.update(zero, 0.0, 0.001), zero);
        assert_eq!(off.update(step, 0.0, 0.001), step);
    }

    #[test]
    fn either_wheel_fires_the_flag() {
        assert!(!predict_slip(
            &[cf(5.0, 100.0), cf(-5.0, 100.0)],
            0.15,
            0.03
        ));
        assert!(predict_slip(
            &[cf(5.0, 100.0), cf(-13.0, 100.0)],
            0.15,
            0.03
        ));
        assert_eq!(cf(-15.0, 100.0).friction_ratio(), Some(0.15));
        assert_eq!(cf(1.0, 4.0).friction_ratio(), None, "unloaded: no ratio");
    }
}
