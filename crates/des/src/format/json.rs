//! The project's own JSON format for automata (DESIGN.md section 8; documented in `docs/des.md`).
//!
//! ```json
//! {
//!   "name": "machine",
//!   "events": [
//!     {"name": "alpha", "controllable": true, "observable": true},
//!     "beta"
//!   ],
//!   "states": [
//!     {"name": "idle", "initial": true, "marked": true},
//!     {"name": "busy"}
//!   ],
//!   "transitions": [["idle", "alpha", "busy"], [1, "beta", 0]]
//! }
//! ```
//!
//! - `name` (string, optional, default `"automaton"`).
//! - `events`: each an object `{"name", "controllable" (default false), "observable" (default
//!   true)}` or just its name (uncontrollable, observable). Names are unique.
//! - `states`: either a list of objects `{"name"?, "initial"? (default false), "marked"? (default
//!   false)}` (a state without `name` is anonymous), or the compact form, a number `n` of
//!   anonymous states.
//! - `initial`, `marked` (optional lists of state references), added to the flags above; they are
//!   how the compact form gives initial and marked states.
//! - `transitions`: triples `[source, event, target]`; an event is given by name, a state by
//!   name (a string) or by its 0-based position in `states` (a number). A name shared by two
//!   states cannot be used as a reference.
//!
//! Unknown fields are errors. Every error carries the line: serde's own for syntax and type
//! errors, the line of the offending list element for unknown or ambiguous references.
//!
//! The writer uses the compact form when every state is anonymous, and refers to a state by its
//! name when that name is unique, else by its position, so `parse(write(a)) == a`.

use std::collections::HashMap;
use std::fmt::Write as _;

use std::borrow::Cow;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};

use crate::alphabet::{Alphabet, Event};
use crate::automaton::{Automaton, AutomatonBuilder};
use crate::error::{DesError, Result};
use crate::id::StateId;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File<'a> {
    #[serde(default)]
    name: Option<String>,
    events: Vec<EventSpec>,
    states: States,
    #[serde(default, borrow)]
    initial: Vec<Ref<'a>>,
    #[serde(default, borrow)]
    marked: Vec<Ref<'a>>,
    #[serde(default, borrow)]
    transitions: Vec<(Ref<'a>, Text<'a>, Ref<'a>)>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum EventSpec {
    Name(String),
    Full(FullEvent),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FullEvent {
    name: String,
    #[serde(default)]
    controllable: bool,
    #[serde(default = "yes")]
    observable: bool,
}

fn yes() -> bool {
    true
}

/// `states`: a count of anonymous states or a list. Deserialized by hand, without serde's
/// untagged buffering, because it can hold millions of entries.
enum States {
    Count(usize),
    List(Vec<StateSpec>),
}

impl<'de> Deserialize<'de> for States {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = States;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of states or a number of anonymous states")
            }
            fn visit_u64<E: de::Error>(self, n: u64) -> std::result::Result<States, E> {
                usize::try_from(n)
                    .map(States::Count)
                    .map_err(|_| E::custom("too many states"))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<States, A::Error> {
                let mut list = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 16));
                while let Some(s) = seq.next_element()? {
                    list.push(s);
                }
                Ok(States::List(list))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateSpec {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    initial: bool,
    #[serde(default)]
    marked: bool,
}

/// A string borrowed from the input when it has no escapes.
struct Text<'a>(Cow<'a, str>);

impl<'de: 'a, 'a> Deserialize<'de> for Text<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        match Ref::deserialize(d)? {
            Ref::Name(s) => Ok(Text(s)),
            Ref::Index(_) => Err(de::Error::custom(
                "an event is given by its name (a string)",
            )),
        }
    }
}

/// A state reference: a name or a 0-based position.
#[derive(Clone)]
enum Ref<'a> {
    Index(usize),
    Name(Cow<'a, str>),
}

