//! Leg dynamics of the paper, Eq. 8-11, for one wheel-leg in its sagittal plane.
//!
//! The leg's plane (the paper's Fig. 2): x forward, y up, z lateral; angles count
//! counter-clockwise from x towards y. The chain starts at the wheel, the floating base:
//! link 0 the wheel (mass m0, radius r), link 1 the crus (L1, m1), link 2 the thigh (L2, m2).
//! q = (theta1 wheel joint, theta2 knee, theta3 hip); theta0 is the wheel's own angle, so
//! theta0 + theta1 is the crus' absolute angle and theta0 + theta1 + theta2 the thigh's.
//! W = (f_x, f_y, n_z) is the wrench the leg applies to the torso at the hip.
//!
//! The paper's M, C, G (Eq. 8, 10) and Eq. 11 take the links as thin uniform rods: the centre of
//! mass at mid-length, the inertia m L^2 / 12 about it. Generalised here (issue 24: a robot
//! from CAD has CoMs anywhere in its links) to a link of any mass distribution in the leg
//! plane, [`LinkMass`]: its CoM at a distance d from its proximal joint in the chain (the axle
//! for the crus, the knee for the thigh) and at an angle delta off the link's axis, and its
//! inertia J about that joint. Each of the paper's terms keeps its form with L_i replaced by
//! the rod length 2 d_i in the CoM's moments, theta by theta + delta_i in their angles, and
//! m_i L_i^2 / 3 by J_i; the paper's rods are the case d = L / 2, delta = 0, J = m L^2 / 3
//! ([`LinkMass::rod`]), for which the expressions are the paper's operation by operation.
//! The model takes each link's own J from the robot's description (for the paper's robot its
//! 3 cm cylinders': 0.27 % above the rods' value; J enters M only, which the controller uses in
//! G_theta0'' alone, left out: `control::solver`) and the wheel's CoM on its axle.

/// A round-numbered leg for the model's and the controller's unit tests: 0.5 m links, a 2 kg
/// wheel of 0.15 m, 1 kg links.
#[cfg(test)]
pub(crate) const TEST_LEG: LegParams = LegParams {
    l1_m: 0.5,
    l2_m: 0.5,
    m0_kg: 2.0,
    m1_kg: 1.0,
    m2_kg: 1.0,
    crus: LinkMass::rod(0.5, 1.0),
    thigh: LinkMass::rod(0.5, 1.0),
    wheel_radius_m: 0.15,
    g_mps2: 9.81,
};

/// A leg link's mass distribution in the leg plane, about its proximal joint in the chain
/// (the axle for the crus, the knee for the thigh).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkMass {
    /// Twice the CoM's distance d from the proximal joint (m): the length of the uniform rod
    /// with this CoM (the paper's links: their length).
    pub rod_m: f64,
    /// The CoM's angle off the link's axis, counter-clockwise in the leg plane (rad); 0 on it.
    pub offset_rad: f64,
    /// The inertia about the proximal joint, about the lateral axis (kg m^2): I_CoM + m d^2.
    pub about_joint_kgm2: f64,
}

impl LinkMass {
    /// The paper's thin uniform rod of `length_m` and `mass_kg`: J = m L^2 / 3.
    pub const fn rod(length_m: f64, mass_kg: f64) -> Self {
        LinkMass {
            rod_m: length_m,
            offset_rad: 0.0,
            about_joint_kgm2: length_m * length_m * mass_kg / 3.0,
        }
    }

    /// A link whose CoM sits `along_m` from the proximal joint towards the distal one and
    /// `across_m` to the side (counter-clockwise in the leg plane), with `inertia_com_kgm2`
    /// about its CoM.
    pub fn from_com(along_m: f64, across_m: f64, mass_kg: f64, inertia_com_kgm2: f64) -> Self {
        let d = along_m.hypot(across_m);
        LinkMass {
            rod_m: 2.0 * d,
            offset_rad: across_m.atan2(along_m),
            about_joint_kgm2: inertia_com_kgm2 + mass_kg * d * d,
        }
    }
}

