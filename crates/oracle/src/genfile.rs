//! Minimal `.gen` writing and reading for the oracle's own files, used only until
//! `des::format::faudes` lands (then this module is replaced by calls into it).
//!
//! The writer names states `q1`, `q2`, ... (libFAUDES rejects a state index 0) and writes `+C+`
//! for controllable and `+o+` for unobservable events. The reader understands what libFAUDES's
//! `Write()` produces for the oracle: comments, numeric or named states, flag tokens, the
//! `<Tag/>` empty forms.

use std::collections::HashMap;
use std::fmt::Write as _;

use des::{Alphabet, Automaton, AutomatonBuilder, Event, StateId};

/// The `.gen` text of `a` (a `System`, so that event flags survive).
pub fn write(a: &Automaton) -> String {
    let mut s = format!(
        "<Generator name=\"{}\" ftype=\"System\">\n<Alphabet>\n",
        a.name()
    );
    for e in a.alphabet().events() {
        s.push_str(&e.name);
        if e.controllable {
            s.push_str(" +C+");
        }
        if !e.observable {
            s.push_str(" +o+");
        }
        s.push('\n');
    }
    s.push_str("</Alphabet>\n<States>\n");
    for q in a.states() {
        let _ = writeln!(s, "q{}", q.index() + 1);
    }
    s.push_str("</States>\n<TransRel>\n");
    for (q, e, t) in a.transitions() {
        let _ = writeln!(
            s,
            "q{} {} q{}",
            q.index() + 1,
            a.alphabet().name(e),
            t.index() + 1
        );
    }
    s.push_str("</TransRel>\n<InitStates>\n");
    for q in a.initial() {
        let _ = writeln!(s, "q{}", q.index() + 1);
    }
    s.push_str("</InitStates>\n<MarkedStates>\n");
    for q in a.marked_states() {
        let _ = writeln!(s, "q{}", q.index() + 1);
    }
    s.push_str("</MarkedStates>\n</Generator>\n");
    s
}

fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('%').next().unwrap_or("");
        let mut chars = line.chars().peekable();
        while let Some(&c) = chars.peek() {
            if c.is_whitespace() {
                chars.next();
            } else if c == '<' {
                let mut t = String::new();
                for c in chars.by_ref() {
                    t.push(c);
                    if c == '>' {
                        break;
                    }
                }
                out.push(t);
            } else if c == '"' {
                chars.next();
                let mut t = String::new();
                for c in chars.by_ref() {
                    if c == '"' {
                        break;
                    }
                    t.push(c);
                }
                out.push(t);
            } else {
                let mut t = String::new();
                while let Some(&c) = chars.peek() {
                    if c.is_whitespace() || c == '<' {
                        break;
                    }
                    t.push(c);
                    chars.next();
                }
                out.push(t);
            }
        }
    }
    out
}

/// Parses a `.gen` text written by libFAUDES.
pub fn read(text: &str) -> Result<Automaton, String> {
    let toks = tokens(text);
    let mut section = String::new();
    let mut events: Vec<Event> = Vec::new();
    let mut states: Vec<String> = Vec::new();
    let mut trans: Vec<String> = Vec::new();
    let mut init: Vec<String> = Vec::new();
    let mut marked: Vec<String> = Vec::new();
    let mut name = String::from("generator");
    let mut consecutive: Option<Vec<u64>> = None;
    for t in toks {
        if let Some(tag) = t.strip_prefix('<') {
            let tag = tag.trim_end_matches('>');
            if let Some(rest) = tag.strip_prefix("Generator") {
                if let Some(i) = rest.find("name=\"") {
                    let r = &rest[i + 6..];
                    name = r[..r.find('"').unwrap_or(r.len())].to_string();
                }
            } else if tag == "Consecutive" {
                consecutive = Some(Vec::new());
            } else if tag == "/Consecutive" {
                // `<Consecutive> a b </Consecutive>` stands for the states a, a+1, ..., b.
                let range = consecutive.take().unwrap_or_default();
                let [lo, hi] = range.as_slice() else {
                    return Err("<Consecutive> needs two state indices".into());
                };
                for q in *lo..=*hi {
                    states.push(q.to_string());
                }
            } else if !tag.starts_with('/') && !tag.ends_with('/') {
                section = tag.to_string();
            } else {
                section.clear();
            }
            continue;
        }
        if let Some(range) = consecutive.as_mut() {
            range.push(
                t.parse::<u64>()
                    .map_err(|_| format!("bad index '{t}' in <Consecutive>"))?,
            );
            continue;
        }
        match section.as_str() {
            "Alphabet" => {
                if t.starts_with('+') && t.ends_with('+') && t.len() >= 2 {
                    let e = events.last_mut().ok_or("flag before any event")?;
                    e.controllable |= t.contains('C');
                    e.observable &= !t.contains('o');
                } else {
                    events.push(Event::uncontrollable(t));
                }
            }
            "States" => states.push(t),
            "TransRel" => trans.push(t),
            "InitStates" => init.push(t),
            "MarkedStates" => marked.push(t),
            other => return Err(format!("unexpected token '{t}' in section '{other}'")),
        }
    }
    let mut b = AutomatonBuilder::new(name, Alphabet::from_events(events));
    let mut ids: HashMap<String, StateId> = HashMap::new();
    for s in states {
        let q = b.add_state(None);
        ids.insert(s, q);
    }
    let id = |s: &str| {
        ids.get(s)
            .copied()
            .ok_or_else(|| format!("unknown state '{s}'"))
    };
    if trans.len() % 3 != 0 {
        return Err("transition list is not a list of triples".into());
    }
    for t in trans.chunks(3) {
        let e = b
            .alphabet()
            .get(&t[1])
            .ok_or_else(|| format!("unknown event '{}'", t[1]))?;
        let (q, r) = (id(&t[0])?, id(&t[2])?);
        b.add_transition(q, e, r);
    }
    for s in &init {
        let q = id(s)?;
        b.add_initial(q);
    }
    for s in &marked {
        let q = id(s)?;
        b.set_marked(q, true);
    }
    Ok(b.build())
}
