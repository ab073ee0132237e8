//! Every figure `README.md` and `docs/verify.md` show about `verify` and `simulate` is checked
//! here against the outputs of a test-checked run:
//!
//! - `verify`'s sample tables and counterexamples (text blocks opening with `scenario `,
//!   `#  obligation` or `[n] `) against the report snapshots `verify__report_<model>.snap`,
//!   which `verify.rs` takes from the proof-freshness run (times redacted on both sides);
//! - the results tables (one column per design) and the state-count table against the committed
//!   proofs `proofs/<model>.json`, which the same run keeps up to date;
//! - the flight table against the snapshots of `simulate.rs`.
//!
//! A figure in one of those tables that no rule here checks fails the test, so a new figure
//! needs a check. The `$ des` examples are checked by `des_docs.rs`.

use std::path::{Path, PathBuf};

use serde_json::Value;

mod support;
use support::assert_in_order;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The content of a committed insta snapshot (after its `---` header).
fn snapshot(name: &str) -> String {
    let text = read(&format!("crates/cli/tests/snapshots/{name}.snap"));
    let body = text.splitn(3, "---\n").nth(2).expect("snapshot header");
    body.to_string()
}

/// The lines of every fenced block of `doc`.
fn blocks(doc: &str) -> Vec<Vec<&str>> {
    let mut out = Vec::new();
    let mut current: Option<Vec<&str>> = None;
    for line in doc.lines() {
        if line.starts_with("```") {
            match current.take() {
                Some(b) => out.push(b),
                None => current = Some(Vec::new()),
            }
        } else if let Some(b) = current.as_mut() {
            b.push(line);
        }
    }
    out
}

/// Every markdown table of `doc`: the header's cells, then each body row's cells.
fn tables(doc: &str) -> Vec<(Vec<String>, Vec<Vec<String>>)> {
    let cells = |l: &str| -> Vec<String> {
        let inner = l.trim().trim_start_matches('|').trim_end_matches('|');
        // `\|` is a pipe inside a cell.
        inner
            .replace("\\|", "\u{0}")
            .split('|')
            .map(|c| c.replace('\u{0}', "|").trim().to_string())
            .collect()
    };
    let mut out: Vec<(Vec<String>, Vec<Vec<String>>)> = Vec::new();
    let mut in_table = false;
    for line in doc.lines() {
        let t = line.trim();
        if !t.starts_with('|') {
            in_table = false;
            continue;
        }
        if !in_table {
            out.push((cells(t), Vec::new()));
            in_table = true;
        } else if !t.starts_with("|--") && !t.starts_with("|---") {
            if let Some((_, rows)) = out.last_mut() {
                rows.push(cells(t));
            }
        }
    }
    out
}

/// The figures of a text with the words before and after each.
fn figures_in_context(text: &str) -> Vec<(String, String, String)> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let strip = |w: &str| {
        w.trim_matches(|c: char| "()[]:;,`*".contains(c))
            .to_string()
    };
    let is_number = |w: &str| {
        let mut groups = w.split(',');
        let first = groups.next().unwrap_or_default();
        !first.is_empty()
            && first.split('.').count() <= 2
            && first
                .split('.')
                .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
            && groups.all(|g| g.len() == 3 && g.bytes().all(|b| b.is_ascii_digit()))
    };
    words
        .iter()
        .enumerate()
        .filter_map(|(i, w)| {
            let n = strip(w);
            let before = i
                .checked_sub(1)
                .map(|j| strip(words[j]))
                .unwrap_or_default();
            let after = words.get(i + 1).map(|u| strip(u)).unwrap_or_default();
            is_number(&n).then_some((before, n, after))
        })
        .collect()
}

fn number_value(n: &str) -> u64 {
    n.replace(',', "").parse().unwrap_or_else(|_| panic!("{n}"))
}

fn proof_rows(stem: &str) -> Vec<Value> {
    let v: Value = serde_json::from_str(&read(&format!("proofs/{stem}.json"))).unwrap();
    v["rows"].as_array().unwrap().clone()
}

#[test]
fn verify_outputs_shown_in_the_docs_are_the_checked_reports() {
    let mut checked = 0;
    for doc in ["README.md", "docs/verify.md"] {
        for b in blocks(&read(doc)) {
            let Some(first) = b.first() else { continue };
            let is_report = first.starts_with("scenario ")
                || first.starts_with("#  obligation")
                || (first.starts_with('[') && first.contains("] ") && first.contains(" ("));
            if !is_report {
                continue;
            }
            let model = first
                .strip_prefix("scenario ")
                .and_then(|r| r.split(':').next())
                .unwrap_or("paper");
            let name = format!("verify__report_{model}");
            assert_in_order(doc, &b, &snapshot(&name), &name);
            checked += 1;
        }
    }
    assert!(checked >= 4, "found {checked} report blocks");
}

