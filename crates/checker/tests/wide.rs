//! Wide packed states ([`checker::Wide`]) against the `u64` path on the same compositions.
//!
//! A small composition fits one word; [`CompositionBuilder::word_space`] spreads its digits
//! over several words of a `Wide<4>` (a word closes when the next digit would take it past
//! the limit), so the multi-word code runs on models small enough to compare state by state.
//! The digit order is the same, so a tuple's wide packing orders like its `u64` packing:
//! every state, successor list, predecessor list and marking must agree after decoding, and
//! whole runs (counts, verdicts, witnesses) must be identical, on every visited set and path.

mod common;

use checker::{
    CheckError, Component, Composition, CompositionBuilder, Config, Model, Packed, Role,
    VisitedMode, Wide, largest_auto_bitmap_space,
};
use des::arbitrary::{Params, automaton};
use des::{Automaton, AutomatonBuilder, Event, StateId};
use proptest::prelude::*;

/// The composition of `automata` over states `S`, at most `limit` tuples per word.
fn build<S: Packed>(automata: &[Automaton], limit: Option<u64>) -> Composition<S> {
    let mut b = automata.iter().fold(CompositionBuilder::new(), |b, a| {
        b.automaton(a.clone(), Role::Other)
    });
    if let Some(l) = limit {
        b = b.word_space(l);
    }
    b.build_packed::<S>().expect("fits")
}

/// The smallest word limit (of a few) whose packing takes at most 4 words, and the wide
/// composition with it.
fn spread(automata: &[Automaton]) -> Composition<Wide<4>> {
    for limit in [8, 64, 4096] {
        let b = automata.iter().fold(CompositionBuilder::new(), |b, a| {
            b.automaton(a.clone(), Role::Other)
        });
        if b.word_space(limit).words().is_ok_and(|w| w <= 4) {
            return build(automata, Some(limit));
        }
    }
    build(automata, None)
}

/// Every state of the `u64` composition's index space against its wide packing.
fn same_on_every_state(automata: &[Automaton]) -> Result<(), TestCaseError> {
    let narrow: Composition = build(automata, None);
    agree_on_every_state(&narrow, &spread(automata)).map(|_| ())
}

/// Every state of `narrow`'s index space against `other`, the same composition packed
/// otherwise: the initial states, and per state the tuple, the successors and predecessors
/// (decoded, in order) and the marking agree. Returns `other`'s packing of every state, in
/// the order of `narrow`'s.
fn agree_on_every_state<S: Packed>(
    narrow: &Composition,
    other: &Composition<S>,
) -> Result<Vec<S>, TestCaseError> {
    let init: Vec<Vec<u32>> = narrow
        .initial_states()
        .iter()
        .map(|&s| narrow.decode(s))
        .collect();
    let init_o: Vec<Vec<u32>> = other
        .initial_states()
        .iter()
        .map(|&s| other.decode(s))
        .collect();
    prop_assert_eq!(init, init_o);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    let mut packed = Vec::with_capacity(narrow.space() as usize);
    for s in 0..narrow.space() {
        let t = narrow.decode(s);
        let w = other.encode(&t).expect("in range");
        prop_assert_eq!(other.decode(w), t);
        a.clear();
        b.clear();
        narrow.successors(s, &mut a);
        other.successors(w, &mut b);
        let a: Vec<(u32, Vec<u32>)> = a.iter().map(|&(l, t)| (l, narrow.decode(t))).collect();
        let b: Vec<(u32, Vec<u32>)> = b.iter().map(|&(l, t)| (l, other.decode(t))).collect();
        prop_assert_eq!(&a, &b, "successors of {}", s);
        pa.clear();
        pb.clear();
        prop_assert_eq!(
            narrow.predecessors(s, &mut pa),
            other.predecessors(w, &mut pb)
        );
        let pa: Vec<Vec<u32>> = pa.iter().map(|&t| narrow.decode(t)).collect();
        let pb: Vec<Vec<u32>> = pb.iter().map(|&t| other.decode(t)).collect();
        prop_assert_eq!(&pa, &pb, "predecessors of {}", s);
        prop_assert_eq!(narrow.is_marked(s), other.is_marked(w), "marking of {}", s);
        packed.push(w);
    }
    Ok(packed)
}