impl<'de: 'a, 'a> Deserialize<'de> for Ref<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V<'a>(std::marker::PhantomData<&'a ()>);
        impl<'de: 'a, 'a> Visitor<'de> for V<'a> {
            type Value = Ref<'a>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a name (string) or a 0-based state position (number)")
            }
            fn visit_u64<E: de::Error>(self, n: u64) -> std::result::Result<Ref<'a>, E> {
                usize::try_from(n)
                    .map(Ref::Index)
                    .map_err(|_| E::custom("state position too large"))
            }
            fn visit_borrowed_str<E: de::Error>(
                self,
                s: &'de str,
            ) -> std::result::Result<Ref<'a>, E> {
                Ok(Ref::Name(Cow::Borrowed(s)))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> std::result::Result<Ref<'a>, E> {
                Ok(Ref::Name(Cow::Owned(s.to_string())))
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

/// The largest state count the compact form accepts: a few bytes of text must not make the
/// reader allocate without bound (a list of states is bounded by the text itself).
pub const MAX_COUNTED_STATES: usize = 1 << 28;

/// Parses the project's JSON format into an automaton (see the module docs).
pub fn parse(text: &str) -> Result<Automaton> {
    let file: File = serde_json::from_str(text).map_err(|e| {
        let full = e.to_string();
        let message = match full.rfind(" at line ") {
            Some(cut) => full[..cut].to_string(),
            None => full,
        };
        DesError::Format {
            line: Some(e.line().max(1)),
            message,
        }
    })?;
    let err = |key: &str, k: usize, message: String| DesError::Format {
        line: element_line(text, key, k),
        message,
    };
    let mut alphabet = Alphabet::new();
    for (k, spec) in file.events.into_iter().enumerate() {
        let event = match spec {
            EventSpec::Name(name) => Event::uncontrollable(name),
            EventSpec::Full(f) => Event {
                name: f.name,
                controllable: f.controllable,
                observable: f.observable,
            },
        };
        if alphabet.contains(&event.name) {
            return Err(err(
                "events",
                k,
                format!("event '{}' is declared twice", event.name),
            ));
        }
        alphabet.insert(event);
    }
    let specs = match file.states {
        States::Count(n) if n > MAX_COUNTED_STATES => {
            return Err(DesError::Format {
                line: None,
                message: format!(
                    "\"states\": {n} exceeds the limit of {MAX_COUNTED_STATES} anonymous states"
                ),
            });
        }
        States::Count(n) => (0..n)
            .map(|_| StateSpec {
                name: None,
                initial: false,
                marked: false,
            })
            .collect(),
        States::List(list) => list,
    };
    // Names map to their state; `None` marks a name shared by several states.
    let mut by_name: HashMap<String, Option<StateId>> = HashMap::new();
    let mut b = AutomatonBuilder::new(file.name.unwrap_or_else(|| "automaton".into()), alphabet);
    for spec in &specs {
        let q = b.add_state(spec.name.clone());
        if let Some(n) = &spec.name {
            by_name
                .entry(n.clone())
                .and_modify(|slot| *slot = None)
                .or_insert(Some(q));
        }
        if spec.initial {
            b.add_initial(q);
        }
        b.set_marked(q, spec.marked);
    }
    let n = specs.len();
    let resolve = |r: &Ref, key: &str, k: usize| -> Result<StateId> {
        match r {
            Ref::Index(i) if *i < n => Ok(StateId::new(*i)),
            Ref::Index(i) => Err(err(
                key,
                k,
                format!("unknown state {i} in '{key}' (there are {n} states, numbered from 0)"),
            )),
            Ref::Name(s) => match by_name.get(s.as_ref()) {
                Some(Some(q)) => Ok(*q),
                Some(None) => Err(err(
                    key,
                    k,
                    format!(
                        "state name '{s}' in '{key}' is ambiguous (several states have it): \
                         refer to the state by its number"
                    ),
                )),
                None => Err(err(key, k, format!("unknown state '{s}' in '{key}'"))),
            },
        }
    };
    for (k, r) in file.initial.iter().enumerate() {
        let q = resolve(r, "initial", k)?;
        b.add_initial(q);
    }
    for (k, r) in file.marked.iter().enumerate() {
        let q = resolve(r, "marked", k)?;
        b.set_marked(q, true);
    }
    for (k, (src, event, dst)) in file.transitions.iter().enumerate() {
        let q = resolve(src, "transitions", k)?;
        let t = resolve(dst, "transitions", k)?;
        let event = &event.0;
        let e = b.alphabet().get(event).ok_or_else(|| {
            err(
                "transitions",
                k,
                format!("unknown event '{event}' in 'transitions' (not in 'events')"),
            )
        })?;
        b.add_transition(q, e, t);
    }
    Ok(b.build())
}