/// The obligation a results table's first cell names (`6 collision-free`,
/// `1 K_Fk controllable`): by its number, and for obligation 6 by its name.
fn obligation_of(label: &str, rows: &[Value]) -> String {
    let (num, rest) = label.split_once(' ').expect("numbered");
    let num: u64 = num.parse().expect("obligation number");
    let mut names: Vec<&str> = rows
        .iter()
        .filter(|r| r["number"].as_u64() == Some(num))
        .map(|r| r["obligation"].as_str().unwrap())
        .collect();
    names.dedup();
    let rest = rest.replace(' ', "-");
    let found = match names.as_slice() {
        [one] => Some(*one),
        many => many.iter().copied().find(|n| rest.starts_with(n)),
    };
    found
        .unwrap_or_else(|| panic!("no obligation for {label:?}"))
        .to_string()
}

/// The verdict of an obligation for a design over all formations: violated if any is.
fn overall(rows: &[&Value]) -> &'static str {
    let words: Vec<&str> = rows
        .iter()
        .map(|r| r["verdict"]["verdict"].as_str().unwrap())
        .collect();
    ["violated", "unknown"]
        .into_iter()
        .find(|w| words.contains(w))
        .unwrap_or("holds")
}

/// A results table's cell: its verdict word and every figure, against the proof's rows of
/// the obligation for that design (the first formation's row for counts).
fn check_result_cell(doc: &str, cell: &str, rows: &[&Value]) {
    assert!(!rows.is_empty(), "{doc}: no proof rows for {cell:?}");
    let word = cell
        .split(|c: char| !c.is_ascii_alphabetic())
        .find(|w| !w.is_empty())
        .unwrap_or_default();
    assert_eq!(word, overall(rows), "{doc}: verdict of {cell:?}");
    let first = rows[0];
    for (before, n, unit) in figures_in_context(cell) {
        let value = number_value(&n);
        let actual = match (before.as_str(), unit.as_str()) {
            (_, "events") => rows
                .iter()
                .find_map(|r| r["verdict"]["witness"]["steps"].as_array())
                .map(|s| s.len() as u64),
            (_, "conditions" | "triples" | "state") => first["states"].as_u64(),
            // "in phase 1": the formation the counts are from.
            ("phase", _) => {
                assert_eq!(first["formation"], format!("phase{n}"), "{doc}: {cell:?}");
                continue;
            }
            // "circling in ring 2": the first follower's ring on every step of the cycle.
            ("ring", _) => {
                let w = &first["verdict"]["witness"];
                let from = w["loop_start"].as_u64().expect("a lasso") as usize;
                let steps = w["steps"].as_array().unwrap();
                let ring = format!("({n},");
                assert!(
                    steps[from..]
                        .iter()
                        .all(|s| s["regions"].as_str().unwrap().starts_with(&ring)),
                    "{doc}: the cycle of {cell:?} leaves ring {n}"
                );
                continue;
            }
            _ => panic!("{doc}: no check for the figure {n} {unit} in {cell:?}"),
        };
        assert_eq!(actual, Some(value), "{doc}: {n} {unit} in {cell:?}");
    }
}

