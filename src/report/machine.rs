//! The facts of the machine and the build a report ran on.

/// The crates' versions as built.
const CARGO_LOCK: &str = include_str!("../../Cargo.lock");

/// The machine a report ran on.
#[derive(Debug, Clone)]
pub struct Machine {
    pub os: String,
    pub kernel: String,
    pub cpu: String,
    pub cores: usize,
}

impl Machine {
    /// Reads /etc/os-release and /proc where present.
    pub fn this() -> Self {
        let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
        let field = |text: &str, key: &str| {
            text.lines().find_map(|l| {
                let (k, v) = l.split_once([':', '='])?;
                (k.trim() == key).then(|| v.trim().trim_matches('"').to_string())
            })
        };
        let cpuinfo = read("/proc/cpuinfo");
        Machine {
            os: field(&read("/etc/os-release"), "PRETTY_NAME")
                .unwrap_or_else(|| std::env::consts::OS.to_string()),
            kernel: read("/proc/sys/kernel/osrelease").trim().to_string(),
            cpu: field(&cpuinfo, "model name")
                .unwrap_or_else(|| std::env::consts::ARCH.to_string()),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// The versions of `name` in this build's Cargo.lock.
pub fn built_version(name: &str) -> String {
    locked_version(CARGO_LOCK, name)
}

/// The versions of `name` in Cargo.lock (several when more than one is built), e.g. "0.36.0".
pub fn locked_version(lock: &str, name: &str) -> String {
    let table: toml::Table = lock.parse().unwrap_or_default();
    let mut versions: Vec<String> = table
        .get("package")
        .and_then(|p| p.as_array())
        .into_iter()
        .flatten()
        .filter(|p| p.get("name").and_then(|n| n.as_str()) == Some(name))
        .filter_map(|p| p.get("version")?.as_str().map(str::to_string))
        .collect();
    versions.sort();
    if versions.is_empty() {
        "not in Cargo.lock".into()
    } else {
        versions.join(", ")
    }
}

/// `secs` since the Unix epoch as a UTC date and time, "2026-12-16 17:05 UTC".
pub fn utc(secs: u64) -> String {
    // days to a civil date (H. Hinnant's algorithm)
    let days = (secs / 86_400) as i64;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let s = secs % 86_400;
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        s / 3600,
        s % 3600 / 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_and_locked_versions() {
        assert_eq!(utc(0), "1970-01-01 00:00 UTC");
        // 2026-12-16 17:05:00 UTC
        assert_eq!(utc(1_797_440_700), "2026-12-16 17:05 UTC");
        assert_eq!(utc(951_782_400), "2000-02-29 00:00 UTC");
        let lock = "[[package]]\nname = \"a\"\nversion = \"1.0.0\"\n\n[[package]]\nname = \
                    \"a\"\nversion = \"0.9.1\"\n";
        assert_eq!(locked_version(lock, "a"), "0.9.1, 1.0.0");
        assert_eq!(locked_version(lock, "b"), "not in Cargo.lock");
        assert!(built_version("rapier3d").starts_with("0.36"));
    }
}
