//! Ask/tell optimisers for the tuner, and CMA-ES behind the trait.
//!
//! [`Cmaes`] follows Hansen's reference implementation `purecma.py` and "The CMA Evolution
//! Strategy: A Tutorial" (Hansen 2016, arXiv:1604.00772) equation by equation; the equation
//! numbers below are the tutorial's. Positive recombination weights only (the tutorial's
//! default before its active variant), the covariance decomposed every generation (the
//! tuner's dimensions are a handful).
//!
//! Why not the `cmaes` crate: cmaes 0.2.2 brings a second nalgebra (0.33), statrs and rand
//! 0.8 into the build (CI time is a tracked goal), and it has no ask/tell interface, so a
//! generation could not run through the workbench's own run pool with a history whose order
//! does not depend on the threads.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// An ask/tell optimiser minimising a cost: `ask` a generation of candidates, evaluate them
/// anywhere in any order, `tell` their costs in the order asked.
pub trait Optimiser {
    /// The next generation's candidates.
    fn ask(&mut self) -> Vec<Vec<f64>>;
    /// The costs of the last asked candidates, in their order (lower is better).
    fn tell(&mut self, costs: &[f64]);
    /// The distribution's mean: the current estimate of the optimum.
    fn mean(&self) -> &[f64];
    /// The overall step size.
    fn sigma(&self) -> f64;
    /// Candidates per generation.
    fn population(&self) -> usize;
}

/// CMA-ES strategy parameters for dimension n (tutorial, Table 1 and Eq. 49-58).
#[derive(Debug, Clone)]
pub struct CmaesParams {
    pub n: usize,
    /// lambda, the population: 4 + floor(3 ln n) (Eq. 48).
    pub lambda: usize,
    /// mu = floor(lambda / 2): the parents.
    pub mu: usize,
    /// w_i = ln((lambda + 1) / 2) - ln i for i <= mu, normalised to sum 1 (Eq. 49, 53).
    pub weights: Vec<f64>,
    /// mu_eff = 1 / sum w_i^2.
    pub mu_eff: f64,
    /// c_sigma = (mu_eff + 2) / (n + mu_eff + 5) (Eq. 55).
    pub c_sigma: f64,
    /// d_sigma = 1 + 2 max(0, sqrt((mu_eff - 1) / (n + 1)) - 1) + c_sigma (Eq. 55).
    pub d_sigma: f64,
    /// c_c = (4 + mu_eff / n) / (n + 4 + 2 mu_eff / n) (Eq. 56).
    pub c_c: f64,
    /// c_1 = 2 / ((n + 1.3)^2 + mu_eff) (Eq. 57).
    pub c_1: f64,
    /// c_mu = min(1 - c_1, 2 (mu_eff - 2 + 1 / mu_eff) / ((n + 2)^2 + mu_eff)) (Eq. 58).
    pub c_mu: f64,
    /// E||N(0, I)|| ~ sqrt(n) (1 - 1 / (4 n) + 1 / (21 n^2)).
    pub chi_n: f64,
}

impl CmaesParams {
    pub fn new(n: usize) -> Self {
        let nf = n as f64;
        let lambda = 4 + (3.0 * nf.ln()).floor() as usize;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        CmaesParams {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
        }
    }
}

/// CMA-ES: a Gaussian N(m, sigma^2 C) adapted from the ranked candidates of each generation.
pub struct Cmaes {
    pub params: CmaesParams,
    mean: Vec<f64>,
    sigma: f64,
    /// The covariance C and its decomposition C = B D^2 B^T (columns of B, diagonal D).
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    /// Evolution paths p_sigma and p_c.
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    /// Generations told so far.
    generation: u64,
    rng: ChaCha8Rng,
    /// The last asked candidates, waiting for their costs.
    asked: Vec<DVector<f64>>,
}

impl Cmaes {
    /// Starts at `mean` with step size `sigma` (C = I), sampling from a ChaCha8 stream seeded
    /// by `seed`.
    pub fn new(mean: &[f64], sigma: f64, seed: u64) -> Self {
        let n = mean.len();
        Cmaes {
            params: CmaesParams::new(n.max(1)),
            mean: mean.to_vec(),
            sigma,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            asked: Vec::new(),
        }
    }

    /// One standard normal number (Box-Muller's cosine branch).
    fn normal(&mut self) -> f64 {
        crate::hardware::standard_normal(&mut self.rng)
    }

