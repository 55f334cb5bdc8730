//! The layering of ARCHITECTURE.md, checked: each module's files may not name what its row's
//! "may not import" column forbids. Reads `use` lines and paths in code (comments stripped),
//! so a forbidden type reached by its full path is caught too.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// External crates, by the name ARCHITECTURE.md uses.
const CRATES: &[(&str, &[&str])] = &[
    ("rapier", &["rapier3d"]),
    ("wgpu", &["wgpu"]),
    (
        "egui",
        &["egui", "eframe", "egui_plot", "egui_wgpu", "egui_kittest"],
    ),
    ("rerun", &["rerun"]),
];

/// A module's rule: forbidden crates, forbidden modules, allowed exceptions.
#[derive(Debug, Default)]
struct Rule {
    crates: Vec<&'static str>,
    modules: Vec<String>,
    except: Vec<String>,
}

fn rules(architecture: &str, modules: &[String]) -> BTreeMap<String, Rule> {
    let mut out = BTreeMap::new();
    for line in architecture.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 5 || !cells[1].starts_with('`') {
            continue;
        }
        let module = cells[1].trim_matches('`').to_string();
        let mut rule = Rule::default();
        for item in cells[3].split(',').map(str::trim) {
            let (name, but) = match item.split_once("(but ") {
                Some((n, b)) => (n.trim(), Some(b.trim_end_matches(')'))),
                None => (item, None),
            };
            if let Some(b) = but {
                // `(but a; b)`: several exceptions
                rule.except
                    .extend(b.split(';').map(|e| e.trim().trim_matches('`').to_string()));
            }
            if name == "every other module" {
                rule.modules
                    .extend(modules.iter().filter(|m| **m != module).cloned());
            } else if name.starts_with('`') {
                rule.modules.push(name.trim_matches('`').to_string());
            } else if let Some((_, names)) = CRATES.iter().find(|(k, _)| *k == name) {
                rule.crates.extend(names.iter());
            } else {
                assert!(
                    name.is_empty() || name == "(composition)",
                    "ARCHITECTURE.md, row {module}: unknown item `{name}`"
                );
            }
        }
        out.insert(module, rule);
    }
    out
}

/// The crate's modules: `src/<m>.rs` or `src/<m>/`.
fn modules() -> Vec<String> {
    let mut m: Vec<String> = std::fs::read_dir("src")
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            let stem = p.file_stem()?.to_str()?.to_string();
            (p.is_dir() || p.extension()? == "rs").then_some(stem)
        })
        .filter(|m| m != "lib")
        .collect();
    m.sort();
    m.dedup();
    m
}

fn files_of(module: &str) -> Vec<PathBuf> {
    let file = PathBuf::from(format!("src/{module}.rs"));
    if file.exists() {
        return vec![file];
    }
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::from(format!("src/{module}"))];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out
}

/// The code of a file without comments (line comments; doc comments are line comments).
fn code(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| match l.find("//") {
            Some(i) if !l[..i].contains('"') => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Whether `text` names `word` followed by `::` as a path start (not as part of a longer name).
fn names_path(text: &str, word: &str) -> Vec<String> {
    let pat = format!("{word}::");
    let mut hits = Vec::new();
    let mut from = 0;
    while let Some(i) = text[from..].find(&pat) {
        let at = from + i;
        let before = text[..at].chars().next_back();
        let standalone = !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':');
        if standalone {
            let end = text[at..]
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .map_or(text.len(), |e| at + e);
            hits.push(text[at..end].to_string());
        }
        from = at + pat.len();
    }
    hits
}

fn violations(modules: &[String], rules: &BTreeMap<String, Rule>) -> Vec<String> {
    let mut bad = Vec::new();
    for module in modules {
        let Some(rule) = rules.get(module) else {
            bad.push(format!("module `{module}` has no row in ARCHITECTURE.md"));
            continue;
        };
        for file in files_of(module) {
            let text = code(&file);
            for c in &rule.crates {
                for hit in names_path(&text, c) {
                    bad.push(format!("{}: `{hit}` ({c} is forbidden)", file.display()));
                }
            }
            for m in &rule.modules {
                for hit in names_path(&text, &format!("crate::{m}")) {
                    let allowed = rule.except.iter().any(|e| {
                        hit.strip_prefix("crate::")
                            .is_some_and(|h| h == e || h.starts_with(&format!("{e}::")))
                    });
                    if !allowed {
                        bad.push(format!("{}: `{hit}` (`{m}` is forbidden)", file.display()));
                    }
                }
            }
        }
    }
    bad
}

#[test]
fn every_module_keeps_to_its_row_of_architecture_md() {
    let arch = std::fs::read_to_string("ARCHITECTURE.md").unwrap();
    let modules = modules();
    let rules = rules(&arch, &modules);
    let bad = violations(&modules, &rules);
    assert!(bad.is_empty(), "layering violations:\n{}", bad.join("\n"));
    // the rows name modules that exist
    for m in rules.keys() {
        assert!(
            modules.contains(m),
            "ARCHITECTURE.md names `{m}`, not in src/"
        );
    }
}

/// The check can fail: a rule forbidding what a module does use is reported.
#[test]
fn a_forbidden_import_is_reported() {
    let modules = modules();
    let strict =
        "| `sim` | x | rapier, `model` |\n| `control` | x | `sensors` (but `sensors::Sensors`) |";
    let rules = rules(strict, &modules);
    let bad: Vec<String> = violations(&["sim".into(), "control".into()], &rules);
    assert!(bad.iter().any(|b| b.contains("rapier3d")), "{bad:?}");
    assert!(bad.iter().any(|b| b.contains("crate::model")), "{bad:?}");
    assert!(
        bad.iter().any(|b| b.contains("crate::sensors::")
            && !b.ends_with("crate::sensors::Sensors` (`sensors` is forbidden)")),
        "{bad:?}"
    );
}

/// Every file of a module with more than one is listed, with its job, in ARCHITECTURE.md's
/// table of files; and every file listed exists.
#[test]
fn every_file_has_its_line_in_architecture_md() {
    let arch = std::fs::read_to_string("ARCHITECTURE.md").unwrap();
    let files_section = arch
        .split("## Files of the modules with more than one")
        .nth(1)
        .expect("ARCHITECTURE.md has its table of files");
    let listed: Vec<String> = files_section
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(String::from)
        .collect();
    let mut missing = Vec::new();
    for module in modules() {
        if Path::new(&format!("src/{module}.rs")).exists() {
            continue;
        }
        for f in files_of(&module) {
            let rel = f
                .strip_prefix("src")
                .unwrap()
                .to_string_lossy()
                .trim_start_matches('/')
                .to_string();
            if !listed.contains(&rel) {
                missing.push(rel);
            }
        }
    }
    assert!(
        missing.is_empty(),
        "files without a line in ARCHITECTURE.md: {missing:?}"
    );
    for l in &listed {
        assert!(
            Path::new("src").join(l).exists(),
            "ARCHITECTURE.md lists `{l}`, not in src/"
        );
    }
}
