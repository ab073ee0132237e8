//! Differential test of the `.gen` reader (issue 13): random files in every syntax form that
//! libFAUDES's token reader accepts (long and short section tags, implicit state sets and
//! alphabets, numbered, named, `name#index` and `<Consecutive>` states, quoted names, flags as
//! options and hexadecimal masks, repeated declarations, attributes, comments, sections out of
//! order), some with a mistake, read by us and by libFAUDES (`System::Read`). Both must accept
//! or both reject, and when both accept they must see the same states, events (with their
//! flags), transitions, initial and marked states.

mod common;

use std::collections::BTreeSet;

use common::{cases, draw, runner};
use des::format::faudes::{Parsed, parse_full};
use oracle::{Batch, Op, Oracle, Outcome, ReadGenerator, Report};
use proptest::prelude::any;

/// Random choices for one file.
struct Dice {
    values: Vec<u32>,
    next: usize,
}

impl Dice {
    fn below(&mut self, n: usize) -> usize {
        let v = self.values[self.next % self.values.len()];
        self.next += 1;
        v as usize % n.max(1)
    }

    fn chance(&mut self, percent: usize) -> bool {
        self.below(100) < percent
    }

    fn pick<'s>(&mut self, items: &[&'s str]) -> &'s str {
        items[self.below(items.len())]
    }
}

/// How the states of a file are written.
#[derive(Clone, Copy, PartialEq, Eq)]
enum StateForm {
    Named,
    Numbered,
    Explicit,
    Consecutive,
    Mixed,
    ImplicitNamed,
    ImplicitNumbered,
}

const NAMES: [&str; 8] = ["s1", "q_2", "idle", "W", "x.y", "B|E", "n-3", "z9"];
const FLAGS: [&str; 11] = [
    "", "", "+C+", "+o+", "+Co+", "+cC+", "+CF+", "0x01", "0x03", "0x00", "+O+",
];
const ATTRIBUTES: [&str; 6] = ["0x01", "+X+", "1.5", "<Attr> 3 x </Attr>", "<E/>", "-2"];

