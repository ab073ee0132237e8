//! Reading a `.gen` generator as libFAUDES 2.34's `vGenerator::DoRead` reads its native form
//! (`cfl_generator.cpp`), on the token stream of [`super::token`]. The module docs of
//! [`super`] list what is accepted; the order of the steps below is libFAUDES's.

use std::borrow::Cow;

use super::token::{Lexer, Tok, format_err};
use super::{Parsed, Warning};
use crate::alphabet::{Alphabet, Event};
use crate::automaton::AutomatonBuilder;
use crate::error::Result;
use crate::id::{EventId, StateId};

/// The largest `<Consecutive>` range accepted: a few bytes of text must not make the reader
/// allocate without bound.
pub const MAX_CONSECUTIVE_STATES: u64 = 1 << 28;

/// The state tables hash with `rustc-hash`: a file's own names need no protection against
/// collision attacks, and the default SipHash was a third of the reading time on large files.
type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// libFAUDES's symbol rule for state and event names (`SymbolTable::ValidSymbol`).
pub(super) fn libfaudes_symbol(name: &str) -> bool {
    !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_graphic() && b != b'"' && b != b'#')
}

/// Indices below this are looked up in a dense table (4 bytes per index), larger ones in a
/// hash map: files number their states from 1 and a table lookup is several times faster.
const DENSE_INDICES: u64 = 1 << 22;

/// The states read so far, by libFAUDES index and by name.
#[derive(Default)]
struct StateTable<'a> {
    /// `dense[i]` is the state of index `i` plus one, or 0.
    dense: Vec<u32>,
    sparse: FxMap<u64, StateId>,
    by_name: FxMap<Cow<'a, str>, StateId>,
    names: Vec<Option<Cow<'a, str>>>,
    indices: Vec<u64>,
    max_index: u64,
}

impl<'a> StateTable<'a> {
    fn add(&mut self, index: u64, name: Option<Cow<'a, str>>, line: usize) -> Result<StateId> {
        let id = StateId::new(self.names.len());
        if !self.insert_index(index, id) {
            return Err(format_err(
                line,
                format!("state index {index} is declared twice in <States>"),
            ));
        }
        if let Some(n) = &name {
            if !libfaudes_symbol(n) {
                return Err(invalid_symbol("state", n, line));
            }
            if self.by_name.insert(n.clone(), id).is_some() {
                return Err(format_err(
                    line,
                    format!("state '{n}' is declared twice in <States>"),
                ));
            }
        }
        self.names.push(name);
        self.indices.push(index);
        self.max_index = self.max_index.max(index);
        Ok(id)
    }

    /// Records `id` under `index`; false if the index was taken.
    fn insert_index(&mut self, index: u64, id: StateId) -> bool {
        if index >= DENSE_INDICES {
            return self.sparse.insert(index, id).is_none();
        }
        let i = index as usize;
        if i >= self.dense.len() {
            self.dense.resize((i + 1).max(2 * self.dense.len()), 0);
        }
        let slot = &mut self.dense[i];
        if *slot != 0 {
            return false;
        }
        *slot = id.index() as u32 + 1;
        true
    }

    /// The state of libFAUDES index `index`.
    fn by_index(&self, index: u64) -> Option<StateId> {
        if index >= DENSE_INDICES {
            return self.sparse.get(&index).copied();
        }
        match self.dense.get(index as usize) {
            Some(&v) if v != 0 => Some(StateId::new(v as usize - 1)),
            _ => None,
        }
    }

    fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The next free libFAUDES index (for states that a transition introduces by name).
    fn next_index(&self) -> u64 {
        self.max_index + 1
    }
}

/// A token that has no place in section `label`.
fn unexpected(line: usize, tok: &Tok<'_>, label: &str) -> crate::error::DesError {
    format_err(line, format!("unexpected {} in <{label}>", tok.describe()))
}

fn invalid_symbol(what: &str, name: &str, line: usize) -> crate::error::DesError {
    format_err(
        line,
        format!(
            "'{name}' is not a valid {what} name for libFAUDES (printable ASCII without blanks, \
             '\"' or '#')"
        ),
    )
}

