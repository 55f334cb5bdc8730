//! Where a Rerun stream goes: a viewer to spawn, a running viewer to connect to, a file.

use std::path::PathBuf;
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
