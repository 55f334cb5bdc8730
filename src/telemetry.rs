//! The Rerun stream: every trace, the robot's links as 3D shapes, the gains and their changes,
//! live to a viewer or to an `.rrd` file.
//!
//! Traces are sent in column batches (`send_columns`, one call per entity per batch of
//! [`BATCH_TICKS`] ticks) on their own thread, fed through a bounded queue: the simulation never
//! waits for the viewer. If the queue is full (a viewer that stopped reading) the batch is
//! dropped and a warning is given once. A `connect` sink is probed first; with no viewer
//! listening the run warns once and goes on without streaming.
//!
//! Entity paths: every signal of the catalogue (`crate::signals`) at its path, plus `events`,
//! `world/robot/<link>`, `world/com`, `world/ground`, `config/gains`, `config/gain_values`,
//! `config/changes`; timelines `sim_time` (seconds) and `step` (control ticks).

use crate::model::description::{Link, RobotDescription, Shape};
use crate::registry::{ParamId, Settings};
use crate::session::TickRecord;
use crate::signals::SIGNALS;
use crate::sim::{leg_link, LegLink, LINK_NAMES, TORSO_LINK};
use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, TimePanel, TimeSeriesView, Vertical};
use rerun::{RecordingStream, TimeColumn};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::Duration;

/// Ticks per column batch (0.5 s at 1 kHz): fewer, larger batches cost less per sample.
pub const BATCH_TICKS: usize = 500;
/// Batches the queue to the Rerun thread holds before dropping.
const QUEUE_BATCHES: usize = 64;

/// Where the stream goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Sink {
    /// Start the viewer (`rerun` on PATH) and stream to it.
    Spawn,
    /// Stream to a running viewer at this URL.
    Connect(String),
    /// Write an `.rrd` file.
    Save(PathBuf),
}

impl Sink {
    /// Parses `spawn`, `connect`, `connect=URL` or `save=FILE.rrd`.
    pub fn parse(arg: &str) -> Result<Sink, String> {
        match arg.split_once('=') {
            None if arg == "spawn" => Ok(Sink::Spawn),
            None if arg == "connect" => Ok(Sink::Connect(rerun::DEFAULT_CONNECT_URL.to_string())),
            Some(("connect", url)) if !url.is_empty() => Ok(Sink::Connect(url.to_string())),
            Some(("save", path)) if !path.is_empty() => Ok(Sink::Save(PathBuf::from(path))),
            _ => Err(format!(
                "--rerun: `{arg}` is not one of spawn, connect, connect=URL, save=FILE.rrd"
            )),
        }
    }
}

/// Why the stream could not start. A missing viewer for `connect` is not one of these: it is a
/// warning, and the run goes on.
#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    #[error("cannot write the Rerun recording {path}: {message}")]
    File { path: String, message: String },
    #[error(
        "cannot start the Rerun viewer: {0} (install it with `pip install rerun-sdk==0.36.3`)"
    )]
    Spawn(String),
    #[error("Rerun: {0}")]
    Other(String),
}

/// The host:port of a viewer URL such as `rerun+http://127.0.0.1:9876/proxy`.
pub fn url_address(url: &str) -> Option<String> {
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let hostport = rest.split('/').next()?;
    if hostport.contains(':') {
        Some(hostport.to_string())
    } else {
        Some(format!("{hostport}:{}", rerun::DEFAULT_SERVER_PORT))
    }
}

/// Whether something listens at `url` (a TCP connect with a short timeout).
pub fn viewer_reachable(url: &str) -> bool {
    use std::net::ToSocketAddrs;
    let Some(addr) = url_address(url) else {
        return false;
    };
    let Ok(addrs) = addr.to_socket_addrs() else {
        return false;
    };
    addrs
        .into_iter()
        .any(|a| std::net::TcpStream::connect_timeout(&a, Duration::from_millis(300)).is_ok())
}

/// A batch of ticks, as columns.
struct Batch {
    t_s: Vec<f64>,
    step: Vec<i64>,
    values: Vec<Vec<f64>>,
    link_pos: [Vec<[f32; 3]>; 7],
    link_rot: [Vec<[f32; 4]>; 7],
    com: Vec<[f32; 3]>,
    events: Vec<(f64, i64, String)>,
}

enum Msg {
    Batch(Box<Batch>),
    /// A settings change: logged as an event at its time, and the table replaced.
    Config(f64, i64, Box<Settings>, String),
}

/// The streaming handle the run holds.
pub struct Telemetry {
    tx: Option<SyncSender<Msg>>,
    thread: Option<std::thread::JoinHandle<()>>,
    batch: Batch,
    every: u64,
    ticks: u64,
    dropped_warned: Arc<AtomicBool>,
    /// Set when the stream runs (false after a missing viewer).
    pub active: bool,
}

