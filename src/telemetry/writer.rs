//! The stream's thread: it opens the recording, then turns each batch of tick records into
//! columns (one chunk per entity per batch) and logs each settings change, at a lower
//! scheduling priority than the simulation.

use super::blueprint::send_blueprint;
use super::sink::Sink;
use super::statics::{log_statics, settings_markdown};
use super::{TelemetryError, APP_ID, BATCH_TICKS};
use crate::model::description::RobotDescription;
use crate::registry::Settings;
use crate::session::TickRecord;
use crate::signals::SIGNALS;
use crate::sim::LINK_NAMES;
use rerun::log::{Chunk, ChunkId, RowId};
use rerun::{RecordingStream, TimeColumn};
use std::sync::mpsc::{Receiver, SyncSender};

/// A batch of ticks: the kept ticks' records as they came (the stream's thread turns them into
/// columns, so the simulation's thread only copies each record once), and every event.
pub(super) struct Batch {
    /// Each kept tick's control step (the `step` timeline) and record.
    pub ticks: Vec<(i64, TickRecord)>,
    pub events: Vec<(f64, i64, String)>,
}

pub(super) enum Msg {
    Batch(Box<Batch>),
    /// A settings change: logged as an event at its time, and the table replaced.
    Config(f64, i64, Box<Settings>, String),
}

pub(super) fn empty_batch(ticks: Vec<(i64, TickRecord)>) -> Batch {
    Batch {
        ticks,
        events: Vec::new(),
    }
}

/// What the stream's thread needs to open the stream: the sink, and the statics it logs first.
pub(super) struct StreamSetup {
    pub sink: Sink,
    pub name: String,
    pub description: RobotDescription,
    pub settings: Settings,
}

impl StreamSetup {
    /// The recording stream, with the blueprint and the statics (the robot's shapes, the
    /// ground, the camera, the settings) sent.
    pub fn open(&self) -> Result<RecordingStream, TelemetryError> {
        let builder = rerun::RecordingStreamBuilder::new(APP_ID).recording_name(&self.name);
        let rec = match &self.sink {
            Sink::Save(path) => {
                // an earlier recording is removed rather than truncated: ext4 writes a file
                // that was truncated and rewritten out at its close, and the run's own files
                // (`trace.csv`, synced) would then wait for the whole recording to reach disk
                // written under `NAME.partial` and renamed when finished (`writer`): a run
                // killed mid-recording leaves the earlier recording, not half of a new one
                let partial = crate::output::partial_path(path);
                let _ = std::fs::remove_file(&partial);
                builder.save(&partial).map_err(|e| TelemetryError::File {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?
            }
            Sink::Spawn => builder
                .spawn()
                .map_err(|e| TelemetryError::Spawn(first_line(&e.to_string())))?,
            Sink::Connect(url) => builder
                .connect_grpc_opts(url.clone())
                .map_err(|e| TelemetryError::Other(e.to_string()))?,
        };
        send_blueprint(&rec)?;
        log_statics(&rec, &self.description, &self.settings);
        // the statics wait in Rerun's batcher, behind every trace batch, unless flushed now: a
        // viewer would then show no robot until the end of the file or stream
        let _ = rec.flush_async();
        Ok(rec)
    }
}

/// Tick buffers the stream's thread prepares before the first batch, so that the simulation's
/// first batches do not wait on fresh memory either.
pub(super) const SPARE_BUFFERS: usize = 2;

/// A tick buffer of [`BATCH_TICKS`] whose memory is already touched: the page faults of a fresh
/// 2.6 MB buffer (about 640 of them) are taken on the stream's thread, not the simulation's.
pub(super) fn touched_buffer() -> Vec<(i64, TickRecord)> {
    // black_box: otherwise the allocation and the zeroing fuse into a `calloc`, which on fresh
    // pages writes nothing and so touches nothing
    let mut buffer = std::hint::black_box(Vec::with_capacity(BATCH_TICKS));
    for slot in buffer.spare_capacity_mut() {
        *slot = std::mem::MaybeUninit::zeroed();
    }
    buffer
}

/// The niceness the stream's thread (and Rerun's threads it spawns) runs at: 10 weighs it about
/// a tenth of a normal thread when the cores are contended, and changes nothing when one is
/// free. Its work (about 3 % of a core at 1 kHz in real time) keeps up even so.
#[cfg(target_os = "linux")]
const STREAM_NICENESS: libc::c_int = 10;

/// Lowers the calling thread's scheduling priority to [`STREAM_NICENESS`]. On Linux the nice
/// value is a per-thread attribute (`setpriority(PRIO_PROCESS, 0, ..)` changes the calling
/// thread only, and threads it spawns inherit it); elsewhere this does nothing. A failure
/// (a sandbox that forbids it) leaves the priority as it was.
pub(super) fn lower_thread_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority takes plain integers and touches no memory of ours
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, STREAM_NICENESS);
    }
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").to_string()
}