/// Everything a run reports, as text (times aside).
fn summary<M: Model>(model: &M, visited: VisitedMode, stored_graph: bool) -> String {
    let r = checker::Checker::new(model)
        .config(Config {
            threads: 2,
            visited,
            stored_graph,
            ..Config::default()
        })
        .nonblocking()
        .convergence(Vec::new())
        .run()
        .expect("runs");
    let show = |v: &checker::PropertyVerdict<M::State>| match v {
        des::Verdict::Violated(c) => format!("violated {c}"),
        other => format!("{}", other.holds()),
    };
    format!(
        "{} {} {} | {} | {} | {}",
        r.stats.states,
        r.stats.transitions,
        r.stats.depth,
        show(&r.deadlock),
        show(r.nonblocking.as_ref().expect("requested")),
        show(r.convergence.as_ref().expect("requested")),
    )
}

/// Whole runs: the `u64` composition on its bitmap (backward search) and on a hash set, the
/// wide one (several words: a hash set, the implicit searches, and the stored graph).
fn same_runs(automata: &[Automaton]) -> Result<(), TestCaseError> {
    let narrow: Composition = build(automata, None);
    let wide = spread(automata);
    let reference = summary(&narrow, VisitedMode::Dense, false);
    prop_assert_eq!(&summary(&narrow, VisitedMode::Sparse, false), &reference);
    prop_assert_eq!(&summary(&wide, VisitedMode::Auto, false), &reference);
    prop_assert_eq!(&summary(&wide, VisitedMode::Auto, true), &reference);
    // The wide type with one word: the bitmap again.
    let one: Composition<Wide<2>> = build(automata, None);
    prop_assert_eq!(one.words(), 1);
    prop_assert_eq!(&summary(&one, VisitedMode::Dense, false), &reference);
    Ok(())
}

/// [`CompositionBuilder::bit_fields`] against the mixed-radix packing of the same composition
/// (one word, and spread over several): they agree on every state of the index space
/// ([`agree_on_every_state`]), the packing is strictly increasing in the mixed-radix index (so
/// the state order is the same), and whole runs report the same.
fn same_with_bit_fields(automata: &[Automaton]) -> Result<(), TestCaseError> {
    let narrow: Composition = build(automata, None);
    let fields = automata
        .iter()
        .fold(CompositionBuilder::new().bit_fields(0), |b, a| {
            b.automaton(a.clone(), Role::Other)
        });
    prop_assert_eq!(fields.words().expect("fits"), 1);
    let bits: Composition = fields.build().expect("fits");
    // Bit fields in one word: the index space is a product of powers of two.
    prop_assert!(bits.space().is_power_of_two() && bits.space() >= narrow.space());
    let packed = agree_on_every_state(&narrow, &bits)?;
    prop_assert!(
        packed.windows(2).all(|w| w[0] < w[1]),
        "the packing keeps the order"
    );
    let reference = summary(&narrow, VisitedMode::Dense, false);
    prop_assert_eq!(&summary(&bits, VisitedMode::Dense, false), &reference);
    prop_assert_eq!(&summary(&bits, VisitedMode::Sparse, false), &reference);
    let spread_bits: Composition<Wide<4>> = automata
        .iter()
        .fold(
            CompositionBuilder::new().bit_fields(0).word_space(64),
            |b, a| b.automaton(a.clone(), Role::Other),
        )
        .build_packed()
        .expect("fits");
    prop_assert_eq!(&summary(&spread_bits, VisitedMode::Auto, false), &reference);
    Ok(())
}

