//! libFAUDES `.gen` token format, read and write (`LIBFAUDES.md`, DESIGN.md section 8).
//!
//! The format is a stream of XML-like tokens separated by whitespace:
//!
//! ```text
//! <Generator name="machine" ftype="System">
//! <Alphabet> alpha +C+ beta </Alphabet>
//! <States> idle busy </States>
//! <TransRel>
//! idle alpha busy
//! busy beta idle
//! </TransRel>
//! <InitStates> idle </InitStates>
//! <MarkedStates> idle </MarkedStates>
//! </Generator>
//! ```
//!
//! Reading accepts what libFAUDES 2.34's token reader accepts for generators and systems
//! (`vGenerator::DoRead`, native form), and rejects what it rejects, naming the line:
//! - **Tokens**: `%` comments, bare, `"quoted"` and `'quoted'` strings (entity
//!   references decoded; a quoted string is never a number), numbers as libFAUDES interprets
//!   them (a bare `12` is the state with index 12, `0x03` a flag mask), options `+C+`, empty
//!   elements `<InitStates/>`, XML comments. Names must be libFAUDES symbols: printable ASCII
//!   without blanks, `"` or `#`.
//! - **Sections in libFAUDES's order**: the root `<Generator>` (what precedes it is skipped; the
//!   `name` attribute, or the old form's string right after the tag, is the name), then
//!   `<Alphabet>` (or `<A>`), `<States>` (or `<S>`), `<TransRel>` (or `<T>`, required),
//!   `<InitStates>` (or `<I>`) and `<MarkedStates>` (or `<M>`), each optional but
//!   `<TransRel>`. What follows, or comes out of this order, is skipped up to `</Generator>`
//!   (libFAUDES ignores it), with a warning.
//! - **The short form**: without declared states, `<TransRel>` introduces them (numbered or
//!   named, whichever comes first; the other kind is then an unknown state); without declared
//!   events it introduces the events. With declarations, an undeclared state or event is an
//!   error.
//! - **Events**: flags after an event, one option (`C` / `c` set / clear controllable, `O` / `o`
//!   observable; clearing wins) or a hexadecimal mask (`0x01` controllable, `0x02` observable).
//!   Default uncontrollable and observable, also in a plain `Generator` file. An event declared
//!   twice takes the flags of its last declaration.
//! - **States**: numbered (libFAUDES's index), named (index = position in `<States>`), all
//!   named ones as `name#index`, and `<Consecutive> first last </Consecutive>` ranges (of at
//!   most [`MAX_CONSECUTIVE_STATES`] states). A state declared twice (by name or index) is an
//!   error. `<InitStates>` and `<MarkedStates>` name declared states; repeats are merged.
//! - **Attributes**: whatever follows an element and is not the next element (options,
//!   hexadecimal, boolean and fractional numbers, whole `<...>` sections), as libFAUDES's
//!   `AttributeVoid::Skip`, is skipped and reported as a [`Warning`]; so are event flags other
//!   than controllable and observable (forcible `F`, ...).
//!
//! Not supported: libFAUDES's XML form (`XWrite`, with `<StateSet>` and
//! `<TransitionRelation>`), refused with an error naming the line.
//!
//! Writing produces `ftype="System"` files that libFAUDES reads (`System.FromString`, `Read`):
//! every state in id order, by name when its name is a valid libFAUDES symbol and unique
//! (quoted when a bare word would read differently: a number, `true`, a flag), otherwise by its
//! number (id + 1; libFAUDES numbers states from 1), runs of three or more numbered states as a
//! `<Consecutive>` range. Because states are written in order, a named state's implicit index
//! equals its number, so names and numbers never collide. Event names must be valid symbols: an
//! automaton with another event name cannot be written.

mod read;
mod token;

use std::borrow::Cow;
use std::fmt::Write as _;

use crate::automaton::Automaton;
use crate::error::{DesError, Result};

pub use read::MAX_CONSECUTIVE_STATES;

/// Something the reader skipped because it has no meaning for an [`Automaton`] (an attribute, a
/// flag, a section libFAUDES ignores): the file is read, and the binaries print the warning.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The 1-based line of the first occurrence.
    pub line: usize,
    /// What was skipped (with the number of further occurrences of the same kind).
    pub message: String,
}

