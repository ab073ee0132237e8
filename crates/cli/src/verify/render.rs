//! The outputs of `verify`: the table with its counterexamples, the JSON report (issue 2's
//! conventions) and the proof files (JSON with times redacted).

use std::fmt::Write as _;

use des::Verdict;
use formation::obligations::{Report, Row};
use formation::witness::Witness;
use serde_json::Value;

/// The JSON report: [`Report`] serialized; `redact` replaces every time by `"[redacted]"`.
pub fn json(report: &Report, redact: bool) -> Value {
    let mut value = serde_json::to_value(report).unwrap_or(Value::Null);
    if redact {
        for row in value["rows"].as_array_mut().into_iter().flatten() {
            row["seconds"] = Value::from("[redacted]");
        }
    }
    value
}

/// The committed proof file of a report: pretty JSON, times redacted, newline-terminated.
pub fn proof_text(report: &Report) -> String {
    let mut s = serde_json::to_string_pretty(&json(report, true)).unwrap_or_default();
    s.push('\n');
    s
}

/// A verdict printed below the table: a row's, or one of its conditions'.
struct Note<'r> {
    /// The obligation, with the condition for a sub-row.
    obligation: String,
    row: &'r Row,
    verdict: &'r Verdict<Witness>,
}

/// The verdict's word for the table; a verdict other than `holds` also goes below the table,
/// and the word points to it.
fn noted<'r>(notes: &mut Vec<Note<'r>>, note: Note<'r>) -> String {
    let w = note.verdict.word().to_string();
    if matches!(note.verdict, Verdict::Holds) {
        return w;
    }
    notes.push(note);
    format!("{w} [{}]", notes.len())
}

/// The table and, below it, every counterexample and every reason for an unknown verdict.
pub fn table(report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "scenario {}: {}", report.scenario, report.parameters);
    for w in &report.warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    let header = [
        "#",
        "obligation",
        "design",
        "formation",
        "verdict",
        "expected",
        "states",
        "transitions",
        "seconds",
    ];
    let mut cells: Vec<Vec<String>> = Vec::new();
    let mut notes: Vec<Note> = Vec::new();
    for r in &report.rows {
        let verdict = noted(
            &mut notes,
            Note {
                obligation: r.obligation.to_string(),
                row: r,
                verdict: &r.verdict,
            },
        );
        let expected = match r.expected {
            None => "-".to_string(),
            Some(e) if r.meets_expectation => e.word().to_string(),
            Some(e) => format!("{} (MISMATCH)", e.word()),
        };
        cells.push(vec![
            r.number.to_string(),
            r.obligation.to_string(),
            r.design.to_string(),
            r.formation.clone().unwrap_or_else(|| "-".into()),
            verdict,
            expected,
            r.states.to_string(),
            r.transitions.to_string(),
            format!("{:.2}", r.seconds),
        ]);
        // The conditions the row rests on, as sub-rows (the expectation is the row's).
        for (_, label, v) in r.conditions.iter().flat_map(|c| c.named()) {
            let verdict = noted(
                &mut notes,
                Note {
                    obligation: format!("{}: {label}", r.obligation),
                    row: r,
                    verdict: v,
                },
            );
            let mut c = vec![String::new(); header.len()];
            c[1] = format!("  {label}");
            c[4] = verdict;
            cells.push(c);
        }
    }
    let widths: Vec<usize> = (0..header.len())
        .map(|i| {
            cells
                .iter()
                .map(|c| c[i].chars().count())
                .chain([header[i].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |out: &mut String, c: &[String]| {
        let parts: Vec<String> = c
            .iter()
            .enumerate()
            .map(|(i, x)| {
                if i >= 6 {
                    format!("{x:>w$}", w = widths[i])
                } else {
                    format!("{x:<w$}", w = widths[i])
                }
            })
            .collect();
        let _ = writeln!(out, "{}", parts.join("  ").trim_end());
    };
    line(&mut out, &header.map(String::from));
    line(
        &mut out,
        &widths.iter().map(|&w| "-".repeat(w)).collect::<Vec<_>>(),
    );
    for c in &cells {
        line(&mut out, c);
    }
    for (i, n) in notes.iter().enumerate() {
        let _ = writeln!(out);
        let r = n.row;
        let place = r
            .formation
            .as_ref()
            .map(|f| format!(", {f}"))
            .unwrap_or_default();
        match n.verdict {
            Verdict::Violated(w) => {
                let _ = writeln!(
                    out,
                    "[{}] {} ({}{}) violated: {}",
                    i + 1,
                    n.obligation,
                    r.design,
                    place,
                    w.summary
                );
                out.push_str(&witness_text(w));
            }
            Verdict::Unknown(reason) => {
                let _ = writeln!(
                    out,
                    "[{}] {} ({}{}) unknown: {}",
                    i + 1,
                    n.obligation,
                    r.design,
                    place,
                    reason
                );
            }
            Verdict::Holds => {}
        }
    }
    out.push('\n');
    out
}

/// A witness as a numbered list of events with the followers' regions after each.
pub fn witness_text(w: &Witness) -> String {
    let mut out = String::new();
    if let Some(init) = &w.initial {
        let _ = writeln!(out, "    initial regions: {init}");
    }
    let width = w.steps.iter().map(|s| s.event.len()).max().unwrap_or(0);
    for (i, s) in w.steps.iter().enumerate() {
        let mark = if w.loop_start == Some(i) {
            "  <- cycle starts here"
        } else {
            ""
        };
        match &s.regions {
            Some(r) => {
                let _ = writeln!(out, "    {:>3}. {:<width$}  -> {r}{mark}", i + 1, s.event);
            }
            None => {
                let _ = writeln!(out, "    {:>3}. {}{mark}", i + 1, s.event);
            }
        }
    }
    if w.loop_start.is_some() {
        let _ = writeln!(out, "    (the cycle repeats forever)");
    }
    if let Some(last) = &w.last_state {
        for l in last.lines() {
            let _ = writeln!(out, "    | {l}");
        }
    }
    out
}