fn empty_batch() -> Batch {
    Batch {
        t_s: Vec::with_capacity(BATCH_TICKS),
        step: Vec::with_capacity(BATCH_TICKS),
        values: (0..SIGNALS.len())
            .map(|_| Vec::with_capacity(BATCH_TICKS))
            .collect(),
        link_pos: Default::default(),
        link_rot: Default::default(),
        com: Vec::new(),
        events: Vec::new(),
    }
}

/// The default blueprint: the 3D view beside grouped time-series panels.
pub fn blueprint() -> Blueprint {
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("Robot").with_origin("/world").into(),
            Vertical::new([
                TimeSeriesView::new("Speed (m/s)")
                    .with_origin("/tracking/speed")
                    .into(),
                TimeSeriesView::new("Height and pitch errors (m, rad)")
                    .with_origin("/tracking/error")
                    .into(),
                TimeSeriesView::new("Sliding variable s and c-hat")
                    .with_origin("/smc")
                    .into(),
                TimeSeriesView::new("Joint torques (N m)")
                    .with_origin("/joints")
                    .with_contents(["+ /joints/*/torque"])
                    .into(),
                TimeSeriesView::new("Friction |F|/N")
                    .with_origin("/contact")
                    .with_contents(["+ /contact/*/ratio_*", "+ /contact/limits/**"])
                    .into(),
            ])
            .into(),
        ])
        .with_column_shares([0.55, 0.45]),
    )
    .with_time_panel(TimePanel::new().with_timeline("sim_time"))
}

impl Telemetry {
    /// Opens the sink. `connect` with no viewer returns an inactive stream and a warning; a
    /// file that cannot be written or a viewer that cannot be spawned is an error.
    pub fn open(
        sink: &Sink,
        name: &str,
        description: &RobotDescription,
        settings: &Settings,
        every: u64,
    ) -> Result<(Telemetry, Option<String>), TelemetryError> {
        let builder = rerun::RecordingStreamBuilder::new("wlr-studio")
            .recording_name(name)
            .with_blueprint(blueprint());
        let rec = match sink {
            Sink::Save(path) => {
                // fail early and clearly: the folder must exist and the file be writable
                std::fs::File::create(path).map_err(|e| TelemetryError::File {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
                builder.save(path).map_err(|e| TelemetryError::File {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?
            }
            Sink::Spawn => builder
                .spawn()
                .map_err(|e| TelemetryError::Spawn(first_line(&e.to_string())))?,
            Sink::Connect(url) => {
                if !viewer_reachable(url) {
                    return Ok((
                        Telemetry::inactive(),
                        Some(format!(
                            "no Rerun viewer listening at {url}: the run goes on without streaming"
                        )),
                    ));
                }
                builder
                    .connect_grpc_opts(url.clone())
                    .map_err(|e| TelemetryError::Other(e.to_string()))?
            }
        };
        log_statics(&rec, description, settings);
        let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE_BATCHES);
        let thread = std::thread::Builder::new()
            .name("wlr-rerun".into())
            .spawn(move || writer(rec, rx))
            .map_err(|e| TelemetryError::Other(e.to_string()))?;
        Ok((
            Telemetry {
                tx: Some(tx),
                thread: Some(thread),
                batch: empty_batch(),
                every: every.max(1),
                ticks: 0,
                dropped_warned: Arc::new(AtomicBool::new(false)),
                active: true,
            },
            None,
        ))
    }

    /// A stream that records nothing.
    pub fn inactive() -> Telemetry {
        Telemetry {
            tx: None,
            thread: None,
            batch: empty_batch(),
            every: 1,
            ticks: 0,
            dropped_warned: Arc::new(AtomicBool::new(false)),
            active: false,
        }
    }

    /// Records one tick (every `every`-th is kept; every event is).
    pub fn record(&mut self, rec: &TickRecord) {
        if self.tx.is_none() {
            return;
        }
        let k = self.ticks;
        self.ticks += 1;
        if rec.control.replanned {
            self.batch.events.push((
                rec.t_s,
                k as i64,
                format!("replanned: x_bmax'' = {:.3} m/s^2", rec.control.a_max_mps2),
            ));
        }
        if rec.control.decel_started {
            self.batch.events.push((
                rec.t_s,
                k as i64,
                "deceleration phase starts (Eq. 28)".into(),
            ));
        }
        if !k.is_multiple_of(self.every) {
            return;
        }
        let b = &mut self.batch;
        b.t_s.push(rec.t_s);
        b.step.push(k as i64);
        for (i, s) in SIGNALS.iter().enumerate() {
            b.values[i].push((s.read)(rec));
        }
        for (l, (p, q)) in rec.truth.link_poses.iter().enumerate() {
            b.link_pos[l].push(p.as_vec3().to_array());
            b.link_rot[l].push(q.as_quat().to_array());
        }
        b.com.push(rec.truth.com_m.as_vec3().to_array());
        if b.t_s.len() >= BATCH_TICKS {
            self.flush();
        }
    }

    /// Logs a change of settings at time `t_s` (the window's sliders): an event naming each
    /// changed parameter with its old and new value, and the table replaced.
    pub fn settings_changed(
        &mut self,
        t_s: f64,
        before: &Settings,
        after: &Settings,
        changed: &[ParamId],
    ) {
        if changed.is_empty() {
            return;
        }
        self.flush();
        let what: Vec<String> = changed
            .iter()
            .map(|id| {
                let p = id.param();
                format!(
                    "{} = {} (was {})",
                    p.id,
                    p.format(after.get(*id)),
                    p.format(before.get(*id))
                )
            })
            .collect();
        if let Some(tx) = &self.tx {
            let _ = tx.try_send(Msg::Config(
                t_s,
                self.ticks as i64,
                Box::new(after.clone()),
                what.join("; "),
            ));
        }
    }

    /// Whether ticks are being recorded.
    pub fn is_active(&self) -> bool {
        self.tx.is_some()
    }

    fn flush(&mut self) {
        let Some(tx) = &self.tx else { return };
        if self.batch.t_s.is_empty() && self.batch.events.is_empty() {
            return;
        }
        let batch = std::mem::replace(&mut self.batch, empty_batch());
        match tx.try_send(Msg::Batch(Box::new(batch))) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                if !self.dropped_warned.swap(true, Ordering::Relaxed) {
                    eprintln!("warning: the Rerun stream is not keeping up (viewer gone?): dropping trace batches");
                }
            }
            Err(TrySendError::Disconnected(_)) => self.tx = None,
        }
    }

    /// Sends what is left and closes the stream, waiting at most `timeout` (a viewer that went
    /// away must not hang the exit; a file is always finished: its writer never blocks).
    pub fn finish(mut self, timeout: Duration) -> bool {
        self.flush();
        self.tx = None; // the writer ends when the queue closes
        let Some(thread) = self.thread.take() else {
            return true;
        };
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = thread.join();
            let _ = done_tx.send(());
        });
        done_rx.recv_timeout(timeout).is_ok()
    }
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").to_string()
}