/// Writes an automaton in the project's JSON format, one event, state and transition per line.
pub fn write(a: &Automaton) -> String {
    let js = |s: &str| serde_json::Value::from(s).to_string();
    let mut out = String::new();
    let _ = writeln!(out, "{{\n  \"name\": {},\n  \"events\": [", js(a.name()));
    let events = a.alphabet().events();
    for (i, e) in events.iter().enumerate() {
        let _ = writeln!(
            out,
            "    {{\"name\": {}, \"controllable\": {}, \"observable\": {}}}{}",
            js(&e.name),
            e.controllable,
            e.observable,
            comma(i, events.len())
        );
    }
    out.push_str("  ],\n");
    let mut count: HashMap<&str, usize> = HashMap::new();
    for q in a.states() {
        if let Some(n) = a.state_name(q) {
            *count.entry(n).or_default() += 1;
        }
    }
    let refs: Vec<String> = a
        .states()
        .map(|q| match a.state_name(q) {
            Some(n) if count[n] == 1 => js(n),
            _ => q.index().to_string(),
        })
        .collect();
    let list = |qs: &mut dyn Iterator<Item = StateId>| {
        qs.map(|q| refs[q.index()].clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if count.is_empty() {
        let _ = writeln!(out, "  \"states\": {},", a.num_states());
        let _ = writeln!(
            out,
            "  \"initial\": [{}],",
            list(&mut a.initial().iter().copied())
        );
        let _ = writeln!(out, "  \"marked\": [{}],", list(&mut a.marked_states()));
    } else {
        out.push_str("  \"states\": [\n");
        for q in a.states() {
            let mut fields = Vec::new();
            if let Some(n) = a.state_name(q) {
                fields.push(format!("\"name\": {}", js(n)));
            }
            if a.is_initial(q) {
                fields.push("\"initial\": true".into());
            }
            if a.is_marked(q) {
                fields.push("\"marked\": true".into());
            }
            let _ = writeln!(
                out,
                "    {{{}}}{}",
                fields.join(", "),
                comma(q.index(), a.num_states())
            );
        }
        out.push_str("  ],\n");
    }
    out.push_str("  \"transitions\": [");
    let total = a.num_transitions();
    if total > 0 {
        out.push('\n');
    }
    for (i, (q, e, t)) in a.transitions().enumerate() {
        let _ = writeln!(
            out,
            "    [{}, {}, {}]{}",
            refs[q.index()],
            js(a.alphabet().name(e)),
            refs[t.index()],
            comma(i, total)
        );
    }
    out.push_str(if total > 0 { "  ]\n}\n" } else { "]\n}\n" });
    out
}

fn comma(i: usize, n: usize) -> &'static str {
    if i + 1 < n { "," } else { "" }
}

/// The 1-based line where element `k` of the top-level array `key` starts, found by a small
/// scan of the JSON text (serde reports positions only for its own errors).
fn element_line(text: &str, key: &str, k: usize) -> Option<usize> {
    let b = text.as_bytes();
    let (mut line, mut depth, mut i) = (1, 0usize, 0);
    let mut last_string: Option<&str> = None;
    let mut in_target = false;
    let mut expecting = false;
    let mut count = 0;
    while i < b.len() {
        let c = b[i];
        let starts_element = in_target && depth == 2 && expecting && !c.is_ascii_whitespace();
        if starts_element && !matches!(c, b']' | b',') {
            if count == k {
                return Some(line);
            }
            count += 1;
            expecting = false;
        }
        match c {
            b'\n' => line += 1,
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                if depth == 1 {
                    last_string = text.get(start..i.min(b.len()));
                }
            }
            b'{' | b'[' => {
                if c == b'[' && depth == 1 && last_string == Some(key) {
                    in_target = true;
                    expecting = true;
                }
                depth += 1;
            }
            b'}' | b']' => {
                depth = depth.saturating_sub(1);
                if in_target && depth == 1 {
                    return None;
                }
            }
            b',' if in_target && depth == 2 => expecting = true,
            _ => {}
        }
        i += 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    fn err_of(text: &str) -> (Option<usize>, String) {
        match parse(text) {
            Err(DesError::Format { line, message }) => (line, message),
            other => panic!("expected a format error, got {other:?}"),
        }
    }

    proptest::proptest! {
        /// The JSON format keeps everything, including duplicated and odd state names.
        #[test]
        fn round_trip_on_random_automata(a in super::super::faudes::named_automata()) {
            proptest::prop_assert_eq!(parse(&write(&a)).unwrap(), a);
        }
    }

    const PIECES: [&str; 24] = [
        "{",
        "}",
        "[",
        "]",
        ",",
        ":",
        "\"events\"",
        "\"states\"",
        "\"transitions\"",
        "\"initial\"",
        "\"marked\"",
        "\"name\"",
        "\"a\"",
        "0",
        "1",
        "-1",
        "2.5",
        "true",
        "null",
        "\"x\\\"y\"",
        "\n",
        "99999999999999999999999",
        "{\"name\": \"a\"}",
        "\"\u{e9}\"",
    ];

    proptest::proptest! {
        /// Any sequence of JSON tokens, and any prefix of a valid file, parses or fails
        /// cleanly with a line: never a panic.
        #[test]
        fn garbage_never_panics(
            picks in proptest::collection::vec(0..PIECES.len(), 0..40),
            cut in 0..200usize,
        ) {
            let valid = write(&crate::automaton::from_lists(
                "m", &[("I", "s", "W"), ("W", "f", "I")], &["I"], &["I"], &["s"],
            ));
            let cut = cut.min(valid.len());
            let text: Vec<&str> = picks.iter().map(|&i| PIECES[i]).collect();
            for t in [text.join(" "), format!("{{\"events\": [], \"states\": {}", text.join(" ")), valid[..cut].to_string()] {
                match parse(&t) {
                    Ok(a) => proptest::prop_assert_eq!(parse(&write(&a)).unwrap(), a),
                    Err(DesError::Format { .. }) => {}
                    Err(e) => proptest::prop_assert!(false, "unexpected error {e:?}"),
                }
            }
        }
    }

    #[test]
    fn snapshots_of_textbook_automata() {
        for (name, a) in super::super::faudes::textbook() {
            let text = write(&a);
            assert_eq!(parse(&text).unwrap(), a, "{name} round-trips");
            insta::assert_snapshot!(format!("json_{name}"), text);
        }
    }

    #[test]
    fn parses_the_documented_example() {
        let a = parse(
            r#"{
  "name": "machine",
  "events": [
    {"name": "alpha", "controllable": true, "observable": true},
    "beta"
  ],
  "states": [
    {"name": "idle", "initial": true, "marked": true},
    {"name": "busy"}
  ],
  "transitions": [["idle", "alpha", "busy"], [1, "beta", 0]]
}"#,
        )
        .unwrap();
        let expected = from_lists(
            "machine",
            &[("idle", "alpha", "busy"), ("busy", "beta", "idle")],
            &["idle"],
            &["idle"],
            &["alpha"],
        );
        assert_eq!(a, expected);
    }

    #[test]
    fn escaped_names_in_references() {
        let a = parse(
            r#"{"events": ["ab"], "states": [{"name": "x\"y", "initial": true}],
                "transitions": [["x\u0022y", "a\u0062", 0]]}"#,
        )
        .unwrap();
        assert_eq!(a.num_transitions(), 1);
        assert_eq!(a.state_name(StateId::new(0)), Some("x\"y"));
        let (l, m) = err_of(r#"{"events": ["a"], "states": 1, "transitions": [[0, 5, 0]]}"#);
        assert_eq!(
            (l, m.contains("event is given by its name")),
            (Some(1), true),
            "{m}"
        );
        let (_, m) = err_of(r#"{"events": ["a"], "states": 1, "transitions": [[-1, "a", 0]]}"#);
        assert!(m.contains("0-based state position"), "{m}");
    }

    #[test]
    fn compact_form() {
        let a = parse(
            r#"{"events": [{"name": "u", "observable": false}], "states": 3,
                "initial": [0], "marked": [2], "transitions": [[0, "u", 1], [1, "u", 2], [1, "u", 0]]}"#,
        )
        .unwrap();
        assert_eq!(a.name(), "automaton");
        assert_eq!((a.num_states(), a.num_transitions()), (3, 3));
        assert!(!a.is_deterministic());
        assert!(!a.alphabet().is_observable(a.alphabet().get("u").unwrap()));
        assert!(a.is_marked(StateId::new(2)));
        assert_eq!(parse(&write(&a)).unwrap(), a);
        assert!(write(&a).contains("\"states\": 3,"));
    }

    #[test]
    fn round_trip_with_duplicate_and_missing_names() {
        let a = from_lists(
            "d \"q\"",
            &[("x", "a", "y"), ("y", "b", "z")],
            &["x"],
            &["z"],
            &["a"],
        );
        let mut b = AutomatonBuilder::new(a.name(), a.alphabet().clone());
        for q in a.states() {
            let name = if q.index() == 2 {
                None
            } else {
                Some("same".to_string())
            };
            let nq = b.add_state(name);
            b.set_marked(nq, a.is_marked(q));
        }
        b.add_initial(StateId::new(0));
        for (q, e, t) in a.transitions() {
            b.add_transition(q, e, t);
        }
        let odd = b.build();
        let text = write(&odd);
        assert!(text.contains("[0, \"a\", 1]"), "{text}");
        assert_eq!(parse(&text).unwrap(), odd);
        assert_eq!(parse(&write(&a)).unwrap(), a);
    }

    #[test]
    fn errors_carry_lines() {
        let head = "{\n\"events\": [\"a\"],\n\"states\": [{\"name\": \"x\", \"initial\": true}, {\"name\": \"y\"}, {\"name\": \"y\"}],\n";
        let cases: &[(&str, usize, &str)] = &[
            (
                "\"transitions\": [\n[\"x\", \"a\", \"x\"],\n[\"x\", \"b\", \"x\"]\n]}",
                6,
                "unknown event 'b'",
            ),
            (
                "\"transitions\": [\n[\"x\", \"a\", \"q\"]]}",
                5,
                "unknown state 'q'",
            ),
            (
                "\"transitions\": [[\"x\", \"a\", 7]]}",
                4,
                "unknown state 7",
            ),
            ("\"transitions\": [[\"x\", \"a\", \"y\"]]}", 4, "ambiguous"),
            (
                "\"marked\": [\"x\",\n\"z\"]}",
                5,
                "unknown state 'z' in 'marked'",
            ),
            ("\"transitions\": [[\"x\", \"a\"]]}", 4, "invalid length 2"),
            (
                "\"transitions\": [[\"x\", \"a\", \"x\"]],\n\"initail\": [0]}",
                5,
                "unknown field `initail`",
            ),
            ("\"transitions\": [[\"x\", \"a\", \"x\"]]", 4, "EOF"),
        ];
        for &(tail, line, msg) in cases {
            let (l, m) = err_of(&format!("{head}{tail}"));
            assert_eq!(l, Some(line), "{tail}: {m}");
            assert!(m.contains(msg), "{tail}: '{m}' lacks '{msg}'");
            assert!(!m.contains("at line"), "{m}");
        }
        let (l, m) = err_of("{\"events\": [\"a\",\n\"a\"], \"states\": 1}");
        assert_eq!((l, m.contains("declared twice")), (Some(2), true));
        let (_, m) = err_of("{\"events\": [], \"states\": 99999999999}");
        assert!(m.contains("exceeds the limit"), "{m}");
        let (l, m) = err_of("{\"states\": 1}");
        assert_eq!((l, m.contains("missing field `events`")), (Some(1), true));
    }
}
