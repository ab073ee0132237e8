//! Compositions: component automata synchronized on shared events by name (the paper's
//! Definition 2, as in `des::compose::sync`, but explored on the fly), Rust components whose
//! enabled events may depend on the whole tuple (the geometry monitor of DESIGN.md section 4),
//! named predicates over the tuple of component states, plant and supervisor roles for
//! closed-loop controllability, and several initial states.
//!
//! A product state is the mixed-radix index `sum_i q_i * mul_i` of the tuple `(q_1, ..., q_n)`.
//! The digits are ordered so that the component with the most events (the one that changes most
//! often) is the lowest digit: successors then land near their parent in the visited bitmap.
//! When the product exceeds 2^64, the state is a [`crate::Wide`] of several words: the digits,
//! in the same order, fill word 0 as a mixed-radix number until the next one would overflow it,
//! then word 1, and so on (no digit straddles two words); every operation below reads and
//! changes one digit within its word, so the `u64` code is the one-word case of the same code.
//!
//! When every radix is a power of two (the transfer line), the digits are bit fields: the
//! enabled events, the events a state can be entered by and the marking are looked up per
//! group of consecutive digits ([`Chunks`]), a participant's digit is read from the packed
//! state, and a transition adds its precomputed change to the packed state; nothing decodes
//! the whole tuple. Otherwise the tuple is decoded once per state, one division per digit.
//! [`CompositionBuilder::bit_fields`] rounds every radix up to a power of two where that takes
//! no more words and the mixed-radix space is too large for a dense visited bitmap anyway (the
//! closed loop's), so that digits are read by shift and mask there too: the packed values
//! change, their order does not.
//!
//! An automaton's transitions are tabulated densely (`states * events` rows, one load per
//! step) unless the automaton is large and has few transitions per state (the refined plant):
//! then each state's transitions are scanned ([`Table::Sparse`]).

use std::cell::RefCell;
use std::sync::OnceLock;

use des::{Alphabet, Automaton, Event, EventId, StateId};

use crate::check::Checker;
use crate::error::CheckError;
use crate::explore::Invariant;
use crate::model::{MAX_WORDS, Model, Packed};

/// The most components a composition may have.
pub const MAX_COMPONENTS: usize = 64;

/// What a component is, for closed-loop controllability.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Role {
    /// Part of the plant: it generates the events.
    Plant,
    /// Part of a supervisor: it may disable controllable events only.
    Supervisor,
    /// Neither (for example an environment monitor).
    #[default]
    Other,
}

/// A component written in Rust, with a small state space of its own whose enabled events and
/// successors may depend on the states of all the other components.
///
/// Like an automaton, it takes part in exactly the events of [`Component::events`] (shared with
/// other components by name): such an event occurs only when every participant has a successor.
pub trait Component: Send + Sync {
    /// The component's name.
    fn name(&self) -> &str;
    /// The number of its own states (at least one).
    fn num_states(&self) -> u32;
    /// Its initial states.
    fn initial(&self) -> Vec<u32>;
    /// Its events, with their flags; [`Component::step`] receives indices into this list.
    fn events(&self) -> Vec<Event>;
    /// Whether its own state is marked.
    fn is_marked(&self, _own: u32) -> bool {
        true
    }
    /// A printable label of its own state.
    fn state_label(&self, own: u32) -> String {
        format!("#{}", own + 1)
    }
    /// Appends to `out` its successors under `event` from its state `own`, when all
    /// components are in `global` (indexed like the composition's components; `global` holds
    /// `own` at this component's index). Must be deterministic.
    fn step(&self, own: u32, global: &[u32], event: usize, out: &mut Vec<u32>);

    /// Whether [`Component::step`] may have a target under `event` from `own`, whatever the
    /// other components' states; `false` lets the composition skip the event without calling
    /// `step` (it joins the enabled-event masks, as an automaton's transitions do). Must be
    /// `true` wherever `step` can have a target. The default: always.
    fn may_enable(&self, _own: u32, _event: usize) -> bool {
        true
    }

    /// Whether [`Component::step`] has a target under `event` from `own` whatever the other
    /// components' states: `true` lets closed-loop controllability skip the event at `own` for
    /// a supervisor (it cannot disable it there). Must be `false` wherever `step` can have no
    /// target. The default: never claimed.
    fn always_enables(&self, _own: u32, _event: usize) -> bool {
        false
    }

    /// Whether every [`Component::step`] has at most one target. The composition then takes
    /// the events it joins with deterministic automata alone on an allocation-free path that
    /// calls [`Component::step_single`] (the closed loop's monitors and supervisors).
    fn single(&self) -> bool {
        false
    }

    /// The one target of [`Component::step`], `None` when it has none; called only when
    /// [`Component::single`] holds. The default runs [`Component::step`]; a component that
    /// overrides it should define `step` by it, so the two cannot disagree.
    fn step_single(&self, own: u32, global: &[u32], event: usize) -> Option<u32> {
        let mut out = Vec::with_capacity(1);
        self.step(own, global, event, &mut out);
        out.first().copied()
    }

    /// Appends to `out` the states of its own from which [`Component::step`] may reach `own`
    /// under `event`, when all components are in `global` *after* the event (for the backward
    /// searches: nonblocking and convergence without a stored graph). A superset is allowed:
    /// the composition keeps a candidate predecessor only after a forward step from it confirms
    /// the transition. The default offers every state of its own, which is exact and cheap for
    /// components with a handful of states.
    fn predecessors(&self, _own: u32, _global: &[u32], _event: usize, out: &mut Vec<u32>) {
        out.extend(0..self.num_states());
    }
}

/// The transition table of an automaton component, in one of two layouts.
enum Table {
    /// Row `q * events + e` lists the targets: one load per step, for `states * events` rows.
    Dense {
        events: usize,
        offsets: Vec<u32>,
        targets: Vec<u32>,
        /// When every row has at most one target: row `r` holds it, or `NONE` (one load per
        /// step).
        single: Option<Vec<u32>>,
    },
    /// The automaton's own transitions, sorted by event for each state (`Automaton::edges_on`),
    /// for a large automaton with few transitions per state (the refined plant: 1,920 states,
    /// 327 events, 4,992 transitions), whose dense rows would take megabytes to build and
    /// would not stay in cache; a deterministic one is stepped on the fast path through
    /// [`Composition::sparse_target`].
    Sparse {
        /// Whether every state has at most one transition per event.
        deterministic: bool,
    },
}

/// A [`Table`] is sparse when it has more than this many dense rows ...
const SPARSE_ROWS: usize = 1 << 16;

/// ... more than this many dense rows per transition, and more than 64 events (so that the
/// power-of-two path of one mask word, which tabulates the change of every dense row, never
/// meets one).
const SPARSE_ROWS_PER_TRANSITION: usize = 16;

/// Where the fast path finds the single targets of a deterministic automaton component.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Single {
    /// Not deterministic, or not an automaton.
    None,
    /// Its dense table starts at this offset of [`Composition::singles`].
    Dense(usize),
    /// Its state offsets start at this offset of [`Composition::sparse_starts`].
    Sparse(usize),
}

/// No successor, in [`Table::Dense`]'s `single` (no predecessor, in [`Inverse::first`]).
const NONE: u32 = u32::MAX;

/// Several predecessors, in [`Inverse::first`].
const MANY: u32 = u32::MAX - 1;

impl Table {
    fn new(a: &Automaton) -> Self {
        let events = a.alphabet().len();
        let rows = a.num_states() * events;
        if events > 64
            && rows > SPARSE_ROWS
            && rows > SPARSE_ROWS_PER_TRANSITION * a.num_transitions()
        {
            let deterministic = a
                .states()
                .all(|q| a.edges(q).windows(2).all(|w| w[0].event != w[1].event));
            return Self::Sparse { deterministic };
        }
        let mut offsets = Vec::with_capacity(a.num_states() * events + 1);
        let mut targets = Vec::with_capacity(a.num_transitions());
        offsets.push(0);
        for q in a.states() {
            let edges = a.edges(q);
            let mut k = 0;
            for e in 0..events {
                while k < edges.len() && edges[k].event.index() == e {
                    targets.push(edges[k].target.as_u32());
                    k += 1;
                }
                offsets.push(targets.len() as u32);
            }
        }
        let single = offsets.windows(2).all(|w| w[1] - w[0] <= 1).then(|| {
            offsets
                .windows(2)
                .map(|w| {
                    if w[1] > w[0] {
                        targets[w[0] as usize]
                    } else {
                        NONE
                    }
                })
                .collect()
        });
        Self::Dense {
            events,
            offsets,
            targets,
            single,
        }
    }

    /// Appends the targets of automaton `a` (this table's) from `q` under its event `e`.
    #[inline]
    fn extend_targets(&self, a: &Automaton, q: u32, e: u32, out: &mut Vec<u32>) {
        match self {
            Self::Dense {
                events,
                offsets,
                targets,
                ..
            } => {
                let r = q as usize * events + e as usize;
                out.extend_from_slice(&targets[offsets[r] as usize..offsets[r + 1] as usize]);
            }
            Self::Sparse { .. } => out.extend(
                a.edges_on(StateId::from_u32(q), EventId::from_u32(e))
                    .iter()
                    .map(|x| x.target.as_u32()),
            ),
        }
    }

    /// Whether automaton `a` (this table's) has a transition from `q` under its event `e`.
    #[inline]
    fn enables(&self, a: &Automaton, q: u32, e: u32) -> bool {
        match self {
            Self::Dense {
                events, offsets, ..
            } => {
                let r = q as usize * events + e as usize;
                offsets[r + 1] > offsets[r]
            }
            Self::Sparse { .. } => !a
                .edges_on(StateId::from_u32(q), EventId::from_u32(e))
                .is_empty(),
        }
    }
}

enum Kind {
    Automaton(Box<(Automaton, Table)>),
    Rust(Box<dyn Component>),
}

struct Part {
    kind: Kind,
    role: Role,
    name: String,
    alphabet: Alphabet,
    size: u64,
    /// The radix of the digit: `size`, or with [`CompositionBuilder::bit_fields`] the next
    /// power of two.
    radix: u64,
    /// The word of the packed state that holds the digit, its weight and (when every radix is
    /// a power of two) its position in the word.
    word: usize,
    mul: u64,
    shift: u32,
}

/// Event masks are used up to this many 64-bit words (1024 events).
const MAX_MASK_WORDS: usize = 32;