    /// C^(-1/2) = B D^-1 B^T.
    fn inv_sqrt_c(&self) -> DMatrix<f64> {
        let d_inv = DMatrix::from_diagonal(&self.d.map(|d| 1.0 / d));
        &self.b * d_inv * self.b.transpose()
    }
}

impl Optimiser for Cmaes {
    /// x_k = m + sigma B D z_k, z_k ~ N(0, I) (Eq. 38-40).
    fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.mean.len();
        let m = DVector::from_column_slice(&self.mean);
        let bd = &self.b * DMatrix::from_diagonal(&self.d);
        self.asked = (0..self.params.lambda)
            .map(|_| {
                let z = DVector::from_iterator(n, (0..n).map(|_| self.normal()));
                &m + self.sigma * (&bd * z)
            })
            .collect();
        self.asked.iter().map(|x| x.as_slice().to_vec()).collect()
    }

    fn tell(&mut self, costs: &[f64]) {
        assert_eq!(
            costs.len(),
            self.asked.len(),
            "one cost per asked candidate"
        );
        let p = self.params.clone();
        let n = self.mean.len();
        let nf = n as f64;
        // rank by cost (ties by index, so the order never depends on anything else)
        let mut order: Vec<usize> = (0..costs.len()).collect();
        order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
        let old = DVector::from_column_slice(&self.mean);
        // y_i = (x_i:lambda - m) / sigma; <y>_w = sum w_i y_i (Eq. 41-42)
        let ys: Vec<DVector<f64>> = order[..p.mu]
            .iter()
            .map(|&k| (&self.asked[k] - &old) / self.sigma)
            .collect();
        let y_w = ys
            .iter()
            .zip(&p.weights)
            .fold(DVector::zeros(n), |acc, (y, w)| acc + y * *w);
        // m <- m + c_m sigma <y>_w, c_m = 1 (Eq. 41)
        let new = &old + self.sigma * &y_w;
        self.mean = new.as_slice().to_vec();
        // p_sigma <- (1 - c_sigma) p_sigma + sqrt(c_sigma (2 - c_sigma) mu_eff) C^-1/2 <y>_w
        // (Eq. 43)
        let cs = p.c_sigma;
        self.p_sigma = (1.0 - cs) * &self.p_sigma
            + (cs * (2.0 - cs) * p.mu_eff).sqrt() * (self.inv_sqrt_c() * &y_w);
        self.generation += 1;
        // h_sigma: stall p_c while ||p_sigma|| is large (after Eq. 45)
        let ps_norm = self.p_sigma.norm();
        let h_sigma = ps_norm / (1.0 - (1.0 - cs).powi(2 * self.generation as i32)).sqrt()
            < (1.4 + 2.0 / (nf + 1.0)) * p.chi_n;
        let h = f64::from(u8::from(h_sigma));
        // p_c <- (1 - c_c) p_c + h_sigma sqrt(c_c (2 - c_c) mu_eff) <y>_w (Eq. 45)
        let cc = p.c_c;
        self.p_c = (1.0 - cc) * &self.p_c + h * (cc * (2.0 - cc) * p.mu_eff).sqrt() * &y_w;
        // C <- (1 + c_1 delta(h) - c_1 - c_mu sum w) C + c_1 p_c p_c^T
        //      + c_mu sum w_i y_i y_i^T, delta(h) = (1 - h) c_c (2 - c_c) (Eq. 47)
        let delta_h = (1.0 - h) * cc * (2.0 - cc);
        let w_sum: f64 = p.weights.iter().sum();
        let mut c = (1.0 + p.c_1 * delta_h - p.c_1 - p.c_mu * w_sum) * &self.c
            + p.c_1 * (&self.p_c * self.p_c.transpose());
        for (y, w) in ys.iter().zip(&p.weights) {
            c += p.c_mu * *w * (y * y.transpose());
        }
        // keep C exactly symmetric
        self.c = 0.5 * (&c + c.transpose());
        // sigma <- sigma exp(c_sigma / d_sigma (||p_sigma|| / E||N(0, I)|| - 1)) (Eq. 44)
        self.sigma *= ((cs / p.d_sigma) * (ps_norm / p.chi_n - 1.0)).exp();
        // C = B D^2 B^T (eigenvalues floored so D stays positive)
        let eig = SymmetricEigen::new(self.c.clone());
        self.b = eig.eigenvectors;
        self.d = eig.eigenvalues.map(|v| v.max(1e-300).sqrt());
        self.asked.clear();
    }

    fn mean(&self) -> &[f64] {
        &self.mean
    }

    fn sigma(&self) -> f64 {
        self.sigma
    }

    fn population(&self) -> usize {
        self.params.lambda
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `opt` on `f` until the best cost is below `target` or `max_evals` are spent;
    /// returns (evaluations, best cost).
    fn minimise(
        opt: &mut dyn Optimiser,
        f: impl Fn(&[f64]) -> f64,
        target: f64,
        max_evals: usize,
    ) -> (usize, f64) {
        let mut evals = 0;
        let mut best = f64::INFINITY;
        while evals < max_evals && best > target {
            let xs = opt.ask();
            let costs: Vec<f64> = xs.iter().map(|x| f(x.as_slice())).collect();
            evals += costs.len();
            best = costs.iter().copied().fold(best, f64::min);
            opt.tell(&costs);
        }
        (evals, best)
    }

    #[test]
    fn the_default_strategy_parameters_are_the_tutorials() {
        let p = CmaesParams::new(4);
        assert_eq!((p.lambda, p.mu), (8, 4));
        assert!((p.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p.weights.windows(2).all(|w| w[0] > w[1]));
        // worked out by hand from Eq. 49 and 55-57 (w_i = ln 4.5 - ln i, normalised)
        assert!((p.mu_eff - 2.600178826).abs() < 1e-8, "{}", p.mu_eff);
        assert!((p.c_sigma - 0.396561027).abs() < 1e-8, "{}", p.c_sigma);
        assert!((p.c_1 - 0.065167427).abs() < 1e-8, "{}", p.c_1);
        assert!(p.c_1 + p.c_mu <= 1.0);
        assert_eq!(CmaesParams::new(10).lambda, 10);
    }

    #[test]
    fn converges_on_a_sphere() {
        let f = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
        let mut opt = Cmaes::new(&[3.0, -2.0, 1.0, 4.0, -1.0], 1.0, 1);
        // measured: 952 evaluations with this seed, 784 to 992 over seeds 0 to 29
        let (evals, best) = minimise(&mut opt, f, 1e-10, 1200);
        assert!(best <= 1e-10, "best {best} after {evals}");
    }

    /// An ellipsoid of condition 1e4, rotated so that no axis is a coordinate: what separates
    /// a learned covariance from a coordinate-wise search.
    #[test]
    fn converges_on_a_rotated_ill_conditioned_ellipsoid() {
        let n = 4;
        // a fixed rotation: the Q of a QR decomposition of a fixed matrix
        let a = DMatrix::from_fn(n, n, |i, j| {
            ((i * 7 + j * 3) % 5) as f64 + if i == j { 2.0 } else { 0.0 }
        });
        let q = a.qr().q();
        let f = move |x: &[f64]| {
            let y = &q * DVector::from_column_slice(x);
            (0..n)
                .map(|i| 1e4f64.powf(i as f64 / (n - 1) as f64) * y[i] * y[i])
                .sum::<f64>()
        };
        let mut opt = Cmaes::new(&[1.0; 4], 0.5, 2);
        // measured: 1,200 evaluations with this seed, 1,080 to 1,400 over seeds 0 to 29
        let (evals, best) = minimise(&mut opt, f, 1e-10, 1800);
        assert!(best <= 1e-10, "best {best} after {evals}");
    }

    #[test]
    fn converges_on_rosenbrock() {
        let f = |x: &[f64]| {
            x.windows(2)
                .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
                .sum::<f64>()
        };
        let mut opt = Cmaes::new(&[0.0; 4], 0.5, 3);
        // measured: 1,232 evaluations with this seed, 1,184 to 2,408 over seeds 0 to 29 (the
        // local minimum near (-1, 1, 1, 1) is escaped by all of them)
        let (evals, best) = minimise(&mut opt, f, 1e-8, 2500);
        assert!(best <= 1e-8, "best {best} after {evals}");
        assert!(
            opt.mean().iter().all(|v| (v - 1.0).abs() < 1e-2),
            "{:?}",
            opt.mean()
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_sequence() {
        let run = |seed| {
            let mut opt = Cmaes::new(&[1.0, 2.0, 3.0], 0.3, seed);
            let mut all = Vec::new();
            for _ in 0..5 {
                let xs = opt.ask();
                let costs: Vec<f64> = xs.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
                opt.tell(&costs);
                all.extend(xs);
            }
            all
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }
}
