//! README.md against the binary and the repository (issue #17): the bracketed defaults of
//! "The CLI at a glance" are the defaults `--help` states, every flag shown there exists,
//! and every relative link and repository path the README names resolves inside the
//! repository (a fresh clone has nothing outside it).
//!
//! The README block's convention, which this test enforces: `[--flag]` is a switch;
//! `[--flag PLACEHOLDER]` (upper case, e.g. `FILE`, `START_M:END_M:NAME`, `K/N`) names a
//! value without claiming a default; `[--flag value]` (anything with a lower-case letter or
//! only digits) claims that `value` is the default — for `a|b|c`, the first of the choices.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn readme() -> String {
    std::fs::read_to_string(repo().join("README.md")).unwrap()
}

/// The command lines of the "CLI at a glance" block: command → its text (continuation
/// lines joined; parenthesised comment lines dropped).
fn glance_commands(readme: &str) -> BTreeMap<String, String> {
    let start = readme.find("## The CLI at a glance").unwrap();
    let block = &readme[start..];
    let open = block.find("```sh\n").unwrap() + 6;
    let close = open + block[open..].find("```").unwrap();
    let mut commands: BTreeMap<String, String> = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in block[open..close].lines() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("adhesion-cli ") {
            let name = rest.split_whitespace().next().unwrap().to_string();
            let text = rest[name.len()..].to_string();
            commands.insert(name.clone(), text);
            current = Some(name);
        } else if t.starts_with('(') || t.is_empty() {
            continue;
        } else if let Some(c) = &current {
            let text = commands.get_mut(c).unwrap();
            text.push(' ');
            text.push_str(t);
        }
    }
    commands
}

/// Top-level `[...]` groups of a command line (nested brackets kept inside their group).
fn groups(text: &str) -> Vec<String> {
    let (mut out, mut depth, mut cur) = (Vec::new(), 0usize, String::new());
    for ch in text.chars() {
        match ch {
            '[' => {
                if depth > 0 {
                    cur.push(ch);
                }
                depth += 1;
            }
            ']' => {
                depth -= 1;
                if depth > 0 {
                    cur.push(ch);
                } else {
                    out.push(std::mem::take(&mut cur));
                }
            }
            _ if depth > 0 => cur.push(ch),
            _ => {}
        }
    }
    out
}

/// Flags written outside brackets (required options such as `--output FILE`).
fn bare_flags(text: &str) -> Vec<String> {
    let mut depth = 0usize;
    let mut outside = String::new();
    for ch in text.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => outside.push(ch),
            _ => outside.push(' '),
        }
    }
    outside
        .split_whitespace()
        .filter(|w| w.starts_with("--"))
        .map(str::to_string)
        .collect()
}

/// `--a X --b Y` → (`--a`, `X`), (`--b`, `Y`); a trailing `...` (repeatable) dropped.
fn flags_and_values(alternative: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, Vec<&str>)> = Vec::new();
    for word in alternative.split_whitespace() {
        if word.starts_with("--") {
            out.push((word.to_string(), Vec::new()));
        } else if let Some((_, v)) = out.last_mut() {
            v.push(word);
        }
    }
    out.into_iter()
        .map(|(f, v)| (f, v.join(" ").trim_end_matches("...").trim().to_string()))
        .collect()
}

/// A value that names what to give rather than claiming a default: it starts with an
/// upper-case letter (`FILE`, `GEOMETRY.csv`, `START_M:END_M:NAME`) or is `..`.
fn is_placeholder(value: &str) -> bool {
    value == ".." || value.starts_with(|c: char| c.is_ascii_uppercase())
}