/// How `<TransRel>` may introduce what `<Alphabet>` and `<States>` left out (libFAUDES's short
/// form): undeclared states always, numbered or named, whichever it introduces first (the other
/// kind is then an error); undeclared events only when no event was declared.
struct Implicit {
    numbered: bool,
    named: bool,
    events: bool,
    /// Whether `<States>` declared states (an undeclared one is then warned about).
    declared: bool,
}

/// Warnings of one kind, reported once with their count and first line.
struct Tally {
    first_line: usize,
    first: String,
    count: usize,
}

pub(super) struct Reader<'a> {
    lexer: Lexer<'a>,
    peeked: Option<(Tok<'a>, usize)>,
    states: StateTable<'a>,
    alphabet: Alphabet,
    builder_transitions: Vec<(StateId, EventId, StateId)>,
    initial: Vec<StateId>,
    marked: Vec<StateId>,
    tallies: Vec<(&'static str, Tally)>,
}

impl<'a> Reader<'a> {
    pub(super) fn new(text: &'a str) -> Self {
        Self {
            lexer: Lexer::new(text),
            peeked: None,
            states: StateTable::default(),
            alphabet: Alphabet::new(),
            builder_transitions: Vec::new(),
            initial: Vec::new(),
            marked: Vec::new(),
            tallies: Vec::new(),
        }
    }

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

    fn warn(&mut self, kind: &'static str, line: usize, what: impl FnOnce() -> String) {
        match self.tallies.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, t)) => t.count += 1,
            None => self.tallies.push((
                kind,
                Tally {
                    first_line: line,
                    first: what(),
                    count: 1,
                },
            )),
        }
    }

    /// Whether the next token begins one of `labels`; returns the label.
    fn begins(&mut self, labels: &[&'static str]) -> Result<Option<&'static str>> {
        Ok(match self.peek()? {
            Some(Tok::Begin { name, .. }) => labels.iter().copied().find(|l| l == name),
            _ => None,
        })
    }

    /// libFAUDES's `Eos(label)`: whether the next token ends `label` (consuming it); another
    /// end tag, or the end of the file, is an error.
    fn eos(&mut self, label: &str) -> Result<bool> {
        let line = self.line()?;
        match self.peek()? {
            Some(Tok::End(n)) if *n == label => {
                self.next()?;
                Ok(true)
            }
            Some(Tok::End(n)) => Err(format_err(
                line,
                format!("</{n}> where </{label}> was expected"),
            )),
            None => Err(format_err(
                line,
                format!("unexpected end of file: missing </{label}>"),
            )),
            Some(_) => Ok(false),
        }
    }

    /// libFAUDES's `ReadEnd(label)`: skips everything (tokens and plain text) up to the end tag
    /// of `label`, and consumes it; returns the first thing skipped, if any.
    fn read_end(&mut self, label: &str) -> Result<Option<(String, usize)>> {
        let mut open: Vec<&'a str> = Vec::new();
        let mut skipped = None;
        loop {
            if self.peeked.is_none() {
                self.lexer.skip_character_data()?;
            }
            let line = self.line()?;
            let Some((tok, l)) = self.next()? else {
                return Err(format_err(
                    line,
                    format!("unexpected end of file: missing </{label}>"),
                ));
            };
            match &tok {
                Tok::End(n) if open.is_empty() && *n == label => return Ok(skipped),
                Tok::End(n) => match open.pop() {
                    Some(o) if o == *n => {}
                    Some(o) => {
                        return Err(format_err(l, format!("</{n}> closes <{o}>")));
                    }
                    None => {
                        return Err(format_err(
                            l,
                            format!("</{n}> where </{label}> was expected"),
                        ));
                    }
                },
                Tok::Begin { name, .. } => open.push(name),
                _ => {}
            }
            skipped.get_or_insert_with(|| (tok.describe(), l));
        }
    }

    /// libFAUDES's `AttributeVoid::Skip`: skips attributes we have no meaning for after an
    /// element (options, floats, hexadecimal and boolean words, whole `<...>` sections).
    fn skip_attributes(&mut self, owner: &'static str) -> Result<()> {
        loop {
            let line = self.line()?;
            let (what, section) = match self.peek()? {
                None => return Ok(()),
                Some(t) if t.ends_attributes() => return Ok(()),
                Some(Tok::Begin { name, .. }) => (format!("<{name}>"), Some(*name)),
                Some(t) => (t.describe(), None),
            };
            self.next()?;
            if let Some(name) = section {
                self.read_end(name)?;
            }
            self.warn(owner, line, || what);
        }
    }

    /// The whole generator.
    pub(super) fn generator(mut self) -> Result<Parsed> {
        let name = self.root()?;
        if let Some(label) = self.begins(&["Alphabet", "A"])? {
            self.alphabet_section(label)?;
        }
        if let Some(label) = self.begins(&["States", "S"])? {
            self.states_section(label)?;
        }
        let Some(label) = self.begins(&["TransRel", "T"])? else {
            let line = self.line()?;
            let found = self
                .peek()?
                .map_or("the end of the file".into(), Tok::describe);
            return Err(format_err(
                line,
                format!(
                    "expected <TransRel> (or <T>) after <Alphabet> and <States>, found {found} \
                     (libFAUDES reads the sections in this order; its XML form is not supported)"
                ),
            ));
        };
        self.transitions_section(label)?;
        if let Some(label) = self.begins(&["InitStates", "I"])? {
            self.initial = self.state_set(label)?;
        }
        if let Some(label) = self.begins(&["MarkedStates", "M"])? {
            self.marked = self.state_set(label)?;
        }
        if let Some((what, line)) = self.read_end("Generator")? {
            self.warn("section", line, || what);
        }
        Ok(self.finish(name))
    }

    /// Finds `<Generator>` (libFAUDES's `ReadBegin` skips what comes before it, as character
    /// data: a `<` or `>` in a `%` comment there is an error) and reads the name: the `name`
    /// attribute, or the old form's string right after the tag.
    fn root(&mut self) -> Result<String> {
        loop {
            if self.peeked.is_none()
                && let Some((word, line)) = self.lexer.skip_character_data()?
            {
                self.warn("prefix", line, || format!("'{word}'"));
            }
            let line = self.line()?;
            match self.next()? {
                None => {
                    return Err(format_err(line, "no <Generator> element in the file"));
                }
                Some((
                    Tok::Begin {
                        name: "Generator",
                        attrs,
                    },
                    _,
                )) => {
                    let mut name = attrs
                        .iter()
                        .find(|(k, _)| *k == "name")
                        .map_or_else(|| "Generator".to_string(), |(_, v)| v.to_string());
                    if self.peek()?.is_some_and(Tok::is_string)
                        && let Some((t, _)) = self.next()?
                    {
                        name = t.string_value().to_string();
                    }
                    return Ok(name);
                }
                Some((t, l)) => self.warn("prefix", l, || t.describe()),
            }
        }
    }

    /// `<Alphabet>`: events with their flags (libFAUDES `NameSet::DoRead` with
    /// `AttributeCFlags`). A repeated event takes the flags of its last declaration.
    fn alphabet_section(&mut self, label: &str) -> Result<()> {
        self.next()?;
        while !self.eos(label)? {
            let line = self.line()?;
            let Some((tok, _)) = self.next()? else {
                unreachable!("eos reports the end of the file")
            };
            if !tok.is_string() {
                return Err(unexpected(line, &tok, label));
            }
            let name = tok.string_value();
            if !libfaudes_symbol(name) {
                return Err(invalid_symbol("event", name, line));
            }
            let (controllable, observable) = self.event_flags()?;
            let id = match self.alphabet.get(name) {
                Some(id) => id,
                None => self.alphabet.insert(Event::uncontrollable(name)),
            };
            self.alphabet.set_controllable(id, controllable);
            self.alphabet.set_observable(id, observable);
            self.skip_attributes("event")?;
        }
        Ok(())
    }

    /// The flags after an event: a hexadecimal mask (`0x01` controllable, `0x02` observable) or
    /// one option (`C` / `c` set / clear controllable, `O` / `o` observable, in that order of
    /// precedence); default uncontrollable and observable. Other flags are warned about.
    fn event_flags(&mut self) -> Result<(bool, bool)> {
        let line = self.line()?;
        let (mut c, mut o) = (false, true);
        match self.peek()? {
            Some(Tok::Word {
                number: super::token::Number::Hex(mask),
                ..
            }) => {
                let mask = *mask;
                self.next()?;
                if mask & !0x03 != 0 {
                    self.warn("flag", line, || format!("0x{mask:x}"));
                }
                (c, o) = (mask & 0x01 != 0, mask & 0x02 != 0);
            }
            Some(Tok::Option(v)) => {
                let v = v.to_string();
                self.next()?;
                c = v.contains('C') && !v.contains('c');
                o = !v.contains('o');
                if let Some(f) = v.chars().find(|f| !"CcOo".contains(*f)) {
                    self.warn("flag", line, || format!("'{f}' in '+{v}+'"));
                }
            }
            _ => {}
        }
        Ok((c, o))
    }

    /// `<States>`: numbered, named, `name#index` and `<Consecutive>` states. A named state
    /// without an index takes its 1-based position as index; a file uses `name#index` for all
    /// its named states or for none.
    fn states_section(&mut self, label: &str) -> Result<()> {
        self.next()?;
        self.reserve_states(label);
        let (mut implicit, mut explicit) = (false, false);
        while !self.eos(label)? {
            let line = self.line()?;
            let position = self.states.names.len() as u64 + 1;
            let Some((tok, _)) = self.next()? else {
                unreachable!("eos reports the end of the file")
            };
            if let Some(index) = tok.integer() {
                self.states.add(index, None, line)?;
            } else if tok.is_string() {
                let name = match tok {
                    Tok::Word { text, .. } | Tok::Option(text) => text,
                    _ => Cow::Borrowed(""),
                };
                let (base, index) = match name.find('#') {
                    None => {
                        implicit = true;
                        (name, position)
                    }
                    Some(k) => {
                        explicit = true;
                        split_index(name, k, line)?
                    }
                };
                self.states.add(index, Some(base), line)?;
            } else if matches!(
                tok,
                Tok::Begin {
                    name: "Consecutive",
                    ..
                }
            ) {
                let (first, last) = self.consecutive(line)?;
                for index in first..=last {
                    self.states.add(index, None, line)?;
                }
                continue;
            } else {
                return Err(unexpected(line, &tok, label));
            }
            self.skip_attributes("state")?;
        }
        if implicit && explicit {
            let line = self.line()?;
            return Err(format_err(
                line,
                "<States> mixes 'name#index' states with plain named states (libFAUDES: \
                 inconsistent explicit symbol table)",
            ));
        }
        Ok(())
    }

    /// Reserves the state tables for the words up to `</label>` (an upper bound of the states
    /// declared; growing the name table was a tenth of the reading time on large files).
    fn reserve_states(&mut self, label: &str) {
        if self.peeked.is_some() {
            return;
        }
        let rest = self.lexer.rest();
        let end = rest.find(&format!("</{label}>")).unwrap_or(0);
        let words = rest[..end].split_ascii_whitespace().count();
        self.states.by_name.reserve(words);
        self.states.names.reserve(words);
        self.states.indices.reserve(words);
    }

    /// `first last </Consecutive>` after `<Consecutive>` (in `<States>`).
    fn consecutive(&mut self, line: usize) -> Result<(u64, u64)> {
        let malformed = || {
            format_err(
                line,
                "malformed <Consecutive>: expected '<Consecutive> first last </Consecutive>'",
            )
        };
        let first = self.next()?.and_then(|(t, _)| t.integer());
        let last = self.next()?.and_then(|(t, _)| t.integer());
        let (Some(first), Some(last)) = (first, last) else {
            return Err(malformed());
        };
        if last >= first && last - first >= MAX_CONSECUTIVE_STATES {
            return Err(format_err(
                line,
                format!(
                    "<Consecutive> range of {} states exceeds the limit of {MAX_CONSECUTIVE_STATES}",
                    last - first + 1
                ),
            ));
        }
        if let Some((what, l)) = self.read_end("Consecutive")? {
            self.warn("section", l, || what);
        }
        Ok((first, last))
    }

    /// A state of a transition by index or name, introduced when the short form allows it.
    fn transition_state(
        &mut self,
        tok: &Tok<'a>,
        line: usize,
        implicit: &mut Implicit,
    ) -> Result<StateId> {
        if let Some(index) = tok.integer() {
            if let Some(q) = self.states.by_index(index) {
                return Ok(q);
            }
            if implicit.numbered {
                implicit.named = false;
                if implicit.declared {
                    self.warn("undeclared", line, || format!("'{index}'"));
                }
                return self.states.add(index, None, line);
            }
            return Err(format_err(
                line,
                format!(
                    "unknown state '{index}' in <TransRel>: a numbered state after named ones \
                     that <TransRel> introduced"
                ),
            ));
        }
        let name = tok.string_value();
        if let Some(&q) = self.states.by_name.get(name) {
            return Ok(q);
        }
        if implicit.named {
            implicit.numbered = false;
            if implicit.declared {
                self.warn("undeclared", line, || format!("'{name}'"));
            }
            let index = self.states.next_index();
            let owned = match tok {
                Tok::Word { text, .. } | Tok::Option(text) => text.clone(),
                _ => Cow::Borrowed(""),
            };
            return self.states.add(index, Some(owned), line);
        }
        Err(format_err(
            line,
            format!(
                "unknown state '{name}' in <TransRel>: a named state after numbered ones that \
                 <TransRel> introduced"
            ),
        ))
    }

    /// The event of a transition, introduced when the short form allows it; `seen` caches the
    /// events found so far by their text (the alphabet's own map hashes more slowly).
    fn transition_event(
        &mut self,
        tok: &Tok<'a>,
        line: usize,
        implicit: bool,
        seen: &mut FxMap<Cow<'a, str>, EventId>,
    ) -> Result<EventId> {
        let name = tok.string_value();
        if let Some(&e) = seen.get(name) {
            return Ok(e);
        }
        if let Some(e) = self.alphabet.get(name) {
            if let Tok::Word { text, .. } | Tok::Option(text) = tok {
                seen.insert(text.clone(), e);
            }
            return Ok(e);
        }
        if !implicit {
            return Err(format_err(
                line,
                format!("unknown event '{name}' in <TransRel> (not declared in <Alphabet>)"),
            ));
        }
        if !libfaudes_symbol(name) {
            return Err(invalid_symbol("event", name, line));
        }
        Ok(self.alphabet.insert(Event::uncontrollable(name)))
    }

    /// The next token of a transition, which must be a string.
    fn transition_token(&mut self, what: &str) -> Result<(Tok<'a>, usize)> {
        let line = self.line()?;
        match self.next()? {
            Some((t, l)) if t.is_string() => Ok((t, l)),
            Some((t, l)) => Err(format_err(
                l,
                format!(
                    "incomplete transition in <TransRel>: expected the {what}, found {}",
                    t.describe()
                ),
            )),
            None => Err(format_err(line, "unexpected end of file in <TransRel>")),
        }
    }

    /// `<TransRel>`: `source event target` triples, each followed by attributes we skip.
    fn transitions_section(&mut self, label: &str) -> Result<()> {
        self.next()?;
        let mut implicit = Implicit {
            numbered: true,
            named: true,
            events: self.alphabet.is_empty(),
            declared: !self.states.is_empty(),
        };
        // libFAUDES writes transitions sorted by source: remember the last one looked up.
        let mut last_source: Option<(Tok<'a>, StateId)> = None;
        let mut seen = FxMap::default();
        while !self.eos(label)? {
            let line = self.line()?;
            if matches!(self.peek()?, Some(Tok::Begin { .. })) {
                // libFAUDES stops reading transitions at a tag where a source is due.
                if let Some((what, l)) = self.read_end(label)? {
                    self.warn("section", l, || what);
                }
                return Ok(());
            }
            let (source_tok, _) = self.transition_token("source state")?;
            let q = match &last_source {
                Some((t, q)) if *t == source_tok => *q,
                _ => {
                    let q = self.transition_state(&source_tok, line, &mut implicit)?;
                    last_source = Some((source_tok, q));
                    q
                }
            };
            let (event_tok, el) = self.transition_token("event")?;
            let e = self.transition_event(&event_tok, el, implicit.events, &mut seen)?;
            let (target_tok, tl) = self.transition_token("target state")?;
            let t = self.transition_state(&target_tok, tl, &mut implicit)?;
            self.builder_transitions.push((q, e, t));
            self.skip_attributes("transition")?;
        }
        Ok(())
    }

    /// `<InitStates>` or `<MarkedStates>`: declared states by index or name, and
    /// `<Consecutive>` ranges; other sections inside are skipped.
    fn state_set(&mut self, label: &'static str) -> Result<Vec<StateId>> {
        self.next()?;
        let mut out = Vec::new();
        while !self.eos(label)? {
            let line = self.line()?;
            let Some((tok, _)) = self.next()? else {
                unreachable!("eos reports the end of the file")
            };
            let unknown = |shown: &str| {
                format_err(
                    line,
                    format!("unknown state '{shown}' in <{label}> (not declared in <States>)"),
                )
            };
            if let Some(index) = tok.integer() {
                let q = self
                    .states
                    .by_index(index)
                    .ok_or_else(|| unknown(&index.to_string()))?;
                out.push(q);
            } else if tok.is_string() {
                let name = tok.string_value();
                if name.contains('#') {
                    return Err(format_err(
                        line,
                        format!("'{name}': no '#index' suffix is allowed in <{label}>"),
                    ));
                }
                out.push(*self.states.by_name.get(name).ok_or_else(|| unknown(name))?);
            } else if let Tok::Begin { name, .. } = tok {
                if name == "Consecutive" {
                    let (first, last) = self.consecutive_set(line, label)?;
                    for index in first..=last {
                        out.push(self.states.by_index(index).ok_or_else(|| {
                            format_err(
                                line,
                                format!("<Consecutive> {first} {last} in <{label}> names undeclared state {index}"),
                            )
                        })?);
                    }
                } else {
                    self.read_end(name)?;
                    self.warn("set", line, || format!("<{name}>"));
                }
                continue;
            } else {
                return Err(unexpected(line, &tok, label));
            }
            self.skip_attributes("state")?;
        }
        Ok(out)
    }

    /// `first last </Consecutive>` in a state set: `first >= 1`, `last >= first`.
    fn consecutive_set(&mut self, line: usize, label: &str) -> Result<(u64, u64)> {
        let (first, last) = self.consecutive(line)?;
        if first == 0 || last < first {
            return Err(format_err(
                line,
                format!("invalid <Consecutive> range {first} {last} in <{label}>"),
            ));
        }
        Ok((first, last))
    }

    fn finish(self, name: String) -> Parsed {
        let mut b = AutomatonBuilder::new(name, self.alphabet);
        for n in self.states.names {
            b.add_state(n.map(Cow::into_owned));
        }
        for (q, e, t) in self.builder_transitions {
            b.add_transition(q, e, t);
        }
        for q in self.initial {
            b.add_initial(q);
        }
        for q in self.marked {
            b.set_marked(q, true);
        }
        let warnings = self.tallies.into_iter().map(|(kind, t)| {
            let what = match kind {
                "event" => "skipped attribute of an event",
                "state" => "skipped attribute of a state",
                "transition" => "skipped attribute of a transition",
                "flag" => "skipped event flag other than controllable / observable",
                "set" => "skipped section inside a state set",
                "prefix" => "skipped text before <Generator>",
                "undeclared" => "state not declared in <States>, added as libFAUDES does",
                _ => "skipped section libFAUDES does not read here",
            };
            let more = match t.count {
                1 => String::new(),
                n => format!(" and {} more", n - 1),
            };
            Warning {
                line: t.first_line,
                message: format!("{what}: {}{more}", t.first),
            }
        });
        Parsed {
            automaton: b.build(),
            indices: self.states.indices,
            warnings: warnings.collect(),
        }
    }
}

/// Splits `name#index` at the `#` at byte `k` (libFAUDES takes the first `#`).
fn split_index(name: Cow<'_, str>, k: usize, line: usize) -> Result<(Cow<'_, str>, u64)> {
    let suffix = &name[k + 1..];
    if suffix.is_empty() {
        return Err(invalid_symbol("state", &name, line));
    }
    let index = suffix.parse().map_err(|_| {
        format_err(
            line,
            format!("'{name}': the part after '#' must be a state index"),
        )
    })?;
    let base = match name {
        Cow::Borrowed(s) => Cow::Borrowed(&s[..k]),
        Cow::Owned(s) => Cow::Owned(s[..k].to_string()),
    };
    Ok((base, index))
}