/// Rust components with at most this many states get enabled-event masks from
/// [`Component::may_enable`].
const RUST_MASK_STATES: u32 = 1 << 14;

/// A participant of an event on the deterministic fast path.
#[derive(Clone, Copy)]
struct FastPart {
    comp: u32,
    /// Offset of the local event's column in the flat dense single-target tables, or (when
    /// `sparse`) of the component's state offsets in [`Composition::sparse_starts`].
    base: usize,
    /// Whether the component's table is [`Table::Sparse`].
    sparse: bool,
    /// The local event.
    le: u32,
    events: u32,
    /// The word of the digit.
    word: u32,
    mul: u64,
    /// The digit's position and mask when every radix is a power of two (the digit is
    /// `(s >> shift) & mask`).
    shift: u32,
    mask: u64,
}

/// The enabled-event masks (one word) of groups of consecutive digits, when every radix is a
/// power of two: the mask of a packed state is the AND of one entry per group instead of one
/// per component (the transfer line's 19 digits are two groups).
struct Chunks {
    /// Per group: the word, position and mask of its digits in the packed state, and the
    /// offset of its entries in `table` (a group lies in one word).
    groups: Vec<(u32, u32, u64, usize)>,
    table: Vec<u64>,
    /// The bits a mask may have (the union events, for event masks).
    valid: u64,
}

/// The most digit bits of one group of [`Chunks`] (8 KB of masks per group), unless a single
/// digit has more.
const CHUNK_BITS: u32 = 10;

impl Chunks {
    /// Groups consecutive digits (`order`: the components by ascending `mul`) into groups of at
    /// most [`CHUNK_BITS`] bits and tabulates, for every value of a group's bits, the AND of
    /// `entry(c, q)` over its components `c` in their states `q`.
    fn new(order: &[usize], parts: &[Part], valid: u64, entry: impl Fn(usize, u32) -> u64) -> Self {
        let mut groups = Vec::new();
        let mut table = Vec::new();
        let mut k = 0;
        while k < order.len() {
            let shift = parts[order[k]].shift;
            let word = parts[order[k]].word;
            let mut bits = 0;
            let mut end = k;
            while end < order.len() {
                let b = parts[order[end]].radix.trailing_zeros();
                if end > k && (bits + b > CHUNK_BITS || parts[order[end]].word != word) {
                    break;
                }
                bits += b;
                end += 1;
            }
            let base = table.len();
            for idx in 0..1u64 << bits {
                let s = idx << shift;
                table.push(order[k..end].iter().fold(!0u64, |m, &c| {
                    let p = &parts[c];
                    let q = (s >> p.shift) & (p.radix - 1);
                    // A digit beyond the component's states (a bit field's padding) is never
                    // read: no packed state has it.
                    m & if q < p.size { entry(c, q as u32) } else { 0 }
                }));
            }
            groups.push((word as u32, shift, (1u64 << bits) - 1, base));
            k = end;
        }
        Self {
            groups,
            table,
            valid,
        }
    }

    /// The AND of the masks of all groups at the packed state `s` (within `valid`).
    #[inline(always)]
    fn mask<S: Packed>(&self, s: S) -> u64 {
        self.groups
            .iter()
            .fold(self.valid, |m, &(word, shift, mask, base)| {
                m & self.table[base + ((s.word(word as usize) >> shift) & mask) as usize]
            })
    }
}

/// The inverse transition tables of a composition of automata only, flat over all components
/// (DESIGN.md section 6: nonblocking as a backward search over inverse tables): row
/// `row_base[c] + q * events[c] + le` of `offsets`/`sources` lists the states of component `c`
/// with a transition on its local event `le` to its state `q`.
struct Inverse {
    /// The participants of all events, flat: event `g`'s are `parts[range[g].0..range[g].1]`.
    parts: Vec<InvPart>,
    range: Vec<(u32, u32)>,
    offsets: Vec<u32>,
    sources: Vec<u32>,
    /// Per row: its only source, [`NONE`] when it has none, [`MANY`] when it has several (one
    /// load per participant in the common case).
    first: Vec<u32>,
    /// Per row with one source: the change of the packed state's word of the row's component
    /// from the row's state to its source, modulo 2^64 (0 for the other rows); empty unless every radix is a power of two
    /// and the masks have one word.
    deltas: Vec<u64>,
    /// Per union event: whether every row of every participant has at most one source.
    single: Vec<bool>,
    /// With event masks: per component, from `mask_base[c] + q * words`, the union events with
    /// a transition into its state `q` or outside its alphabet.
    mask_base: Vec<usize>,
    mask: Vec<u64>,
}

/// A participant of an event, for [`Inverse`]: its rows for the event are
/// `base + q * events`.
#[derive(Clone, Copy)]
struct InvPart {
    comp: u32,
    events: u32,
    base: usize,
    /// As in [`FastPart`].
    word: u32,
    mul: u64,
    shift: u32,
    mask: u64,
}

impl Inverse {
    /// The tables of the automata components (a Rust component has no rows: its
    /// predecessors come from [`Component::predecessors`]), or `None` when the tables would not
    /// fit 32-bit entries.
    fn new(
        parts: &[Part],
        maps: &[Vec<EventId>],
        participants: &[Vec<(u32, u32)>],
        outside: &[Vec<u64>],
        words: usize,
        pow2: bool,
    ) -> Option<Self> {
        let automata: Vec<Option<&Automaton>> = parts
            .iter()
            .map(|p| match &p.kind {
                Kind::Automaton(b) => Some(&b.0),
                Kind::Rust(_) => None,
            })
            .collect();
        let mut row_base = Vec::with_capacity(parts.len());
        let mut rows = 0usize;
        let mut total = 0usize;
        for a in &automata {
            row_base.push(rows);
            if let Some(a) = a {
                rows += a.num_states() * a.alphabet().len();
                total += a.num_transitions();
            }
        }
        if total >= u32::MAX as usize
            || automata
                .iter()
                .flatten()
                .any(|a| a.num_states() >= MANY as usize)
        {
            return None;
        }
        // Counting sort of all transitions by (component, target, event).
        let row = |c: usize, a: &Automaton, q: StateId, e: EventId| {
            row_base[c] + q.index() * a.alphabet().len() + e.index()
        };
        let mut offsets = vec![0u32; rows + 1];
        for (c, a) in automata.iter().enumerate() {
            let Some(a) = a else { continue };
            for q in a.states() {
                for x in a.edges(q) {
                    offsets[row(c, a, x.target, x.event) + 1] += 1;
                }
            }
        }
        for r in 0..rows {
            offsets[r + 1] += offsets[r];
        }
        let mut fill = offsets.clone();
        let mut sources = vec![0u32; total];
        let mut mask_base = Vec::with_capacity(parts.len());
        let mut mask = Vec::new();
        for (c, a) in automata.iter().enumerate() {
            let Some(a) = a else {
                mask_base.push(usize::MAX);
                continue;
            };
            mask_base.push(mask.len());
            let start = mask.len();
            for _ in 0..a.num_states() {
                mask.extend_from_slice(&outside[c]);
            }
            for q in a.states() {
                for x in a.edges(q) {
                    let r = row(c, a, x.target, x.event);
                    sources[fill[r] as usize] = q.as_u32();
                    fill[r] += 1;
                    if words > 0 {
                        let g = maps[c][x.event.index()].index();
                        mask[start + x.target.index() * words + g / 64] |= 1u64 << (g % 64);
                    }
                }
            }
        }
        let first: Vec<u32> = offsets
            .windows(2)
            .map(|w| match w[1] - w[0] {
                0 => NONE,
                1 => sources[w[0] as usize],
                _ => MANY,
            })
            .collect();
        // Only the power-of-two fast path of predecessors reads them.
        let fast = pow2 && words == 1;
        let mut deltas = vec![0u64; if fast { rows } else { 0 }];
        for (c, a) in automata.iter().enumerate().filter(|_| fast) {
            let Some(a) = a else { continue };
            let events = a.alphabet().len();
            for r in row_base[c]..row_base[c] + a.num_states() * events {
                if first[r] < MANY {
                    let q = ((r - row_base[c]) / events) as u64;
                    deltas[r] = (first[r] as u64).wrapping_sub(q).wrapping_mul(parts[c].mul);
                }
            }
        }
        let single = participants
            .iter()
            .map(|ps| {
                ps.iter().all(|&(c, le)| {
                    let (c, le) = (c as usize, le as usize);
                    automata[c].is_some_and(|a| {
                        let events = a.alphabet().len();
                        (0..a.num_states()).all(|q| first[row_base[c] + q * events + le] != MANY)
                    })
                })
            })
            .collect();
        // The automata participants of every event (Rust ones are handled by the caller).
        let mut flat = Vec::new();
        let mut range = Vec::with_capacity(participants.len());
        for ps in participants {
            let lo = flat.len() as u32;
            flat.extend(ps.iter().filter_map(|&(c, le)| {
                let a = automata[c as usize]?;
                Some(InvPart {
                    comp: c,
                    events: a.alphabet().len() as u32,
                    base: row_base[c as usize] + le as usize,
                    word: parts[c as usize].word as u32,
                    mul: parts[c as usize].mul,
                    shift: parts[c as usize].shift,
                    mask: parts[c as usize].radix.wrapping_sub(1),
                })
            }));
            range.push((lo, flat.len() as u32));
        }
        Some(Self {
            first,
            deltas,
            single,
            parts: flat,
            range,
            offsets,
            sources,
            mask_base,
            mask,
        })
    }
}

/// The union events' bits of a one-word mask (so no bit beyond them is ever set).
fn events_mask(alphabet: &Alphabet) -> u64 {
    u64::MAX >> (64 - alphabet.len().clamp(1, 64))
}

/// The inverse tables of a composition and the grouped masks of the power-of-two fast path of
/// predecessors over them.
struct Inverted {
    tables: Option<Inverse>,
    chunks: Option<Chunks>,
}

impl<S: Packed> Composition<S> {
    /// The inverse tables, built on first use.
    fn inverted(&self) -> &Inverted {
        self.inverted.get_or_init(|| {
            let (parts, words) = (&self.parts, self.words);
            let tables = Inverse::new(
                parts,
                &self.maps,
                &self.participants,
                &self.outside,
                words,
                self.pow2,
            );
            let chunks = match &tables {
                Some(inv)
                    if self.pow2
                        && words == 1
                        && inv.mask_base.iter().all(|&b| b != usize::MAX) =>
                {
                    Some(Chunks::new(
                        &self.digits,
                        parts,
                        events_mask(&self.alphabet),
                        |c, q| inv.mask[inv.mask_base[c] + q as usize],
                    ))
                }
                _ => None,
            };
            Inverted { tables, chunks }
        })
    }
}