fn help(command: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([command, "--help"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{command} --help");
    String::from_utf8(out.stdout).unwrap()
}

/// The help paragraph of `flag` (from its option line to the next option line).
fn paragraph(help: &str, flag: &str) -> Option<String> {
    let lines: Vec<&str> = help.lines().collect();
    let is_option = |l: &str| {
        let t = l.trim_start();
        let short = t.len() > 4 && t.starts_with('-') && t.get(2..4) == Some(", ");
        l.starts_with("  ") && (t.starts_with("--") || short)
    };
    let names = |l: &str| l.split([' ', ',', '=', '<', '[']).any(|w| w == flag);
    let start = lines.iter().position(|l| is_option(l) && names(l))?;
    let end = lines[start + 1..]
        .iter()
        .position(|l| is_option(l))
        .map_or(lines.len(), |k| start + 1 + k);
    Some(lines[start..end].join("\n"))
}

fn states_default(paragraph: &str, value: &str) -> bool {
    let p = paragraph.replace('\n', " ");
    let p = p.split_whitespace().collect::<Vec<_>>().join(" ");
    [
        format!("[default: {value}]"),
        format!("Default {value}."),
        format!("Default {value};"),
        format!("Default {value} "),
        format!("default {value})"),
        format!("default {value}."),
        format!("default {value};"),
        format!("default {value},"),
        format!("default {value} "),
        format!("Default: {value}"),
    ]
    .iter()
    .any(|needle| p.contains(needle.as_str()) || p.ends_with(needle.trim_end()))
}

#[test]
fn readme_cli_defaults_are_the_help_defaults() {
    let text = readme();
    let commands = glance_commands(&text);
    assert!(commands.len() >= 13, "{:?}", commands.keys());
    let mut problems = Vec::new();
    let mut claims = 0;
    for (command, line) in &commands {
        // `analyze` lists its methods, each with its own help (docs/cli-analyze.md).
        if command == "analyze" {
            continue;
        }
        let h = help(command);
        // Flags shown outside brackets are required: clap's usage line names them.
        let usage = h.lines().find(|l| l.starts_with("Usage:")).unwrap_or("");
        for flag in bare_flags(line) {
            if paragraph(&h, &flag).is_none() {
                problems.push(format!("{command}: {flag} is not an option of --help"));
            } else if !usage.split_whitespace().any(|w| w == flag) {
                problems.push(format!(
                    "{command}: README shows {flag} as required, --help's usage does not: {usage}"
                ));
            }
        }
        for group in groups(line) {
            for (flag, value) in group.split(" | ").flat_map(flags_and_values) {
                let Some(p) = paragraph(&h, &flag) else {
                    problems.push(format!("{command}: {flag} is not an option of --help"));
                    continue;
                };
                if value.is_empty() || value.starts_with('[') || is_placeholder(&value) {
                    continue;
                }
                let claimed = value.split('|').next().unwrap();
                claims += 1;
                if !states_default(&p, claimed) {
                    problems.push(format!(
                        "{command}: README shows [{flag} {value}] but --help does not state default {claimed}:\n{p}"
                    ));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(
        claims >= 20,
        "only {claims} defaults checked: has the block changed form?"
    );
}

/// Each `[text](target)` link and each repository path in backticks resolves inside the
/// repository; nothing points outside it.
#[test]
fn readme_links_resolve_inside_the_repository() {
    let text = readme();
    assert!(
        !text.contains("../"),
        "README points outside the repository"
    );
    let mut missing = Vec::new();
    let mut checked = 0;
    // Markdown links.
    let mut rest = text.as_str();
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        let end = after.find(')').unwrap();
        let target = after[..end].split('#').next().unwrap();
        rest = &after[end..];
        if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
            continue;
        }
        checked += 1;
        if !repo().join(target).exists() {
            missing.push(target.to_string());
        }
    }
    // Paths in backticks: `docs/x.md`, `crates/adhesion/examples/pipeline.rs`, …
    let roots = [
        "docs/",
        "crates/",
        "fixtures/",
        "tools/",
        "studies/",
        "examples/",
        "python/",
    ];
    for span in text.split('`').skip(1).step_by(2) {
        for word in span.split_whitespace() {
            let w = word.trim_matches(|c: char| matches!(c, ',' | ';' | ':' | '.' | '(' | ')'));
            if !roots.iter().any(|r| w.starts_with(r)) || w.contains(['*', '{', '<']) {
                continue;
            }
            checked += 1;
            if !repo().join(w).exists() {
                missing.push(w.to_string());
            }
        }
    }
    for f in [
        "LICENSE-MIT",
        "LICENSE-APACHE",
        "CITATION.cff",
        "CHANGELOG.md",
    ] {
        assert!(repo().join(f).exists(), "{f}");
    }
    assert!(checked >= 20, "only {checked} links checked");
    assert!(
        missing.is_empty(),
        "README names paths that do not exist: {missing:?}"
    );
}
