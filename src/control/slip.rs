//! Slippage predictor, Eq. 23-26.
//!
//! Reads: each leg's contact force (F, N) estimated by Eq. 11 from the commanded wrench and
//! the measured motion (there is no force sensor), mu and eps. Emits: one boolean per tick,
//! true when either wheel's demanded force leaves the shrunken cone
//! -(mu - eps) N <= F <= (mu - eps) N, or N <= 0 (Eq. 24). The lateral force S is not
//! considered, as in the paper (Eq. 25).

use crate::model::leg::ContactForce;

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