/// A priority rule of [`CompositionBuilder::priority`], by union event id.
struct Priority {
    urgent: Vec<u32>,
    is_urgent: Vec<bool>,
    is_preempted: Vec<bool>,
}

impl Priority {
    fn new(
        alphabet: &Alphabet,
        urgent: &[String],
        preempted: &[String],
    ) -> Result<Self, CheckError> {
        let ids = |names: &[String]| -> Result<Vec<u32>, CheckError> {
            names
                .iter()
                .map(|n| {
                    alphabet.get(n).map(|e| e.as_u32()).ok_or_else(|| {
                        CheckError::Invalid(format!("priority rule: unknown event '{n}'"))
                    })
                })
                .collect()
        };
        let urgent = ids(urgent)?;
        let mut is_urgent = vec![false; alphabet.len()];
        let mut is_preempted = vec![false; alphabet.len()];
        for &u in &urgent {
            is_urgent[u as usize] = true;
        }
        for p in ids(preempted)? {
            if is_urgent[p as usize] {
                return Err(CheckError::Invalid(format!(
                    "priority rule: event '{}' is both urgent and preempted",
                    alphabet.name(EventId::from_u32(p))
                )));
            }
            is_preempted[p as usize] = true;
        }
        Ok(Self {
            urgent,
            is_urgent,
            is_preempted,
        })
    }

    /// Removes the preempted transitions of `out[start..]` when an urgent one is among them.
    #[inline]
    fn apply<S: Copy>(&self, out: &mut Vec<(u32, S)>, start: usize) {
        if out[start..]
            .iter()
            .any(|&(l, _)| self.is_urgent[l as usize])
        {
            let mut keep = start;
            for i in start..out.len() {
                if !self.is_preempted[out[i].0 as usize] {
                    out[keep] = out[i];
                    keep += 1;
                }
            }
            out.truncate(keep);
        }
    }
}

/// A named predicate over the tuple of component states.
type TuplePredicate = Box<dyn Fn(&[u32]) -> bool + Send + Sync>;

/// Builds a [`Composition`].
#[derive(Default)]
#[must_use]
pub struct CompositionBuilder {
    parts: Vec<(Kind, Role)>,
    predicates: Vec<(String, TuplePredicate)>,
    /// The initial tuples, flat (each one component state per component), when given.
    initial: Option<Vec<u32>>,
    priority: Option<(Vec<String>, Vec<String>)>,
    /// The largest index space of one word (`None`: 2^64).
    word_space: Option<u64>,
    /// Bit fields are used beyond this mixed-radix space (or beyond one word) where they
    /// take no more words (`None`: never).
    bit_fields: Option<u64>,
}

