//! The DESUMA / UMDES `.fsm` text format (issue 13; described in `docs/des.md`).
//!
//! ```text
//! 2
//!
//! I 1 1
//! s1 W c o
//!
//! W 0 1
//! f1 I uc o
//! ```
//!
//! The first line is the number of states. Each state follows as a line `NAME MARKED COUNT`
//! (`MARKED` is `1` or `0`) and then `COUNT` transition lines `EVENT TARGET c|uc o|uo`
//! (controllable or not, observable or not). The first state is the initial one. Fields are
//! separated by tabs (shown as blanks here; any blanks are read); blank lines are skipped.
//!
//! The format has no automaton name (the caller gives it, normally the file stem), no event
//! list (an automaton's alphabet is the events of its transitions) and exactly one initial
//! state. Writing an automaton that needs more (an event on no transition, no or several
//! initial states) is refused, naming what cannot be written; everything else survives
//! `parse(write(a))` up to state names.

use std::collections::HashMap;
use std::fmt::Write as _;

use crate::alphabet::{Alphabet, Event};
use crate::automaton::{Automaton, AutomatonBuilder};
use crate::error::{DesError, Result};
use crate::format::names::unique_state_names;
use crate::id::StateId;

fn err(line: usize, message: impl Into<String>) -> DesError {
    DesError::Format {
        line: Some(line),
        message: message.into(),
    }
}

/// The non-blank lines with their 1-based numbers, split into fields.
fn records(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split_whitespace().collect::<Vec<_>>()))
        .filter(|(_, f)| !f.is_empty())
}

struct Pending<'a> {
    line: usize,
    source: StateId,
    event: &'a str,
    target: &'a str,
}

fn flag(line: usize, field: &str, yes: &str, no: &str) -> Result<bool> {
    match field {
        f if f == yes => Ok(true),
        f if f == no => Ok(false),
        f => Err(err(line, format!("'{f}' is neither '{yes}' nor '{no}'"))),
    }
}

fn number(line: usize, field: &str, what: &str) -> Result<usize> {
    field
        .parse()
        .map_err(|_| err(line, format!("{what} '{field}' is not a number")))
}

/// Parses an `.fsm` file into an automaton called `name`.
pub fn parse(text: &str, name: &str) -> Result<Automaton> {
    let mut lines = records(text);
    let Some((l, head)) = lines.next() else {
        return Err(err(1, "empty file: the first line is the number of states"));
    };
    if head.len() != 1 {
        return Err(err(l, "the first line is the number of states alone"));
    }
    let n = number(l, head[0], "the number of states")?;
    let mut alphabet = Alphabet::new();
    let mut b = AutomatonBuilder::new(name, Alphabet::new());
    let mut index: HashMap<&str, StateId> = HashMap::new();
    let mut pending = Vec::new();
    let mut last = l;
    for _ in 0..n {
        let Some((l, f)) = lines.next() else {
            return Err(err(last, format!("the file ends before its {n} states")));
        };
        last = l;
        let [state, marked, count] = f[..] else {
            return Err(err(l, "a state line is NAME MARKED COUNT"));
        };
        let marked = match marked {
            "1" => true,
            "0" => false,
            m => return Err(err(l, format!("marking '{m}' is neither 1 nor 0"))),
        };
        if index.contains_key(state) {
            return Err(err(l, format!("state '{state}' is listed twice")));
        }
        let q = b.add_state(Some(state.to_string()));
        b.set_marked(q, marked);
        index.insert(state, q);
        for _ in 0..number(l, count, "the transition count")? {
            let Some((l, f)) = lines.next() else {
                return Err(err(
                    last,
                    format!("state '{state}' has fewer than {count} transitions"),
                ));
            };
            let [event, target, c, o] = f[..] else {
                return Err(err(l, "a transition line is EVENT TARGET c|uc o|uo"));
            };
            let e = Event {
                name: event.to_string(),
                controllable: flag(l, c, "c", "uc")?,
                observable: flag(l, o, "o", "uo")?,
            };
            if let Some(id) = alphabet.get(event) {
                if alphabet.event(id) != &e {
                    return Err(err(
                        l,
                        format!("event '{event}' has other flags than before"),
                    ));
                }
            } else {
                alphabet.insert(e);
            }
            pending.push(Pending {
                line: l,
                source: q,
                event,
                target,
            });
            last = l;
        }
    }
    if let Some((l, _)) = lines.next() {
        return Err(err(l, format!("more lines than the {n} states declared")));
    }
    *b.alphabet_mut() = alphabet;
    for p in pending {
        let t = *index
            .get(p.target)
            .ok_or_else(|| err(p.line, format!("unknown target state '{}'", p.target)))?;
        let e = b.alphabet().require(p.event)?;
        b.add_transition(p.source, e, t);
    }
    if n > 0 {
        b.add_initial(StateId::new(0));
    }
    Ok(b.build())
}

