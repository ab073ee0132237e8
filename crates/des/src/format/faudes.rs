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
//! Reading accepts what libFAUDES writes and reads:
//! - the root element `<Generator>` or `<System>`, with any attributes (`name` is used, the rest
//!   ignored), and the old form where the name is a quoted string right after the root tag;
//! - `%` comments to the end of the line, quoted names (`"a name"`), empty elements (`<InitStates/>`);
//! - event flag tokens after an event: `+C+` controllable, `+o+` unobservable, combined as in
//!   `+Co+`; lower-case `c` / upper-case `O` clear them again, other letters (`F` forcible, `A`, ...)
//!   are accepted and ignored. A plain `Generator` file has no flags, so its events are
//!   uncontrollable and observable (flags that do appear are honoured);
//! - named states, anonymous states (a number `>= 1`, libFAUDES's state index), both mixed, the
//!   `name#index` form libFAUDES writes when indices are not consecutive, and
//!   `<Consecutive> first last </Consecutive>` ranges of anonymous states. A named state without
//!   an explicit index takes its 1-based position in `<States>` as index, as libFAUDES does;
//! - `<Alphabet>`, `<States>`, `<TransRel>` are required; `<InitStates>` and `<MarkedStates>` may
//!   be missing (empty). A file without initial states is a valid `.gen` file; operations that
//!   need one initial state report its absence. Unknown elements are skipped.
//!
//! Stricter than libFAUDES on purpose: a transition or state set naming a state that `<States>`
//! does not declare is an error (libFAUDES silently adds numbered states), as is an event missing
//! from `<Alphabet>`.
//!
//! Writing produces `ftype="System"` files that libFAUDES reads (`System.FromString`, `Read`):
//! every state in id order, by name when its name is a valid libFAUDES symbol (printable ASCII
//! without blanks, `"`, `#`, `<`, `>`, not all digits) and unique, otherwise by its number
//! (id + 1; libFAUDES numbers states from 1). Because states are written in order, a named
//! state's implicit index equals its number, so names and numbers never collide. Event names must
//! be valid symbols: an automaton with another event name cannot be written.

use std::collections::HashMap;
use std::fmt::Write as _;

use crate::alphabet::{Alphabet, Event};
use crate::automaton::{Automaton, AutomatonBuilder};
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};

/// The largest `<Consecutive>` range accepted: a few bytes of text must not make the reader
/// allocate without bound.
pub const MAX_CONSECUTIVE_STATES: u64 = 1 << 28;

/// Parses a libFAUDES `.gen` text into an automaton (see the module docs for what is accepted).
pub fn parse(text: &str) -> Result<Automaton> {
    Parser {
        lexer: Lexer {
            text,
            i: 0,
            line: 1,
        },
        peeked: None,
    }
    .generator()
}

