//! The README cannot drift from the program: every flag its command synopses name must be one
//! that the subcommand's `--help` lists, and every subcommand the program has must have a
//! synopsis. (The README's Rust code is compiled and run as doctests from `src/lib.rs`.)

use std::collections::BTreeMap;
use std::process::Command;

const README: &str = include_str!("../README.md");

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_droplet"))
        .args(args)
        .arg("--help")
        .output()
        .expect("the droplet binary runs");
    assert!(out.status.success(), "droplet {args:?} --help failed");
    String::from_utf8(out.stdout).expect("help is UTF-8")
}

/// The synopses: the code block under "## The command line", one entry per subcommand, its
/// continuation lines (ending in `\`) joined.
fn synopses() -> BTreeMap<String, String> {
    let section = README
        .split("## The command line")
        .nth(1)
        .expect("README has a '## The command line' section");
    let block = section
        .split("```")
        .nth(1)
        .expect("the section opens with a code block of synopses");
    let mut out = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in block.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("droplet ") {
            let sub = rest.split_whitespace().next().unwrap_or("").to_string();
            current = Some(sub.clone());
            out.entry(sub).or_insert_with(String::new).push_str(rest);
        } else if let Some(sub) = &current {
            out.get_mut(sub).unwrap().push_str(line);
        }
        out.entry(current.clone().unwrap_or_default())
            .or_insert_with(String::new)
            .push(' ');
    }
    out.remove("");
    out
}

fn flags(text: &str) -> Vec<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .filter(|w| w.starts_with("--") && w.len() > 2)
        .map(str::to_string)
        .collect()
}

#[test]
fn every_synopsis_flag_is_in_the_subcommands_help() {
    let synopses = synopses();
    assert!(synopses.len() >= 10, "found only {:?}", synopses.keys());
    let mut missing = Vec::new();
    for (sub, text) in &synopses {
        let h = help(&[sub]);
        for flag in flags(text) {
            if !h.contains(&flag) {
                missing.push(format!("droplet {sub} {flag}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "README flags that --help does not list: {missing:?}"
    );
}

#[test]
fn every_subcommand_has_a_synopsis() {
    let synopses = synopses();
    let top = help(&[]);
    let commands = top
        .split("Commands:")
        .nth(1)
        .expect("the top-level help lists its commands");
    let mut missing = Vec::new();
    for line in commands.lines() {
        let line = line.trim_start();
        if line.is_empty() || line.starts_with("Options:") {
            if line.starts_with("Options:") {
                break;
            }
            continue;
        }
        let name = line.split_whitespace().next().unwrap_or("");
        // Continuation lines of a command's description start with lower-case prose too;
        // a command name is followed by at least two spaces in clap's layout.
        if !line.contains("  ") || name == "help" {
            continue;
        }
        if !synopses.contains_key(name) {
            missing.push(name.to_string());
        }
    }
    assert!(
        missing.is_empty(),
        "subcommands without a README synopsis: {missing:?}"
    );
}