/// A `.gen` file as read: the automaton, each state's libFAUDES index, what was skipped.
#[derive(Clone, Debug)]
pub struct Parsed {
    /// The automaton.
    pub automaton: Automaton,
    /// The libFAUDES index of each state (by [`crate::StateId`]): the number an anonymous
    /// state is written as.
    pub indices: Vec<u64>,
    /// What the reader skipped.
    pub warnings: Vec<Warning>,
}

/// Parses a libFAUDES `.gen` text into an automaton (see the module docs for what is accepted),
/// dropping the warnings.
pub fn parse(text: &str) -> Result<Automaton> {
    parse_full(text).map(|p| p.automaton)
}

/// Parses a libFAUDES `.gen` text, with the state indices and the warnings.
pub fn parse_full(text: &str) -> Result<Parsed> {
    read::Reader::new(text).generator()
}

/// Writes an automaton as a libFAUDES `.gen` text (`ftype="System"`, with `+C+` and `+o+`
/// flags); fails when an event name is not a valid libFAUDES symbol. Runs of three or more
/// anonymous states are written as `<Consecutive>` ranges, as libFAUDES does.
pub fn write(a: &Automaton) -> Result<String> {
    let labels = state_tokens(a);
    let label_bytes: usize = labels.iter().map(|l| l.len()).sum();
    let mut out = String::with_capacity(256 + label_bytes + 24 * a.num_transitions());
    let name: String = a
        .name()
        .chars()
        .map(|c| if c == '"' || c.is_control() { '_' } else { c })
        .collect();
    let _ = writeln!(out, "<Generator name=\"{name}\" ftype=\"System\">");
    let _ = writeln!(
        out,
        "% states: {}, events: {}, transitions: {}",
        a.num_states(),
        a.alphabet().len(),
        a.num_transitions()
    );
    write_alphabet(a, &mut out)?;
    write_states(a, &labels, &mut out);
    out.push_str("\n<TransRel>\n");
    let events: Vec<Cow<str>> = a.alphabet().names().map(symbol).collect();
    for (q, e, t) in a.transitions() {
        for piece in [
            &labels[q.index()],
            " ",
            &events[e.index()],
            " ",
            &labels[t.index()],
            "\n",
        ] {
            out.push_str(piece);
        }
    }
    out.push_str("</TransRel>\n");
    write_set(
        &mut out,
        "InitStates",
        a.initial().iter().map(|q| &labels[q.index()]),
    );
    write_set(
        &mut out,
        "MarkedStates",
        a.marked_states().map(|q| &labels[q.index()]),
    );
    out.push_str("\n</Generator>\n");
    Ok(out)
}

/// `<Alphabet>` with each event's flags.
fn write_alphabet(a: &Automaton, out: &mut String) -> Result<()> {
    out.push_str("\n<Alphabet>\n");
    for e in a.alphabet().events() {
        if !valid_symbol(&e.name) {
            return Err(DesError::Invalid(format!(
                "event name '{}' cannot be written in the .gen format (libFAUDES symbols are \
                 printable ASCII without blanks, '\"' or '#')",
                e.name
            )));
        }
        out.push_str(&symbol(&e.name));
        let flags = match (e.controllable, e.observable) {
            (true, true) => " +C+",
            (true, false) => " +Co+",
            (false, false) => " +o+",
            (false, true) => "",
        };
        out.push_str(flags);
        out.push('\n');
    }
    out.push_str("</Alphabet>\n");
    Ok(())
}

/// `<States>`: each state's token, runs of anonymous states as `<Consecutive>`.
fn write_states(a: &Automaton, labels: &[Cow<str>], out: &mut String) {
    out.push_str("\n<States>\n");
    let anonymous = |i: usize| labels[i].as_bytes()[0].is_ascii_digit();
    let mut i = 0;
    while i < labels.len() {
        let mut j = i;
        while j < labels.len() && anonymous(j) {
            j += 1;
        }
        if j - i >= 3 {
            let _ = writeln!(out, "<Consecutive> {} {} </Consecutive>", i + 1, j);
            i = j;
            continue;
        }
        out.push_str(&labels[i]);
        out.push('\n');
        i += 1;
    }
    debug_assert_eq!(labels.len(), a.num_states());
    out.push_str("</States>\n");
}