impl CompositionBuilder {
    /// Packs at most `limit` tuples of digits into one word of the packed state (a word is
    /// closed when the next digit would take its mixed-radix space beyond `limit`; a digit
    /// larger than `limit` gets a word of its own). The default is 2^64. A smaller limit
    /// spreads a small composition over several words of a [`crate::Wide`] state: the tests
    /// compare that packing against the one-word packing.
    pub fn word_space(mut self, limit: u64) -> Self {
        self.word_space = Some(limit);
        self
    }

    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Packs every digit into a bit field of its own (its radix the component's size rounded
    /// up to a power of two) when the mixed-radix packing takes more than one word of the
    /// packed state or an index space larger than `above` states, and the bit fields take no
    /// more words than it: a digit is then read by a shift and a mask instead of a division.
    /// The order of the packed states is the same (both are the lexicographic order of the
    /// tuples, highest digit first), so exploration positions and counterexamples are too;
    /// the packed values and the index space are not. The padding multiplies the index space
    /// (about tenfold for the closed loop), so a model whose mixed-radix space is small enough
    /// for a dense visited bitmap should keep it: pass the largest space a bitmap is chosen
    /// for (tests pass 0, to apply bit fields to every composition).
    pub fn bit_fields(mut self, above: u64) -> Self {
        self.bit_fields = Some(above);
        self
    }

    /// Adds an automaton component.
    pub fn automaton(mut self, a: Automaton, role: Role) -> Self {
        let table = Table::new(&a);
        self.parts
            .push((Kind::Automaton(Box::new((a, table))), role));
        self
    }

    /// Adds a Rust component.
    pub fn component(mut self, c: Box<dyn Component>, role: Role) -> Self {
        self.parts.push((Kind::Rust(c), role));
        self
    }

    /// Adds a named predicate over the tuple of component states (in the order added); the
    /// composition checks it as an invariant: no reachable tuple may satisfy it.
    pub fn predicate(
        mut self,
        name: impl Into<String>,
        bad: impl Fn(&[u32]) -> bool + Send + Sync + 'static,
    ) -> Self {
        self.predicates.push((name.into(), Box::new(bad)));
        self
    }

    /// A priority rule (urgency): in a state where a transition labelled with one of the
    /// `urgent` events is enabled, the transitions labelled with the `preempted` events are
    /// removed. The closed loop of DESIGN.md section 4 uses it for stop requests, which are
    /// issued before the next region crossing completes.
    pub fn priority(mut self, urgent: Vec<String>, preempted: Vec<String>) -> Self {
        self.priority = Some((urgent, preempted));
        self
    }

    /// Replaces the initial states (by default every combination of the components' initial
    /// states) by this set of tuples.
    pub fn initial_tuples(mut self, tuples: Vec<Vec<u32>>) -> Self {
        self.initial = Some(tuples.concat());
        self
    }

    /// [`CompositionBuilder::initial_tuples`] with the tuples one after the other in one
    /// vector, each one state per component in component order (millions of tuples without
    /// one allocation each).
    pub fn initial_flat(mut self, tuples: Vec<u32>) -> Self {
        self.initial = Some(tuples);
        self
    }

    /// Checks the sizes and builds the composition over `u64` states
    /// ([`CheckError::IndexSpaceTooLarge`] when the product of the component sizes exceeds
    /// 2^64; see [`CompositionBuilder::words`] and [`CompositionBuilder::build_packed`] for
    /// wider states).
    pub fn build(self) -> Result<Composition, CheckError> {
        self.build_packed::<u64>()
    }

    /// The number of 64-bit words a packed state of this composition needs (digits in digit
    /// order, each word filled as a mixed-radix number, no digit straddling two words), or
    /// [`CheckError::StateTooWide`] beyond [`MAX_WORDS`].
    pub fn words(&self) -> Result<usize, CheckError> {
        let sizes: Vec<(usize, u64)> = self
            .parts
            .iter()
            .map(|(kind, _)| match kind {
                Kind::Automaton(b) => (b.0.alphabet().len(), b.0.num_states() as u64),
                Kind::Rust(c) => (c.events().len(), c.num_states() as u64),
            })
            .collect();
        let mut order: Vec<usize> = (0..sizes.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(sizes[i].0));
        let in_order: Vec<u64> = order.iter().map(|&i| sizes[i].1.max(1)).collect();
        let (words, _, _) = place(&in_order, self.word_space, self.bit_fields);
        if words > MAX_WORDS {
            return Err(too_wide(
                words,
                MAX_WORDS,
                sizes.iter().map(|&(_, z)| z.max(1)),
            ));
        }
        Ok(words.max(1))
    }

    /// Checks the sizes and builds the composition over states of type `S`: `u64`, or a
    /// [`crate::Wide`] when the product of the component sizes exceeds 2^64
    /// ([`CheckError::StateTooWide`] when the packing needs more words than `S` has).
    pub fn build_packed<S: Packed>(self) -> Result<Composition<S>, CheckError> {
        let n = self.parts.len();
        if n > MAX_COMPONENTS {
            return Err(CheckError::TooManyComponents {
                given: n,
                limit: MAX_COMPONENTS,
            });
        }
        let mut parts: Vec<Part> = Vec::with_capacity(n);
        for (kind, role) in self.parts {
            let (name, alphabet, size) = match &kind {
                Kind::Automaton(b) => (
                    b.0.name().to_string(),
                    b.0.alphabet().clone(),
                    b.0.num_states() as u64,
                ),
                Kind::Rust(c) => (
                    c.name().to_string(),
                    Alphabet::from_events(c.events()),
                    c.num_states() as u64,
                ),
            };
            if size == 0 {
                return Err(CheckError::EmptyComponent(name));
            }
            if let Kind::Rust(c) = &kind
                && c.events().len() != alphabet.len()
            {
                return Err(CheckError::Invalid(format!(
                    "component '{name}' declares an event twice"
                )));
            }
            parts.push(Part {
                kind,
                role,
                name,
                alphabet,
                size,
                radix: size,
                word: 0,
                mul: 0,
                shift: 0,
            });
        }
        // Digit order: most events first (lowest digit), ties in input order.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(parts[i].alphabet.len()));
        let in_order: Vec<u64> = order.iter().map(|&i| parts[i].size).collect();
        let (used, places, radices) = place(&in_order, self.word_space, self.bit_fields);
        if used > S::WORDS {
            let sizes = parts.iter().map(|p| p.size);
            return Err(if S::WORDS == 1 {
                CheckError::IndexSpaceTooLarge {
                    sizes: sizes.map(|z| z.to_string()).collect::<Vec<_>>().join(", "),
                }
            } else {
                too_wide(used, S::WORDS, sizes)
            });
        }
        for ((&i, &(word, mul)), &radix) in order.iter().zip(&places).zip(&radices) {
            parts[i].radix = radix;
            parts[i].word = word;
            parts[i].mul = mul;
            parts[i].shift = mul.trailing_zeros();
        }
        // The index space of word 0, when it is the only word (else there is none).
        let space: u64 = parts
            .iter()
            .filter(|p| p.word == 0)
            .map(|p| p.radix)
            .product();
        let one_word = used <= 1;
        let pow2 = parts.iter().all(|p| p.radix.is_power_of_two());
        let (alphabet, maps) = Alphabet::union(parts.iter().map(|p| &p.alphabet));
        let priority = match &self.priority {
            None => None,
            Some((urgent, preempted)) => Some(Priority::new(&alphabet, urgent, preempted)?),
        };
        let mut participants: Vec<Vec<(u32, u32)>> = vec![Vec::new(); alphabet.len()];
        for (i, map) in maps.iter().enumerate() {
            for (local, global) in map.iter().enumerate() {
                participants[global.index()].push((i as u32, local as u32));
            }
        }
        // Flat single-target tables of all deterministic automata, one after the other: the
        // dense ones in `singles`, the sparse ones' transitions in `sparse_edges`.
        let mut single_of = vec![Single::None; n];
        let mut singles: Vec<u32> = Vec::new();
        let mut sparse_starts: Vec<u32> = Vec::new();
        let mut sparse_edges: Vec<u64> = Vec::new();
        for (c, p) in parts.iter_mut().enumerate() {
            let Kind::Automaton(b) = &mut p.kind else {
                continue;
            };
            let (a, table) = &mut **b;
            match table {
                Table::Dense { single, .. } => {
                    if let Some(t) = single.take() {
                        single_of[c] = Single::Dense(singles.len());
                        if singles.is_empty() {
                            singles = t;
                        } else {
                            singles.extend_from_slice(&t);
                        }
                    }
                }
                Table::Sparse { deterministic } if *deterministic => {
                    single_of[c] = Single::Sparse(sparse_starts.len());
                    for q in a.states() {
                        sparse_starts.push(sparse_edges.len() as u32);
                        sparse_edges.extend(
                            a.edges(q)
                                .iter()
                                .map(|x| (x.event.index() as u64) << 32 | x.target.as_u32() as u64),
                        );
                    }
                    sparse_starts.push(sparse_edges.len() as u32);
                }
                Table::Sparse { .. } => {}
            }
        }
        // The events whose participants are deterministic automata and single-target Rust
        // components, at least one of them Rust: the allocation-free path of
        // [`Composition::single_step`].
        let single_path: Vec<bool> = participants
            .iter()
            .map(|ps| {
                let rust = |c: u32| match &parts[c as usize].kind {
                    Kind::Rust(r) => Some(r.single()),
                    Kind::Automaton(_) => None,
                };
                ps.iter().any(|&(c, _)| rust(c).is_some())
                    && ps
                        .iter()
                        .all(|&(c, _)| rust(c).unwrap_or(single_of[c as usize] != Single::None))
            })
            .collect();
        let fast: Vec<Vec<FastPart>> = participants
            .iter()
            .map(|ps| {
                if ps
                    .iter()
                    .any(|&(c, _)| single_of[c as usize] == Single::None)
                {
                    return Vec::new();
                }
                ps.iter()
                    .map(|&(c, le)| FastPart {
                        comp: c,
                        base: match single_of[c as usize] {
                            Single::Dense(base) => base + le as usize,
                            Single::Sparse(base) => base,
                            Single::None => unreachable!("checked above"),
                        },
                        sparse: matches!(single_of[c as usize], Single::Sparse(_)),
                        le,
                        events: parts[c as usize].alphabet.len() as u32,
                        word: parts[c as usize].word as u32,
                        mul: parts[c as usize].mul,
                        shift: parts[c as usize].shift,
                        mask: parts[c as usize].radix.wrapping_sub(1),
                    })
                    .collect()
            })
            .collect();
        // Enabled-event masks: one bit per union event, per component state.
        let words = alphabet.len().div_ceil(64);
        let words = if words <= MAX_MASK_WORDS { words } else { 0 };
        let mut masks = Vec::with_capacity(n);
        let mut outside = Vec::with_capacity(n);
        for (p, map) in parts.iter().zip(&maps) {
            let mut out = vec![!0u64; words];
            if words > 0 {
                for g in map {
                    out[g.index() / 64] &= !(1u64 << (g.index() % 64));
                }
            }
            let mask = match &p.kind {
                Kind::Automaton(b) if words > 0 => {
                    let mut m = vec![0u64; b.0.num_states() * words];
                    for q in b.0.states() {
                        for x in b.0.edges(q) {
                            let g = map[x.event.index()].index();
                            m[q.index() * words + g / 64] |= 1u64 << (g % 64);
                        }
                    }
                    m
                }
                // A small Rust component's own bound on its events (its step decides the rest);
                // none when it may enable everything.
                Kind::Rust(r) if words > 0 && r.num_states() <= RUST_MASK_STATES => {
                    let mut m = vec![0u64; r.num_states() as usize * words];
                    let mut refuses = false;
                    for q in 0..r.num_states() {
                        for (le, g) in map.iter().enumerate() {
                            if r.may_enable(q, le) {
                                let g = g.index();
                                m[q as usize * words + g / 64] |= 1u64 << (g % 64);
                            } else {
                                refuses = true;
                            }
                        }
                    }
                    if refuses { m } else { Vec::new() }
                }
                _ => Vec::new(),
            };
            masks.push(mask);
            outside.push(out);
        }
        let sparse_masks: Vec<SparseMask> = if words > 1 {
            masks
                .iter()
                .zip(&outside)
                .enumerate()
                .filter(|(_, (m, _))| !m.is_empty())
                .map(|(c, (m, o))| SparseMask::new(c, m, o, words))
                .collect()
        } else {
            Vec::new()
        };
        // Single-word masks, flat, for the common case of at most 64 events.
        let mut mask1 = Vec::new();
        let mut mask1_base = Vec::with_capacity(n);
        if words == 1 {
            for (m, o) in masks.iter().zip(&outside) {
                if m.is_empty() {
                    mask1_base.push(usize::MAX);
                } else {
                    mask1_base.push(mask1.len());
                    mask1.extend(m.iter().map(|&x| x | o[0]));
                }
            }
        }
        // The markings of all automata, flat (`usize::MAX`: a Rust component, ask it).
        let mut marked = Vec::new();
        let marked_base: Vec<usize> = parts
            .iter()
            .map(|p| match &p.kind {
                Kind::Automaton(b) => {
                    marked.extend_from_slice(b.0.marking());
                    marked.len() - b.0.num_states()
                }
                Kind::Rust(_) => usize::MAX,
            })
            .collect();
        // The power-of-two fast path: one mask word, every radix a power of two, and (for
        // successors) every event on the deterministic fast path.
        let mut digits: Vec<usize> = (0..n).collect();
        digits.sort_by_key(|&c| (parts[c].word, parts[c].mul));
        let all_fast = fast
            .iter()
            .zip(&participants)
            .all(|(f, ps)| ps.is_empty() || !f.is_empty());
        let all_dense = single_of.iter().all(|s| !matches!(s, Single::Sparse(_)));
        let chunks = (pow2 && words == 1 && all_fast && all_dense).then(|| {
            Chunks::new(
                &digits,
                &parts,
                events_mask(&alphabet),
                |c, q| match mask1_base[c] {
                    usize::MAX => !0,
                    base => mask1[base + q as usize],
                },
            )
        });
        // With them, the change of the packed state of each transition of the single-target
        // tables (its target's digit minus its source's, times the digit's weight, modulo
        // 2^64; 0 where there is none).
        let mut deltas = Vec::new();
        if chunks.is_some() {
            deltas = vec![0u64; singles.len()];
            for (c, p) in parts.iter().enumerate() {
                let (Single::Dense(base), events) = (single_of[c], p.alphabet.len()) else {
                    continue;
                };
                if events == 0 {
                    continue;
                }
                for r in 0..p.size as usize * events {
                    let q = singles[base + r];
                    if q != NONE {
                        deltas[base + r] = (q as u64)
                            .wrapping_sub((r / events) as u64)
                            .wrapping_mul(p.mul);
                    }
                }
            }
        }
        // Markings the same way (all ones where every component of the group is marked).
        let marked_chunks = (pow2 && marked_base.iter().all(|&b| b != usize::MAX)).then(|| {
            Chunks::new(&digits, &parts, !0, |c, q| {
                if marked[marked_base[c] + q as usize] {
                    !0
                } else {
                    0
                }
            })
        });
        // Closed-loop controllability looks only at uncontrollable events with a plant and a
        // supervisor taking part.
        let mut control_candidates = vec![0u64; alphabet.len().div_ceil(64).max(words)];
        for (g, ps) in participants.iter().enumerate() {
            let role = |r: Role| ps.iter().any(|&(c, _)| parts[c as usize].role == r);
            if !alphabet.is_controllable(EventId::new(g))
                && role(Role::Plant)
                && role(Role::Supervisor)
            {
                control_candidates[g / 64] |= 1 << (g % 64);
            }
        }
        // The automata of a role with masks: the plants' filter the candidates, the
        // supervisors' say what they disable (Rust supervisors: their step decides).
        let automata_of = |role: Role| -> Vec<usize> {
            (0..n)
                .filter(|&c| {
                    parts[c].role == role
                        && matches!(parts[c].kind, Kind::Automaton(_))
                        && !masks[c].is_empty()
                })
                .collect()
        };
        let plant_automata = automata_of(Role::Plant);
        let supervisor_automata = automata_of(Role::Supervisor);
        let mut opaque_supervised = vec![0u64; control_candidates.len()];
        for (g, ps) in participants.iter().enumerate() {
            if ps.iter().any(|&(c, _)| {
                parts[c as usize].role == Role::Supervisor
                    && !supervisor_automata.contains(&(c as usize))
            }) {
                opaque_supervised[g / 64] |= 1 << (g % 64);
            }
        }
        // Per supervisor and state: whether it may disable a candidate event there (an
        // automaton: one it has and does not enable; a small Rust component: one it does not
        // claim always to enable). Where none may and no other supervisor takes part in a
        // candidate, the state cannot violate controllability.
        let is_candidate = |g: usize| control_candidates[g / 64] & (1 << (g % 64)) != 0;
        let mut may_disable: Vec<(usize, Vec<bool>)> = supervisor_automata
            .iter()
            .map(|&c| {
                let rows = masks[c].chunks(words.max(1));
                let bits = rows
                    .map(|row| {
                        row.iter()
                            .zip(&outside[c])
                            .zip(&control_candidates)
                            .any(|((&r, &o), &k)| k & !(r | o) != 0)
                    })
                    .collect();
                (c, bits)
            })
            .collect();
        let mut opaque_candidates = false;
        for (c, p) in parts.iter().enumerate() {
            let own: Vec<(usize, usize)> = maps[c]
                .iter()
                .enumerate()
                .map(|(le, g)| (le, g.index()))
                .filter(|&(_, g)| is_candidate(g))
                .collect();
            if p.role != Role::Supervisor || own.is_empty() || supervisor_automata.contains(&c) {
                continue;
            }
            let r = match &p.kind {
                Kind::Rust(r) if r.num_states() <= RUST_MASK_STATES => r,
                // A supervisor whose disablements are not tabulated: every state in full.
                _ => {
                    opaque_candidates = true;
                    continue;
                }
            };
            let bits = (0..r.num_states())
                .map(|q| own.iter().any(|&(le, _)| !r.always_enables(q, le)))
                .collect();
            may_disable.push((c, bits));
        }
        let exact_inverse =
            priority.is_none() && parts.iter().all(|p| matches!(p.kind, Kind::Automaton(_)));
        let mut comp = Composition {
            priority,
            exact_inverse,
            marked,
            marked_base,
            maps,
            inverted: OnceLock::new(),
            chunks,
            marked_chunks,
            digits,
            deltas,
            parts,
            words,
            masks,
            outside,
            sparse_masks,
            mask1,
            mask1_base,
            fast: fast.iter().flatten().copied().collect(),
            fast_range: fast
                .iter()
                .scan(0u32, |at, f| {
                    let r = (*at, *at + f.len() as u32);
                    *at = r.1;
                    Some(r)
                })
                .collect(),
            singles,
            sparse_starts,
            sparse_edges,
            single_of,
            single_path,
            alphabet,
            participants,
            pow2,
            space,
            one_word,
            initial: Vec::new(),
            predicates: self.predicates,
            control_candidates,
            plant_automata,
            supervisor_automata,
            opaque_supervised,
            may_disable,
            opaque_candidates,
        };
        let tuples: Vec<u32> = match self.initial {
            Some(t) => {
                if n > 0 && t.len() % n != 0 {
                    return Err(CheckError::Invalid(format!(
                        "{} initial tuple entries for {n} components",
                        t.len()
                    )));
                }
                t
            }
            None => {
                let mut combos: Vec<Vec<u32>> = vec![Vec::new()];
                for p in &comp.parts {
                    let init: Vec<u32> = match &p.kind {
                        Kind::Automaton(b) => b.0.initial().iter().map(|q| q.as_u32()).collect(),
                        Kind::Rust(c) => c.initial(),
                    };
                    combos = combos
                        .iter()
                        .flat_map(|c| {
                            init.iter().map(move |&q| {
                                let mut c2 = c.clone();
                                c2.push(q);
                                c2
                            })
                        })
                        .collect();
                }
                if n == 0 { Vec::new() } else { combos.concat() }
            }
        };
        use rayon::prelude::*;
        comp.initial = tuples
            .par_chunks(n.max(1))
            .map(|t| comp.encode(t))
            .collect::<Result<_, _>>()?;
        Ok(comp)
    }
}

/// The places of digits of the given sizes, in digit order, packed into 64-bit words: the
/// number of words used and, per digit, its word and weight in the word.
fn pack(sizes: impl Iterator<Item = u64>, limit: Option<u64>) -> (usize, Vec<(usize, u64)>) {
    let mut places = Vec::new();
    let (mut word, mut space) = (0usize, 1u64);
    let mut any = false;
    for size in sizes {
        let fits = space
            .checked_mul(size)
            .filter(|&x| limit.is_none_or(|l| x <= l || space == 1));
        any = true;
        match fits {
            Some(x) => {
                places.push((word, space));
                space = x;
            }
            None => {
                word += 1;
                places.push((word, 1));
                space = size;
            }
        }
    }
    (if any { word + 1 } else { 1 }, places)
}

/// The packing of digits of `sizes` (in digit order) into 64-bit words ([`pack`]), and each
/// digit's radix: its size, or with `bit_fields: Some(above)` its size rounded up to a power
/// of two when the mixed-radix packing takes more than one word or a space beyond `above`, and
/// the bit fields take no more words.
fn place(
    sizes: &[u64],
    limit: Option<u64>,
    bit_fields: Option<u64>,
) -> (usize, Vec<(usize, u64)>, Vec<u64>) {
    let (used, places) = pack(sizes.iter().copied(), limit);
    if let Some(above) = bit_fields {
        let wanted = used > 1
            || sizes
                .iter()
                .try_fold(1u64, |space, &z| space.checked_mul(z))
                .is_none_or(|space| space > above);
        let radices: Option<Vec<u64>> = sizes
            .iter()
            .map(|z| z.checked_next_power_of_two())
            .collect();
        if let (true, Some(radices)) = (wanted, radices) {
            let (words, fields) = pack(radices.iter().copied(), limit);
            if words <= used {
                return (words, fields, radices);
            }
        }
    }
    (used, places, sizes.to_vec())
}

/// The error of a packing of `words` words into a state of `max` words.
fn too_wide(words: usize, max: usize, sizes: impl Iterator<Item = u64> + Clone) -> CheckError {
    let bits: f64 = sizes.clone().map(|z| (z as f64).log2()).sum();
    CheckError::StateTooWide {
        words,
        bits: bits.ceil() as u32,
        max_bits: 64 * max as u32,
        sizes: sizes.map(|z| z.to_string()).collect::<Vec<_>>().join(", "),
    }
}

/// The next combination of `cursor` (one position per participant, each within its range of
/// `ranges`), odometer order with the first participant fastest; `false` after the last one.
fn advance<T>(cursor: &mut [T], ranges: &[(T, T)]) -> bool
where
    T: Copy + PartialOrd + std::ops::Add<Output = T> + From<u8>,
{
    for (c, r) in cursor.iter_mut().zip(ranges) {
        *c = *c + T::from(1);
        if *c < r.1 {
            return true;
        }
        *c = r.0;
    }
    false
}

/// Targets of the participants of one event, their ranges, and the combination cursor.
type Scratch = (Vec<u32>, Vec<(usize, usize)>, Vec<usize>);

/// The source ranges of the participants of one event and the combination cursor.
type PredScratch = (Vec<(u32, u32)>, Vec<u32>);

thread_local! {
    /// Scratch of [`Composition::pred_step`] for events with several predecessors.
    static PRED_SCRATCH: RefCell<PredScratch> = const { RefCell::new((Vec::new(), Vec::new())) };

    /// Targets of the participants of one event, and their ranges (Rust components append
    /// their successors here).
    static SCRATCH: RefCell<Scratch> =
        const { RefCell::new((Vec::new(), Vec::new(), Vec::new())) };

    /// Scratch of [`Composition::enables`] for Rust components.
    static ENABLE_SCRATCH: RefCell<Vec<u32>> = const { RefCell::new(Vec::new()) };

    /// Scratch of [`Composition::checked_pred_step`].
    static CHECKED_SCRATCH: RefCell<CheckedScratch> = const {
        RefCell::new(CheckedScratch {
            candidates: Vec::new(),
            ranges: Vec::new(),
            cursor: Vec::new(),
            tuple: Vec::new(),
        })
    };
}

/// The buffers of one confirmed predecessor step: the participants' candidate states and their
/// ranges, the combination cursor and the candidate tuple (its forward steps: [`with_steps`]).
struct CheckedScratch {
    candidates: Vec<u32>,
    ranges: Vec<(usize, usize)>,
    cursor: Vec<usize>,
    tuple: Vec<u32>,
}

thread_local! {
    /// The forward steps of [`Composition::checked_pred_step`], typed by the state type at
    /// run time (one buffer per thread, reused while the state type stays the same).
    static STEPS: RefCell<Option<Box<dyn std::any::Any>>> = const { RefCell::new(None) };
}

/// Runs `f` with this thread's step buffer for states `S` (emptied).
fn with_steps<S: Packed, R>(f: impl FnOnce(&mut Vec<(u32, S)>) -> R) -> R {
    let slot = STEPS.with(|c| c.borrow_mut().take());
    let mut buf: Box<Vec<(u32, S)>> = match slot.map(|b| b.downcast::<Vec<(u32, S)>>()) {
        Some(Ok(b)) => b,
        _ => Box::default(),
    };
    buf.clear();
    let r = f(&mut buf);
    STEPS.with(|c| *c.borrow_mut() = Some(buf));
    r
}

/// A composition of components, explored on the fly over packed states `S` (`u64`, or a
/// [`crate::Wide`] for a product beyond 2^64); it implements [`Model`].
pub struct Composition<S: Packed = u64> {
    parts: Vec<Part>,
    /// The priority rule, when there is one.
    priority: Option<Priority>,
    /// Whether the inverse tables alone give exactly the predecessors (every component is an
    /// automaton and there is no priority rule); otherwise every candidate is confirmed by a
    /// forward step.
    exact_inverse: bool,
    /// The markings of the automata, flat, from `marked_base[c]` (`usize::MAX` for a Rust
    /// component).
    marked: Vec<bool>,
    marked_base: Vec<usize>,
    /// Each component's events as events of the union.
    maps: Vec<Vec<EventId>>,
    /// The inverse tables, built when predecessors are first asked for (an exploration that
    /// never asks, such as the closed loop's, does not pay for them).
    inverted: OnceLock<Inverted>,
    /// The grouped masks of the power-of-two fast path of successors.
    chunks: Option<Chunks>,
    /// The grouped markings, when every radix is a power of two and every component is an
    /// automaton.
    marked_chunks: Option<Chunks>,
    /// The components in digit order (ascending word, then `mul`).
    digits: Vec<usize>,
    /// 64-bit words per event mask (0: masks not used, too many events).
    words: usize,
    /// Per component, the mask of the union events it enables at each of its states (row
    /// `q * words`); empty for Rust components.
    masks: Vec<Vec<u64>>,
    /// Per component, the mask of the union events outside its alphabet.
    outside: Vec<Vec<u64>>,
    /// The masks of successors with more than one word, restricted to the words where each
    /// component has events.
    sparse_masks: Vec<SparseMask>,
    /// With one mask word: all automata's masks in one array, each already joined with the
    /// events outside the component's alphabet, and each component's offset (`usize::MAX` for
    /// a Rust component).
    mask1: Vec<u64>,
    mask1_base: Vec<usize>,
    /// The fast-path participants of all events, flat: event `g`'s are
    /// `fast[fast_range[g].0..fast_range[g].1]`; an empty range sends the event to the general
    /// path (a Rust participant, a nondeterministic one, or no participant at all).
    fast: Vec<FastPart>,
    fast_range: Vec<(u32, u32)>,
    alphabet: Alphabet,
    participants: Vec<Vec<(u32, u32)>>,
    /// The single-target tables of the deterministic automata, flat (see [`FastPart::base`]),
    /// and, on the power-of-two fast path, the change of the packed state of each of their
    /// transitions.
    singles: Vec<u32>,
    deltas: Vec<u64>,
    /// The transitions of the sparse deterministic automata ([`Table::Sparse`]), flat: state
    /// `q` of a component whose [`Single::Sparse`] offset is `b` has
    /// `sparse_edges[sparse_starts[b + q]..sparse_starts[b + q + 1]]`, each
    /// `local event << 32 | target`, in increasing order.
    sparse_starts: Vec<u32>,
    sparse_edges: Vec<u64>,
    /// Per component, where the fast path finds its single targets.
    single_of: Vec<Single>,
    /// Per event, whether [`Composition::single_step`] takes it.
    single_path: Vec<bool>,
    pow2: bool,
    space: u64,
    /// Whether every digit lies in word 0 (then `space` is the index space).
    one_word: bool,
    initial: Vec<S>,
    predicates: Vec<(String, TuplePredicate)>,
    /// The uncontrollable events with a plant and a supervisor among their participants, as
    /// a mask over the union events.
    control_candidates: Vec<u64>,
    /// The plant components that are automata (their masks filter the candidates).
    plant_automata: Vec<usize>,
    /// The supervisor components that are automata (their masks say which candidates they
    /// disable), and the union events with another supervisor taking part, as a mask.
    supervisor_automata: Vec<usize>,
    opaque_supervised: Vec<u64>,
    /// Per supervisor taking part in a candidate event (automata and small Rust components)
    /// and per state of its own: whether it may disable a candidate there; and whether a
    /// larger Rust supervisor takes part in one (then every state is checked in full). A byte
    /// per state, not a bit: the test runs on every state explored, and a `BitVec`'s checked
    /// indexing costs several times a byte load.
    may_disable: Vec<(usize, Vec<bool>)>,
    opaque_candidates: bool,
}

impl Composition {
    /// The composition of automata (all with [`Role::Other`]).
    pub fn of(automata: &[&Automaton]) -> Result<Composition, CheckError> {
        automata
            .iter()
            .fold(CompositionBuilder::new(), |b, a| {
                b.automaton((*a).clone(), Role::Other)
            })
            .build()
    }
}

impl<S: Packed> Composition<S> {
    /// The number of components.
    pub fn len(&self) -> usize {
        self.parts.len()
    }

