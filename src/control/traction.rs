//! Traction control, beyond the paper: a wheel that slips anyway has its torque limited until
//! it grips again.
//!
//! Reads: each wheel's torque from Eq. 22, the wheel's slip as the estimator sees it (its
//! odometry minus the torso's estimated speed, m/s), the time step. Emits: the wheel torques
//! to command and whether each was limited.
//!
//! The paper's predictor acts before the cone is left, on the friction it assumes; a patch
//! more slippery than assumed, a push or a mu slider dragged down live still make a wheel
//! slip, and then the speed loop keeps raising f_x against a saturated contact, Eq. 22 turns
//! that into more wheel torque, and the wheel spins up. As wheeled robots' and cars'
//! traction control does (which needs no friction model), the torque's magnitude is capped:
//! at the torque of the tick the slip was seen, cut by [`CUT_PER_S`] while the wheel still
//! slips (the torque falls below what the ground transmits, and the wheel's spin decays
//! onto the ground speed), then raised by [`RESTORE_NM_PER_S`] once it grips, until the cap
//! no longer binds. `slip.traction = false` is the paper's behaviour.

/// While slipping, the cap decays as exp(-CUT_PER_S t): halved in 23 ms, about the time a
/// slipping wheel's spin takes to decay onto the ground speed on ice (the wheel's inertia is
/// 0.0225 kg m^2 against a friction torque of about 5 N m at mu = 0.15).
pub const CUT_PER_S: f64 = 30.0;
/// Once gripping, the cap rises by this much per second (N m/s): back to a standing robot's
/// wheel torque within about 0.1 s, slowly enough not to slip again at once.
pub const RESTORE_NM_PER_S: f64 = 100.0;

/// A wheel spinning up: slip beyond this engages the cap (m/s). Well above the creep of a
/// gripping wheel on ice (up to 0.1 m/s while the lean mode swings), which the cap must leave
/// alone: cutting the torque there loses the balance the wheel torque keeps.
pub const ENGAGE_MPS: f64 = 0.25;
/// Below this slip the cap is restored (m/s): the estimator's slip gate.
pub const RELEASE_MPS: f64 = super::estimator::SLIP_GATE_MPS;

/// One wheel's traction state: the torque cap while active (N m).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Traction {
    pub cap_nm: Option<f64>,
}

impl Traction {
    /// The torque to command for Eq. 22's `tau_nm` given the wheel's slip, and whether it was
    /// limited. Above [`ENGAGE_MPS`] the cap is cut; between [`RELEASE_MPS`] and that it holds
    /// (a wheel creeping on ice keeps the torque it balances with); below, it is restored.
    pub fn limit(&mut self, tau_nm: f64, slip_mps: f64, dt_s: f64) -> (f64, bool) {
        let slip = slip_mps.abs();
        let cap = match self.cap_nm {
            None if slip <= ENGAGE_MPS => return (tau_nm, false),
            None => tau_nm.abs(),
            Some(c) if slip > ENGAGE_MPS => c * (-CUT_PER_S * dt_s).exp(),
            Some(c) if slip > RELEASE_MPS => c,
            Some(c) => c + RESTORE_NM_PER_S * dt_s,
        };
        if slip <= RELEASE_MPS && cap >= tau_nm.abs() {
            self.cap_nm = None;
            return (tau_nm, false);
        }
        self.cap_nm = Some(cap);
        (tau_nm.clamp(-cap, cap), true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gripping_wheels_are_left_alone() {
        let mut t = Traction::default();
        for _ in 0..100 {
            assert_eq!(
                t.limit(20.0, 0.1, 0.001),
                (20.0, false),
                "creep is left alone"
            );
        }
    }

    /// Slipping: the cap starts at the torque of the first slipping tick and decays; gripping
    /// again, it rises at the restore rate until it no longer binds.
    #[test]
    fn the_cap_falls_while_slipping_and_recovers_after() {
        let dt = 0.001;
        let mut t = Traction::default();
        assert_eq!(t.limit(-20.0, -0.5, dt), (-20.0, true));
        // 23 ms of slip halve it; Eq. 22 asking for more does not raise it
        let mut tau = 0.0;
        for _ in 0..23 {
            tau = t.limit(-40.0, -0.5, dt).0;
        }
        assert!(
            (tau + 20.0 * (-CUT_PER_S * 0.023).exp()).abs() < 1e-9,
            "{tau}"
        );
        assert!((tau + 10.0).abs() < 0.1, "about half: {tau}");
        // creeping (between release and engage): the cap holds
        assert_eq!(t.limit(-40.0, -0.1, dt).0, tau);
        // gripping: +0.1 N m per tick, released once the command fits under the cap
        let (tau, limited) = t.limit(-15.0, 0.01, dt);
        assert!(limited && (tau + 10.0 * 1.0).abs() < 0.2);
        let mut ticks = 1;
        while t.limit(-15.0, 0.01, dt).1 {
            ticks += 1;
        }
        assert!((45..=55).contains(&ticks), "released after {ticks} ticks");
        assert_eq!(t.cap_nm, None);
    }
}