/// `<InitStates>` or `<MarkedStates>` with these state tokens.
fn write_set<'l>(out: &mut String, section: &str, states: impl Iterator<Item = &'l Cow<'l, str>>) {
    let _ = writeln!(out, "\n<{section}>");
    for label in states {
        out.push_str(label);
        out.push('\n');
    }
    let _ = writeln!(out, "</{section}>");
}

/// Whether libFAUDES accepts `name` as a state or event symbol.
fn valid_symbol(name: &str) -> bool {
    read::libfaudes_symbol(name)
}

/// A valid symbol as a token: bare when it reads back as that name, otherwise quoted, with `&`,
/// `<` and `>` as entity references (a leading digit, sign or `+` would read as a number or a
/// flag, `true` / `false` / `inf` as numbers, `%` could start a comment).
fn symbol(name: &str) -> Cow<'_, str> {
    let first = name.as_bytes()[0];
    let bare = (first.is_ascii_alphabetic() || first == b'_')
        && !matches!(name, "true" | "True" | "false" | "False" | "inf")
        && !name.contains(['%', '<', '>', '&']);
    if bare {
        return Cow::Borrowed(name);
    }
    let escaped = name
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    Cow::Owned(format!("\"{escaped}\""))
}

/// The token that names each state in a written file: its name when valid and unique, else its
/// number.
fn state_tokens(a: &Automaton) -> Vec<Cow<'_, str>> {
    let mut count: rustc_hash::FxHashMap<&str, usize> =
        rustc_hash::FxHashMap::with_capacity_and_hasher(a.num_states(), Default::default());
    for q in a.states() {
        if let Some(n) = a.state_name(q) {
            *count.entry(n).or_default() += 1;
        }
    }
    a.states()
        .map(|q| match a.state_name(q) {
            Some(n) if count[n] == 1 && valid_symbol(n) => symbol(n),
            _ => Cow::Owned((q.index() + 1).to_string()),
        })
        .collect()
}

/// Textbook automata whose renderings in every format are pinned by snapshots.
#[cfg(test)]
pub(super) fn textbook() -> Vec<(&'static str, Automaton)> {
    use crate::automaton::from_lists;
    let machine = from_lists(
        "machine",
        &[("I", "s1", "W"), ("W", "f1", "I")],
        &["I"],
        &["I"],
        &["s1"],
    );
    let buffer = from_lists(
        "buffer",
        &[("E", "f1", "F"), ("F", "s2", "E")],
        &["E"],
        &["E"],
        &["s2"],
    );
    // Cassandras & Lafortune's machine with breakdowns: the breakdown 'b' is neither
    // controllable nor observable, the repair 'r' is controllable.
    let breakdown = from_lists(
        "breakdown",
        &[
            ("I", "s", "W"),
            ("W", "f", "I"),
            ("W", "b", "D"),
            ("D", "r", "I"),
        ],
        &["I"],
        &["I"],
        &["s", "r"],
    );
    let mut flags = breakdown.alphabet().clone();
    flags.set_observable(flags.get("b").expect("b is an event"), false);
    let breakdown = breakdown.with_flags_from(&flags);
    // a.b + a.c with anonymous states: nondeterministic on 'a'.
    let branching = from_lists(
        "branching",
        &[
            ("0", "a", "1"),
            ("0", "a", "2"),
            ("1", "b", "3"),
            ("2", "c", "4"),
        ],
        &["0"],
        &["3", "4"],
        &[],
    )
    .anonymous();
    vec![
        ("machine", machine),
        ("buffer", buffer),
        ("breakdown", breakdown),
        ("branching", branching),
    ]
}