/// `a` with unreachable sink states up to the next power of two (the power-of-two fast path).
fn padded(a: &Automaton) -> Automaton {
    let n = a.num_states().next_power_of_two();
    let mut b = AutomatonBuilder::new(a.name(), a.alphabet().clone());
    b.add_states(n);
    for q in 0..n {
        b.set_marked(
            StateId::new(q),
            q < a.num_states() && a.is_marked(StateId::new(q)),
        );
    }
    for &q in a.initial() {
        b.add_initial(q);
    }
    for (q, e, t) in a.transitions() {
        b.add_transition(q, e, t);
    }
    b.build()
}

fn pow2(deterministic: bool) -> impl Strategy<Value = Vec<Automaton>> {
    let params = if deterministic {
        Params::deterministic(6, 4)
    } else {
        Params::nondeterministic(6, 4)
    };
    proptest::collection::vec(automaton(params), 2..=6).prop_map(|v| v.iter().map(padded).collect())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn deterministic_compositions_agree(automata in common::automata(true, 50)) {
        same_on_every_state(&automata)?;
        same_runs(&automata)?;
    }

    #[test]
    fn nondeterministic_compositions_agree(automata in common::automata(false, 30)) {
        same_on_every_state(&automata)?;
        same_runs(&automata)?;
    }

    /// Every radix a power of two: grouped masks and precomputed changes, word by word.
    #[test]
    fn power_of_two_compositions_agree(automata in pow2(true)) {
        same_on_every_state(&automata)?;
        same_runs(&automata)?;
    }

    #[test]
    fn nondeterministic_power_of_two_compositions_agree(automata in pow2(false)) {
        same_on_every_state(&automata)?;
        same_runs(&automata)?;
    }

    /// Bit fields: digits read by shift and mask, the grouped masks over padded digits.
    #[test]
    fn bit_field_compositions_agree(automata in common::automata(true, 50)) {
        same_with_bit_fields(&automata)?;
    }

    #[test]
    fn nondeterministic_bit_field_compositions_agree(automata in common::automata(false, 30)) {
        same_with_bit_fields(&automata)?;
    }
}

