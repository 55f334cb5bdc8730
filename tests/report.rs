//! `wlr-studio report` as a user meets it: the binary writes one self-contained HTML page with
//! both scenarios' tables, a tuned preset's column and every departure from the paper, and the
//! page renders in a real browser (Debian's headless Chromium), not blank. Bad input is
//! refused with exit 2 before any run.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");

mod tempdir;
use tempdir::TmpDir;

/// A folder for the test, removed when it drops (the test passed or failed).
fn tmp(name: &str) -> TmpDir {
    TmpDir::new("report", name)
}

/// A preset beyond the paper (both feedforwards), so the tuned column differs from the defaults.
const PRESET: &str = "[gains]\naccel_feedforward = true\nmoment_feedforward = true\n";

/// docs/departures.md's departures, read here independently of `report`: one item per `- ` line
/// between the markers, continuation lines joined, markdown's `**` and backticks dropped.
fn readme_departures() -> Vec<String> {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/departures.md"))
            .unwrap();
    let start = readme
        .find("<!-- departures:")
        .expect("docs/departures.md: departures marker");
    let end = readme
        .find("<!-- departures end -->")
        .expect("docs/departures.md: end marker");
    let list = &readme[start..end];
    let mut items: Vec<String> = Vec::new();
    for line in list.lines().skip(1) {
        match line.strip_prefix("- ") {
            Some(item) => items.push(item.to_string()),
            None => items.last_mut().unwrap().push_str(&format!(" {line}")),
        }
    }
    items
        .iter()
        .map(|i| normalise(&i.replace("**", "").replace('`', "")))
        .collect()
}

fn normalise(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The page's text: tags removed (block tags leave a space, inline ones nothing), the entities
/// `report::escape` writes decoded, white space collapsed.
fn text_of(html: &str) -> String {
    let mut out = String::new();
    let mut tag: Option<String> = None;
    for c in html.chars() {
        match (&mut tag, c) {
            (None, '<') => tag = Some(String::new()),
            (Some(t), '>') => {
                let name = t
                    .trim_start_matches('/')
                    .split_whitespace()
                    .next()
                    .unwrap_or("");
                if !matches!(name, "strong" | "code") {
                    out.push(' ');
                }
                tag = None;
            }
            (Some(t), c) => t.push(c),
            (None, c) => out.push(c),
        }
    }
    let out = out
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    normalise(&out)
}

/// Every value of `attr="..."` in `html`.
fn attribute_values<'a>(html: &'a str, attr: &str) -> Vec<&'a str> {
    let key = format!("{attr}=\"");
    html.match_indices(&key)
        .map(|(i, _)| {
            let rest = &html[i + key.len()..];
            &rest[..rest.find('"').unwrap_or(rest.len())]
        })
        .collect()
}

#[test]
fn the_report_is_self_contained_complete_and_renders_in_chromium() {
    let dir = tmp("full");
    let preset = dir.join("feedforward.toml");
    std::fs::write(&preset, PRESET).unwrap();
    let out = dir.join("out");
    // from a folder with no assets: the scenarios are embedded in the binary
    let o = Command::new(BIN)
        .current_dir(&dir)
        .args(["report", "--out"])
        .arg(&out)
        .arg("--preset")
        .arg(&preset)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "exit {:?}: {stderr}", o.status);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("tuned") && stdout.contains("report.html"),
        "{stdout}"
    );
    let path = out.join("report.html");
    let html = std::fs::read_to_string(&path).unwrap();

    assert_self_contained(&html);
    assert_tables(&html);
    assert_departures(&html);
    assert_renders_in_chromium(&dir, &path);
}

/// No address anywhere in the page, every image an inline PNG of the plots' size.
fn assert_self_contained(html: &str) {
    let lower = html.to_lowercase();
    for bad in [
        "http://", "https://", "url(", "@import", "href=", "<script", "<link",
    ] {
        assert!(!lower.contains(bad), "the page holds `{bad}`");
    }
    let sources = attribute_values(html, "src");
    assert!(
        sources.len() >= 6,
        "A's 4 plots and B's 2: {} sources",
        sources.len()
    );
    for src in &sources {
        let b64 = src
            .strip_prefix("data:image/png;base64,")
            .unwrap_or_else(|| panic!("a source that is not a data: PNG: {src:.60}"));
        use base64::Engine as _;
        let png = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .expect("valid base64");
        let img = image::load_from_memory(&png).expect("a valid PNG");
        assert_eq!(
            (img.width(), img.height()),
            wlr_studio::report::figures::PLOT_SIZE
        );
    }
}