/// Every registry parameter's value as a markdown table.
fn settings_markdown(s: &Settings) -> String {
    let mut md = String::from("| parameter | symbol | value | paper |\n|---|---|---|---|\n");
    for id in ParamId::all() {
        let p = id.param();
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            p.id,
            p.symbol,
            p.format(s.get(id)),
            p.equation
        ));
    }
    md
}

fn rgb(c: [f32; 4]) -> [u8; 3] {
    let s = |v: f32| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8;
    [s(c[0]), s(c[1]), s(c[2])]
}

fn log_link_shape(rec: &RecordingStream, path: &str, link: &Link, color: [u8; 3]) {
    let origin = link.shape_origin_m.as_vec3().to_array();
    let _ = match link.shape {
        Shape::Box { size_m } => rec.log_static(
            path,
            &rerun::Boxes3D::from_centers_and_sizes([origin], [size_m.as_vec3().to_array()])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Cylinder { radius_m, length_m } => {
            // Rerun's cylinders run along +Z; the wheels' along +Y
            let q = if link.shape_axis_y {
                let h = std::f32::consts::FRAC_1_SQRT_2;
                rerun::Quaternion::from_xyzw([-h, 0.0, 0.0, h])
            } else {
                rerun::Quaternion::IDENTITY
            };
            rec.log_static(
                path,
                &rerun::Cylinders3D::from_lengths_and_radii([length_m as f32], [radius_m as f32])
                    .with_centers([origin])
                    .with_quaternions([q])
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid),
            )
        }
    };
}