/// Writes `a` as `.fsm`, its initial state first.
pub fn write(a: &Automaton) -> Result<String> {
    let refuse =
        |why: String| DesError::Invalid(format!("cannot write '{}' as .fsm: {why}", a.name()));
    if let Some(e) = a
        .alphabet()
        .events()
        .iter()
        .find(|e| e.name.is_empty() || e.name.contains(char::is_whitespace))
    {
        return Err(refuse(format!(
            "event '{}' is not a blank-free name",
            e.name
        )));
    }
    let mut used = vec![false; a.alphabet().len()];
    a.transitions().for_each(|(_, e, _)| used[e.index()] = true);
    if let Some(e) = a.alphabet().ids().find(|e| !used[e.index()]) {
        return Err(refuse(format!(
            "event '{}' is on no transition, and .fsm has no event list",
            a.alphabet().name(e)
        )));
    }
    let order: Vec<StateId> = match (a.num_states(), a.initial()) {
        (0, _) => Vec::new(),
        (_, [q0]) => std::iter::once(*q0)
            .chain(a.states().filter(|q| q != q0))
            .collect(),
        (_, init) => {
            return Err(refuse(format!(
                "it has {} initial states and .fsm has exactly one",
                init.len()
            )));
        }
    };
    let names = unique_state_names(a, "s", |n| !n.contains(char::is_whitespace));
    let ab = a.alphabet();
    let mut out = format!("{}\n", a.num_states());
    for q in order {
        let edges = a.edges(q);
        let _ = write!(
            out,
            "\n{}\t{}\t{}\n",
            names[q.index()],
            u8::from(a.is_marked(q)),
            edges.len()
        );
        for x in edges {
            let _ = writeln!(
                out,
                "{}\t{}\t{}\t{}",
                ab.name(x.event),
                names[x.target.index()],
                if ab.is_controllable(x.event) {
                    "c"
                } else {
                    "uc"
                },
                if ab.is_observable(x.event) { "o" } else { "uo" }
            );
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const FACTORY_M1: &str = "2\n\nI\t1\t1\ns1\tW\tc\to\n\nW\t0\t1\nf1\tI\tuc\to\n";

    #[test]
    fn a_desuma_file_reads_and_writes_back_identically() {
        let a = parse(FACTORY_M1, "M1").unwrap();
        assert_eq!(
            (a.num_states(), a.num_transitions(), a.num_marked()),
            (2, 2, 1)
        );
        assert!(
            a.alphabet()
                .is_controllable(a.alphabet().get("s1").unwrap())
        );
        assert_eq!(a.run_names(&["s1", "f1"]), a.initial_state());
        assert_eq!(write(&a).unwrap(), FACTORY_M1);
    }

    fn check_error(text: &str, line: usize, needle: &str) {
        let e = parse(text, "x").unwrap_err();
        let DesError::Format {
            line: Some(l),
            message,
        } = &e
        else {
            panic!("{e}")
        };
        assert_eq!(*l, line, "{e}");
        assert!(message.contains(needle), "{e}");
    }

    #[test]
    fn bad_files_are_refused_with_their_line() {
        check_error("", 1, "empty file");
        check_error("two\n", 1, "not a number");
        check_error("1\n\nI 1\n", 3, "NAME MARKED COUNT");
        check_error("1\n\nI 2 0\n", 3, "neither 1 nor 0");
        check_error("1\n\nI 1 1\na J c o\n", 4, "unknown target state 'J'");
        check_error("1\n\nI 1 1\na I x o\n", 4, "neither 'c' nor 'uc'");
        check_error("1\n\nI 1 2\na I c o\nb I c\n", 5, "EVENT TARGET");
        check_error("1\n\nI 1 2\na I c o\na I uc o\n", 5, "other flags");
        check_error("2\n\nI 1 0\nI 0 0\n", 4, "listed twice");
        check_error("1\n\nI 1 0\nJ 0 0\n", 4, "more lines");
        check_error("2\n\nI 1 0\n", 3, "ends before");
    }

    #[test]
    fn what_fsm_cannot_hold_is_refused_when_writing() {
        let mut b = AutomatonBuilder::new("g", Alphabet::from_events([Event::controllable("a")]));
        b.add_state(None);
        let e = write(&b.clone().build()).unwrap_err().to_string();
        assert!(e.contains("event 'a' is on no transition"), "{e}");
        b.add_transition(StateId::new(0), crate::id::EventId::new(0), StateId::new(0));
        let e = write(&b.build()).unwrap_err().to_string();
        assert!(e.contains("0 initial states"), "{e}");
    }
}