/// Both scenarios' tables, with the paper's figures, the tuned column and a verdict per
/// compared row and column.
fn assert_tables(html: &str) {
    for id in ["id=\"scenario-a\"", "id=\"scenario-b\""] {
        assert!(html.contains(id), "no table {id}");
    }
    let text = text_of(html);
    for figure in [
        "2.656 %",
        "-0.1204 m/s",
        "+0.1328 m/s",
        "-2.573 mm",
        "+4.84 mm",
        "-0.0184 rad",
        "+0.0169 rad",
        "about 45 N m",
        "1.115 s",
        "1.719 s",
        "3.522 s",
        "within mu = 0.15",
        "tuned: feedforward.toml",
        "paper-velocity",
        "paper-ice",
        "rapier3d",
        "wgpu",
        "egui",
        "rerun",
        "steps/s",
    ] {
        assert!(text.contains(figure), "the page lacks `{figure}`");
    }
    // a row per figure of the catalogue: 12 compared for A and 4 for B, each with a verdict
    // per column, and B's 4 event times and engine |F|/N shown without one
    let verdicts = html.matches("class=\"pass\"").count() + html.matches("class=\"fail\"").count();
    assert_eq!(
        verdicts,
        2 * (12 + 4),
        "a verdict per compared row and column"
    );
    assert_eq!(
        html.matches("class=\"info\"").count(),
        2 * 4,
        "B's rows without a verdict"
    );
    assert!(
        text.contains("of 16 of the paper's figures met"),
        "the tally counts comparisons"
    );
}

/// Every departure of docs/departures.md, in full.
fn assert_departures(html: &str) {
    let text = text_of(html);
    let departures = readme_departures();
    assert!(departures.len() >= 10, "{departures:?}");
    assert_eq!(
        html.matches("class=\"departure\"").count(),
        departures.len()
    );
    for d in &departures {
        assert!(
            text.contains(d.as_str()),
            "the page lacks the departure `{d}`"
        );
    }
}

/// The page rendered by a real browser is not blank: its plots and tables show.
fn assert_renders_in_chromium(dir: &Path, path: &Path) {
    let shot = dir.join("shot.png");
    let profile = dir.join("chromium-profile");
    let browser = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1280,2000")
        .arg(format!("file://{}", path.display()))
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run chromium ({e}): install Debian's package with \
                 `apt-get install -y chromium` (scripts/test-all.sh does)"
            )
        });
    assert!(
        browser.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&browser.stderr)
    );
    let img = image::open(&shot).expect("chromium wrote a PNG").to_rgb8();
    assert_eq!(img.dimensions(), (1280, 2000));
    let n = f64::from(img.width() * img.height());
    let non_white = img.pixels().filter(|p| p.0 != [255, 255, 255]).count() as f64 / n;
    let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    // the defaults' line colour, drawn only inside the plots (the page's CSS has no such
    // colour): the PNGs were decoded and shown
    let ours_line = img.pixels().filter(|p| p.0 == [31, 119, 180]).count();
    eprintln!(
        "screenshot: {:.1} % not white, {} colours, {ours_line} pixels of the plots' blue",
        100.0 * non_white,
        colours.len()
    );
    // A blank page is 100 % white with one colour and no blue. This page (the grey
    // background, the table cells, the text, the plots) measured 46 % not white, about 2,700
    // colours and 6,400 pixels of the plots' blue in this window (2026-12-16, Chromium 156):
    // the thresholds are about half of that, so a page whose plots or tables did not render
    // fails while a change of layout or of fonts passes.
    assert!(non_white > 0.2, "{:.1} % not white", 100.0 * non_white);
    assert!(colours.len() > 1000, "{} colours", colours.len());
    assert!(ours_line > 3000, "{ours_line} pixels of the plots' blue");
}

#[test]
fn bad_input_is_refused_before_any_run() {
    let dir = tmp("bad");
    // a preset that is not there: exit 2, the file named, nothing written
    let out = dir.join("out");
    let missing = dir.join("no-such-preset.toml");
    let o = Command::new(BIN)
        .args(["report", "--out"])
        .arg(&out)
        .arg("--preset")
        .arg(&missing)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no-such-preset.toml"), "{err}");
    assert!(!out.exists());
    // a preset value out of its range: the key and the range named
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[gains]\nlambda = -1.0\n").unwrap();
    let o = Command::new(BIN)
        .args(["report", "--out"])
        .arg(&out)
        .arg("--preset")
        .arg(&bad)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("gains.lambda") && err.contains("(0, 1000]"),
        "{err}"
    );
    assert!(!out.exists());
    // an output folder that cannot be made (below a plain file): exit 2, no run (the summary
    // is printed only after the runs)
    let file = dir.join("plain-file");
    std::fs::write(&file, b"").unwrap();
    let o = Command::new(BIN)
        .args(["report", "--out"])
        .arg(file.join("report"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--out") && err.contains("plain-file"), "{err}");
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!err.contains("panicked"), "{err}");
}