/// Constant parameters of one leg (the paper's L1, L2, m0, m1, m2, r).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegParams {
    /// Crus length L1 (m).
    pub l1_m: f64,
    /// Thigh length L2 (m).
    pub l2_m: f64,
    /// Wheel mass m0 (kg).
    pub m0_kg: f64,
    /// Crus mass m1 (kg).
    pub m1_kg: f64,
    /// Thigh mass m2 (kg).
    pub m2_kg: f64,
    /// The crus' mass distribution about the axle.
    pub crus: LinkMass,
    /// The thigh's mass distribution about the knee.
    pub thigh: LinkMass,
    /// Wheel radius r (m).
    pub wheel_radius_m: f64,
    /// Gravity g (m/s^2), positive.
    pub g_mps2: f64,
}

/// Joint positions and rates of one leg in the paper's coordinates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LegJoints {
    /// theta0 + theta1: the crus' absolute angle from forward (rad).
    pub th01_rad: f64,
    /// theta2: the knee angle, thigh relative to crus (rad).
    pub th2_rad: f64,
    /// theta0': the wheel's absolute rate (rad/s); rolling forward makes it negative.
    pub dth0_radps: f64,
    /// theta1': wheel-joint rate, crus relative to wheel (rad/s).
    pub dth1_radps: f64,
    /// theta2': knee rate (rad/s).
    pub dth2_radps: f64,
}

impl LegJoints {
    /// theta0' + theta1': the crus' absolute rate (rad/s).
    pub fn dth01_radps(&self) -> f64 {
        self.dth0_radps + self.dth1_radps
    }
    /// theta0 + theta1 + theta2: the thigh's absolute angle (rad).
    pub fn th012_rad(&self) -> f64 {
        self.th01_rad + self.th2_rad
    }
}

/// A 3x3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// Eq. 8's inertia matrix M(q), with the OCR defect fixed (M22 = L2^2 m2 / 3), generalised
/// ([`LinkMass`]: m_i L_i^2 / 3 is J_i, the thigh's CoM term takes its rod length and offset).
/// Row and column 3 (the hip) are zero: the hip joint carries no leg mass beyond it.
pub fn mass_matrix(p: &LegParams, q: &LegJoints) -> Mat3 {
    let (l1, m2) = (p.l1_m, p.m2_kg);
    let (j1, j2) = (p.crus.about_joint_kgm2, p.thigh.about_joint_kgm2);
    let l2 = p.thigh.rod_m;
    let c2 = (q.th2_rad + p.thigh.offset_rad).cos();
    let m11 = j1 + l1 * l1 * m2 + j2 + l1 * l2 * m2 * c2;
    let m12 = j2 + l1 * l2 * m2 * c2 / 2.0;
    let m22 = j2;
    [[m11, m12, 0.0], [m12, m22, 0.0], [0.0, 0.0, 0.0]]
}

/// Eq. 8's Coriolis and centrifugal vector C(q, q'), as docs/paper-notes.md (Eq. 8) reads it,
/// generalised ([`LinkMass`]: the thigh's rod length and CoM offset).
pub fn coriolis(p: &LegParams, q: &LegJoints) -> [f64; 3] {
    let k = p.l1_m * p.thigh.rod_m * p.m2_kg * (q.th2_rad + p.thigh.offset_rad).sin();
    let (d01, d2) = (q.dth01_radps(), q.dth2_radps);
    [
        -k * (q.dth0_radps * d2 + q.dth1_radps * d2) - k * d2 * d2 / 2.0,
        k * d01 * d01 / 2.0,
        0.0,
    ]
}

/// Eq. 9: the hip's Jacobian, rows d(x, y, torso angle)/d(theta1, theta2, theta3).
pub fn jacobian(p: &LegParams, q: &LegJoints) -> Mat3 {
    let (s01, c01) = q.th01_rad.sin_cos();
    let (s012, c012) = q.th012_rad().sin_cos();
    let (l1, l2) = (p.l1_m, p.l2_m);
    [
        [-l1 * s01 - l2 * s012, -l2 * s012, 0.0],
        [l1 * c01 + l2 * c012, l2 * c012, 0.0],
        [1.0, 1.0, 1.0],
    ]
}

/// The hip's position relative to the wheel axle in the leg plane (m): the kinematics Eq. 9
/// differentiates.
pub fn hip_in_wheel_m(p: &LegParams, q: &LegJoints) -> [f64; 2] {
    let (s01, c01) = q.th01_rad.sin_cos();
    let (s012, c012) = q.th012_rad().sin_cos();
    [p.l1_m * c01 + p.l2_m * c012, p.l1_m * s01 + p.l2_m * s012]
}