/// A component of `2^31` states and one event that moves it to the next state.
struct Counter(&'static str, u32);

impl Component for Counter {
    fn name(&self) -> &str {
        self.0
    }
    fn num_states(&self) -> u32 {
        self.1
    }
    fn initial(&self) -> Vec<u32> {
        vec![0]
    }
    fn events(&self) -> Vec<Event> {
        vec![Event::controllable(format!("tick_{}", self.0))]
    }
    fn step(&self, own: u32, _global: &[u32], _event: usize, out: &mut Vec<u32>) {
        if own + 1 < self.num_states() {
            out.push(own + 1);
        }
    }
}

/// Counters of the given sizes (names `a`, `b`, ...), `bit_fields(above)` when given.
fn sized(sizes: &[u32], above: Option<u64>) -> CompositionBuilder {
    const NAMES: [&str; 4] = ["a", "b", "c", "d"];
    let b = match above {
        Some(above) => CompositionBuilder::new().bit_fields(above),
        None => CompositionBuilder::new(),
    };
    sizes.iter().zip(NAMES).fold(b, |b, (&size, name)| {
        b.component(Box::new(Counter(name, size)), Role::Other)
    })
}

/// `n` counters: two fit one word (2^62), so `n` of them take `ceil(n / 2)` words.
fn counters(n: usize) -> CompositionBuilder {
    const NAMES: [&str; 9] = ["a", "b", "c", "d", "e", "f", "g", "h", "i"];
    NAMES[..n]
        .iter()
        .fold(CompositionBuilder::new(), |b, &name| {
            b.component(Box::new(Counter(name, 1 << 31)), Role::Other)
        })
}

/// Bit fields pad the index space only beyond their threshold, or where the mixed-radix
/// packing takes more than one word: a composition small enough for a bitmap keeps its space.
#[test]
fn bit_fields_pad_only_beyond_their_threshold() {
    let space = |b: CompositionBuilder| b.build().expect("fits").space();
    assert_eq!(space(sized(&[3, 5], None)), 15);
    assert_eq!(space(sized(&[3, 5], Some(15))), 15);
    assert_eq!(space(sized(&[3, 5], Some(14))), 32);
    assert_eq!(space(sized(&[3, 5], Some(0))), 32);
    // Two words of mixed radix (25, then 5) are padded whatever the threshold (64, then 8).
    let spread = |above| {
        sized(&[5, 5, 5], above)
            .word_space(64)
            .build_packed::<Wide<2>>()
            .expect("fits")
            .space()
    };
    assert_eq!(spread(None), 25);
    assert_eq!(spread(Some(u64::MAX)), 64);
}

/// [`largest_auto_bitmap_space`] is the exploration's own rule: at that space
/// [`VisitedMode::Auto`] chooses a bitmap, one state more and it chooses the hash set.
#[test]
fn the_largest_auto_bitmap_space_is_where_auto_stops_choosing_a_bitmap() {
    let largest = largest_auto_bitmap_space(1);
    assert_eq!(largest, 1 << 28, "SMALL_BITMAP: 64 MiB of two bitmaps");
    let dense = |size: u64| {
        let model = sized(&[u32::try_from(size).expect("fits u32")], None)
            .build()
            .expect("fits");
        let report = model.checker().threads(1).max_states(Some(10)).run();
        report.expect("runs").stats.dense
    };
    assert!(dense(largest));
    assert!(!dense(largest + 1));
    // Beyond SMALL_BITMAP, 64 bytes per initial state, up to the default dense limit.
    assert_eq!(largest_auto_bitmap_space(1 << 22), 1 << 30);
    assert_eq!(largest_auto_bitmap_space(1 << 30), 1 << 31);
}

#[test]
fn a_model_too_wide_for_the_widest_state_gets_a_clear_error() {
    let sizes = ["2147483648"; 9].join(", ");
    let expected = CheckError::StateTooWide {
        words: 5,
        bits: 279,
        max_bits: 256,
        sizes: sizes.clone(),
    };
    assert_eq!(counters(9).words(), Err(expected.clone()));
    assert_eq!(
        counters(9).build_packed::<Wide<4>>().err(),
        Some(expected.clone())
    );
    assert_eq!(
        expected.to_string(),
        format!(
            "the packed state needs 5 words of 64 bits (279 bits of component state, sizes \
             {sizes}), more than the 256 bits of the state type"
        )
    );
    // Too wide for a narrower type than it needs.
    assert_eq!(
        counters(5).build_packed::<Wide<2>>().err(),
        Some(CheckError::StateTooWide {
            words: 3,
            bits: 155,
            max_bits: 128,
            sizes: ["2147483648"; 5].join(", "),
        })
    );
    assert!(matches!(
        counters(3).build(),
        Err(CheckError::IndexSpaceTooLarge { .. })
    ));
    // What fits builds, and steps across the words.
    assert_eq!(counters(8).words(), Ok(4));
    let m = counters(8).build_packed::<Wide<4>>().expect("fits 4 words");
    assert_eq!(m.words(), 4);
    assert_eq!(m.index_space(), None);
    let s0 = m.initial_states()[0];
    let mut out = Vec::new();
    m.successors(s0, &mut out);
    assert_eq!(out.len(), 8);
    for (k, &(_, t)) in out.iter().enumerate() {
        let mut want = vec![0u32; 8];
        want[k] = 1;
        assert_eq!(m.decode(t), want);
        assert_eq!((0..4).filter(|&w| t.word(w) != 0).count(), 1);
    }
    let last = m.encode(&[(1 << 31) - 1; 8]).expect("in range");
    assert_eq!(m.decode(last), vec![(1u32 << 31) - 1; 8]);
    assert!(last.word(3) > 0);
}