    /// Whether there are no components.
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// The union alphabet; transition labels are its event ids.
    pub fn alphabet(&self) -> &Alphabet {
        &self.alphabet
    }

    /// The component names in order.
    pub fn component_names(&self) -> impl Iterator<Item = &str> {
        self.parts.iter().map(|p| p.name.as_str())
    }

    /// The automaton of component `i`, when it is one.
    pub fn automaton(&self, i: usize) -> Option<&Automaton> {
        match &self.parts.get(i)?.kind {
            Kind::Automaton(b) => Some(&b.0),
            Kind::Rust(_) => None,
        }
    }

    /// The size of the index space of word 0 (the product of the radices of the components
    /// whose digits lie there: all of them when [`Composition::words`] is 1; a radix is the
    /// component's size, rounded up to a power of two with [`CompositionBuilder::bit_fields`]).
    pub fn space(&self) -> u64 {
        self.space
    }

    /// The number of 64-bit words of the packed state that hold digits (at most `S::WORDS`).
    pub fn words(&self) -> usize {
        1 + self.parts.iter().map(|p| p.word).max().unwrap_or(0)
    }

    /// The initial packed states.
    pub fn initial_states(&self) -> &[S] {
        &self.initial
    }

    /// Packs a tuple of component states.
    pub fn encode(&self, tuple: &[u32]) -> Result<S, CheckError> {
        if tuple.len() != self.parts.len() {
            return Err(CheckError::Invalid(format!(
                "a tuple of {} states for {} components",
                tuple.len(),
                self.parts.len()
            )));
        }
        let mut s = S::default();
        for (p, &q) in self.parts.iter().zip(tuple) {
            if q as u64 >= p.size {
                return Err(CheckError::Invalid(format!(
                    "state {q} of component '{}' is out of range (it has {} states)",
                    p.name, p.size
                )));
            }
            s.add(p.word, q as u64 * p.mul);
        }
        Ok(s)
    }