/// Random automata with a mix of named (some unwritable or duplicated), anonymous states and
/// unobservable events, for the round-trip properties of the formats.
#[cfg(test)]
pub(super) fn named_automata() -> impl proptest::strategy::Strategy<Value = Automaton> {
    use crate::arbitrary::{Params, automaton};
    use proptest::prelude::*;
    const NAMES: [&str; 8] = [
        "q",
        "x y",
        "12",
        "a#2",
        "\u{e9}t\u{e9}",
        "ok|1",
        "dup",
        "3b",
    ];
    automaton(Params::nondeterministic(5, 12)).prop_flat_map(|a| {
        let n = a.num_states();
        let k = a.alphabet().len();
        (
            Just(a),
            proptest::collection::vec(proptest::option::of(0..NAMES.len() + 3), n),
            proptest::collection::vec(any::<bool>(), k),
        )
            .prop_map(|(a, names, hidden)| {
                let mut ab = a.alphabet().clone();
                for (e, h) in ab.ids().zip(&hidden) {
                    ab.set_observable(e, !h);
                }
                let mut b = crate::automaton::AutomatonBuilder::new(a.name(), ab);
                for (q, choice) in a.states().zip(&names) {
                    let name = choice.map(|c| match NAMES.get(c) {
                        Some(fixed) => fixed.to_string(),
                        None => format!("s{}", q.index()),
                    });
                    let nq = b.add_state(name);
                    b.set_marked(nq, a.is_marked(q));
                }
                for &q in a.initial() {
                    b.add_initial(q);
                }
                for (q, e, t) in a.transitions() {
                    b.add_transition(q, e, t);
                }
                b.build()
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;
    use crate::id::StateId;

    /// The example written by libFAUDES's `Write()`, verbatim from `LIBFAUDES.md`.
    const MACHINE: &str = r#"<Generator name="machine" ftype="System">

% 
%  Statistics for machine
% 
%  States:        2
%  Init/Marked:   1/1
%  Events:        2
%  Transitions:   2
%  StateSymbols:  2
%  Attrib. E/S/T: 1/0/0
% 

<Alphabet>
alpha          +C+            beta          
</Alphabet>

<States>
idle           busy          
</States>

<TransRel>
idle           alpha          busy          
busy           beta           idle          
</TransRel>

<InitStates>
idle          
</InitStates>

<MarkedStates>
idle          
</MarkedStates>


</Generator>
"#;

    fn err_of(text: &str) -> (Option<usize>, String) {
        match parse(text) {
            Err(DesError::Format { line, message }) => (line, message),
            other => panic!("expected a format error, got {other:?}"),
        }
    }

    proptest::proptest! {
        /// Writing and reading back keeps everything but the state names that libFAUDES cannot
        /// take (invalid symbols, or shared by several states), which become numbers.
        #[test]
        fn round_trip_on_random_automata(a in named_automata()) {
            let b = parse(&write(&a).unwrap()).unwrap();
            proptest::prop_assert_eq!(b.alphabet(), a.alphabet());
            proptest::prop_assert_eq!(b.initial(), a.initial());
            proptest::prop_assert_eq!(b.marking(), a.marking());
            proptest::prop_assert!(b.transitions().eq(a.transitions()));
            for q in a.states() {
                let kept = a.state_name(q).filter(|n| {
                    valid_symbol(n) && a.states().filter(|&r| a.state_name(r) == Some(n)).count() == 1
                });
                proptest::prop_assert_eq!(b.state_name(q), kept);
            }
        }
    }

    const PIECES: [&str; 36] = [
        "<Generator>",
        "</Generator>",
        "<Alphabet>",
        "</Alphabet>",
        "<States>",
        "</States>",
        "<TransRel>",
        "</TransRel>",
        "<InitStates>",
        "</InitStates>",
        "<MarkedStates>",
        "</MarkedStates>",
        "<Consecutive>",
        "</Consecutive>",
        "a",
        "b",
        "x",
        "y",
        "1",
        "2",
        "0",
        "+C+",
        "+o+",
        "\"q r\"",
        "x#3",
        "%c\n",
        "\n",
        "<",
        ">",
        "/>",
        "<Foo/>",
        "\"",
        "<X k=\"v\">",
        "</X>",
        "\u{e9}",
        "99999999999999999999999",
    ];

    proptest::proptest! {
        /// Any sequence of tokens, and any prefix of a valid file, parses or fails cleanly:
        /// never a panic, and errors carry a line.
        #[test]
        fn garbage_never_panics(
            picks in proptest::collection::vec(0..PIECES.len(), 0..40),
            cut in 0..MACHINE.len(),
        ) {
            let text: Vec<&str> = picks.iter().map(|&i| PIECES[i]).collect();
            for t in [text.join(" "), format!("<Generator> {}", text.join(" ")), MACHINE[..cut].to_string()] {
                match parse(&t) {
                    Ok(a) => {
                        let _ = write(&a);
                    }
                    Err(DesError::Format { line: Some(_), .. }) => {}
                    Err(e) => proptest::prop_assert!(false, "unexpected error {e:?}"),
                }
            }
        }
    }

    #[test]
    fn snapshots_of_textbook_automata() {
        for (name, a) in textbook() {
            let text = write(&a).unwrap();
            assert_eq!(parse(&text).unwrap(), a, "{name} round-trips");
            insta::assert_snapshot!(format!("gen_{name}"), text);
        }
    }

    #[test]
    fn parses_the_libfaudes_example() {
        let a = parse(MACHINE).unwrap();
        assert_eq!(a.name(), "machine");
        assert_eq!(a.num_states(), 2);
        assert_eq!(a.num_transitions(), 2);
        let alpha = a.alphabet().get("alpha").unwrap();
        let beta = a.alphabet().get("beta").unwrap();
        assert!(a.alphabet().is_controllable(alpha));
        assert!(!a.alphabet().is_controllable(beta));
        assert!(a.alphabet().is_observable(alpha) && a.alphabet().is_observable(beta));
        let idle = a.initial_state().unwrap();
        assert_eq!(a.state_name(idle), Some("idle"));
        assert!(a.is_marked(idle));
        let busy = a.run_names(&["alpha"]).unwrap();
        assert_eq!(a.state_name(busy), Some("busy"));
        assert!(!a.is_marked(busy));
        assert_eq!(a.run_names(&["alpha", "beta"]), Some(idle));
    }

    #[test]
    fn mixed_anonymous_and_named_states_and_flags() {
        let a = parse(
            "<Generator name=\"m\" ftype=\"System\"> <Alphabet> a +C+ b +F+ c +o+ d +Co+ </Alphabet>\n\
             <States> 1 2 named </States>\n<TransRel> 1 a 2 2 b named named c 1 3 d 3 </TransRel>\n\
             <InitStates> 1 </InitStates> <MarkedStates> 3 </MarkedStates> </Generator>",
        )
        .unwrap();
        let ab = a.alphabet();
        let flags: Vec<(bool, bool)> = ab
            .events()
            .iter()
            .map(|e| (e.controllable, e.observable))
            .collect();
        assert_eq!(
            flags,
            [(true, true), (false, true), (false, false), (true, false)]
        );
        assert_eq!(a.state_name(StateId::new(0)), None);
        assert_eq!(a.state_name(StateId::new(2)), Some("named"));
        // 'named' is the third state, so the index 3 refers to it.
        assert!(a.is_marked(StateId::new(2)));
        assert_eq!(a.num_transitions(), 4);
        assert_eq!(a.run_names(&["a", "b", "d"]), Some(StateId::new(2)));
    }

    #[test]
    fn accepts_what_libfaudes_writes_for_sparse_indices() {
        // `ToString()` of a libFAUDES System after deleting a state (captured from faudes 2.34.5).
        let a = parse(
            "<Generator ftype=\"System\">  <Alphabet> a </Alphabet> <States> x#1 z#3 4 w#5 \
             </States> <TransRel> x a z 4 a w </TransRel> <InitStates> x </InitStates> \
             <MarkedStates/>  </Generator>",
        )
        .unwrap();
        assert_eq!(a.name(), "Generator");
        assert_eq!(a.num_states(), 4);
        assert_eq!(a.num_marked(), 0);
        assert_eq!(a.state_name(StateId::new(1)), Some("z"));
        assert_eq!(a.run_names(&["a"]), Some(StateId::new(1)));
        assert_eq!(
            a.transitions()
                .map(|(q, _, t)| (q.index(), t.index()))
                .collect::<Vec<_>>(),
            [(0, 1), (2, 3)]
        );
    }

    /// A one-line summary of what was read, to compare with libFAUDES's answers: states (name
    /// or `#index`), events (`!` controllable, `~` unobservable), transitions, initial, marked.
    fn summary(a: &Automaton) -> String {
        let st = |q: StateId| a.state_label(q);
        let events: Vec<String> = a
            .alphabet()
            .events()
            .iter()
            .map(|e| {
                let c = if e.controllable { "!" } else { "" };
                let o = if e.observable { "" } else { "~" };
                format!("{}{c}{o}", e.name)
            })
            .collect();
        let trans: Vec<String> = a
            .transitions()
            .map(|(q, e, t)| format!("{}-{}-{}", st(q), a.alphabet().name(e), st(t)))
            .collect();
        format!(
            "Q={} E={} T={} I={} M={}",
            a.states().map(st).collect::<Vec<_>>().join(","),
            events.join(","),
            trans.join(","),
            a.initial()
                .iter()
                .map(|&q| st(q))
                .collect::<Vec<_>>()
                .join(","),
            a.marked_states().map(st).collect::<Vec<_>>().join(",")
        )
    }

    /// Known answers: each file was given to libFAUDES 2.34.5 (`System.FromString`) and the
    /// expected summary (or the error's line) is what it answered.
    #[test]
    fn known_answers_of_libfaudes() {
        let g = |body: &str| format!("<Generator>\n{body}\n</Generator>");
        let ok: &[(&str, &str)] = &[
            // The short form: states and events introduced by <T>, sets by <I>, <M>.
            (
                "<T> a x b b y a </T>\n<I> a </I>\n<M> b </M>",
                "Q=a,b E=x,y T=a-x-b,b-y-a I=a M=b",
            ),
            (
                "<T> 1 x 2 2 y 1 </T>\n<I> 1 </I>",
                "Q=#1,#2 E=x,y T=#1-x-#2,#2-y-#1 I=#1 M=",
            ),
            (
                "<Alphabet> a </Alphabet>\n<TransRel> x a y </TransRel>",
                "Q=x,y E=a T=x-a-y I= M=",
            ),
            // Undeclared states are added (numbered or named, whichever comes first).
            (
                "<Alphabet> a </Alphabet>\n<States> 1 2 </States>\n<TransRel> 1 a ghost </TransRel>",
                "Q=#1,#2,ghost E=a T=#1-a-ghost I= M=",
            ),
            // Flags: one option, clearing wins; hex masks; the last declaration wins.
            (
                "<A> a +o+ b 0x03 c 0x00 d +Co+ e +cC+ f 0x0b </A>\n<S> x </S>\n<T> x a x </T>",
                "Q=x E=a~,b!,c~,d!~,e,f! T=x-a-x I= M=",
            ),
            (
                "<Alphabet> a +C+ a </Alphabet>\n<States> x </States>\n<TransRel> </TransRel>",
                "Q=x E=a T= I= M=",
            ),
            (
                "<Alphabet> +C+ a </Alphabet>\n<States> x </States>\n<TransRel/>",
                "Q=x E=C,a T= I= M=",
            ),
            // Attributes after states and transitions are skipped, sections too.
            (
                "<Alphabet> a b </Alphabet>\n<States> \"busy\" 0x01 x <Foo/> y <Bar> z </Bar> </States>\n\
                 <TransRel> x a y <Attr> 1 2 </Attr> y b x 0x01 +F+ x b y </TransRel>",
                "Q=busy,x,y E=a,b T=x-a-y,x-b-y,y-b-x I= M=",
            ),
            // Numbers: a quoted number is a name, `true` is the index 1.
            (
                "<Alphabet> 12 a </Alphabet>\n<States> \"12\" x </States>\n<TransRel> x 12 x </TransRel>",
                "Q=12,x E=12,a T=x-12-x I= M=",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> true </States>\n<TransRel> 1 a 1 </TransRel>",
                "Q=#1 E=a T=#1-a-#1 I= M=",
            ),
            // Explicit indices, consecutive ranges, sets by index.
            (
                "<Alphabet> a </Alphabet>\n<States> x#1 y#5 </States>\n<TransRel> x a y 5 a 1 </TransRel>\n<I> 5 </I>",
                "Q=x,y E=a T=x-a-y,y-a-x I=y M=",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> <Consecutive> 1 3 </Consecutive> x </States>\n\
                 <TransRel> x a 1 </TransRel>\n<InitStates> <Consecutive> 2 3 </Consecutive> </InitStates>",
                "Q=#1,#2,#3,x E=a T=x-a-#1 I=#2,#3 M=",
            ),
            // Out of order or unknown sections after <TransRel> are ignored.
            (
                "<Alphabet> a </Alphabet>\n<States> x y </States>\n<TransRel> x a y </TransRel>\n<MarkedStates> y </MarkedStates>\n<InitStates> x </InitStates>",
                "Q=x,y E=a T=x-a-y I= M=y",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x y </States>\n<TransRel> x a y </TransRel>\n<I> x </I>\n<Bogus> 1 </Bogus>\n<M> y </M>",
                "Q=x,y E=a T=x-a-y I=x M=",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x </States>\n<TransRel> x a x </TransRel>\n<Extra> \"unterminated </Extra>",
                "Q=x E=a T=x-a-x I= M=",
            ),
            // Repeats in sets and transitions merge.
            (
                "<Alphabet> a </Alphabet>\n<States> x 'y' </States>\n<TransRel> x a 'y' x a y </TransRel>\n<I> x x </I>",
                "Q=x,y E=a T=x-a-y I=x M=",
            ),
            // The old form: the name as a string after the root tag.
            (
                "\"old\" <Alphabet> a </Alphabet>\n<TransRel> 1 a 2 </TransRel>\n<InitStates> 1 </InitStates>",
                "Q=#1,#2 E=a T=#1-a-#2 I=#1 M=",
            ),
        ];
        for (body, want) in ok {
            let a = parse(&g(body)).unwrap_or_else(|e| panic!("{body}: {e}"));
            assert_eq!(summary(&a), *want, "{body}");
        }
        let bad: &[(&str, usize, &str)] = &[
            (
                "<Alphabet> a </Alphabet>\n<TransRel> 1 a 2 2 a x </TransRel>",
                3,
                "unknown state 'x'",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x y </States>\n<TransRel> x b y </TransRel>",
                4,
                "unknown event 'b'",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x y </States>\n<TransRel> x a y 1 2 3 </TransRel>",
                4,
                "unknown event '2'",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> \"x y\" </States>\n<TransRel/>",
                3,
                "not a valid state name",
            ),
            (
                "<Alphabet> \"a b\" </Alphabet>\n<TransRel/>",
                2,
                "not a valid event name",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x x </States>\n<TransRel/>",
                3,
                "declared twice",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x#2 y </States>\n<TransRel/>",
                3,
                "declared twice",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x# </States>\n<TransRel/>",
                3,
                "not a valid state name",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x#1 y#3 </States>\n<TransRel> x#1 a y </TransRel>",
                4,
                "not a valid state name",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x y </States>\n<TransRel> x a y </TransRel>\n<I> x </Foo>",
                5,
                "</Foo>",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x y </States>\n<TransRel> x a </TransRel>",
                4,
                "incomplete transition",
            ),
            (
                "<Alphabet> a </Alphabet>\n<States> x </States>",
                4,
                "expected <TransRel>",
            ),
        ];
        for (body, line, msg) in bad {
            let (l, m) = err_of(&g(body));
            assert_eq!(l, Some(*line), "{body}: {m}");
            assert!(m.contains(msg), "{body}: '{m}' lacks '{msg}'");
        }
        let (l, m) = err_of("<System>\n<Alphabet> a </Alphabet>\n<TransRel/>\n</System>");
        assert_eq!((l, m.contains("no <Generator>")), (Some(4), true), "{m}");
        let (l, m) = err_of("<Generator>\n<Alphabet> a </Alphabet>\n<TransRel/>");
        assert_eq!(
            (l, m.contains("missing </Generator>")),
            (Some(3), true),
            "{m}"
        );
        let (l, m) = err_of(
            "<Generator>\n<Alphabet> a </Alphabet>\n<States> <Consecutive> 1 999999999999 </Consecutive>",
        );
        assert_eq!((l, m.contains("exceeds the limit")), (Some(3), true), "{m}");
    }

    #[test]
    fn skipped_attributes_are_warned_about_once_per_kind() {
        let Parsed {
            automaton: a,
            warnings: w,
            ..
        } = parse_full(
            "junk <Generator>\n<Alphabet> a +CF+ b </Alphabet>\n<States> x 0x01 y 0x02 </States>\n\
             <TransRel> x a y +F+ </TransRel>\n<Extra/>\n</Generator>",
        )
        .unwrap();
        assert_eq!(a.num_states(), 2);
        let got: Vec<(usize, &str)> = w.iter().map(|w| (w.line, w.message.as_str())).collect();
        assert_eq!(
            got,
            [
                (1, "skipped text before <Generator>: 'junk'"),
                (
                    2,
                    "skipped event flag other than controllable / observable: 'F' in '+CF+'"
                ),
                (3, "skipped attribute of a state: '0x01' and 1 more"),
                (4, "skipped attribute of a transition: '+F+'"),
                (5, "skipped section libFAUDES does not read here: <Extra>"),
            ]
        );
    }

    #[test]
    fn round_trip_keeps_everything() {
        let mut a = from_lists(
            "factory",
            &[
                ("I", "s1", "W"),
                ("W", "f1", "I"),
                ("W", "f1", "D"),
                ("D", "r", "I"),
            ],
            &["I", "W"],
            &["I"],
            &["s1", "r"],
        );
        let mut ab = a.alphabet().clone();
        ab.set_observable(ab.get("r").unwrap(), false);
        ab.set_observable(ab.get("f1").unwrap(), false);
        a = a.with_flags_from(&ab);
        let text = write(&a).unwrap();
        let b = parse(&text).unwrap();
        assert_eq!(a, b, "{text}");
        let anon = a.anonymous();
        assert_eq!(parse(&write(&anon).unwrap()).unwrap(), anon);
    }

    #[test]
    fn unwritable_state_names_fall_back_to_numbers() {
        let a = from_lists(
            "g",
            &[
                ("7", "a", "x y"),
                ("x y", "a", "dup"),
                ("dup", "a", "p#1"),
                ("p#1", "a", "ok"),
            ],
            &["7"],
            &["ok"],
            &[],
        );
        let names: Vec<Option<String>> = a
            .states()
            .map(|q| a.state_name(q).map(String::from))
            .collect();
        assert_eq!(names.len(), 5);
        let text = write(&a).unwrap();
        assert!(
            text.contains("<States>\n\"7\"\n2\ndup\n4\nok\n</States>"),
            "{text}"
        );
        let b = parse(&text).unwrap();
        assert_eq!(b.num_transitions(), 4);
        assert_eq!(
            b.state_name(StateId::new(0)),
            Some("7"),
            "a quoted number is a name"
        );
        assert_eq!(b.state_name(StateId::new(4)), Some("ok"));
        assert_eq!(b.run_names(&["a", "a", "a", "a"]), Some(StateId::new(4)));
    }

    #[test]
    fn quoting_and_bad_event_names() {
        let a = from_lists("g", &[("1x", "+e", "q")], &["1x"], &[], &[]);
        let text = write(&a).unwrap();
        assert!(text.contains("\"1x\" \"+e\" q"), "{text}");
        assert_eq!(parse(&text).unwrap(), a);
        let bad = from_lists("g", &[("q", "a b", "q")], &["q"], &[], &[]);
        assert!(matches!(write(&bad), Err(DesError::Invalid(_))));
        let numeric = from_lists("g", &[("true", "12", "a<&>b")], &["true"], &[], &[]);
        let text = write(&numeric).unwrap();
        assert!(
            text.contains("\"true\" \"12\" \"a&lt;&amp;&gt;b\""),
            "{text}"
        );
        assert_eq!(parse(&text).unwrap(), numeric);
    }
}