/// One random `.gen` file.
fn gen_file(d: &mut Dice) -> String {
    let forms = [
        StateForm::Named,
        StateForm::Numbered,
        StateForm::Explicit,
        StateForm::Consecutive,
        StateForm::Mixed,
        StateForm::ImplicitNamed,
        StateForm::ImplicitNumbered,
    ];
    let form = forms[d.below(forms.len())];
    let n = 1 + d.below(5);
    let k = 1 + d.below(3);
    let events: Vec<String> = (0..k).map(|e| format!("e{e}")).collect();
    // Each state's reference (how a transition or set names it) and declaration.
    let mut refs = Vec::new();
    let mut decls = Vec::new();
    let mut used = BTreeSet::new();
    for q in 0..n {
        let numbered = match form {
            StateForm::Numbered | StateForm::Consecutive | StateForm::ImplicitNumbered => true,
            StateForm::Mixed => d.chance(50),
            _ => false,
        };
        if numbered {
            let index = match form {
                StateForm::Consecutive => q + 1,
                _ => 1 + d.below(12),
            };
            refs.push(index.to_string());
            decls.push(index.to_string());
        } else {
            let mut name = NAMES[d.below(NAMES.len())].to_string();
            while !used.insert(name.clone()) {
                name.push('x');
            }
            let quoted = match d.below(4) {
                0 => format!("\"{name}\""),
                1 => format!("'{name}'"),
                _ => name.clone(),
            };
            refs.push(quoted.clone());
            decls.push(if form == StateForm::Explicit {
                format!("{name}#{}", 2 * q + 1 + d.below(2))
            } else {
                quoted
            });
        }
    }
    let mistake = d.chance(15).then(|| d.below(6));
    let tag = |d: &mut Dice, long: &'static str, short: &'static str| {
        if d.chance(30) { short } else { long }
    };
    let mut out = String::new();
    if d.chance(20) {
        out.push_str("% a comment\n");
    }
    match d.below(3) {
        0 => out.push_str("<Generator name=\"g\">\n"),
        1 => out.push_str("<Generator>\n\"old\"\n"),
        _ => out.push_str("<Generator ftype=\"System\">\n"),
    }
    let implicit_events = d.chance(20);
    if !implicit_events {
        let a = tag(d, "Alphabet", "A");
        out.push_str(&format!("<{a}>\n"));
        for e in &events {
            out.push_str(&format!("{e} {}\n", d.pick(&FLAGS)));
            if d.chance(10) {
                out.push_str(&format!("{e} {}\n", d.pick(&FLAGS)));
            }
        }
        if mistake == Some(0) {
            out.push_str("\"bad event\"\n");
        }
        out.push_str(&format!("</{a}>\n"));
    }
    let implicit_states = matches!(form, StateForm::ImplicitNamed | StateForm::ImplicitNumbered);
    if !implicit_states {
        let s = tag(d, "States", "S");
        out.push_str(&format!("<{s}>\n"));
        if form == StateForm::Consecutive {
            out.push_str(&format!("<Consecutive> 1 {n} </Consecutive>\n"));
        } else {
            for decl in &decls {
                out.push_str(decl);
                if d.chance(15) {
                    out.push(' ');
                    out.push_str(d.pick(&ATTRIBUTES));
                }
                out.push('\n');
            }
        }
        if mistake == Some(1) {
            out.push_str(&decls[0]);
            out.push('\n');
        }
        out.push_str(&format!("</{s}>\n"));
    }
    let t = tag(d, "TransRel", "T");
    out.push_str(&format!("<{t}>\n"));
    let mut transitions = d.below(8);
    if implicit_states {
        // Every state appears in a transition, so that both readers know it.
        transitions = transitions.max(n);
    }
    for i in 0..transitions {
        let q = if implicit_states && i < n {
            i
        } else {
            d.below(n)
        };
        let e = &events[d.below(k)];
        let t = d.below(n);
        out.push_str(&format!("{} {e} {}", refs[q], refs[t]));
        if d.chance(10) {
            out.push(' ');
            out.push_str(d.pick(&ATTRIBUTES));
        }
        out.push('\n');
    }
    if mistake == Some(2) {
        out.push_str(&format!("{} undeclared {}\n", refs[0], refs[0]));
    }
    if mistake == Some(3) {
        out.push_str(&format!("{} {} ghost\n", refs[0], events[0]));
    }
    out.push_str(&format!("</{t}>\n"));
    let mut sets = vec![("InitStates", "I"), ("MarkedStates", "M")];
    if d.chance(10) {
        sets.reverse();
    }
    for (long, short) in sets {
        let label = tag(d, long, short);
        if d.chance(15) {
            out.push_str(&format!("<{label}/>\n"));
            continue;
        }
        out.push_str(&format!("<{label}>"));
        for r in &refs {
            if d.chance(40) {
                out.push_str(&format!(" {r}"));
            }
        }
        if form == StateForm::Consecutive && d.chance(30) {
            out.push_str(&format!(
                " <Consecutive> 1 {} </Consecutive>",
                1 + d.below(n)
            ));
        }
        if mistake == Some(4) {
            out.push_str(" nowhere");
        }
        if mistake == Some(5) {
            out.push_str(" s1#1");
        }
        out.push_str(&format!(" </{label}>\n"));
    }
    if d.chance(10) {
        out.push_str("<Extra> anything \"at all </Extra>\n");
    }
    out.push_str("</Generator>\n");
    out
}

/// A state as libFAUDES's `ToLists` labels it.
fn label(p: &Parsed, q: des::StateId) -> String {
    match p.automaton.state_name(q) {
        Some(n) => n.to_string(),
        None => format!("#{}", p.indices[q.index()]),
    }
}

/// What we read, in libFAUDES's terms (sorted, so that orders do not matter).
fn ours(p: &Parsed) -> ReadGenerator {
    let a = &p.automaton;
    let mut g = ReadGenerator {
        name: a.name().to_string(),
        states: a.states().map(|q| label(p, q)).collect(),
        events: a
            .alphabet()
            .events()
            .iter()
            .map(|e| (e.name.clone(), e.controllable, e.observable))
            .collect(),
        transitions: a
            .transitions()
            .map(|(q, e, t)| (label(p, q), a.alphabet().name(e).to_string(), label(p, t)))
            .collect(),
        initial: a.initial().iter().map(|&q| label(p, q)).collect(),
        marked: a.marked_states().map(|q| label(p, q)).collect(),
    };
    normalize(&mut g);
    g
}

