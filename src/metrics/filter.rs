//! The chattering metric's filter.

/// A second-order Butterworth high-pass filter, by the bilinear transform with the cut-off
/// pre-warped (direct form I). It starts as if its first input had always been there, so a
/// constant input gives exactly 0 and the run's first torque is no step.
#[derive(Debug, Clone, Copy, Default)]
pub struct HighPass {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
    started: bool,
}

impl HighPass {
    pub fn new(cutoff_hz: f64, dt_s: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz * dt_s).tan();
        let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
        HighPass {
            b: [norm, -2.0 * norm, norm],
            a: [
                2.0 * (k * k - 1.0) * norm,
                (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
            ],
            ..Default::default()
        }
    }

    pub fn filter(&mut self, x: f64) -> f64 {
        if !self.started {
            self.x = [x, x];
            self.started = true;
        }
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::CHATTER_CUTOFF_HZ;

    /// The mean square of a unit sine at `f_hz` after the chattering filter's transient.
    fn passed_power(f_hz: f64) -> f64 {
        let dt = 1e-3;
        let mut hp = HighPass::new(CHATTER_CUTOFF_HZ, dt);
        let n = 4000;
        let ys: Vec<f64> = (0..n)
            .map(|k| hp.filter((std::f64::consts::TAU * f_hz * k as f64 * dt).sin()))
            .collect();
        ys[1000..].iter().map(|y| y * y).sum::<f64>() / (n - 1000) as f64
    }

    #[test]
    fn the_chatter_filter_passes_switching_and_stops_the_manoeuvre() {
        // a unit sine has mean square 0.5; a 2nd-order Butterworth gives |H|^2 =
        // 1 / (1 + (fc/f)^4): 0.9985 at 100 Hz, 0.5 at the cut-off, 1e-4 at 2 Hz
        assert!((passed_power(100.0) - 0.5 * 0.9985).abs() < 0.01);
        assert!((passed_power(CHATTER_CUTOFF_HZ) - 0.25).abs() < 0.02);
        assert!(passed_power(2.0) < 0.5 * 2e-4);
        // a constant input gives 0 from the first sample on
        let mut hp = HighPass::new(CHATTER_CUTOFF_HZ, 1e-3);
        assert!((0..100).all(|_| hp.filter(45.0) == 0.0));
    }
}