/// Writes an automaton as a libFAUDES `.gen` text (`ftype="System"`, with `+C+` and `+o+`
/// flags); fails when an event name is not a valid libFAUDES symbol.
pub fn write(a: &Automaton) -> Result<String> {
    let mut out = String::new();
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
    out.push_str("\n<Alphabet>\n");
    for e in a.alphabet().events() {
        if !valid_symbol(&e.name) {
            return Err(DesError::Invalid(format!(
                "event name '{}' cannot be written in the .gen format (libFAUDES symbols are \
                 printable ASCII without blanks, '\"', '#', '<', '>', and not all digits)",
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
    out.push_str("</Alphabet>\n\n<States>\n");
    let labels = state_tokens(a);
    for label in &labels {
        out.push_str(label);
        out.push('\n');
    }
    out.push_str("</States>\n\n<TransRel>\n");
    for (q, e, t) in a.transitions() {
        let _ = writeln!(
            out,
            "{} {} {}",
            labels[q.index()],
            symbol(a.alphabet().name(e)),
            labels[t.index()]
        );
    }
    out.push_str("</TransRel>\n\n<InitStates>\n");
    for q in a.initial() {
        out.push_str(&labels[q.index()]);
        out.push('\n');
    }
    out.push_str("</InitStates>\n\n<MarkedStates>\n");
    for q in a.marked_states() {
        out.push_str(&labels[q.index()]);
        out.push('\n');
    }
    out.push_str("</MarkedStates>\n\n</Generator>\n");
    Ok(out)
}

/// Whether libFAUDES accepts `name` as a state or event symbol.
fn valid_symbol(name: &str) -> bool {
    !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_graphic() && !matches!(b, b'"' | b'#' | b'<' | b'>'))
        && !name.bytes().all(|b| b.is_ascii_digit())
}

/// A valid symbol as a token: bare when it reads back as a symbol, quoted otherwise (a leading
/// digit, sign or `+` would read as a number or a flag; `%` could start a comment).
fn symbol(name: &str) -> String {
    let first = name.as_bytes()[0];
    if (first.is_ascii_alphabetic() || first == b'_') && !name.contains('%') {
        name.to_string()
    } else {
        format!("\"{name}\"")
    }
}

/// The token that names each state in a written file: its name when valid and unique, else its
/// number.
fn state_tokens(a: &Automaton) -> Vec<String> {
    let mut count: HashMap<&str, usize> = HashMap::new();
    for q in a.states() {
        if let Some(n) = a.state_name(q) {
            *count.entry(n).or_default() += 1;
        }
    }
    a.states()
        .map(|q| match a.state_name(q) {
            Some(n) if count[n] == 1 && valid_symbol(n) => symbol(n),
            _ => (q.index() + 1).to_string(),
        })
        .collect()
}

/// One lexical token of a `.gen` file, borrowing from the text.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Tok<'a> {
    /// `<Name attr="v" ...>`, or `<Name .../>` when `empty`.
    Begin {
        name: &'a str,
        attrs: Vec<(&'a str, &'a str)>,
        empty: bool,
    },
    /// `</Name>`.
    End(&'a str),
    /// A symbol, bare or quoted.
    Name(&'a str),
    /// A bare unsigned integer (a state index).
    Int(u64),
    /// A flag token `+...+`.
    Flags(&'a str),
}

impl Tok<'_> {
    fn describe(&self) -> String {
        match self {
            Tok::Begin { name, .. } => format!("<{name}>"),
            Tok::End(name) => format!("</{name}>"),
            Tok::Name(n) => format!("'{n}'"),
            Tok::Int(i) => format!("'{i}'"),
            Tok::Flags(f) => format!("'{f}'"),
        }
    }
}

fn format_err(line: usize, message: impl Into<String>) -> DesError {
    DesError::Format {
        line: Some(line),
        message: message.into(),
    }
}

/// Splits the text into tokens on demand (files of millions of transitions are read without
/// materializing their tokens), with 1-based line numbers.
struct Lexer<'a> {
    text: &'a str,
    i: usize,
    line: usize,
}

impl<'a> Lexer<'a> {
    /// The last line of the file, for errors at its end.
    fn eof_line(&self) -> usize {
        if self.text.ends_with('\n') && self.line > 1 {
            self.line - 1
        } else {
            self.line
        }
    }

    fn lex(&mut self) -> Result<Option<(Tok<'a>, usize)>> {
        let text = self.text;
        let bytes = text.as_bytes();
        while self.i < bytes.len() {
            let c = bytes[self.i];
            let line = self.line;
            if c == b'\n' {
                self.line += 1;
                self.i += 1;
            } else if c.is_ascii_whitespace() {
                self.i += 1;
            } else if c == b'%' {
                while self.i < bytes.len() && bytes[self.i] != b'\n' {
                    self.i += 1;
                }
            } else if c == b'"' {
                let start = self.i + 1;
                let Some(len) = text[start..].find(['"', '\n']) else {
                    return Err(format_err(line, "unterminated quoted name"));
                };
                if bytes[start + len] == b'\n' {
                    return Err(format_err(
                        line,
                        "quoted name runs past the end of the line",
                    ));
                }
                self.i = start + len + 1;
                return Ok(Some((Tok::Name(&text[start..start + len]), line)));
            } else if c == b'<' {
                let (tok, next) = tag(text, self.i, line)?;
                self.i = next;
                return Ok(Some((tok, line)));
            } else if c == b'>' {
                return Err(format_err(line, "unexpected '>'"));
            } else {
                let start = self.i;
                while self.i < bytes.len()
                    && !bytes[self.i].is_ascii_whitespace()
                    && !matches!(bytes[self.i], b'<' | b'>' | b'"')
                {
                    self.i += 1;
                }
                let word = &text[start..self.i];
                let tok =
                    if word.bytes().all(|b| b.is_ascii_digit()) {
                        Tok::Int(word.parse().map_err(|_| {
                            format_err(line, format!("number '{word}' is too large"))
                        })?)
                    } else if word.len() >= 2 && word.starts_with('+') && word.ends_with('+') {
                        Tok::Flags(&word[1..word.len() - 1])
                    } else {
                        Tok::Name(word)
                    };
                return Ok(Some((tok, line)));
            }
        }
        Ok(None)
    }
}

/// Reads one `<...>` tag starting at byte `start`; returns the token and the byte after it.
fn tag(text: &str, start: usize, line: usize) -> Result<(Tok<'_>, usize)> {
    let bytes = text.as_bytes();
    let mut i = start + 1;
    let closing = bytes.get(i) == Some(&b'/');
    if closing {
        i += 1;
    }
    let name_start = i;
    while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
        i += 1;
    }
    let name = &text[name_start..i];
    if name.is_empty() {
        return Err(format_err(line, "a '<' not followed by an element name"));
    }
    let mut attrs = Vec::new();
    loop {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() && bytes[i] != b'\n' {
            i += 1;
        }
        match bytes.get(i) {
            None | Some(b'\n') => {
                return Err(format_err(
                    line,
                    format!("tag <{name}> is not closed by '>'"),
                ));
            }
            Some(b'>') => {
                let tok = if closing {
                    Tok::End(name)
                } else {
                    Tok::Begin {
                        name,
                        attrs,
                        empty: false,
                    }
                };
                return Ok((tok, i + 1));
            }
            Some(b'/') if !closing && bytes.get(i + 1) == Some(&b'>') => {
                return Ok((
                    Tok::Begin {
                        name,
                        attrs,
                        empty: true,
                    },
                    i + 2,
                ));
            }
            Some(_) if !closing => {
                let key_start = i;
                while i < bytes.len()
                    && !bytes[i].is_ascii_whitespace()
                    && !matches!(bytes[i], b'=' | b'>' | b'/')
                {
                    i += 1;
                }
                let key = &text[key_start..i];
                if bytes.get(i) != Some(&b'=') || bytes.get(i + 1) != Some(&b'"') {
                    return Err(format_err(
                        line,
                        format!("malformed attribute '{key}' in <{name}>: expected {key}=\"...\""),
                    ));
                }
                let vstart = i + 2;
                let Some(len) = text[vstart..].find('"') else {
                    return Err(format_err(
                        line,
                        format!("unterminated value of attribute '{key}'"),
                    ));
                };
                attrs.push((key, &text[vstart..vstart + len]));
                i = vstart + len + 1;
            }
            Some(&c) => {
                return Err(format_err(
                    line,
                    format!("unexpected '{}' in </{name}>", c as char),
                ));
            }
        }
    }
}

/// A reference to a state in `<TransRel>`, `<InitStates>` or `<MarkedStates>`.
#[derive(Clone, Debug)]
enum StateRef<'a> {
    Index(u64),
    Name(&'a str),
}

/// The state tables hash with `rustc-hash`: a file's own names need no protection against
/// collision attacks, and the default SipHash was a third of the reading time on large files.
type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

impl StateRef<'_> {
    /// Whether two references are written the same way (and so name the same state).
    fn same(&self, other: &StateRef<'_>) -> bool {
        match (self, other) {
            (StateRef::Index(a), StateRef::Index(b)) => a == b,
            (StateRef::Name(a), StateRef::Name(b)) => a == b,
            _ => false,
        }
    }
}

/// Where the declared states are found by name and index.
#[derive(Default)]
struct StateTable {
    by_index: FxMap<u64, StateId>,
    by_name: FxMap<String, StateId>,
    names: Vec<Option<String>>,
}

impl StateTable {
    fn declare(&mut self, index: u64, name: Option<&str>, line: usize) -> Result<()> {
        if index == 0 {
            return Err(format_err(
                line,
                "state index 0 is invalid (libFAUDES numbers states from 1)",
            ));
        }
        if self.names.len() >= StateId::MAX {
            return Err(format_err(line, "too many states"));
        }
        let id = StateId::new(self.names.len());
        if self.by_index.insert(index, id).is_some() {
            return Err(format_err(
                line,
                format!("state index {index} is declared twice in <States>"),
            ));
        }
        if let Some(n) = name
            && self.by_name.insert(n.to_string(), id).is_some()
        {
            return Err(format_err(
                line,
                format!("state '{n}' is declared twice in <States>"),
            ));
        }
        self.names.push(name.map(str::to_string));
        Ok(())
    }

    fn resolve(&self, r: &StateRef<'_>, line: usize, section: &str) -> Result<StateId> {
        let found = match r {
            StateRef::Index(i) => self.by_index.get(i).copied(),
            StateRef::Name(n) => self
                .by_name
                .get(*n)
                .copied()
                .or_else(|| split_index(n).and_then(|(_, i)| self.by_index.get(&i).copied())),
        };
        found.ok_or_else(|| {
            let shown = match r {
                StateRef::Index(i) => i.to_string(),
                StateRef::Name(n) => n.to_string(),
            };
            format_err(
                line,
                format!("unknown state '{shown}' in <{section}> (not declared in <States>)"),
            )
        })
    }
}

/// Splits the `name#index` form.
fn split_index(word: &str) -> Option<(&str, u64)> {
    let (name, idx) = word.rsplit_once('#')?;
    if name.is_empty() || idx.is_empty() || !idx.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((name, idx.parse().ok()?))
}

/// The transitions of `<TransRel>`: resolved while reading when `<Alphabet>` and `<States>` came
/// first (as libFAUDES writes them), else kept as references until the end.
enum Transitions<'a> {
    Resolved(Vec<(StateId, EventId, StateId)>),
    Pending(Vec<(StateRef<'a>, &'a str, StateRef<'a>, usize)>),
}

struct Parser<'a> {
    lexer: Lexer<'a>,
    peeked: Option<(Tok<'a>, usize)>,
}

impl<'a> Parser<'a> {
    fn peek(&mut self) -> Result<Option<&Tok<'a>>> {
        if self.peeked.is_none() {
            self.peeked = self.lexer.lex()?;
        }
        Ok(self.peeked.as_ref().map(|(t, _)| t))
    }

    /// The line of the next token (or of the end of the file).
    fn line(&mut self) -> Result<usize> {
        self.peek()?;
        Ok(self
            .peeked
            .as_ref()
            .map_or(self.lexer.eof_line(), |&(_, l)| l))
    }

    fn next(&mut self) -> Result<Option<(Tok<'a>, usize)>> {
        match self.peeked.take() {
            Some(t) => Ok(Some(t)),
            None => self.lexer.lex(),
        }
    }

    fn generator(mut self) -> Result<Automaton> {
        let line = self.line()?;
        let (root, attrs, empty) = match self.next()? {
            Some((Tok::Begin { name, attrs, empty }, _)) => (name, attrs, empty),
            Some((t, l)) => {
                return Err(format_err(
                    l,
                    format!("expected <Generator>, found {}", t.describe()),
                ));
            }
            None => return Err(format_err(line, "empty file: expected <Generator>")),
        };
        if root != "Generator" && root != "System" {
            return Err(format_err(
                line,
                format!("expected <Generator> or <System>, found <{root}>"),
            ));
        }
        if empty {
            return Err(format_err(line, format!("<{root}/> has no <Alphabet>")));
        }
        let mut name = attrs
            .iter()
            .find(|(k, _)| *k == "name")
            .map(|(_, v)| v.to_string());
        if let Some(&Tok::Name(n)) = self.peek()? {
            // The old format: the name as the first string inside the root element.
            name = Some(n.to_string());
            self.next()?;
        }
        let mut alphabet: Option<Alphabet> = None;
        let mut states: Option<StateTable> = None;
        let mut trans: Option<Transitions<'a>> = None;
        let mut init: Option<Vec<(StateRef<'a>, usize)>> = None;
        let mut marked: Option<Vec<(StateRef<'a>, usize)>> = None;
        let end_line = loop {
            let line = self.line()?;
            match self.next()? {
                None => {
                    return Err(format_err(
                        line,
                        format!("unexpected end of file: missing </{root}>"),
                    ));
                }
                Some((Tok::End(n), l)) if n == root => break l,
                Some((Tok::Begin { name, empty, .. }, l)) => {
                    let twice = || format_err(l, format!("section <{name}> appears twice"));
                    match name {
                        "Alphabet" => {
                            if alphabet.is_some() {
                                return Err(twice());
                            }
                            alphabet = Some(self.alphabet(empty)?);
                        }
                        "States" => {
                            if states.is_some() {
                                return Err(twice());
                            }
                            states = Some(self.states(empty)?);
                        }
                        "TransRel" => {
                            if trans.is_some() {
                                return Err(twice());
                            }
                            let known = alphabet.as_ref().zip(states.as_ref());
                            trans = Some(self.transitions(empty, known)?);
                        }
                        "InitStates" | "MarkedStates" => {
                            let set = self.state_set(name, empty)?;
                            let slot = if name == "InitStates" {
                                &mut init
                            } else {
                                &mut marked
                            };
                            if slot.is_some() {
                                return Err(twice());
                            }
                            *slot = Some(set);
                        }
                        _ => self.skip_element(name, empty, l)?,
                    }
                }
                Some((t, l)) => {
                    return Err(format_err(
                        l,
                        format!("unexpected {} inside <{root}>", t.describe()),
                    ));
                }
            }
        };
        let missing = |s: &str| format_err(end_line, format!("missing <{s}> section"));
        let alphabet = alphabet.ok_or_else(|| missing("Alphabet"))?;
        let table = states.ok_or_else(|| missing("States"))?;
        let trans = trans.ok_or_else(|| missing("TransRel"))?;
        let resolved = match trans {
            Transitions::Resolved(v) => v,
            Transitions::Pending(refs) => refs
                .iter()
                .map(|(q, e, t, line)| resolve_transition(&alphabet, &table, q, e, t, *line))
                .collect::<Result<_>>()?,
        };
        let mut b = AutomatonBuilder::new(name.unwrap_or_else(|| "Generator".into()), alphabet);
        for n in table.names.iter() {
            b.add_state(n.clone());
        }
        for (q, e, t) in resolved {
            b.add_transition(q, e, t);
        }
        for (r, line) in init.unwrap_or_default() {
            let q = table.resolve(&r, line, "InitStates")?;
            b.add_initial(q);
        }
        for (r, line) in marked.unwrap_or_default() {
            let q = table.resolve(&r, line, "MarkedStates")?;
            b.set_marked(q, true);
        }
        Ok(b.build())
    }

    /// Skips an element and everything nested in it (attributes libFAUDES may attach).
    fn skip_element(&mut self, name: &str, empty: bool, line: usize) -> Result<()> {
        if empty {
            return Ok(());
        }
        let mut stack = vec![name.to_string()];
        while let Some(open) = stack.last().cloned() {
            match self.next()? {
                None => {
                    return Err(format_err(
                        line,
                        format!("element <{open}> is never closed"),
                    ));
                }
                Some((Tok::Begin { name, empty, .. }, _)) if !empty => stack.push(name.into()),
                Some((Tok::End(n), l)) => {
                    if n != open {
                        return Err(format_err(
                            l,
                            format!("</{n}> closes <{open}>, expected </{open}>"),
                        ));
                    }
                    stack.pop();
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// Checks that `found` is the end tag of `section`, or reports what was found instead.
    fn expect_end(&mut self, section: &str, found: Option<(Tok<'a>, usize)>) -> Result<()> {
        match found {
            Some((Tok::End(n), _)) if n == section => Ok(()),
            Some((t, l)) => Err(format_err(
                l,
                format!("unexpected {} in <{section}>", t.describe()),
            )),
            None => Err(format_err(
                self.lexer.eof_line(),
                format!("unexpected end of file: missing </{section}>"),
            )),
        }
    }

    fn alphabet(&mut self, empty: bool) -> Result<Alphabet> {
        let mut alphabet = Alphabet::new();
        if empty {
            return Ok(alphabet);
        }
        let mut last: Option<EventId> = None;
        loop {
            match self.next()? {
                Some((Tok::Name(n), l)) => {
                    if alphabet.contains(n) {
                        return Err(format_err(
                            l,
                            format!("event '{n}' is declared twice in <Alphabet>"),
                        ));
                    }
                    last = Some(alphabet.insert(Event::uncontrollable(n)));
                }
                Some((Tok::Flags(f), l)) => {
                    let Some(e) = last else {
                        return Err(format_err(
                            l,
                            format!("flags '+{f}+' before any event in <Alphabet>"),
                        ));
                    };
                    for c in f.chars() {
                        match c {
                            'C' => alphabet.set_controllable(e, true),
                            'c' => alphabet.set_controllable(e, false),
                            'o' => alphabet.set_observable(e, false),
                            'O' => alphabet.set_observable(e, true),
                            _ => {}
                        }
                    }
                }
                Some((Tok::Int(i), l)) => {
                    return Err(format_err(
                        l,
                        format!("'{i}' is not a valid event name (event names are not numbers)"),
                    ));
                }
                Some((Tok::Begin { name, empty, .. }, l)) => self.skip_element(name, empty, l)?,
                other => {
                    self.expect_end("Alphabet", other)?;
                    return Ok(alphabet);
                }
            }
        }
    }

    fn states(&mut self, empty: bool) -> Result<StateTable> {
        let mut table = StateTable::default();
        if empty {
            return Ok(table);
        }
        loop {
            let position = table.names.len() as u64 + 1;
            match self.next()? {
                Some((Tok::Int(i), l)) => table.declare(i, None, l)?,
                Some((Tok::Name(n), l)) => match split_index(n) {
                    Some((base, i)) => table.declare(i, Some(base), l)?,
                    None => table.declare(position, Some(n), l)?,
                },
                Some((Tok::Flags(_), _)) => {}
                Some((Tok::Begin { name, empty, .. }, l)) if name == "Consecutive" && !empty => {
                    let (first, last) = self.consecutive(l)?;
                    for i in first..=last {
                        table.declare(i, None, l)?;
                    }
                }
                Some((Tok::Begin { name, empty, .. }, l)) => self.skip_element(name, empty, l)?,
                other => {
                    self.expect_end("States", other)?;
                    return Ok(table);
                }
            }
        }
    }

    /// Reads `first last </Consecutive>` after `<Consecutive>`.
    fn consecutive(&mut self, line: usize) -> Result<(u64, u64)> {
        let range = match (self.next()?, self.next()?, self.next()?) {
            (Some((Tok::Int(a), _)), Some((Tok::Int(b), _)), Some((Tok::End(e), _)))
                if e == "Consecutive" && a <= b =>
            {
                (a, b)
            }
            _ => {
                return Err(format_err(
                    line,
                    "malformed <Consecutive>: expected '<Consecutive> first last </Consecutive>'",
                ));
            }
        };
        if range.1 - range.0 >= MAX_CONSECUTIVE_STATES {
            return Err(format_err(
                line,
                format!(
                    "<Consecutive> range of {} states exceeds the limit of {MAX_CONSECUTIVE_STATES}",
                    range.1 - range.0 + 1
                ),
            ));
        }
        Ok(range)
    }

    fn state_set(&mut self, section: &str, empty: bool) -> Result<Vec<(StateRef<'a>, usize)>> {
        let mut out = Vec::new();
        if empty {
            return Ok(out);
        }
        loop {
            match self.next()? {
                Some((Tok::Int(i), l)) => out.push((StateRef::Index(i), l)),
                Some((Tok::Name(n), l)) => out.push((StateRef::Name(n), l)),
                Some((Tok::Flags(_), _)) => {}
                Some((Tok::Begin { name, empty, .. }, l)) if name == "Consecutive" && !empty => {
                    let (first, last) = self.consecutive(l)?;
                    out.extend((first..=last).map(|i| (StateRef::Index(i), l)));
                }
                Some((Tok::Begin { name, empty, .. }, l)) => self.skip_element(name, empty, l)?,
                other => {
                    self.expect_end(section, other)?;
                    return Ok(out);
                }
            }
        }
    }

    fn state_ref(&mut self, what: &str, line: usize) -> Result<StateRef<'a>> {
        match self.next()? {
            Some((Tok::Int(i), _)) => Ok(StateRef::Index(i)),
            Some((Tok::Name(n), _)) => Ok(StateRef::Name(n)),
            Some((t, l)) => Err(format_err(
                l,
                format!(
                    "incomplete transition in <TransRel>: expected the {what} state, found {}",
                    t.describe()
                ),
            )),
            None => Err(format_err(line, "unexpected end of file in <TransRel>")),
        }
    }

    fn transitions(
        &mut self,
        empty: bool,
        known: Option<(&Alphabet, &StateTable)>,
    ) -> Result<Transitions<'a>> {
        let mut resolved = Vec::new();
        let mut pending = Vec::new();
        let finish = |resolved, pending| match known {
            Some(_) => Transitions::Resolved(resolved),
            None => Transitions::Pending(pending),
        };
        if empty {
            return Ok(finish(resolved, pending));
        }
        let mut any = false;
        // libFAUDES sorts transitions by source: remember the last one looked up.
        let mut last_source: Option<(StateRef<'a>, StateId)> = None;
        loop {
            let line = self.line()?;
            let source = match self.peek()? {
                Some(Tok::Int(_) | Tok::Name(_)) => self.state_ref("source", line)?,
                Some(Tok::Flags(_)) => {
                    self.next()?;
                    continue;
                }
                Some(Tok::Begin { .. }) if any => {
                    // Transition attributes follow their transition.
                    if let Some((Tok::Begin { name, empty, .. }, l)) = self.next()? {
                        self.skip_element(name, empty, l)?;
                    }
                    continue;
                }
                _ => {
                    let t = self.next()?;
                    self.expect_end("TransRel", t)?;
                    return Ok(finish(resolved, pending));
                }
            };
            let event = match self.next()? {
                Some((Tok::Name(n), _)) => n,
                Some((Tok::Int(i), l)) => {
                    return Err(format_err(
                        l,
                        format!("'{i}' is not a valid event name in <TransRel>"),
                    ));
                }
                Some((t, l)) => {
                    return Err(format_err(
                        l,
                        format!(
                            "incomplete transition in <TransRel>: expected an event, found {}",
                            t.describe()
                        ),
                    ));
                }
                None => return Err(format_err(line, "unexpected end of file in <TransRel>")),
            };
            let target = self.state_ref("target", line)?;
            any = true;
            match known {
                Some((alphabet, table)) => {
                    let q = match &last_source {
                        Some((r, q)) if r.same(&source) => *q,
                        _ => {
                            let q = table.resolve(&source, line, "TransRel")?;
                            last_source = Some((source, q));
                            q
                        }
                    };
                    let t = table.resolve(&target, line, "TransRel")?;
                    resolved.push((q, resolve_event(alphabet, event, line)?, t));
                }
                None => pending.push((source, event, target, line)),
            }
        }
    }
}

/// Looks up the states and the event of one transition.
fn resolve_transition(
    alphabet: &Alphabet,
    table: &StateTable,
    source: &StateRef<'_>,
    event: &str,
    target: &StateRef<'_>,
    line: usize,
) -> Result<(StateId, EventId, StateId)> {
    let q = table.resolve(source, line, "TransRel")?;
    let t = table.resolve(target, line, "TransRel")?;
    Ok((q, resolve_event(alphabet, event, line)?, t))
}

/// Looks up the event of a transition.
fn resolve_event(alphabet: &Alphabet, event: &str, line: usize) -> Result<EventId> {
    alphabet.get(event).ok_or_else(|| {
        format_err(
            line,
            format!("unknown event '{event}' in <TransRel> (not declared in <Alphabet>)"),
        )
    })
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
                let mut b = AutomatonBuilder::new(a.name(), ab);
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

    #[test]
    fn old_format_plain_generator_and_consecutive() {
        let a = parse(
            "% a plain generator\n<Generator>\n\"old name\"\n<Alphabet> \"a\" \"b\" </Alphabet>\n\
             <States> <Consecutive> 1 3 </Consecutive> \"s 4\" </States>\n\
             <TransRel> 1 a 2 2 b \"s 4\" </TransRel>\n<InitStates> <Consecutive> 1 2 </Consecutive> \
             </InitStates>\n<MarkedStates> </MarkedStates>\n</Generator>",
        )
        .unwrap();
        assert_eq!(a.name(), "old name");
        assert_eq!(a.num_states(), 4);
        assert_eq!(a.initial().len(), 2);
        assert!(
            a.alphabet()
                .events()
                .iter()
                .all(|e| !e.controllable && e.observable)
        );
        assert_eq!(a.state_name(StateId::new(3)), Some("s 4"));
    }

    #[test]
    fn other_root_attributes_and_unknown_elements_are_skipped() {
        let a = parse(
            "<System name=\"s\" version=\"2\" ftype=\"System\"> <Alphabet> a </Alphabet> \
             <States> x </States> <StateAttributes> <Foo> 1 </Foo> </StateAttributes> \
             <TransRel> x a x </TransRel> </System>",
        )
        .unwrap();
        assert_eq!(a.name(), "s");
        assert_eq!(a.num_transitions(), 1);
        assert!(a.initial().is_empty(), "a file without InitStates is valid");
    }

    #[test]
    fn sections_in_any_order() {
        let a = parse(
            "<Generator>\n<TransRel> x a y y b x </TransRel>\n<MarkedStates> y </MarkedStates>\n\
             <States> x y </States>\n<Alphabet> a b +C+ </Alphabet>\n<InitStates> x </InitStates>\n\
             </Generator>",
        )
        .unwrap();
        assert_eq!(a.num_transitions(), 2);
        assert_eq!(a.run_names(&["a", "b", "a"]), Some(StateId::new(1)));
        let (l, m) = err_of(
            "<Generator>\n<TransRel>\nx a y\ny c x\n</TransRel>\n<States> x y </States>\n\
             <Alphabet> a </Alphabet>\n</Generator>",
        );
        assert_eq!((l, m.contains("unknown event 'c'")), (Some(4), true), "{m}");
    }

    #[test]
    fn errors_name_the_line() {
        let head = "<Generator name=\"g\">\n<Alphabet> a </Alphabet>\n<States> x y </States>\n";
        let cases: &[(&str, usize, &str)] = &[
            (
                "<TransRel>\nx a q\n</TransRel>\n</Generator>",
                5,
                "unknown state 'q'",
            ),
            (
                "<TransRel>\nx b y\n</TransRel>\n</Generator>",
                5,
                "unknown event 'b'",
            ),
            (
                "<TransRel>\n</TransRel>\n<InitStates> z </InitStates>\n</Generator>",
                6,
                "unknown state 'z' in <InitStates>",
            ),
            (
                "<TransRel>\n</TransRel>\n<MarkedStates> 7 </MarkedStates>\n</Generator>",
                6,
                "unknown state '7' in <MarkedStates>",
            ),
            (
                "<TransRel>\nx a\n</TransRel>\n</Generator>",
                6,
                "incomplete transition",
            ),
            ("<TransRel>\n</TransRel>\n", 5, "missing </Generator>"),
            ("</Generator>", 4, "missing <TransRel> section"),
            (
                "<TransRel> x a y </TransRel>\n<TransRel> </TransRel> </Generator>",
                5,
                "appears twice",
            ),
            (
                "<TransRel x a y </TransRel> </Generator>",
                4,
                "malformed attribute",
            ),
        ];
        for &(tail, line, msg) in cases {
            let (l, m) = err_of(&format!("{head}{tail}"));
            assert_eq!(l, Some(line), "{tail}: {m}");
            assert!(m.contains(msg), "{tail}: '{m}' lacks '{msg}'");
        }
        let (l, m) = err_of("<Automaton>\n</Automaton>");
        assert_eq!((l, m.contains("expected <Generator>")), (Some(1), true));
        let (l, m) = err_of("<Generator>\n<Alphabet> a </Alphabet>\n<States> 0 </States>");
        assert_eq!((l, m.contains("index 0")), (Some(3), true));
        let (l, m) = err_of(
            "<Generator>\n<Alphabet> a </Alphabet>\n<States> <Consecutive> 1 999999999999 </Consecutive>",
        );
        assert_eq!((l, m.contains("exceeds the limit")), (Some(3), true), "{m}");
        let (l, m) = err_of("<Generator>\n<Alphabet> a a </Alphabet>");
        assert_eq!((l, m.contains("twice")), (Some(2), true));
        let (l, m) = err_of("<Generator>\n<Alphabet> a </Alphabet>\n<States> x\n1 </States>");
        assert_eq!(
            (l, m.contains("index 1 is declared twice")),
            (Some(4), true)
        );
        let (l, _) = err_of("");
        assert_eq!(l, Some(1));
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
            text.contains("<States>\n1\n2\ndup\n4\nok\n</States>"),
            "{text}"
        );
        let b = parse(&text).unwrap();
        assert_eq!(b.num_transitions(), 4);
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
        let numeric = from_lists("g", &[("q", "12", "q")], &["q"], &[], &[]);
        assert!(write(&numeric).is_err());
    }
}