    /// Unpacks a state into `out` (one entry per component).
    #[inline]
    pub fn decode_into(&self, s: S, out: &mut [u32]) {
        if self.pow2 {
            for (o, p) in out.iter_mut().zip(&self.parts) {
                *o = ((s.word(p.word) >> p.shift) & (p.radix - 1)) as u32;
            }
        } else if S::WORDS == 1 {
            // Lowest digit first: one division per digit.
            let mut rest = s.word(0);
            for &c in &self.digits {
                let radix = self.parts[c].radix;
                out[c] = (rest % radix) as u32;
                rest /= radix;
            }
        } else {
            // The same, word by word (the digits are in word order).
            let (mut rest, mut word) = (0, usize::MAX);
            for &c in &self.digits {
                let p = &self.parts[c];
                if p.word != word {
                    word = p.word;
                    rest = s.word(word);
                }
                out[c] = (rest % p.radix) as u32;
                rest /= p.radix;
            }
        }
    }

    /// The state of component `c` in the packed state `s` (one digit of
    /// [`Composition::decode_into`], read alone).
    #[inline]
    pub fn digit(&self, s: S, c: usize) -> u32 {
        let p = &self.parts[c];
        if self.pow2 {
            ((s.word(p.word) >> p.shift) & (p.radix - 1)) as u32
        } else {
            ((s.word(p.word) / p.mul) % p.radix) as u32
        }
    }

    /// Unpacks a state into a tuple.
    pub fn decode(&self, s: S) -> Vec<u32> {
        let mut t = vec![0; self.parts.len()];
        self.decode_into(s, &mut t);
        t
    }

    /// A checker of this composition with its named predicates as invariants.
    pub fn checker(&self) -> Checker<'_, Composition<S>> {
        self.invariants()
            .into_iter()
            .fold(Checker::new(self), |c, inv| c.invariant(inv))
    }

