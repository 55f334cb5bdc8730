//! The panel catalogue: every plot panel defined once, by signal ids.
//!
//! One row per panel: its id, its title, and its curves (a signal, a scale and the unit after
//! scaling), each marked with how the window draws it: a line, a level (a horizontal line at
//! the latest value: the boundary layer, the friction limits), or not at all (the window's
//! plots keep to the few lines a glance takes in). The window's plots (`ui`), the Rerun
//! blueprint's views (`telemetry`, each view listing its signals' entity paths: a renamed path
//! cannot empty a view) and the report's figures (`report`) all read this table.

use crate::signals::Sig;

/// How the window draws a curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Draw {
    /// A line over the history.
    Line,
    /// A horizontal line at the latest value.
    Level,
    /// Not drawn in the window (Rerun and the report still show it).
    Hidden,
}

/// One curve of a panel.
#[derive(Debug, Clone, Copy)]
pub struct Curve {
    pub sig: Sig,
    /// The value shown is the signal's times `scale`, in `unit`.
    pub scale: f64,
    pub unit: &'static str,
    pub draw: Draw,
    /// The legend's name where it is not the signal's label.
    pub legend: Option<&'static str>,
    /// A colour (RGB) where the window's default colours would not do.
    pub colour: Option<[u8; 3]>,
}

impl Curve {
    /// The legend: the signal's label (or the curve's own), with the unit.
    pub fn name(&self) -> String {
        let label = self.legend.unwrap_or(self.sig.signal().label);
        if self.unit.is_empty() {
            label.to_string()
        } else {
            format!("{label} ({})", self.unit)
        }
    }
}

/// A panel's id: its index in [`PANELS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PanelId {
    Speed,
    SpeedError,
    Errors,
    Smc,
    AdaptiveGain,
    Friction,
    Torques,
}

/// One panel.
pub struct Panel {
    pub id: PanelId,
    /// A short id (the window's plot id).
    pub key: &'static str,
    pub title: &'static str,
    pub curves: &'static [Curve],
    /// Whether the window shows it, and marks the replannings on it.
    pub window: bool,
    pub replans: bool,
    /// Whether the Rerun blueprint has a view of it.
    pub rerun: bool,
}

const fn c(sig: Sig, scale: f64, unit: &'static str, draw: Draw) -> Curve {
    Curve {
        sig,
        scale,
        unit,
        draw,
        legend: None,
        colour: None,
    }
}

const fn level(sig: Sig, legend: &'static str, colour: [u8; 3]) -> Curve {
    Curve {
        sig,
        scale: 1.0,
        unit: "",
        draw: Draw::Level,
        legend: Some(legend),
        colour: Some(colour),
    }
}

use Draw::{Hidden, Line};

const GREY: [u8; 3] = [160, 160, 160];
const ORANGE: [u8; 3] = [230, 150, 0];
const RED: [u8; 3] = [210, 40, 40];

/// Every panel, top to bottom.
pub static PANELS: &[Panel] = &[
    Panel {
        id: PanelId::Speed,
        key: "speed",
        title: "Speed (m/s)",
        curves: &[
            c(Sig::VRef, 1.0, "m/s", Line),
            c(Sig::VEst, 1.0, "m/s", Hidden),
            c(Sig::VTrue, 1.0, "m/s", Line),
        ],
        window: true,
        replans: false,
        rerun: true,
    },
    Panel {
        id: PanelId::SpeedError,
        key: "speed_error",
        title: "Speed error (m/s)",
        curves: &[c(Sig::ESpeed, 1.0, "m/s", Line)],
        window: false,
        replans: false,
        rerun: false,
    },
    Panel {
        id: PanelId::Errors,
        key: "errors",
        title: "Height, pitch and heading errors (m, rad)",
        curves: &[
            c(Sig::EHeight, 1000.0, "mm", Line),
            c(Sig::EPitch, 1000.0, "mrad", Line),
            c(Sig::EHeading, 1000.0, "mrad", Line),
        ],
        window: true,
        replans: false,
        rerun: true,
    },
    // s and c-hat on axes of their own: c-hat near its bound of 120 N would flatten s (a few
    // m/s^2 inside its band of +-Delta) to a line on a shared axis
    Panel {
        id: PanelId::Smc,
        key: "smc",
        title: "Sliding variable s (m/s^2)",
        curves: &[
            c(Sig::S, 1.0, "m/s^2", Line),
            level(Sig::DeltaUpper, "+Delta", GREY),
            level(Sig::DeltaLower, "-Delta", GREY),
        ],
        window: true,
        replans: false,
        rerun: true,
    },
    Panel {
        id: PanelId::AdaptiveGain,
        key: "c_hat",
        title: "Adaptive gain c-hat (N)",
        curves: &[c(Sig::CHat, 1.0, "N", Line)],
        window: true,
        replans: false,
        rerun: true,
    },
    Panel {
        id: PanelId::Friction,
        key: "friction",
        title: "Friction |F|/N",
        curves: &[
            c(Sig::RatioEstL, 1.0, "", Line),
            c(Sig::RatioEstR, 1.0, "", Line),
            c(Sig::RatioTrueL, 1.0, "", Hidden),
            c(Sig::RatioTrueR, 1.0, "", Hidden),
            level(Sig::MuMinusEps, "mu - eps", ORANGE),
            level(Sig::MuAssumed, "mu", RED),
        ],
        window: true,
        replans: true,
        rerun: true,
    },
    Panel {
        id: PanelId::Torques,
        key: "torques",
        title: "Joint torques (N m)",
        curves: &[
            c(Sig::TauHipL, 1.0, "N m", Line),
            c(Sig::TauKneeL, 1.0, "N m", Line),
            c(Sig::TauWheelL, 1.0, "N m", Line),
            c(Sig::TauHipR, 1.0, "N m", Hidden),
            c(Sig::TauKneeR, 1.0, "N m", Hidden),
            c(Sig::TauWheelR, 1.0, "N m", Hidden),
        ],
        window: true,
        replans: false,
        rerun: true,
    },
];

impl PanelId {
    pub fn panel(self) -> &'static Panel {
        &PANELS[self as usize]
    }
}

/// The colour of the replanning markers.
pub const REPLAN_COLOUR: [u8; 3] = RED;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_index_the_table_and_keys_are_unique() {
        for (i, p) in PANELS.iter().enumerate() {
            assert_eq!(p.id as usize, i, "{}", p.key);
            assert!(!p.curves.is_empty(), "{}", p.key);
        }
        let mut keys: Vec<&str> = PANELS.iter().map(|p| p.key).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), PANELS.len());
    }

    /// s and c-hat on panels of their own, both in the window and in Rerun: on one axis,
    /// c-hat's tens of newtons flatten s (a few m/s^2) to a line.
    #[test]
    fn s_and_c_hat_have_their_own_axes() {
        let panel_of = |sig: Sig| {
            let holds = |p: &&Panel| {
                p.curves
                    .iter()
                    .any(|c| c.sig == sig && c.draw == Draw::Line)
            };
            PANELS.iter().find(holds).expect("a panel draws it")
        };
        let (s, c_hat) = (panel_of(Sig::S), panel_of(Sig::CHat));
        assert_ne!(s.id, c_hat.id);
        for p in [s, c_hat] {
            assert!(p.window && p.rerun, "{}", p.key);
            assert!(
                !p.curves.iter().any(|c| c.sig == Sig::S)
                    || !p.curves.iter().any(|c| c.sig == Sig::CHat)
            );
        }
    }
}
