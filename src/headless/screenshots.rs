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

/// The frames due as a run goes: the next time of the plan, the frames rendered so far, the
/// first rendering error.
struct Shooter<'a> {
    plan: &'a ScreenshotPlan,
    renderer: &'a mut render::Headless,
    dt_s: f64,
    next: usize,
    frames: Vec<Frame>,
    error: Option<RenderError>,
}

impl<'a> Shooter<'a> {
    fn new(plan: &'a ScreenshotPlan, renderer: &'a mut render::Headless, dt_s: f64) -> Self {
        Shooter {
            plan,
            renderer,
            dt_s,
            next: 0,
            frames: Vec::new(),
            error: None,
        }
    }

    /// After the tick at `t_s`: renders `scene()` for each frame due by then.
    fn after_tick(&mut self, t_s: f64, scene: impl Fn() -> crate::scene::Scene) {
        let times = &self.plan.times_s;
        while self.next < times.len() && t_s >= times[self.next] - 0.5 * self.dt_s {
            match self.renderer.render(&scene()) {
                Ok(rgba) => match render::encode_png(self.plan.width, self.plan.height, &rgba) {
                    Ok(png) => self.frames.push((times[self.next], png)),
                    Err(e) => self.error = Some(RenderError::Readback(e)),
                },
                Err(e) => self.error = Some(e),
            }
            self.next += 1;
        }
    }

    /// The frames, or the first error; the adapter into `metrics`.
    fn finish(
        self,
        metrics: &mut [&mut crate::metrics::Metrics],
    ) -> Result<Vec<Frame>, RenderError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let adapter = serde_json::to_value(&self.renderer.adapter).unwrap_or_default();
        for m in metrics {
            m.adapter = Some(adapter.clone());
        }
        Ok(self.frames)
    }
}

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
    let mut shooter = Shooter::new(plan, renderer, scenario.settings.sim.dt_s);
    let mut result = simulate_until(scenario, stop, |session, rec| {
        also(session, rec);
        shooter.after_tick(rec.t_s, || session.scene(rec));
    });
    let frames = shooter.finish(&mut [&mut result.metrics])?;
    Ok((result, frames))
}

/// [`super::simulate_ab`] with frames at `plan.times_s`: B drawn as a single run's are, and A
/// as a ghost over it (or beside it, `ghost_beside`) at the same tick (`scene::add_ghost`);
/// `also` sees each tick as `simulate_ab`'s `each` does. Returns A's run, B's run and the
/// frames.
pub fn simulate_ab_with_screenshots(
    a: Scenario,
    b: Scenario,
    plan: &ScreenshotPlan,
    renderer: &mut render::Headless,
    stop: &AtomicBool,
    ghost_beside: bool,
    mut also: impl FnMut(&Session, &TickRecord, &[TickRecord]),
) -> Result<(RunResult, RunResult, Vec<Frame>), RenderError> {
    let mut shooter = Shooter::new(plan, renderer, b.settings.sim.dt_s);
    let description = a.description.clone();
    let (mut ra, mut rb) = super::simulate_ab(a, b, stop, |session, rec, trace_a| {
        also(session, rec, trace_a);
        shooter.after_tick(rec.t_s, || {
            let mut scene = session.scene(rec);
            if let Some(ra) = trace_a.last() {
                let heading = crate::scene::follow_heading_rad(&rec.truth);
                let side = (heading, ghost_beside);
                let overlays = crate::scene::Overlays::default();
                crate::scene::add_ghost(&mut scene, &description, &ra.truth, side, &overlays);
            }
            scene
        });
    });
    let frames = shooter.finish(&mut [&mut ra.metrics, &mut rb.metrics])?;
    Ok((ra, rb, frames))
}