    /// The named predicates as invariants of the packed state.
    pub fn invariants(&self) -> Vec<Invariant<'_, S>> {
        self.predicates
            .iter()
            .map(|(name, f)| {
                Invariant::new(name.clone(), move |s| {
                    let mut t = [0u32; MAX_COMPONENTS];
                    let t = &mut t[..self.parts.len()];
                    self.decode_into(s, t);
                    f(t)
                })
            })
            .collect()
    }

    /// The ids of the events called `names` (for convergence's exempt self-loops).
    pub fn event_ids(&self, names: &[&str]) -> Result<Vec<u32>, CheckError> {
        names
            .iter()
            .map(|n| {
                self.alphabet
                    .get(n)
                    .map(|e| e.as_u32())
                    .ok_or_else(|| CheckError::Invalid(format!("unknown event '{n}'")))
            })
            .collect()
    }

    /// Whether component `c` enables its local event `le` at the tuple `t`.
    fn enables(&self, c: usize, le: u32, t: &[u32]) -> bool {
        match &self.parts[c].kind {
            Kind::Automaton(b) => b.1.enables(&b.0, t[c], le),
            Kind::Rust(r) => ENABLE_SCRATCH.with(|cell| {
                let mut out = cell.borrow_mut();
                out.clear();
                r.step(t[c], t, le as usize, &mut out);
                !out.is_empty()
            }),
        }
    }

    /// The first closed-loop controllability violation at `s`, by name: an uncontrollable
    /// event that every plant component taking part in it enables and some supervisor
    /// component disables, and that supervisor.
    pub fn disabled_uncontrollable(&self, s: S) -> Option<(&str, &str)> {
        self.uncontrollable_disabled(s)
            .map(|(e, c)| (self.alphabet.name(e), self.parts[c].name.as_str()))
    }

    /// The first closed-loop controllability violation at `s`: an uncontrollable event that
    /// every plant component taking part in it enables and some supervisor component disables.
    /// Returns the event and the supervisor.
    fn uncontrollable_disabled(&self, s: S) -> Option<(EventId, usize)> {
        if self.words > 0
            && !self.opaque_candidates
            && self
                .may_disable
                .iter()
                .all(|(c, d)| !d[self.digit(s, *c) as usize])
        {
            // No supervisor disables a candidate event here (the common case, decided on the
            // supervisors' digits alone).
            return None;
        }
        let mut t = [0u32; MAX_COMPONENTS];
        let t = &mut t[..self.parts.len()];
        self.decode_into(s, t);
        let check = |g: usize| -> Option<(EventId, usize)> {
            let parts = &self.participants[g];
            let plants_enable = parts
                .iter()
                .filter(|&&(c, _)| self.parts[c as usize].role == Role::Plant)
                .all(|&(c, le)| self.enables(c as usize, le, t));
            if !plants_enable {
                return None;
            }
            parts
                .iter()
                .find(|&&(c, le)| {
                    self.parts[c as usize].role == Role::Supervisor
                        && !self.enables(c as usize, le, t)
                })
                .map(|&(c, _)| (EventId::new(g), c as usize))
        };
        if self.words == 0 {
            return (0..self.participants.len())
                .filter(|&g| self.control_candidates[g / 64] & (1 << (g % 64)) != 0)
                .find_map(check);
        }
        // The candidate events that every plant automaton enables (or ignores), in event order.
        let mut bits = [0u64; MAX_MASK_WORDS];
        let bits = &mut bits[..self.words];
        bits.copy_from_slice(&self.control_candidates);
        for &c in &self.plant_automata {
            let row = &self.masks[c][t[c] as usize * self.words..(t[c] as usize + 1) * self.words];
            for ((b, &r), &o) in bits.iter_mut().zip(row).zip(&self.outside[c]) {
                *b &= r | o;
            }
        }
        // Only those some supervisor may disable: an automaton that has the event and does not
        // enable it, or a supervisor without masks taking part.
        let mut disabled = [0u64; MAX_MASK_WORDS];
        let disabled = &mut disabled[..self.words];
        disabled.copy_from_slice(&self.opaque_supervised);
        for &c in &self.supervisor_automata {
            let row = &self.masks[c][t[c] as usize * self.words..(t[c] as usize + 1) * self.words];
            for ((d, &r), &o) in disabled.iter_mut().zip(row).zip(&self.outside[c]) {
                *d |= !(r | o);
            }
        }
        for (b, &d) in bits.iter_mut().zip(disabled.iter()) {
            *b &= d;
        }
        for (w, &word) in bits.iter().enumerate() {
            let mut word = word;
            while word != 0 {
                let g = w * 64 + word.trailing_zeros() as usize;
                word &= word - 1;
                if let Some(v) = check(g) {
                    return Some(v);
                }
            }
        }
        None
    }

    /// Closed-loop controllability as an invariant named `controllability`: no reachable state
    /// where the plant enables an uncontrollable event that a supervisor disables.
    pub fn controllability(&self) -> Invariant<'_, S> {
        Invariant::explained(
            "controllability",
            move |s| self.uncontrollable_disabled(s).is_some(),
            move |s| match self.uncontrollable_disabled(s) {
                Some((e, c)) => format!(
                    "the plant enables the uncontrollable event '{}' but supervisor '{}' \
                     disables it",
                    self.alphabet.name(e),
                    self.parts[c].name
                ),
                None => String::new(),
            },
        )
    }

    /// Successors of event `g` at the tuple `t` (packed `s`).
    #[inline(always)]
    fn event_step(&self, g: usize, t: &[u32], s: S, out: &mut Vec<(u32, S)>) {
        let (lo, hi) = self.fast_range[g];
        if lo == hi {
            if self.single_path[g] {
                self.single_step(g, t, s, out);
            } else if !self.participants[g].is_empty() {
                // Rust participants or several successors: the general path.
                self.general_step(g, t, s, out);
            }
            return;
        }
        let fast = &self.fast[lo as usize..hi as usize];
        // Deterministic fast path: one table load per participant.
        let mut next = s;
        for p in fast {
            let c = p.comp as usize;
            let q = if p.sparse {
                self.sparse_target(p.base, t[c], p.le)
            } else {
                self.singles[p.base + t[c] as usize * p.events as usize]
            };
            if q == NONE {
                return;
            }
            next.add(
                p.word as usize,
                (q as u64 * p.mul).wrapping_sub(t[c] as u64 * p.mul),
            );
        }
        out.push((g as u32, next));
    }

    /// The successors of `s` when every radix is a power of two, the enabled events come from
    /// [`Chunks`] and every event is on the deterministic fast path: each participant's digit
    /// is read from `s` and its transition's change added to `s`.
    #[inline(always)]
    fn pow2_successors(&self, chunks: &Chunks, s: S, out: &mut Vec<(u32, S)>) {
        let mut bits = chunks.mask(s);
        while bits != 0 {
            let g = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let (lo, hi) = self.fast_range[g];
            // Every participant enables `g` (the mask says so) and has exactly one successor.
            let mut next = s;
            for p in &self.fast[lo as usize..hi as usize] {
                let q = ((s.word(p.word as usize) >> p.shift) & p.mask) as usize;
                next.add(p.word as usize, self.deltas[p.base + q * p.events as usize]);
            }
            if lo != hi {
                out.push((g as u32, next));
            }
        }
    }

    /// Appends the predecessors of `s` (the tuple `t`, or read from `s` digit by digit when
    /// `POW2`) under event `g`: every combination of the participants' predecessors under
    /// their local event, the other components unchanged.
    #[inline(always)]
    fn pred_step<const POW2: bool>(
        &self,
        inv: &Inverse,
        g: usize,
        t: &[u32],
        s: S,
        out: &mut Vec<S>,
    ) {
        let digit = |x: &InvPart| {
            if POW2 {
                ((s.word(x.word as usize) >> x.shift) & x.mask) as u32
            } else {
                t[x.comp as usize]
            }
        };
        let (lo, hi) = inv.range[g];
        if lo == hi {
            return;
        }
        let parts = &inv.parts[lo as usize..hi as usize];
        // First pass: the common case of one predecessor per participant, without scratch.
        let mut p = s;
        let mut single = true;
        for x in parts {
            let q = digit(x);
            match inv.first[x.base + q as usize * x.events as usize] {
                NONE => return,
                MANY => single = false,
                r => p.add(
                    x.word as usize,
                    (r as u64 * x.mul).wrapping_sub(q as u64 * x.mul),
                ),
            }
        }
        if single {
            out.push(p);
            return;
        }
        PRED_SCRATCH.with(|cell| {
            let mut cell = cell.borrow_mut();
            let (ranges, cursor) = &mut *cell;
            ranges.clear();
            let mut base = s;
            for x in parts {
                let q = digit(x);
                let row = x.base + q as usize * x.events as usize;
                ranges.push((inv.offsets[row], inv.offsets[row + 1]));
                base.add(x.word as usize, (q as u64 * x.mul).wrapping_neg());
            }
            cursor.clear();
            cursor.extend(ranges.iter().map(|r| r.0));
            loop {
                let mut p = base;
                for (&k, x) in cursor.iter().zip(parts) {
                    p.add(x.word as usize, inv.sources[k as usize] as u64 * x.mul);
                }
                out.push(p);
                if !advance(cursor, ranges) {
                    return;
                }
            }
        });
    }

    /// The target of the sparse deterministic automaton whose state offsets start at `base`,
    /// from its state `q` under its local event `le` ([`NONE`] when there is none): a scan of
    /// the state's few transitions, a binary search of many.
    #[inline(always)]
    fn sparse_target(&self, base: usize, q: u32, le: u32) -> u32 {
        let at = base + q as usize;
        let edges = &self.sparse_edges
            [self.sparse_starts[at] as usize..self.sparse_starts[at + 1] as usize];
        let le = le as u64;
        if edges.len() <= 8 {
            for &x in edges {
                if x >> 32 == le {
                    return x as u32;
                }
            }
            return NONE;
        }
        let k = edges.partition_point(|&x| x >> 32 < le);
        match edges.get(k) {
            Some(&x) if x >> 32 == le => x as u32,
            _ => NONE,
        }
    }

    /// The successor under event `g` when every participant has at most one target (see
    /// `single_path`): one table load per automaton, one [`Component::step_single`] per Rust
    /// component, no scratch. The same transition [`Composition::general_step`] would give.
    #[inline]
    fn single_step(&self, g: usize, t: &[u32], s: S, out: &mut Vec<(u32, S)>) {
        let mut next = s;
        for &(c, le) in &self.participants[g] {
            let c = c as usize;
            let p = &self.parts[c];
            let q = match (&p.kind, self.single_of[c]) {
                (Kind::Rust(r), _) => r.step_single(t[c], t, le as usize).unwrap_or(NONE),
                (_, Single::Sparse(base)) => self.sparse_target(base, t[c], le),
                (_, Single::Dense(base)) => {
                    self.singles[base + le as usize + t[c] as usize * p.alphabet.len()]
                }
                (_, Single::None) => unreachable!("single_path takes deterministic automata"),
            };
            if q == NONE {
                return;
            }
            next.add(p.word, (q as u64 * p.mul).wrapping_sub(t[c] as u64 * p.mul));
        }
        out.push((g as u32, next));
    }

    /// Successors of one event through the scratch buffers (events with a Rust participant or
    /// several successors in some participant).
    fn general_step(&self, g: usize, t: &[u32], s: S, out: &mut Vec<(u32, S)>) {
        SCRATCH.with(|cell| {
            let mut cell = cell.borrow_mut();
            let (targets, ranges, cursor) = &mut *cell;
            targets.clear();
            ranges.clear();
            let parts = &self.participants[g];
            let mut base = s;
            for &(c, le) in parts {
                let c = c as usize;
                let start = targets.len();
                match &self.parts[c].kind {
                    Kind::Automaton(b) => b.1.extend_targets(&b.0, t[c], le, targets),
                    Kind::Rust(r) => {
                        r.step(t[c], t, le as usize, targets);
                        targets[start..].sort_unstable();
                        crate::explore::dedup_from(targets, start);
                    }
                }
                if targets.len() == start {
                    return;
                }
                ranges.push((start, targets.len()));
                let p = &self.parts[c];
                base.add(p.word, (t[c] as u64 * p.mul).wrapping_neg());
            }
            cursor.clear();
            cursor.extend(ranges.iter().map(|r| r.0));
            loop {
                let mut next = base;
                for (k, &(c, _)) in parts.iter().enumerate() {
                    let p = &self.parts[c as usize];
                    next.add(p.word, targets[cursor[k]] as u64 * p.mul);
                }
                out.push((g as u32, next));
                if !advance(cursor, ranges) {
                    break;
                }
            }
        });
    }
}

/// One component's successor mask over more than one word, restricted to the words where the
/// component has events (joined there with the events outside its alphabet): runs of
/// consecutive words, so that a state's row is and-ed into the enabled events a slice at a time.
#[derive(Clone, Debug)]
struct SparseMask {
    comp: usize,
    /// `(first word, words)` of each run, in increasing order.
    runs: Vec<(u16, u16)>,
    /// The words of all runs.
    width: usize,
    /// Row `q` is `rows[q * width..(q + 1) * width]`, the runs' words one after the other.
    rows: Vec<u64>,
}

impl SparseMask {
    /// The mask of component `comp` from its full rows `m` (`words` per state) and the events
    /// `outside` its alphabet.
    fn new(comp: usize, m: &[u64], outside: &[u64], words: usize) -> Self {
        let mut runs: Vec<(u16, u16)> = Vec::new();
        for w in (0..words).filter(|&w| outside[w] != !0) {
            match runs.last_mut() {
                Some((first, len)) if (*first + *len) as usize == w => *len += 1,
                _ => runs.push((w as u16, 1)),
            }
        }
        let width = runs.iter().map(|&(_, len)| len as usize).sum();
        let states = m.len() / words;
        let mut rows = Vec::with_capacity(states * width);
        for q in 0..states {
            for &(first, len) in &runs {
                let ws = first as usize..(first + len) as usize;
                rows.extend(ws.map(|w| m[q * words + w] | outside[w]));
            }
        }
        Self {
            comp,
            runs,
            width,
            rows,
        }
    }

    /// Ands the row of state `q` into `enabled`.
    #[inline(always)]
    fn restrict(&self, q: usize, enabled: &mut [u64]) {
        let mut row = &self.rows[q * self.width..(q + 1) * self.width];
        for &(first, len) in &self.runs {
            let (head, rest) = row.split_at(len as usize);
            let first = first as usize;
            for (e, &r) in enabled[first..first + len as usize].iter_mut().zip(head) {
                *e &= r;
            }
            row = rest;
        }
    }
}

impl<S: Packed> Model for Composition<S> {
    type State = S;

