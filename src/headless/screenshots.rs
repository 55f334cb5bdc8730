//! Frames of a headless run: the robot rendered off screen at given simulation times.

use super::{simulate_until, RunResult};
use crate::render::{self, RenderError};
use crate::scenario::Scenario;
use crate::session::{Session, TickRecord};
use std::sync::atomic::AtomicBool;

/// Requested screenshot times and image size.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenshotPlan {
    pub times_s: Vec<f64>,
    pub width: u32,
    pub height: u32,
}

/// The file name of the frame at `t_s`: `frame_<t>.png` with t in seconds to the millisecond,
/// e.g. `frame_1.500.png`.
pub fn frame_name(t_s: f64) -> String {
    format!("frame_{t_s:.3}.png")
}

/// A rendered frame: its simulation time and PNG bytes.
pub type Frame = (f64, Vec<u8>);

/// Runs `scenario` and renders a frame at each of `plan.times_s` (the robot's state at that
/// time, which the tick at that time measured). Returns the run and the frames as (time, PNG
/// bytes).
pub fn simulate_with_screenshots(
    scenario: Scenario,
    plan: &ScreenshotPlan,
    renderer: &mut render::Headless,
    stop: &AtomicBool,
    mut also: impl FnMut(&Session, &TickRecord),
) -> Result<(RunResult, Vec<Frame>), RenderError> {
    let mut frames = Vec::new();
    let mut next = 0;
    let mut error = None;
    let dt = scenario.settings.sim.dt_s;
    let mut result = simulate_until(scenario, stop, |session, rec| {
        also(session, rec);
        while next < plan.times_s.len() && rec.t_s >= plan.times_s[next] - 0.5 * dt {
            let scene = session.scene(rec);
            match renderer.render(&scene) {
                Ok(rgba) => match render::encode_png(plan.width, plan.height, &rgba) {
                    Ok(png) => frames.push((plan.times_s[next], png)),
                    Err(e) => error = Some(RenderError::Readback(e)),
                },
                Err(e) => error = Some(e),
            }
            next += 1;
        }
    });
    if let Some(e) = error {
        return Err(e);
    }
    result.metrics.adapter = Some(serde_json::to_value(&renderer.adapter).unwrap_or_default());
    Ok((result, frames))
}