/// The rate of [`hip_in_wheel_m`] (m/s).
pub fn hip_rate_in_wheel_mps(p: &LegParams, q: &LegJoints) -> [f64; 2] {
    // Eq. 9's J times (theta0' + theta1', theta2')
    let j = jacobian(p, q);
    let (d01, d2) = (q.dth01_radps(), q.dth2_radps);
    [j[0][0] * d01 + j[0][1] * d2, j[1][0] * d01 + j[1][1] * d2]
}

/// Eq. 10's G-hat, split into its three parts so the torque solver can weigh them separately.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GHat {
    /// G_g: gravity (N m).
    pub gravity: [f64; 3],
    /// G_a: the floating base's forward acceleration a (N m). Printed as "G_a2" for the second
    /// row: read G_a1 (docs/paper-notes.md, Eq. 10).
    pub base_accel: [f64; 3],
    /// G_theta0'': the wheel's angular acceleration (N m).
    pub wheel_accel: [f64; 3],
}

impl GHat {
    /// G_g + G_a + G_theta0'' (Eq. 10).
    pub fn total(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.gravity[i] + self.base_accel[i] + self.wheel_accel[i])
    }
}

/// Eq. 10: G-hat for base acceleration `a_mps2` (the wheel axle's forward acceleration) and
/// wheel angular acceleration `ddth0_radps2`; generalised ([`LinkMass`]: each CoM's moment at
/// its rod length and offset angle).
pub fn g_hat(p: &LegParams, q: &LegJoints, a_mps2: f64, ddth0_radps2: f64) -> GHat {
    let (s01, c01) = q.th01_rad.sin_cos();
    let (s1, c1) = (q.th01_rad + p.crus.offset_rad).sin_cos();
    let (s2, c2) = (q.th012_rad() + p.thigh.offset_rad).sin_cos();
    let (l1, m1, m2) = (p.l1_m, p.m1_kg, p.m2_kg);
    let (r1, r2) = (p.crus.rod_m, p.thigh.rod_m);
    let m = mass_matrix(p, q);
    GHat {
        gravity: [
            (r1 * m1 * c1 / 2.0 + l1 * m2 * c01 + r2 * m2 * c2 / 2.0) * p.g_mps2,
            r2 * m2 * c2 / 2.0 * p.g_mps2,
            0.0,
        ],
        base_accel: [
            -(r1 * m1 * s1 / 2.0 + l1 * m2 * s01 + r2 * m2 * s2 / 2.0) * a_mps2,
            -r2 * m2 * s2 / 2.0 * a_mps2,
            0.0,
        ],
        wheel_accel: [m[0][0] * ddth0_radps2, m[1][0] * ddth0_radps2, 0.0],
    }
}

/// Eq. 8 solved for the joint torques: tau = M q'' + C + G + J^T W.
pub fn inverse_dynamics(
    p: &LegParams,
    q: &LegJoints,
    ddq: [f64; 3],
    a_mps2: f64,
    ddth0_radps2: f64,
    w: [f64; 3],
) -> [f64; 3] {
    let m = mass_matrix(p, q);
    let c = coriolis(p, q);
    let g = g_hat(p, q, a_mps2, ddth0_radps2).total();
    let jtw = jacobian_transpose_times(&jacobian(p, q), w);
    std::array::from_fn(|i| {
        m[i][0] * ddq[0] + m[i][1] * ddq[1] + m[i][2] * ddq[2] + c[i] + g[i] + jtw[i]
    })
}

/// J^T W.
pub fn jacobian_transpose_times(j: &Mat3, w: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| j[0][i] * w[0] + j[1][i] * w[1] + j[2][i] * w[2])
}

/// A ground force on a wheel: F forward (friction) and N up (support), in N. Eq. 11's
/// estimate, or the engine's measurement.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactForce {
    pub friction_n: f64,
    pub normal_n: f64,
}