    fn init_states(&self, out: &mut Vec<S>) {
        out.extend_from_slice(&self.initial);
    }

    fn successors(&self, s: S, out: &mut Vec<(u32, S)>) {
        match &self.priority {
            None => self.synchronized_successors(s, out),
            Some(p) => {
                let start = out.len();
                self.synchronized_successors(s, out);
                p.apply(out, start);
            }
        }
    }

    /// Supported when the inverse tables fit: the combinations of the participants'
    /// predecessors (from the inverse tables, and [`Component::predecessors`] for Rust
    /// components) under every event, each confirmed by a forward step when the composition
    /// has Rust components or a priority rule.
    fn predecessors(&self, s: S, out: &mut Vec<S>) -> bool {
        let inverted = self.inverted();
        let Some(inv) = &inverted.tables else {
            return false;
        };
        if self.exact_inverse {
            self.inverse_predecessors(inv, inverted.chunks.as_ref(), s, out);
        } else {
            self.checked_predecessors(inv, s, out);
        }
        true
    }

    fn index_space(&self) -> Option<u64> {
        self.one_word.then_some(self.space)
    }

    fn is_marked(&self, s: S) -> bool {
        self.marked_at(s)
    }

    fn label_name(&self, label: u32) -> String {
        self.alphabet.name(EventId::from_u32(label)).to_string()
    }

    fn state_name(&self, s: S) -> String {
        let t = self.decode(s);
        self.parts
            .iter()
            .zip(&t)
            .map(|(p, &q)| match &p.kind {
                Kind::Automaton(b) => b.0.state_label(StateId::from_u32(q)),
                Kind::Rust(r) => r.state_label(q),
            })
            .collect::<Vec<_>>()
            .join("|")
    }
}

impl<S: Packed> Composition<S> {
    /// The transitions of the synchronous product at `s`, before any priority rule.
    fn synchronized_successors(&self, s: S, out: &mut Vec<(u32, S)>) {
        if let Some(chunks) = &self.chunks {
            self.pow2_successors(chunks, s, out);
            return;
        }
        let mut t = [0u32; MAX_COMPONENTS];
        let t = &mut t[..self.parts.len()];
        self.decode_into(s, t);
        if self.words == 0 {
            for g in 0..self.participants.len() {
                self.event_step(g, t, s, out);
            }
            return;
        }
        if self.words == 1 {
            let mut bits = !0u64;
            for (c, &q) in t.iter().enumerate() {
                let base = self.mask1_base[c];
                if base != usize::MAX {
                    bits &= self.mask1[base + q as usize];
                }
            }
            while bits != 0 {
                let g = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if g >= self.participants.len() {
                    break;
                }
                self.event_step(g, t, s, out);
            }
            return;
        }
        // The events every component enables or ignores; Rust components ignore none of
        // theirs here (their step decides).
        let mut enabled = [!0u64; MAX_MASK_WORDS];
        let enabled = &mut enabled[..self.words];
        for m in &self.sparse_masks {
            m.restrict(t[m.comp] as usize, enabled);
        }
        for (w, &bits) in enabled.iter().enumerate() {
            let mut bits = bits;
            while bits != 0 {
                let g = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if g >= self.participants.len() {
                    break;
                }
                self.event_step(g, t, s, out);
            }
        }
    }

    /// The predecessors of `s` from the inverse tables alone (every component an automaton,
    /// no priority rule): every combination of the participants' predecessors under every
    /// event.
    fn inverse_predecessors(&self, inv: &Inverse, chunks: Option<&Chunks>, s: S, out: &mut Vec<S>) {
        if let Some(chunks) = chunks {
            let mut bits = chunks.mask(s);
            while bits != 0 {
                let g = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if inv.single[g] {
                    // Every participant has exactly one predecessor (the mask says at least one).
                    let (lo, hi) = inv.range[g];
                    let mut p = s;
                    for x in &inv.parts[lo as usize..hi as usize] {
                        let q = ((s.word(x.word as usize) >> x.shift) & x.mask) as usize;
                        p.add(x.word as usize, inv.deltas[x.base + q * x.events as usize]);
                    }
                    if lo != hi {
                        out.push(p);
                    }
                } else {
                    self.pred_step::<true>(inv, g, &[], s, out);
                }
            }
            return;
        }
        let mut t = [0u32; MAX_COMPONENTS];
        let t = &mut t[..self.parts.len()];
        self.decode_into(s, t);
        if self.words == 0 {
            for g in 0..self.participants.len() {
                self.pred_step::<false>(inv, g, t, s, out);
            }
            return;
        }
        if self.words == 1 {
            let mut bits = !0u64;
            for (c, &q) in t.iter().enumerate() {
                bits &= inv.mask[inv.mask_base[c] + q as usize];
            }
            while bits != 0 {
                let g = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if g >= self.participants.len() {
                    break;
                }
                self.pred_step::<false>(inv, g, t, s, out);
            }
            return;
        }
        // The events every component can have arrived by, or ignores.
        let mut into = [!0u64; MAX_MASK_WORDS];
        let into = &mut into[..self.words];
        for (c, &q) in t.iter().enumerate() {
            let at = inv.mask_base[c] + q as usize * self.words;
            let row = &inv.mask[at..at + self.words];
            for (e, &r) in into.iter_mut().zip(row) {
                *e &= r;
            }
        }
        for (w, &bits) in into.iter().enumerate() {
            let mut bits = bits;
            while bits != 0 {
                let g = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if g >= self.participants.len() {
                    break;
                }
                self.pred_step::<false>(inv, g, t, s, out);
            }
        }
    }

    /// The predecessors of `s` when the inverse tables alone do not decide them (a Rust
    /// component takes part, or a priority rule may remove the transition): every combination
    /// of the participants' candidate predecessors under every event the automata can have
    /// arrived by, kept when a forward step from it reaches `s` and no urgent event preempts
    /// that step.
    fn checked_predecessors(&self, inv: &Inverse, s: S, out: &mut Vec<S>) {
        let mut t = [0u32; MAX_COMPONENTS];
        let t = &mut t[..self.parts.len()];
        self.decode_into(s, t);
        if self.words == 0 {
            for g in 0..self.participants.len() {
                self.checked_pred_step(inv, g, t, s, out);
            }
            return;
        }
        // The events every automaton can have arrived by, or ignores (Rust components: all).
        let mut into = [!0u64; MAX_MASK_WORDS];
        let into = &mut into[..self.words];
        for (c, &q) in t.iter().enumerate() {
            let base = inv.mask_base[c];
            if base == usize::MAX {
                continue;
            }
            let at = base + q as usize * self.words;
            for (e, &r) in into.iter_mut().zip(&inv.mask[at..at + self.words]) {
                *e &= r;
            }
        }
        for (w, &bits) in into.iter().enumerate() {
            let mut bits = bits;
            while bits != 0 {
                let g = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if g >= self.participants.len() {
                    break;
                }
                self.checked_pred_step(inv, g, t, s, out);
            }
        }
    }

    /// The confirmed predecessors of `s` (the tuple `t`) under event `g`.
    fn checked_pred_step(&self, inv: &Inverse, g: usize, t: &[u32], s: S, out: &mut Vec<S>) {
        let parts = &self.participants[g];
        if parts.is_empty() {
            return;
        }
        CHECKED_SCRATCH.with(|cell| {
            with_steps::<S, ()>(|steps| {
                let mut cell = cell.borrow_mut();
                let CheckedScratch {
                    candidates,
                    ranges,
                    cursor,
                    tuple,
                } = &mut *cell;
                candidates.clear();
                ranges.clear();
                let (lo, _) = inv.range[g];
                let mut automaton = lo as usize;
                for &(c, le) in parts {
                    let c = c as usize;
                    let start = candidates.len();
                    match &self.parts[c].kind {
                        Kind::Automaton(_) => {
                            let x = &inv.parts[automaton];
                            automaton += 1;
                            let row = x.base + t[c] as usize * x.events as usize;
                            let (a, b) = (inv.offsets[row] as usize, inv.offsets[row + 1] as usize);
                            candidates.extend_from_slice(&inv.sources[a..b]);
                        }
                        Kind::Rust(r) => {
                            r.predecessors(t[c], t, le as usize, candidates);
                            candidates[start..].sort_unstable();
                            let mut k = start;
                            for i in start..candidates.len() {
                                if (i == start || candidates[i] != candidates[k - 1])
                                    && u64::from(candidates[i]) < self.parts[c].size
                                {
                                    candidates[k] = candidates[i];
                                    k += 1;
                                }
                            }
                            candidates.truncate(k);
                        }
                    }
                    if candidates.len() == start {
                        return;
                    }
                    ranges.push((start, candidates.len()));
                }
                cursor.clear();
                cursor.extend(ranges.iter().map(|r| r.0));
                let preempted = self.priority.as_ref().filter(|p| p.is_preempted[g]);
                loop {
                    tuple.clear();
                    tuple.extend_from_slice(t);
                    let mut p = s;
                    for (k, &(c, _)) in parts.iter().enumerate() {
                        let c = c as usize;
                        let q = candidates[cursor[k]];
                        tuple[c] = q;
                        let x = &self.parts[c];
                        p.add(
                            x.word,
                            (u64::from(q) * x.mul).wrapping_sub(u64::from(t[c]) * x.mul),
                        );
                    }
                    steps.clear();
                    self.event_step(g, tuple, p, steps);
                    let reaches = steps.iter().any(|&(_, x)| x == s);
                    let kept = reaches
                        && preempted.is_none_or(|pr| {
                            pr.urgent.iter().all(|&u| {
                                steps.clear();
                                self.event_step(u as usize, tuple, p, steps);
                                steps.is_empty()
                            })
                        });
                    if kept {
                        out.push(p);
                    }
                    if !advance(cursor, ranges) {
                        return;
                    }
                }
            })
        });
    }

    /// Whether every component is marked at `s`.
    fn marked_at(&self, s: S) -> bool {
        if let Some(chunks) = &self.marked_chunks {
            return chunks.mask(s) != 0;
        }
        // Digit by digit, stopping at the first unmarked component.
        (self.parts.iter().zip(&self.marked_base).enumerate()).all(|(c, (p, &base))| {
            let q = self.digit(s, c);
            match &p.kind {
                _ if base != usize::MAX => self.marked[base + q as usize],
                Kind::Rust(r) => r.is_marked(q),
                Kind::Automaton(b) => b.0.is_marked(StateId::from_u32(q)),
            }
        })
    }
}