/// The stream's thread: sends each batch (and hands its emptied tick buffer back to
/// `recycle`) and each settings change, in order, until the queue closes.
pub(super) fn writer(
    rec: RecordingStream,
    rx: Receiver<Msg>,
    recycle: SyncSender<Vec<(i64, TickRecord)>>,
    sink: &Sink,
) {
    while let Ok(msg) = rx.recv() {
        match msg {
            Msg::Batch(b) => {
                send_batch(&rec, &b);
                let mut ticks = b.ticks;
                ticks.clear();
                let _ = recycle.try_send(ticks);
            }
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
    // dropping `rec` flushes it; for a file this writes the footer, and the whole file then
    // takes the recording's name
    drop(rec);
    if let Sink::Save(path) = sink {
        if let Err(e) = std::fs::rename(crate::output::partial_path(path), path) {
            eprintln!(
                "warning: the recording could not be renamed to {}: {e}",
                path.display()
            );
        }
    }
}

/// `rec.send_columns` for rows already in time order (a batch's ticks are): the same chunk,
/// with row ids counted up from a fresh one. Rerun's `send_columns` sorts a permutation of the
/// rows by time first (a comparison looks both timelines up in a map), which took a sixth of
/// the stream thread's time on rows that never needed it.
fn send_sorted_columns(
    rec: &RecordingStream,
    entity_path: impl Into<rerun::EntityPath>,
    times: [TimeColumn; 2],
    columns: impl IntoIterator<Item = rerun::SerializedComponentColumn>,
) {
    let components: rerun::log::ChunkComponents = columns
        .into_iter()
        .map(|column| (column.descriptor, column.list_array))
        .collect();
    let rows = times[0].num_rows();
    let row_ids: Vec<RowId> = std::iter::successors(Some(RowId::new()), |id| Some(id.next()))
        .take(rows)
        .collect();
    let timelines = times
        .into_iter()
        .map(|column| (*column.timeline().name(), column))
        .collect();
    if let Ok(chunk) = Chunk::from_native_row_ids(
        ChunkId::new(),
        entity_path.into(),
        Some(true),
        &row_ids,
        timelines,
        components,
    ) {
        rec.send_chunk(chunk);
    }
}

fn send_batch(rec: &RecordingStream, b: &Batch) {
    if !b.ticks.is_empty() {
        // built once a batch: each entity's chunk shares their buffers
        let time_columns = [
            TimeColumn::new_duration_secs("sim_time", b.ticks.iter().map(|(_, r)| r.t_s)),
            TimeColumn::new_sequence("step", b.ticks.iter().map(|(k, _)| *k)),
        ];
        let times = || time_columns.clone();
        for s in SIGNALS {
            let values = b.ticks.iter().map(|(_, r)| (s.read)(r));
            if let Ok(cols) = rerun::Scalars::new(values).columns_of_unit_batches() {
                send_sorted_columns(rec, s.path, times(), cols);
            }
        }
        for (l, link) in LINK_NAMES.iter().enumerate() {
            let poses = || b.ticks.iter().map(|(_, r)| r.truth.link_poses[l]);
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(poses().map(|(p, _)| p.as_vec3().to_array()))
                .with_many_quaternion(
                    poses().map(|(_, q)| rerun::Quaternion::from_xyzw(q.as_quat().to_array())),
                )
                .columns_of_unit_batches();
            if let Ok(cols) = cols {
                send_sorted_columns(rec, format!("world/robot/{link}"), times(), cols);
            }
        }
        let com = b
            .ticks
            .iter()
            .map(|(_, r)| r.truth.com_m.as_vec3().to_array());
        if let Ok(cols) = rerun::Points3D::new(com).columns_of_unit_batches() {
            send_sorted_columns(rec, "world/com", times(), cols);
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