fn normalize(g: &mut ReadGenerator) {
    g.states.sort();
    g.events.sort();
    g.transitions.sort();
    g.initial.sort();
    g.marked.sort();
}

/// Compares our reading of `text` with libFAUDES's answer `o` on job `job`; returns whether
/// both accepted (`Some(true)`), both rejected (`Some(false)`), or they disagree (`None`).
fn compare(report: &mut Report, job: usize, text: &str, o: &Outcome) -> Option<bool> {
    report.case();
    match (parse_full(text), &o.error, &o.generator) {
        (Ok(p), None, Some(theirs)) => {
            let mut theirs = theirs.clone();
            normalize(&mut theirs);
            let mine = ours(&p);
            let same = mine == theirs;
            report.check(job, same, || {
                format!("read differently: ours {mine:?}, libFAUDES {theirs:?}")
            });
            same.then_some(true)
        }
        (Err(e), Some(_), _) => {
            let lined = matches!(e, des::DesError::Format { line: Some(_), .. });
            report.check(job, lined, || format!("our error has no line: {e}"));
            lined.then_some(false)
        }
        (Ok(_), Some(err), _) => {
            report.disagree(job, format!("libFAUDES rejects ({err}), we accept"));
            None
        }
        (Err(e), None, _) => {
            report.disagree(job, format!("we reject ({e}), libFAUDES accepts"));
            None
        }
        (Ok(_), None, None) => {
            report.disagree(job, "libFAUDES gave no generator");
            None
        }
    }
}

#[test]
fn gen_reader_agrees_with_libfaudes() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let mut r = runner("gen_reader");
    let mut batch = Batch::new("gen_reader").unwrap();
    let mut texts = Vec::new();
    for _ in 0..cases() {
        let values = draw(&mut r, proptest::collection::vec(any::<u32>(), 256));
        let text = gen_file(&mut Dice { values, next: 0 });
        batch.push_text(Op::Read, &text).unwrap();
        texts.push(text);
    }
    let outcomes = faudes.run(&mut batch).unwrap();
    let mut report = Report::new();
    let (mut accepted, mut rejected) = (0, 0);
    for (job, (text, o)) in texts.iter().zip(&outcomes).enumerate() {
        match compare(&mut report, job, text, o) {
            Some(true) => accepted += 1,
            Some(false) => rejected += 1,
            None => {}
        }
    }
    eprintln!("oracle: gen_reader: {accepted} files accepted by both, {rejected} rejected by both");
    assert!(
        rejected >= cases() / 20 && accepted >= cases() / 2,
        "{accepted} accepted, {rejected} rejected"
    );
    report.finish("gen_reader", &mut batch);
}

/// The corpus `tests/data/gen/`: one file per syntax form (from libFAUDES's documentation of the
/// format), files libFAUDES 2.34.5 wrote (`written_*`), and files it rejects (`bad_*`).
fn corpus() -> Vec<(String, String)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gen");
    let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    files.sort();
    assert!(files.len() >= 30, "{} corpus files", files.len());
    files
}

#[test]
fn corpus_files_are_read_or_refused_as_named() {
    for (name, text) in corpus() {
        let result = parse_full(&text);
        if name.starts_with("bad_") {
            let e = result.expect_err(&name);
            assert!(
                matches!(e, des::DesError::Format { line: Some(_), .. }),
                "{name}: {e}"
            );
        } else {
            let p = result.unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(p.automaton.num_states() > 0, "{name}");
        }
    }
}

#[test]
fn corpus_reads_as_libfaudes_reads_it() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let files = corpus();
    let mut batch = Batch::new("gen_corpus").unwrap();
    for (_, text) in &files {
        batch.push_text(Op::Read, text).unwrap();
    }
    let outcomes = faudes.run(&mut batch).unwrap();
    let mut report = Report::new();
    for (job, ((name, text), o)) in files.iter().zip(&outcomes).enumerate() {
        let want = !name.starts_with("bad_");
        let got = compare(&mut report, job, text, o);
        report.check(job, got.is_none() || got == Some(want), || {
            format!("{name}: both {}", if want { "reject" } else { "accept" })
        });
    }
    report.finish("gen_corpus", &mut batch);
}