fn log_statics(rec: &RecordingStream, d: &RobotDescription, settings: &Settings) {
    use crate::scene::palette;
    log_link_shape(
        rec,
        &format!("world/robot/{}/shape", LINK_NAMES[TORSO_LINK]),
        &d.torso,
        rgb(palette::TORSO),
    );
    for (i, leg) in d.legs.iter().enumerate() {
        log_link_shape(
            rec,
            &format!(
                "world/robot/{}/shape",
                LINK_NAMES[leg_link(i, LegLink::Thigh)]
            ),
            &leg.thigh,
            rgb(palette::THIGH),
        );
        log_link_shape(
            rec,
            &format!(
                "world/robot/{}/shape",
                LINK_NAMES[leg_link(i, LegLink::Crus)]
            ),
            &leg.crus,
            rgb(palette::CRUS),
        );
        log_link_shape(
            rec,
            &format!(
                "world/robot/{}/shape",
                LINK_NAMES[leg_link(i, LegLink::Wheel)]
            ),
            &leg.wheel,
            rgb(palette::WHEEL),
        );
    }
    let _ = rec.log_static(
        "world/ground",
        &rerun::Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, -0.005]], [[60.0, 3.0, 0.005]])
            .with_colors([rgb(palette::GROUND)])
            .with_fill_mode(rerun::FillMode::Solid),
    );
    let _ = rec.log_static(
        "config/gains",
        &rerun::TextDocument::from_markdown(settings_markdown(settings)),
    );
    let mut any = rerun::AnyValues::default();
    for id in ParamId::all() {
        any = any.with_component::<rerun::components::Scalar>(id.param().id, [settings.get(id)]);
    }
    let _ = rec.log_static("config/gain_values", &any);
    let _ = rec.log_static(
        "tracking/speed",
        &rerun::SeriesLines::new().with_widths([1.5f32]),
    );
}

fn writer(rec: RecordingStream, rx: Receiver<Msg>) {
    while let Ok(msg) = rx.recv() {
        match msg {
            Msg::Batch(b) => send_batch(&rec, &b),
            Msg::Config(t, step, cfg, what) => {
                rec.set_duration_secs("sim_time", t.max(0.0));
                rec.set_time_sequence("step", step);
                let _ = rec.log(
                    "config/changes",
                    &rerun::TextLog::new(what).with_level(rerun::TextLogLevel::INFO),
                );
                let _ = rec.log(
                    "config/gains",
                    &rerun::TextDocument::from_markdown(settings_markdown(&cfg)),
                );
            }
        }
    }
    // dropping `rec` flushes it; for a file this writes the footer
}

fn send_batch(rec: &RecordingStream, b: &Batch) {
    if !b.t_s.is_empty() {
        let times = || {
            [
                TimeColumn::new_duration_secs("sim_time", b.t_s.iter().copied()),
                TimeColumn::new_sequence("step", b.step.iter().copied()),
            ]
        };
        for (i, s) in SIGNALS.iter().enumerate() {
            if let Ok(cols) =
                rerun::Scalars::new(b.values[i].iter().copied()).columns_of_unit_batches()
            {
                let _ = rec.send_columns(s.path, times(), cols);
            }
        }
        for (l, link) in LINK_NAMES.iter().enumerate() {
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(b.link_pos[l].iter().copied())
                .with_many_quaternion(
                    b.link_rot[l]
                        .iter()
                        .map(|q| rerun::Quaternion::from_xyzw(*q)),
                )
                .columns_of_unit_batches();
            if let Ok(cols) = cols {
                let _ = rec.send_columns(format!("world/robot/{link}"), times(), cols);
            }
        }
        if let Ok(cols) = rerun::Points3D::new(b.com.iter().copied()).columns_of_unit_batches() {
            let _ = rec.send_columns("world/com", times(), cols);
        }
    }
    for (t, step, text) in &b.events {
        rec.set_duration_secs("sim_time", t.max(0.0));
        rec.set_time_sequence("step", *step);
        let _ = rec.log(
            "events",
            &rerun::TextLog::new(text.as_str()).with_level(rerun::TextLogLevel::INFO),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinks_parse() {
        assert_eq!(Sink::parse("spawn").unwrap(), Sink::Spawn);
        assert_eq!(
            Sink::parse("connect").unwrap(),
            Sink::Connect(rerun::DEFAULT_CONNECT_URL.into())
        );
        assert_eq!(
            Sink::parse("connect=rerun+http://10.0.0.2:9000/proxy").unwrap(),
            Sink::Connect("rerun+http://10.0.0.2:9000/proxy".into())
        );
        assert_eq!(
            Sink::parse("save=a.rrd").unwrap(),
            Sink::Save("a.rrd".into())
        );
        assert!(Sink::parse("save=").is_err() && Sink::parse("view").is_err());
        assert_eq!(
            url_address("rerun+http://127.0.0.1:9876/proxy").unwrap(),
            "127.0.0.1:9876"
        );
    }

    #[test]
    fn the_settings_table_names_every_parameter() {
        let s = Settings::defaults(&RobotDescription::paper());
        let md = settings_markdown(&s);
        for p in crate::registry::PARAMS {
            assert!(md.contains(&format!("| {} |", p.id)), "{}", p.id);
        }
    }
}