#[test]
fn results_tables_match_the_committed_proofs() {
    let rows = proof_rows("paper");
    let mut checked = 0;
    for doc in ["README.md", "docs/verify.md"] {
        for (header, body) in tables(&read(doc)) {
            if header.first().map(String::as_str) != Some("obligation") {
                continue;
            }
            assert!(header[1].starts_with("paper's design"), "{doc}: {header:?}");
            assert!(
                header[2].starts_with("corrected design"),
                "{doc}: {header:?}"
            );
            for cells in &body {
                let obligation = obligation_of(&cells[0], &rows);
                for (design, cell) in ["paper", "corrected"].iter().zip(&cells[1..]) {
                    let of: Vec<&Value> = rows
                        .iter()
                        .filter(|r| r["obligation"] == obligation && r["design"] == *design)
                        .collect();
                    check_result_cell(doc, cell, &of);
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 22, "checked {checked} result rows");
}

#[test]
fn state_count_table_matches_the_committed_proofs() {
    let readme = read("README.md");
    let (_, body) = tables(&readme)
        .into_iter()
        .find(|(h, _)| h.first().map(String::as_str) == Some("model"))
        .expect("the state-count table");
    assert!(body.len() >= 3);
    for cells in &body {
        let stem = cells[0]
            .split('`')
            .nth(1)
            .and_then(|p| p.strip_prefix("models/"))
            .and_then(|p| p.strip_suffix(".toml"))
            .unwrap_or_else(|| panic!("model cell {:?}", cells[0]));
        let v: Value = serde_json::from_str(&read(&format!("proofs/{stem}.json"))).unwrap();
        let parameters = v["parameters"].as_str().unwrap();
        for (before, n, unit) in figures_in_context(&cells[0]) {
            let fact = match (before.as_str(), unit.as_str()) {
                // The partition has n_theta - 1 sectors per ring.
                (_, "sectors") => format!("n_theta = {} ", number_value(&n) + 1),
                ("=", _) => format!("N = {n},"),
                _ => panic!("README: no check for {n} {unit} in {:?}", cells[0]),
            };
            assert!(
                parameters.contains(&fact),
                "README: {:?}: {parameters}",
                cells[0]
            );
        }
        let rows = v["rows"].as_array().unwrap();
        for (design, cell) in ["paper", "corrected"].iter().zip(&cells[1..]) {
            // Phase 1: the scenario's first formation, the first row of the design.
            let row = rows
                .iter()
                .find(|r| r["obligation"] == "collision-free" && r["design"] == *design)
                .unwrap_or_else(|| panic!("{stem}: no collision-free row for {design}"));
            assert_eq!(
                row["states"].as_u64(),
                Some(number_value(cell)),
                "README: states of {stem} ({design})"
            );
        }
    }
}

#[test]
fn flight_table_matches_the_simulate_snapshots() {
    let readme = read("README.md");
    let (header, body) = tables(&readme)
        .into_iter()
        .find(|(h, _)| {
            h.get(1)
                .is_some_and(|c| c.starts_with("corrected (default)"))
        })
        .expect("the flight table");
    assert_eq!(header[2], "paper's design");
    assert_eq!(header[3], "the paper");
    let corrected = snapshot("simulate__paper_summary");
    let paper_design = snapshot("simulate__paper_design_summary");
    let mut checked = 0;
    for cells in &body {
        for (column, cell) in cells.iter().enumerate().skip(1) {
            // "follower 1", "ring 3": names, not measurements.
            let measured = figures_in_context(cell)
                .into_iter()
                .filter(|(before, _, _)| before != "follower" && before != "ring")
                .map(|(_, n, unit)| (n, unit));
            for (n, unit) in measured {
                let (text, shown) = match (column, unit.as_str()) {
                    (3, "s") => (&corrected, format!("(paper: {n} s)")),
                    (1 | 2, "s" | "m") => (
                        if column == 1 {
                            &corrected
                        } else {
                            &paper_design
                        },
                        format!("{n} {unit}"),
                    ),
                    (1 | 2, "events") => (
                        if column == 1 {
                            &corrected
                        } else {
                            &paper_design
                        },
                        format!("({n} events"),
                    ),
                    _ => panic!("README: no check for {n} {unit} in {cell:?}"),
                };
                assert!(
                    text.contains(&shown),
                    "README flight table: {shown:?} ({cell:?}) is not in the simulate snapshot"
                );
                checked += 1;
            }
            for alarm in cell.split('`').filter(|w| w.starts_with("Ca_")) {
                let text = if column == 2 {
                    &paper_design
                } else {
                    &corrected
                };
                assert!(text.contains(&format!("alarm {alarm}")), "README: {cell:?}");
            }
        }
    }
    assert!(checked >= 12, "checked {checked} flight figures");
}

#[test]
fn the_scenario_start_paragraph_of_docs_verify_matches_the_notes() {
    // "Each closed-loop row's note also says what happens from the scenario's own initial
    // regions alone ...": its region pairs and state counts are in the notes of proofs/paper.json.
    let doc = read("docs/verify.md");
    let start = doc
        .find("Each closed-loop row's note")
        .expect("the paragraph");
    let paragraph = &doc[start..start + doc[start..].find("\n\n").unwrap_or(doc.len() - start)];
    let notes: Vec<String> = proof_rows("paper")
        .iter()
        .filter(|r| r["obligation"] == "collision-free")
        .map(|r| r["note"].as_str().unwrap().to_string())
        .collect();
    let mut checked = 0;
    for pair in paragraph.split('`').skip(1).step_by(2) {
        let shown = format!("own initial regions {pair} alone");
        assert!(
            notes.iter().any(|n| n.contains(&shown)),
            "docs/verify.md: {pair}"
        );
        checked += 1;
    }
    let flight = snapshot("simulate__paper_summary");
    for (before, n, unit) in figures_in_context(paragraph) {
        match (before.as_str(), unit.as_str()) {
            // "phase 2 states no initial offsets": a phase's name.
            ("phase", _) => {}
            (_, "states") => {
                let shown = format!("({n} states)");
                assert!(
                    notes.iter().any(|x| x.contains(&shown)),
                    "docs/verify.md: {shown}"
                );
            }
            // The paper's alarm time, as the flight summary quotes it.
            (_, "s") => assert!(flight.contains(&format!("(paper: {n} s)")), "{n} s"),
            _ => panic!("docs/verify.md: no check for {n} {unit}"),
        }
        checked += 1;
    }
    assert!(checked >= 3, "checked {checked}");
}
