//! Where a Rerun stream goes: a viewer to spawn, a running viewer to connect to, a file; and
//! the two Rerun sinks of ours that make each failure visible: the `.rrd` file written by
//! Rerun's encoder onto a file of ours (a failed write is seen here with its OS error, not
//! only in Rerun's log), and the viewer's gRPC link whose state can be read.

use rerun::external::re_log_encoding::{CrateVersion, EncodeError, Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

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

/// An `.rrd` file: Rerun's own encoder (the format and the footer Rerun's `FileSink` writes)
/// onto a buffered file of ours. The first failed write is kept, with its OS error, and nothing
/// is written after it; [`RrdFile::finish`] writes the footer and says whether the whole file
/// reached the disk. Clones share the file: one is Rerun's sink, one stays with the stream's
/// thread to finish it.
#[derive(Clone)]
pub(super) struct RrdFile(Arc<Mutex<RrdState>>);

struct RrdState {
    /// None once finished or failed.
    encoder: Option<Encoder<BufWriter<std::fs::File>>>,
    error: Option<String>,
}

/// The file's write buffer: a chunk of a batch is a few hundred KB.
const RRD_BUFFER_BYTES: usize = 1 << 20;

/// A write error as its cause alone (`No space left on device (os error 28)`).
fn cause(e: EncodeError) -> String {
    match e {
        EncodeError::Write(io) => io.to_string(),
        other => other.to_string(),
    }
}

impl RrdFile {
    /// Creates (truncates) `path` and writes the stream's header.
    pub fn create(path: &Path) -> Result<RrdFile, String> {
        let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            BufWriter::with_capacity(RRD_BUFFER_BYTES, file),
        )
        .map_err(cause)?;
        Ok(RrdFile(Arc::new(Mutex::new(RrdState {
            encoder: Some(encoder),
            error: None,
        }))))
    }

    fn state(&self) -> MutexGuard<'_, RrdState> {
        // a panic while holding it leaves plain data: the state is still usable
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The first write that failed, if one did.
    pub fn error(&self) -> Option<String> {
        self.state().error.clone()
    }

    /// Writes the footer and flushes the buffer: Ok when every byte of the recording was
    /// written, else the first failure. Nothing is written after this.
    pub fn finish(&self) -> Result<(), String> {
        let mut s = self.state();
        if let Some(mut encoder) = s.encoder.take() {
            let done = encoder.finish().and_then(|()| encoder.into_inner());
            let flushed = done
                .map_err(cause)
                .and_then(|w| w.into_inner().map_err(|e| e.error().to_string()));
            if let Err(e) = flushed {
                s.error.get_or_insert(e);
            }
        }
        s.error.clone().map_or(Ok(()), Err)
    }
}

impl LogSink for RrdFile {
    fn send(&self, msg: LogMsg) {
        let mut s = self.state();
        if let Some(encoder) = s.encoder.as_mut() {
            if let Err(e) = encoder.append(&msg) {
                s.encoder = None;
                s.error = Some(cause(e));
            }
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut s = self.state();
        let flushed = s
            .encoder
            .as_mut()
            .map(|e| e.flush_blocking().map_err(cause));
        if let Some(Err(e)) = flushed {
            s.encoder = None;
            s.error = Some(e);
        }
        s.error
            .clone()
            .map_or(Ok(()), |e| Err(SinkFlushError::failed(e)))
    }
}

/// The gRPC link to a viewer, shared: Rerun's sink sends through it, the stream's thread reads
/// whether the viewer closed it (Rerun's client does not reconnect once disconnected).
#[derive(Clone)]
pub(super) struct ViewerLink(Arc<GrpcSink>);

impl ViewerLink {
    pub fn new(url: &str) -> Result<ViewerLink, String> {
        let uri: rerun::external::re_uri::ProxyUri = url
            .parse()
            .map_err(|e| format!("`{url}` is not a viewer's URL: {e}"))?;
        Ok(ViewerLink(Arc::new(GrpcSink::new(uri))))
    }

    /// Whether the viewer closed the connection or it broke (no more data goes through).
    pub fn is_closed(&self) -> bool {
        matches!(self.0.status(), GrpcSinkConnectionState::Disconnected(_))
    }
}

impl LogSink for ViewerLink {
    fn send(&self, msg: LogMsg) {
        self.0.send(msg);
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        self.0.flush_blocking(timeout)
    }

    fn default_batcher_config(&self) -> rerun::log::ChunkBatcherConfig {
        self.0.default_batcher_config()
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
}