/// Below this normal force (N) a wheel counts as unloaded: its |F|/N is undefined, and it is
/// left out of the friction and slip metrics. 5 N is 1 % of the robot's weight (48 kg): the
/// engine's normal force of a resting wheel never falls below it, while a wheel lifting off
/// passes through it within a tick or two.
pub const CONTACT_MIN_N: f64 = 5.0;

impl ContactForce {
    /// Whether the wheel bears load: N above [`CONTACT_MIN_N`].
    pub fn bears_load(&self) -> bool {
        self.normal_n > CONTACT_MIN_N
    }

    /// |F| / N, the friction the wheel uses or demands; `None` while it bears no load. The one
    /// definition of the ratio (metrics, trace, Rerun, plots).
    pub fn friction_ratio(&self) -> Option<f64> {
        self.bears_load()
            .then(|| self.friction_n.abs() / self.normal_n)
    }
}

/// Eq. 11, re-derived: the ground force on the wheel from Newton's law for the whole leg
/// (wheel, crus, thigh), given the leg's wrench on the torso `hip_force_n` = (IF_x, IF_z).
///
/// Departure from the printed equation (docs/paper-notes.md, Eq. 11): summing m_i times each link's CoM
/// acceleration (crus CoM at L1/2, thigh CoM at L1 + L2/2; generalised to [`LinkMass`]'s
/// CoMs, the crus' CoM and the knee then at different angles), the (theta0' + theta1')^2 term
/// carries no "/2" in F or N, the theta2'' term in F carries "/2", and the OCR's "26958" in N
/// is "+ IF_z". The wheel axle is assumed not to accelerate vertically (flat ground).
/// `ddth01` is theta0'' + theta1'' and `ddth2` is theta2''.
pub fn contact_force(
    p: &LegParams,
    q: &LegJoints,
    a_mps2: f64,
    ddth01_radps2: f64,
    ddth2_radps2: f64,
    hip_force_n: [f64; 2],
) -> ContactForce {
    let (s01, c01) = q.th01_rad.sin_cos();
    let (s1, c1) = (q.th01_rad + p.crus.offset_rad).sin_cos();
    let (s2, c2) = (q.th012_rad() + p.thigh.offset_rad).sin_cos();
    let (l1, m0, m1, m2) = (p.l1_m, p.m0_kg, p.m1_kg, p.m2_kg);
    let (d01, d2) = (q.dth01_radps(), q.dth2_radps);
    let d012 = d01 + d2;
    let dd012 = ddth01_radps2 + ddth2_radps2;
    // First moments about the axle: the crus' CoM, the knee (carrying the thigh's mass), the
    // thigh's CoM about the knee; each at its own angle. A crus with its CoM on its axis
    // shares the knee's angle: the two are one term, as the paper groups them (its traces
    // stay bit for bit).
    let (k1, k_knee) = if p.crus.offset_rad == 0.0 {
        (p.crus.rod_m * m1 / 2.0 + l1 * m2, 0.0)
    } else {
        (p.crus.rod_m * m1 / 2.0, l1 * m2)
    };
    let k2 = p.thigh.rod_m * m2 / 2.0;
    let friction_n = (m0 + m1 + m2) * a_mps2
        - k1 * (s1 * ddth01_radps2 + c1 * d01 * d01)
        - k_knee * (s01 * ddth01_radps2 + c01 * d01 * d01)
        - k2 * (s2 * dd012 + c2 * d012 * d012)
        + hip_force_n[0];
    let normal_n = (m0 + m1 + m2) * p.g_mps2
        + k1 * (c1 * ddth01_radps2 - s1 * d01 * d01)
        + k_knee * (c01 * ddth01_radps2 - s01 * d01 * d01)
        + k2 * (c2 * dd012 - s2 * d012 * d012)
        + hip_force_n[1];
    ContactForce {
        friction_n,
        normal_n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The crus' and thigh's CoMs (along the link from its proximal joint, across it
    /// counter-clockwise) and inertias about them: off the links' axes and not at their
    /// middles, as in a robot from CAD, so that the checks below cover the generalisation.
    const CRUS_COM: (f64, f64, f64) = (0.22, 0.03, 0.031);
    const THIGH_COM: (f64, f64, f64) = (0.2, -0.04, 0.017);

    fn params() -> LegParams {
        LegParams {
            l1_m: 0.5,
            l2_m: 0.45,
            m0_kg: 2.0,
            m1_kg: 1.0,
            m2_kg: 1.3,
            crus: LinkMass::from_com(CRUS_COM.0, CRUS_COM.1, 1.0, CRUS_COM.2),
            thigh: LinkMass::from_com(THIGH_COM.0, THIGH_COM.1, 1.3, THIGH_COM.2),
            wheel_radius_m: 0.15,
            g_mps2: 9.81,
        }
    }

    /// A point `along` a link at angle `a` and `across` it (counter-clockwise), and its
    /// velocity for the link's rate `w`.
    fn on_link(a: f64, along: f64, across: f64, w: f64) -> ([f64; 2], [f64; 2]) {
        let (s, c) = a.sin_cos();
        let pos = [along * c - across * s, along * s + across * c];
        (pos, [-w * pos[1], w * pos[0]])
    }

    /// The paper's rods are `LinkMass::rod`: J = m L^2 / 3 is m L^2 / 12 + m (L / 2)^2.
    #[test]
    fn a_rod_is_a_link_with_its_com_at_the_middle() {
        let rod = LinkMass::rod(0.5, 1.2);
        let com = LinkMass::from_com(0.25, 0.0, 1.2, 1.2 * 0.25 / 12.0);
        assert_eq!(rod.rod_m, com.rod_m);
        assert_eq!(rod.offset_rad, com.offset_rad);
        assert!((rod.about_joint_kgm2 - com.about_joint_kgm2).abs() < 1e-15);
    }

    /// A leg motion used by the independent checks: base position, crus angle, knee angle as
    /// smooth functions of time (wheel axle x, theta0 + theta1, theta2).
    fn motion(t: f64) -> (f64, f64, f64) {
        (
            0.3 * t + 0.7 * t * t,
            1.1 + 0.4 * (1.3 * t).sin(),
            0.9 + 0.5 * (0.7 * t + 0.2).cos(),
        )
    }

    /// Lagrangian of the crus and thigh (their CoMs off their axes, their own inertias),
    /// written from scratch from positions.
    fn lagrangian(p: &LegParams, x: [f64; 3], v: [f64; 3]) -> f64 {
        let (xw, a1, a2r) = (x[0], x[1], x[2]);
        let (vw, w1, w2r) = (v[0], v[1], v[2]);
        let a2 = a1 + a2r;
        let w2 = w1 + w2r;
        let (c1, v1) = on_link(a1, CRUS_COM.0, CRUS_COM.1, w1);
        let (knee, vk) = on_link(a1, p.l1_m, 0.0, w1);
        let (c2k, v2k) = on_link(a2, THIGH_COM.0, THIGH_COM.1, w2);
        let c1 = [xw + c1[0], c1[1]];
        let v1 = [vw + v1[0], v1[1]];
        let c2 = [xw + knee[0] + c2k[0], knee[1] + c2k[1]];
        let v2 = [vw + vk[0] + v2k[0], vk[1] + v2k[1]];
        let t = 0.5 * p.m1_kg * (v1[0] * v1[0] + v1[1] * v1[1])
            + 0.5 * p.m2_kg * (v2[0] * v2[0] + v2[1] * v2[1])
            + 0.5 * CRUS_COM.2 * w1 * w1
            + 0.5 * THIGH_COM.2 * w2 * w2;
        let u = p.g_mps2 * (p.m1_kg * c1[1] + p.m2_kg * c2[1]);
        t - u
    }

    /// Generalized forces d/dt dL/dv - dL/dx by central differences along `motion`.
    fn generalized_forces(p: &LegParams, t: f64) -> [f64; 3] {
        let h = 1e-4;
        let state = |t: f64| {
            let x = motion(t);
            let xp = motion(t + h);
            let xm = motion(t - h);
            let x = [x.0, x.1, x.2];
            let v = [
                (xp.0 - xm.0) / (2.0 * h),
                (xp.1 - xm.1) / (2.0 * h),
                (xp.2 - xm.2) / (2.0 * h),
            ];
            (x, v)
        };
        let dl_dv = |t: f64, i: usize| {
            let (x, mut v) = state(t);
            let e = 1e-5;
            v[i] += e;
            let lp = lagrangian(p, x, v);
            v[i] -= 2.0 * e;
            let lm = lagrangian(p, x, v);
            (lp - lm) / (2.0 * e)
        };
        std::array::from_fn(|i| {
            let ddt = (dl_dv(t + h, i) - dl_dv(t - h, i)) / (2.0 * h);
            let (mut x, v) = state(t);
            let e = 1e-5;
            x[i] += e;
            let lp = lagrangian(p, x, v);
            x[i] -= 2.0 * e;
            let lm = lagrangian(p, x, v);
            ddt - (lp - lm) / (2.0 * e)
        })
    }

    fn joints_at(t: f64, dth0: f64) -> (LegJoints, f64, f64, f64) {
        let h = 1e-4;
        let (_, a1, a2) = motion(t);
        let (_, a1p, a2p) = motion(t + h);
        let (_, a1m, a2m) = motion(t - h);
        let (xw_p, _, _) = motion(t + h);
        let (xw, _, _) = motion(t);
        let (xw_m, _, _) = motion(t - h);
        let d01 = (a1p - a1m) / (2.0 * h);
        let d2 = (a2p - a2m) / (2.0 * h);
        let dd01 = (a1p - 2.0 * a1 + a1m) / (h * h);
        let dd2 = (a2p - 2.0 * a2 + a2m) / (h * h);
        let a = (xw_p - 2.0 * xw + xw_m) / (h * h);
        (
            LegJoints {
                th01_rad: a1,
                th2_rad: a2,
                dth0_radps: dth0,
                dth1_radps: d01 - dth0,
                dth2_radps: d2,
            },
            dd01,
            dd2,
            a,
        )
    }

    /// M, C, G of Eq. 8-10 against the Euler-Lagrange equations of an independently written
    /// Lagrangian. The torque conjugate to theta1 is the one conjugate to the crus' absolute
    /// angle (theta0 is the base's), so M applied to (theta0'' + theta1'', theta2'') plus C, G_g
    /// and G_a must equal it; this also checks G_theta0'' = M[:,0] theta0''.
    #[test]
    fn m_c_g_match_euler_lagrange() {
        let p = params();
        for &t in &[0.1, 0.8, 1.7, 2.9] {
            for &dth0 in &[0.0, -3.0, 7.0] {
                let (q, dd01, dd2, a) = joints_at(t, dth0);
                let ddth0 = 1.7;
                let ddq = [dd01 - ddth0, dd2, 0.0];
                let tau = inverse_dynamics(&p, &q, ddq, a, ddth0, [0.0; 3]);
                let qf = generalized_forces(&p, t);
                // Tolerance: central differences of second order with h = 1e-4 on
                // O(1) N m torques: errors are ~1e-6; 1e-4 N m leaves room.
                assert!(
                    (tau[0] - qf[1]).abs() < 1e-4,
                    "tau1 {} vs {}",
                    tau[0],
                    qf[1]
                );
                assert!(
                    (tau[1] - qf[2]).abs() < 1e-4,
                    "tau2 {} vs {}",
                    tau[1],
                    qf[2]
                );
                assert_eq!(tau[2], 0.0);
            }
        }
    }

    /// Eq. 9 against finite differences of the hip's position; the third row is the torso's
    /// angle theta0 + theta1 + theta2 + theta3.
    #[test]
    fn jacobian_matches_finite_differences_of_kinematics() {
        let p = params();
        let q = LegJoints {
            th01_rad: 1.1,
            th2_rad: 0.95,
            ..Default::default()
        };
        let j = jacobian(&p, &q);
        let e = 1e-6;
        let at = |d1: f64, d2: f64| {
            hip_in_wheel_m(
                &p,
                &LegJoints {
                    th01_rad: q.th01_rad + d1,
                    th2_rad: q.th2_rad + d2,
                    ..q
                },
            )
        };
        for (col, (d1, d2)) in [(e, 0.0), (0.0, e)].into_iter().enumerate() {
            let hp = at(d1, d2);
            let hm = at(-d1, -d2);
            for row in 0..2 {
                let fd = (hp[row] - hm[row]) / (2.0 * e);
                // Central difference error ~ e^2 = 1e-12, rounding ~1e-10.
                assert!((j[row][col] - fd).abs() < 1e-8, "J[{row}][{col}]");
            }
        }
        assert_eq!(j[0][2], 0.0);
        assert_eq!(j[1][2], 0.0);
        assert_eq!(j[2], [1.0, 1.0, 1.0]);
    }

    /// Virtual work: J^T W is the static torque that holds W at the hip. Check it against the
    /// moment of the hip force about each joint, worked out by hand.
    #[test]
    fn jacobian_transpose_is_the_moment_of_the_hip_force() {
        let p = params();
        let q = LegJoints {
            th01_rad: 1.2,
            th2_rad: 0.8,
            ..Default::default()
        };
        let w = [30.0, 200.0, 5.0];
        let tau = jacobian_transpose_times(&jacobian(&p, &q), w);
        let hip = hip_in_wheel_m(&p, &q);
        let knee = [p.l1_m * q.th01_rad.cos(), p.l1_m * q.th01_rad.sin()];
        // moment about the axle and about the knee of (fx, fy) at the hip, plus n_z
        let m_axle = hip[0] * w[1] - hip[1] * w[0] + w[2];
        let m_knee = (hip[0] - knee[0]) * w[1] - (hip[1] - knee[1]) * w[0] + w[2];
        assert!((tau[0] - m_axle).abs() < 1e-12);
        assert!((tau[1] - m_knee).abs() < 1e-12);
        assert_eq!(tau[2], 5.0);
    }

    /// Eq. 11 against Newton's law: the ground force must equal the leg's total momentum rate
    /// minus gravity plus the reaction of the torso's push, computed here from the same
    /// motion with finite differences of the CoM positions.
    #[test]
    fn contact_force_is_newtons_law_for_the_leg() {
        let p = params();
        let h = 1e-4;
        let com = |t: f64| {
            let (xw, a1, a2r) = motion(t);
            let a2 = a1 + a2r;
            let (c1, _) = on_link(a1, CRUS_COM.0, CRUS_COM.1, 0.0);
            let (c2, _) = on_link(a2, THIGH_COM.0, THIGH_COM.1, 0.0);
            let x =
                p.m0_kg * xw + p.m1_kg * (xw + c1[0]) + p.m2_kg * (xw + p.l1_m * a1.cos() + c2[0]);
            let y = p.m1_kg * c1[1] + p.m2_kg * (p.l1_m * a1.sin() + c2[1]);
            [x, y]
        };
        for &t in &[0.2, 1.1, 2.4] {
            let (q, dd01, dd2, a) = joints_at(t, -2.0);
            let hip_force = [40.0, 180.0];
            let cf = contact_force(&p, &q, a, dd01, dd2, hip_force);
            let acc: [f64; 2] = std::array::from_fn(|i| {
                (com(t + h)[i] - 2.0 * com(t)[i] + com(t - h)[i]) / (h * h)
            });
            let m = p.m0_kg + p.m1_kg + p.m2_kg;
            // Ground force = sum m a - m g (y) + force the leg exerts on the torso.
            let f = acc[0] + hip_force[0];
            let n = acc[1] + m * p.g_mps2 + hip_force[1];
            // Second differences with h = 1e-4 of O(1) positions: error ~1e-5 N.
            assert!(
                (cf.friction_n - f).abs() < 1e-3,
                "F {} vs {}",
                cf.friction_n,
                f
            );
            assert!((cf.normal_n - n).abs() < 1e-3, "N {} vs {}", cf.normal_n, n);
        }
    }

    /// The standing robot's knee torque: the paper reports about 45 N m (Section IV-A).
    #[test]
    fn standing_knee_torque_is_about_the_papers() {
        let p = TEST_LEG;
        let a = 27f64.to_radians();
        let q = LegJoints {
            th01_rad: std::f64::consts::FRAC_PI_2 - a,
            th2_rad: 2.0 * a,
            ..Default::default()
        };
        // half the torso's weight on each leg
        let tau = inverse_dynamics(&p, &q, [0.0; 3], 0.0, 0.0, [0.0, 20.0 * 9.81, 0.0]);
        assert!((tau[1].abs() - 45.0).abs() < 1.5, "knee {}", tau[1]);
        // Hip straight above the axle: no wheel torque beyond the legs' own weight.
        assert!(tau[0].abs() < 3.0, "wheel {}", tau[0]);
    }
}
