//! The independent checker of `verify`'s certificates (issue 15; the format is
//! `docs/certificates.md`, what a checked certificate establishes is `SOUNDNESS.md`).
//!
//! A certificate claims that some closed-loop rows of obligation 6, or obligation 5 or 3, hold
//! for one design and formation of a scenario file. This crate reads it ([`read`]), rebuilds
//! the closed loop from the scenario with crate `formation` (its initial states, its successor
//! function `ClosedLoop::step`, its predicates; for the synthesized design, its plant under the
//! supervisor the certificate carries, [`supervised`]), and checks each condition below on its
//! own, one state at a time, single-threaded. It uses none of the engine's searches: no visited set, no
//! breadth-first search, no backward search, no cycle detection; only membership in the
//! certificate's sorted list.
//!
//! The conditions, each one function of [`conditions`]:
//! - the states are strictly increasing ([`read`] rejects any other list);
//! - every initial state is in the list;
//! - every successor of every listed state is in the list (with the previous one: the list
//!   holds every reachable state, an inductive invariant);
//! - `collision-free`: no listed state is a collision; `closed-loop-controllable`: no listed
//!   state has a supervisor disabling an uncontrollable event the plant offers;
//! - `deadlock-free`: every listed state has a successor;
//! - `nonblocking`: a state's distance is 0 exactly in the formation, and every other state has
//!   a successor whose distance is one less;
//! - `convergence`: along every transition leaving a state outside the formation, except a
//!   hover command's self-loop, the rank strictly decreases;
//! - `bisimilar` (obligation 5, a certificate of its own: pairs of the closed loop under the
//!   design's supervisors and the one flown with its local supervisors,
//!   `Design::decentralized`): every pair of initial states is listed, the two states of every
//!   listed pair are deterministic, enable the same events and agree on marking, and their
//!   successors under each event form a listed pair;
//! - `decomposable` (obligation 3, a certificate of its own: the triples of the direct test with
//!   their table of sets, for every pair's `K_C'` of the corrected design or `A_C` of the paper's
//!   or a file design, read through [`conditions::Decomposed`]; for an `A_C` in both projection
//!   forms, the quotient's classes computed here by a union-find, [`conditions::Classes`]): the
//!   conditions of [`check_decomposable`];
//! - the synthesized design: every initial state its certificate excludes is an initial state
//!   of the plant, and the rows' conditions above hold for the plant under the certificate's
//!   supervisor.

pub mod conditions;
pub mod supervised;

use std::io::Read as _;

use formation::certificate::{DesignFiles, sha256_hex};
pub use formation::certificate::{Header, MAGIC};
use formation::closedloop::{
    AnyClosedLoop, AnyDecentralized, ClosedLoop, Decentralized, Packed, all_safe_tuples,
};
use formation::corrected::Plan;
use formation::with_width;
use std::sync::Arc;

use conditions::Decomposed as _;
use des::Automaton;
use des::decompose::Agents;
use formation::closedloop::PairSupervisor;
use formation::design::paper::{Paper, pair_agents};
use formation::design::{Design, DesignName};
use formation::geometry::Geometry;
use formation::models::Names;
use formation::scenario::Scenario;
use formation::split::{self, KcPrime};
use formation::synthesis::NO_RANK;

/// A certificate, read.
#[derive(Clone, Debug)]
pub struct Certificate {
    /// What it claims.
    pub header: Header,
    /// The states, strictly increasing, each `header.width` words (in the order of the closed
    /// loop's packed state).
    pub states: Vec<u64>,
    /// Each state's distance to the formation, when `nonblocking` is claimed.
    pub distance: Option<Vec<u64>>,
    /// Each state's convergence rank, when `convergence` is claimed.
    pub rank: Option<Vec<u64>>,
    /// For obligation 5 (width 3 to 6), the state pairs' words, each pair `header.width` words
    /// (the centralized state, the decentralized closed loop's state, its local supervisors'
    /// word), strictly increasing (`states` is then empty).
    pub pairs: Vec<u64>,
    /// For obligation 3 (width 4), the triples (pair index, state of the pair's supervisor, the indices of
    /// the two projections' sets in `sets`), strictly increasing.
    pub triples: Vec<conditions::Triple>,
    /// For obligation 3, the sets of the supervisors' states, each strictly increasing.
    pub sets: Sets,
    /// For the synthesized design, the team supervisor's rank of each state.
    pub supervisor: Option<Vec<u32>>,
    /// For the synthesized design, the initial states its supervisor excludes, each
    /// `header.width` words.
    pub excluded: Vec<u64>,
    /// For a design from files, its templates, from the end of the body.
    pub design_files: Option<DesignFiles>,
}

/// What a certificate's entries are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// A closed loop's states (obligation 6).
    States,
    /// Obligation 5's state pairs.
    Pairs,
    /// Obligation 3's triples.
    Triples,
}

/// Obligation 3's table of sets of supervisor states, flat: set `i` is `states[ends[i - 1]..ends[i]]`
/// (indexing gives it as a slice).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Sets {
    states: Vec<u32>,
    ends: Vec<usize>,
}

impl Sets {
    /// Appends a set.
    pub fn push(&mut self, set: &[u32]) {
        self.states.extend_from_slice(set);
        self.ends.push(self.states.len());
    }

    /// The number of sets.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// Whether there is no set.
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// The sets in order.
    pub fn iter(&self) -> impl Iterator<Item = &[u32]> {
        (0..self.len()).map(|i| &self[i])
    }
}

impl std::ops::Index<usize> for Sets {
    type Output = [u32];
    fn index(&self, i: usize) -> &[u32] {
        let from = if i == 0 { 0 } else { self.ends[i - 1] };
        &self.states[from..self.ends[i]]
    }
}

/// Why a certificate is not valid: the condition that fails, where, and what was found.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{row}: {condition} fails{}: {detail}", state.as_ref().map(|s| format!(" at state {s}")).unwrap_or_default())]
pub struct Invalid {
    /// The rows (design / formation, and the obligation when one is at stake).
    pub row: String,
    /// The condition, by the name of its function in [`conditions`].
    pub condition: &'static str,
    /// The state at fault, named as the closed loop names it.
    pub state: Option<String>,
    /// What is wrong.
    pub detail: String,
}

/// Obligation 5's row, certified on its own (a certificate of width 3).
pub const BISIMILAR: &str = "bisimilar";

/// Obligation 3's row, certified on its own (width 4).
pub const DECOMPOSABLE: &str = "decomposable";

/// The closed-loop rows that may be certified together, in the order they are checked.
pub const ROWS: [&str; 5] = [
    "collision-free",
    "deadlock-free",
    "nonblocking",
    "convergence",
    "closed-loop-controllable",
];

/// Reads LEB128 numbers.
struct Numbers<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Numbers<'_> {
    fn next(&mut self) -> Option<u64> {
        let mut x = 0u64;
        for shift in (0..64).step_by(7) {
            let b = *self.bytes.get(self.at)?;
            self.at += 1;
            x |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(x);
            }
        }
        None
    }
}

/// Reads a certificate: the magic line, the header, and the compressed body, with the states
/// strictly increasing (`Err` with what is wrong: a malformed certificate is bad input, or, for
/// a list out of order, a condition that fails).
pub fn read(bytes: &[u8]) -> Result<Certificate, String> {
    let line = |from: usize| -> Result<(&str, usize), String> {
        let end = bytes[from..]
            .iter()
            .position(|&b| b == b'\n')
            .ok_or("the certificate ends before its header")?;
        let text = std::str::from_utf8(&bytes[from..from + end])
            .map_err(|_| "the header is not UTF-8".to_string())?;
        Ok((text, from + end + 1))
    };
    let (magic, at) = line(0)?;
    if magic != MAGIC {
        return Err(format!(
            "not a certificate (first line '{magic}', expected '{MAGIC}')"
        ));
    }
    let (json, at) = line(at)?;
    let header: Header =
        serde_json::from_str(json).map_err(|e| format!("the header is not valid: {e}"))?;
    let alone = |o: &str| -> Result<(), String> {
        if header.obligations != [o] || header.distance || header.rank {
            return Err(format!(
                "a certificate of width {} certifies '{o}' alone, with no distances or ranks",
                header.width
            ));
        }
        Ok(())
    };
    // What the entries are follows from the rows claimed: obligation 5's pairs (width 3),
    // obligation 3's triples (width 4) with their sets, or a closed loop's states (1 to 4
    // words each, as its packed states have).
    let kind = if header.obligations.iter().any(|o| o == BISIMILAR) {
        alone(BISIMILAR)?;
        Kind::Pairs
    } else if header.obligations.iter().any(|o| o == DECOMPOSABLE) {
        alone(DECOMPOSABLE)?;
        Kind::Triples
    } else {
        Kind::States
    };
    let expected = match kind {
        Kind::Pairs => (3..=6).contains(&header.width) && header.sets == 0,
        Kind::Triples => header.width == 4,
        Kind::States => (1..=4).contains(&header.width) && header.sets == 0,
    };
    if !expected {
        return Err(format!(
            "the header's width is {} with {} sets (1 to 4 for a closed loop's states, 3 to 6 \
             for obligation 5's pairs, 4 for obligation 3's triples with their sets)",
            header.width, header.sets
        ));
    }
    if let Some(o) = header
        .obligations
        .iter()
        .find(|o| kind == Kind::States && !ROWS.contains(&o.as_str()))
    {
        return Err(format!(
            "the header names an obligation that is not certified: '{o}'"
        ));
    }
    let mut body = Vec::new();
    flate2::read::ZlibDecoder::new(&bytes[at..])
        .read_to_end(&mut body)
        .map_err(|e| format!("the body does not decompress: {e}"))?;
    let mut numbers = Numbers {
        bytes: &body,
        at: 0,
    };
    let n = usize::try_from(header.states).map_err(|_| "too many states".to_string())?;
    let mut take = |what: &str| -> Result<u64, String> {
        numbers
            .next()
            .ok_or_else(|| format!("the body ends inside the {what}"))
    };
    // Each entry: its first word as the delta from the previous entry's, every other word as
    // the zigzag of its difference from the previous entry's same word.
    let width = header.width as usize;
    let mut words: Vec<u64> = Vec::with_capacity(n * width);
    let mut last = vec![0u64; width];
    let mut entry = vec![0u64; width];
    for i in 0..n {
        entry[0] = last[0].checked_add(take("states")?).ok_or_else(|| {
            format!("the states are not strictly increasing (state {i}: the deltas pass 2^64)")
        })?;
        for j in 1..width {
            let z = take("states")?;
            let diff = ((z >> 1) as i64) ^ -((z & 1) as i64);
            entry[j] = last[j].wrapping_add(diff as u64);
        }
        if i > 0 && entry <= last {
            return Err(format!(
                "the states are not strictly increasing (state {i})"
            ));
        }
        last.copy_from_slice(&entry);
        words.extend_from_slice(&entry);
    }
    let (mut states, mut pairs, mut triples) = (Vec::new(), Vec::new(), Vec::new());
    let entries = words.chunks_exact(width);
    match kind {
        Kind::Pairs => pairs = words,
        Kind::Triples => triples = entries.map(|e| (e[0], e[1], e[2], e[3])).collect(),
        Kind::States => states = words,
    }
    let mut list = |on: bool, what: &str| -> Result<Option<Vec<u64>>, String> {
        on.then(|| (0..n).map(|_| take(what)).collect()).transpose()
    };
    let distance = list(header.distance, "distances")?;
    let rank = list(header.rank, "ranks")?;
    let supervisor = list(header.supervisor, "supervisor's ranks")?
        .map(|l| {
            l.into_iter()
                .map(|x| u32::try_from(x).ok().filter(|&x| x != NO_RANK))
                .collect::<Option<Vec<u32>>>()
                .ok_or("a supervisor's rank is not below 2^32 - 1")
        })
        .transpose()?;
    let excluded = (0..header.excluded.saturating_mul(header.width))
        .map(|_| take("excluded states"))
        .collect::<Result<Vec<u64>, String>>()?;
    // Each set: its size, its first state as the (wrapping) delta from the previous set's
    // first, each further state as the delta from the previous one.
    let mut sets = Sets::default();
    let mut set: Vec<u32> = Vec::new();
    for i in 0..header.sets {
        let len = numbers.next().ok_or("the body ends inside the sets")?;
        let previous = set.first().copied().unwrap_or(0);
        set.clear();
        for j in 0..len {
            let x = numbers.next().ok_or("the body ends inside the sets")?;
            let x = if j == 0 {
                Some(u64::from(previous).wrapping_add(x))
            } else {
                (x > 0).then(|| u64::from(set[set.len() - 1]) + x)
            };
            set.push(
                x.and_then(|x| u32::try_from(x).ok())
                    .ok_or_else(|| format!("set {i} is not strictly increasing 32-bit states"))?,
            );
        }
        if set.is_empty() {
            return Err(format!("set {i} is empty"));
        }
        sets.push(&set);
    }
    if let Some(t) = triples
        .iter()
        .find(|t| t.2 >= header.sets || t.3 >= header.sets || t.1 > u64::from(u32::MAX))
    {
        return Err(format!(
            "a triple names a set or a state that is not there: {t:?}"
        ));
    }
    let design_files = match header.design_files {
        None => None,
        Some(sizes) => {
            let mut text = |n: u64| -> Result<String, String> {
                let bytes = (0..n)
                    .map(|_| {
                        let x = numbers
                            .next()
                            .ok_or("the body ends inside the design's files")?;
                        u8::try_from(x).map_err(|_| "the design's files are not bytes".to_string())
                    })
                    .collect::<Result<Vec<u8>, String>>()?;
                String::from_utf8(bytes).map_err(|_| "the design's files are not UTF-8".into())
            };
            let pair_supervisor = text(sizes.pair_supervisor)?;
            let follower_module = sizes.follower_module.map(&mut text).transpose()?;
            Some(DesignFiles {
                pair_supervisor,
                follower_module,
            })
        }
    };
    if numbers.at != body.len() {
        return Err("the body has bytes after its last rank".into());
    }
    Ok(Certificate {
        header,
        states,
        distance,
        rank,
        pairs,
        triples,
        sets,
        supervisor,
        excluded,
        design_files,
    })
}

/// The closed loop the certificate is about, rebuilt from the scenario file's bytes: `Err` when
/// the file is not the one certified or the design or formation is unknown (bad input).
pub fn closed_loop(cert: &Certificate, scenario: &[u8]) -> Result<AnyClosedLoop, String> {
    let (s, g) = scenario_geometry(cert, scenario)?;
    let synthesized = DesignName::from_word(&cert.header.design) == DesignName::Synthesized;
    if synthesized != cert.supervisor.is_some() {
        return Err(format!(
            "a certificate of the synthesized design carries its supervisor, and only such a \
             certificate does (design '{}', supervisor {})",
            cert.header.design,
            if cert.supervisor.is_some() {
                "present"
            } else {
                "absent"
            }
        ));
    }
    if synthesized {
        // The design's rows are on its plant under the certificate's supervisor.
        return AnyClosedLoop::plant(g.clone(), &all_safe_tuples(&g)).map_err(|e| e.to_string());
    }
    let design = design(cert, s, &g)?;
    design
        .closed_loop(g.clone(), &all_safe_tuples(&g))
        .map_err(|e| e.to_string())
}

/// The scenario and the geometry of the certified formation, from the scenario file's bytes:
/// `Err` when the file is not the one certified or has no such formation (bad input).
fn scenario_geometry(cert: &Certificate, scenario: &[u8]) -> Result<(Scenario, Geometry), String> {
    let h = &cert.header;
    if sha256_hex(scenario) != h.scenario_sha256 {
        return Err(format!(
            "{} is not the scenario file certified (its SHA-256 differs)",
            h.scenario
        ));
    }
    let text = std::str::from_utf8(scenario).map_err(|_| "the scenario is not UTF-8")?;
    let s = Scenario::parse(text).map_err(|e| format!("{}: {e}", h.scenario))?;
    let f = s
        .formations
        .iter()
        .find(|f| f.name == h.formation)
        .ok_or_else(|| format!("{} has no formation '{}'", h.scenario, h.formation))?;
    let g = s.geometry(f).map_err(|e| e.to_string())?;
    Ok((s, g))
}

/// The certified design: a built-in one, or a design from files rebuilt from the automata
/// embedded in the header (bad input when they are missing or do not read as its templates).
fn design(cert: &Certificate, mut s: Scenario, g: &Geometry) -> Result<Arc<dyn Design>, String> {
    let h = &cert.header;
    let name = DesignName::from_word(&h.design);
    if name.builtin().is_none() {
        let files = cert.design_files.as_ref().ok_or_else(|| {
            format!(
                "design '{}' is a design from files and the certificate does not embed them",
                h.design
            )
        })?;
        let d = files
            .design(&h.design, g.partition())
            .map_err(|e| format!("the design '{}' embedded: {e}", h.design))?;
        s.attach(&h.design, Paper::from_files(d))
            .map_err(|e| e.to_string())?;
    }
    s.design(&name).map_err(|e| e.to_string())
}

/// The pair supervisors of an obligation-3 certificate, rebuilt from the scenario file.
pub enum PairSupervisors {
    /// The corrected design: each pair's `K_C'` is built from the formation's geometry.
    Corrected(Geometry),
    /// A design whose pair supervisors are automata (the paper's `A_C`, or a design from
    /// files'): each pair's, in pair order, with the followers as its agents.
    Automata(Vec<((usize, usize), Automaton, Agents)>),
}

/// The pair supervisors whose decomposition an obligation-3 certificate claims (bad input when
/// the file is not the one certified, or the design has no pair supervisors to decompose).
pub fn pair_supervisors(cert: &Certificate, scenario: &[u8]) -> Result<PairSupervisors, String> {
    let (s, g) = scenario_geometry(cert, scenario)?;
    match DesignName::from_word(&cert.header.design) {
        DesignName::Corrected if cert.header.quotient => {
            return Err("the corrected design's K_C' has no quotient form to certify".into());
        }
        DesignName::Corrected => return Ok(PairSupervisors::Corrected(g)),
        DesignName::Synthesized => {
            return Err("obligation 3 is not certified for the synthesized design".into());
        }
        _ => {}
    }
    if !cert.header.quotient {
        return Err(format!(
            "a certificate of design '{}''s obligation 3 carries both projection forms \
             (header 'quotient')",
            cert.header.design
        ));
    }
    let d = design(cert, s, &g)?;
    let none = || {
        format!(
            "design '{}' has no pair supervisors whose decomposition is certified",
            cert.header.design
        )
    };
    let names = Names::new(g.followers());
    let pairs = formation::design::pairs(g.followers());
    let supervisors = d.pair_supervisors(&g).ok_or_else(none)?;
    let mut out = Vec::new();
    for ((k, l), sup) in pairs.into_iter().zip(supervisors) {
        let PairSupervisor::Centralized(kc) = sup else {
            return Err(none());
        };
        let agents = pair_agents(&names, g.partition(), (k, l), &kc).map_err(|e| e.to_string())?;
        out.push(((k, l), kc, agents));
    }
    Ok(PairSupervisors::Automata(out))
}

/// Checks the conditions of obligation 3's certificate for every pair of followers, in pair
/// order; the first that fails is the answer.
pub fn check_decomposable(
    cert: &Certificate,
    supervisors: &PairSupervisors,
) -> Result<(), Invalid> {
    let h = &cert.header;
    let row = |name: &str| {
        format!("{} / {} {DECOMPOSABLE} {name}", h.design, h.formation)
            .trim_end()
            .to_string()
    };
    let count = match supervisors {
        PairSupervisors::Corrected(g) => formation::design::pairs(g.followers()).len(),
        // The observer form's part of each pair, then the quotient form's.
        PairSupervisors::Automata(v) => 2 * v.len(),
    };
    if let Some(t) = cert.triples.iter().find(|t| t.0 >= count as u64) {
        return Err(Invalid {
            row: row(""),
            condition: "contains_every_root",
            state: None,
            detail: format!("a triple names pair {}, of {count}", t.0),
        });
    }
    let triples = |i: usize| {
        let from = cert.triples.partition_point(|t| t.0 < i as u64);
        let to = cert.triples.partition_point(|t| t.0 <= i as u64);
        &cert.triples[from..to]
    };
    match supervisors {
        PairSupervisors::Corrected(g) => {
            for (i, (k, l)) in formation::design::pairs(g.followers())
                .into_iter()
                .enumerate()
            {
                let plan = Plan::new(g, k, l);
                let Some(kc) = KcPrime::new(g, &plan, k, l) else {
                    return Err(Invalid {
                        row: row(&format!("K_C'{}{}", k + 1, l + 1)),
                        condition: "contains_every_root",
                        state: None,
                        detail: "the partition has too many regions for K_C'".into(),
                    });
                };
                let pair = conditions::CorrectedPair::new(&kc, (k, l));
                let roots: Vec<u32> = split::roots(g, k, l)
                    .into_iter()
                    .map(|(rk, rl)| kc.root(rk, rl))
                    .collect();
                check_pair(&pair, triples(i), &cert.sets, &roots)
                    .map_err(|c| c.at(row(&pair.name())))?;
            }
        }
        PairSupervisors::Automata(v) => {
            for (i, (_, kc, agents)) in v.iter().enumerate() {
                let pair = conditions::AutomatonPair::new(kc, agents);
                let roots: Vec<u32> = kc.initial().iter().map(|q| q.as_u32()).collect();
                check_pair(&pair, triples(i), &cert.sets, &roots)
                    .map_err(|c| c.at(row(&format!("{} (observer)", pair.name()))))?;
                check_quotient(&pair, triples(v.len() + i), &cert.sets, &roots)
                    .map_err(|c| c.at(row(&format!("{} (quotient)", pair.name()))))?;
            }
        }
    }
    Ok(())
}

/// Obligation 3's conditions for one pair's `A_C` in the quotient form, from its `roots`, in
/// order: a bisimulation between `A_C` and the team of its quotients, whose states the sets
/// are (its classes), and which may step nondeterministically.
fn check_quotient(
    kc: &conditions::AutomatonPair,
    triples: &[conditions::Triple],
    sets: &Sets,
    roots: &[u32],
) -> Result<(), Failure> {
    use conditions::*;
    let split = Split::new(kc, triples, sets);
    let classes = Classes::new(kc);
    every_event_observed(&split)?;
    for &root in roots {
        contains_the_quotient_root(&split, root)?;
    }
    sets_are_the_quotient_classes(&split, &classes)?;
    joint_implies_global(&split)?;
    global_implies_joint(&split)?;
    closed_under_quotient_steps(&split, &classes)
}

/// Obligation 3's conditions for one pair's supervisor `kc` from its `roots`, in order.
fn check_pair<D: conditions::Decomposed>(
    kc: &D,
    triples: &[conditions::Triple],
    sets: &Sets,
    roots: &[u32],
) -> Result<(), Failure> {
    use conditions::*;
    let split = Split::new(kc, triples, sets);
    every_event_observed(&split)?;
    contains_every_root(&split, roots)?;
    sets_hold_the_state_and_are_closed(&split)?;
    joint_implies_global(&split)?;
    closed_under_projected_steps(&split)
}

/// The decentralized closed loop that the design's obligation 5 flies against `cl` (bad input
/// when the design flies none).
pub fn decentralized(
    cert: &Certificate,
    cl: &ClosedLoop,
    scenario: &[u8],
) -> Result<AnyDecentralized, String> {
    let h = &cert.header;
    let (s, g) = scenario_geometry(cert, scenario)?;
    match design(cert, s, &g)?.decentralized(cl) {
        Some(d) => d.map_err(|e| e.to_string()),
        None => Err(format!(
            "design '{}' flies no decentralized closed loop for obligation 5",
            h.design
        )),
    }
}

/// The certificate's pairs as pairs of the centralized closed loop's state and the
/// decentralized one's (`S`, then its local supervisors' word): `Err` with what is wrong when
/// the certificate's width is not `S::WORDS + 2`.
pub fn pairs<S: Packed>(cert: &Certificate) -> Result<Vec<conditions::Pair<S>>, String> {
    let width = S::WORDS + 2;
    if cert.header.width != width as u64 {
        return Err(format!(
            "the certificate's pairs have {} words, the closed loops' {width}",
            cert.header.width
        ));
    }
    Ok(cert
        .pairs
        .chunks_exact(width)
        .map(|w| (w[0], (from_words(&w[1..=S::WORDS]), w[width - 1])))
        .collect())
}

/// Checks the conditions of obligation 5's certificate (its pairs `set`, [`pairs`]) on the
/// centralized closed loop `cl` and the decentralized one, in order; the first that fails is
/// the answer.
pub fn check_bisimilar<S: Packed>(
    cert: &Certificate,
    set: &[conditions::Pair<S>],
    cl: &ClosedLoop,
    decentral: &Decentralized<S>,
) -> Result<(), Invalid> {
    use conditions::*;
    let h = &cert.header;
    let ls = Lockstep::new(cl, decentral);
    let fail = |c: Failure| Invalid {
        row: format!("{} / {} {BISIMILAR}", h.design, h.formation),
        condition: c.condition,
        state: c.state,
        detail: c.detail,
    };
    contains_every_initial_pair(&ls, set).map_err(fail)?;
    pairs_agree(&ls, set).map_err(fail)?;
    closed_under_lockstep(&ls, set).map_err(fail)
}

/// The words of `cl`'s packed states.
fn closed_loop_words<S: Packed>(_: &ClosedLoop<S>) -> u64 {
    S::WORDS as u64
}

/// The certificate's states as `S`s (each `S::WORDS` words of the list, in order).
fn packed<S: Packed>(words: &[u64]) -> Vec<S> {
    words.chunks_exact(S::WORDS).map(from_words).collect()
}

/// The state whose words in order are `w` (`S::WORDS` of them).
fn from_words<S: Packed>(w: &[u64]) -> S {
    let mut s = S::default();
    for (i, &x) in w.iter().enumerate() {
        s.add(i, x);
    }
    s
}

/// Checks every condition of the certificate's claims on `cl` (module documentation), in
/// order; the first that fails is the answer. The certificate's states have `S::WORDS` words.
/// For the synthesized design, `cl` is the plant, checked under the certificate's supervisor
/// from the initial states it does not exclude ([`supervised`]).
pub fn check<S: Packed>(cert: &Certificate, cl: &ClosedLoop<S>) -> Result<(), Invalid> {
    let set = packed::<S>(&cert.states);
    let Some(ranks) = &cert.supervisor else {
        return check_system(cert, cl, &set);
    };
    let h = &cert.header;
    let fail = |c: Failure| Invalid {
        row: format!("{} / {}", h.design, h.formation),
        condition: c.condition,
        state: c.state,
        detail: c.detail,
    };
    let excluded = packed::<S>(&cert.excluded);
    conditions::excluded_are_initial_states(cl, &excluded).map_err(fail)?;
    check_system(
        cert,
        &supervised::Supervised::new(cl, &set, ranks, &excluded),
        &set,
    )
}

/// [`check`] on the system `cl`, the certificate's states being `set`.
fn check_system<S: Packed>(
    cert: &Certificate,
    cl: &impl conditions::System<S>,
    set: &[S],
) -> Result<(), Invalid> {
    use conditions::*;
    let h = &cert.header;
    let row = |o: Option<&str>| match o {
        Some(o) => format!("{} / {} {o}", h.design, h.formation),
        None => format!("{} / {}", h.design, h.formation),
    };
    let claims = |o: &str| h.obligations.iter().any(|x| x == o);
    let fail = |o: Option<&str>, c: Failure| Invalid {
        row: row(o),
        condition: c.condition,
        state: c.state,
        detail: c.detail,
    };
    // What each listed state must be on its own first, then the set's closure, then the
    // ranks.
    contains_every_initial_state(cl, set).map_err(|c| fail(None, c))?;
    if claims("collision-free") {
        no_collision(cl, set).map_err(|c| fail(Some("collision-free"), c))?;
    }
    if claims("closed-loop-controllable") {
        no_disabled_uncontrollable(cl, set)
            .map_err(|c| fail(Some("closed-loop-controllable"), c))?;
    }
    if claims("deadlock-free") {
        every_state_has_a_successor(cl, set).map_err(|c| fail(Some("deadlock-free"), c))?;
    }
    closed_under_successors(cl, set).map_err(|c| fail(None, c))?;
    if claims("nonblocking") {
        let d = cert.distance.as_deref().ok_or_else(|| {
            fail(
                Some("nonblocking"),
                Failure::missing("distance_decreases", "distances"),
            )
        })?;
        distance_decreases(cl, set, d).map_err(|c| fail(Some("nonblocking"), c))?;
    }
    if claims("convergence") {
        let r = cert.rank.as_deref().ok_or_else(|| {
            fail(
                Some("convergence"),
                Failure::missing("rank_decreases", "ranks"),
            )
        })?;
        rank_decreases(cl, set, r).map_err(|c| fail(Some("convergence"), c))?;
    }
    Ok(())
}

/// A condition that fails: its name, the state, and what is wrong.
#[derive(Clone, Debug)]
pub struct Failure {
    /// The condition's function name.
    pub condition: &'static str,
    /// The state at fault, named as the closed loop names it.
    pub state: Option<String>,
    /// What is wrong.
    pub detail: String,
}

impl Failure {
    /// The failure as the verdict on `row`.
    fn at(self, row: String) -> Invalid {
        Invalid {
            row,
            condition: self.condition,
            state: self.state,
            detail: self.detail,
        }
    }

    fn missing(condition: &'static str, what: &str) -> Self {
        Self {
            condition,
            state: None,
            detail: format!("the certificate has no {what}"),
        }
    }
}

/// The outcome of checking one certificate file.
#[derive(Debug)]
pub enum Outcome {
    /// Every condition holds: the header's rows are certified (states checked).
    Valid(Header),
    /// A condition fails.
    Invalid(Invalid),
}

/// Checks the certificate `bytes`, reading the scenario file it names with `read_scenario`
/// (the caller's IO): `Err` for bad input (not a certificate, a different or missing scenario
/// file), else the outcome.
pub fn check_bytes(
    bytes: &[u8],
    read_scenario: impl Fn(&str) -> Result<Vec<u8>, String>,
) -> Result<Outcome, String> {
    let cert = match read(bytes) {
        Ok(c) => c,
        // A list out of order is a claim that fails, not bad input.
        Err(e) if e.starts_with("the states are not strictly increasing") => {
            return Ok(Outcome::Invalid(Invalid {
                row: "the certificate".into(),
                condition: "states_strictly_increasing",
                state: None,
                detail: e,
            }));
        }
        Err(e) => return Err(e),
    };
    let scenario = read_scenario(&cert.header.scenario)?;
    if cert.header.obligations == [DECOMPOSABLE] {
        let supervisors = pair_supervisors(&cert, &scenario)?;
        return Ok(match check_decomposable(&cert, &supervisors) {
            Ok(()) => Outcome::Valid(cert.header),
            Err(i) => Outcome::Invalid(i),
        });
    }
    let any = closed_loop(&cert, &scenario)?;
    let checked = if cert.header.obligations == [BISIMILAR] {
        let AnyClosedLoop::Narrow(cl) = &any else {
            return Err("obligation 5 is certified on closed loops of 64-bit states only".into());
        };
        with_width!(&decentralized(&cert, cl, &scenario)?, d => {
            check_bisimilar(&cert, &pairs(&cert)?, cl, d)
        })
    } else {
        with_width!(&any, cl => {
            if cert.header.width != closed_loop_words(cl) {
                return Err(format!(
                    "the certificate's states have {} words, the closed loop's {}",
                    cert.header.width,
                    closed_loop_words(cl)
                ));
            }
            check(&cert, cl)
        })
    };
    Ok(match checked {
        Ok(()) => Outcome::Valid(cert.header),
        Err(i) => Outcome::Invalid(i),
    })
}

/// Checks every `*.cert` file of `dir` in name order: [`run_paths`] of `dir` alone.
pub fn run_dir(dir: &std::path::Path, out: &mut dyn std::io::Write) -> Result<bool, String> {
    run_paths(&[dir], out)
}

/// The certificates `paths` name: a directory names its `*.cert` files in name order, any other
/// path names itself. Errors (naming the path): one that cannot be read, a directory without a
/// certificate.
fn certificates(paths: &[&std::path::Path]) -> Result<Vec<std::path::PathBuf>, String> {
    let mut all = Vec::new();
    for &path in paths {
        let meta = std::fs::metadata(path).map_err(|e| format!("{}: {e}", path.display()))?;
        if !meta.is_dir() {
            all.push(path.to_path_buf());
            continue;
        }
        let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "cert"))
            .collect();
        if files.is_empty() {
            return Err(format!("{}: no certificate (*.cert)", path.display()));
        }
        files.sort();
        all.extend(files);
    }
    Ok(all)
}

/// Checks the certificates `paths` name (each a certificate file, or a directory standing for
/// its `*.cert` files in name order), reading the scenario files they name relative to the
/// current directory, and prints one line per certificate to `out`: `Ok(true)` when every one
/// is valid, `Ok(false)` when one is not, `Err` (naming the file) for bad input (checked before
/// anything is printed: no certificate, an unreadable one, a missing or different scenario
/// file).
pub fn run_paths(paths: &[&std::path::Path], out: &mut dyn std::io::Write) -> Result<bool, String> {
    let files = certificates(paths)?;
    let mut lines = Vec::new();
    let mut all = true;
    for f in &files {
        let bytes = std::fs::read(f).map_err(|e| format!("{}: {e}", f.display()))?;
        let outcome = check_bytes(&bytes, |s| {
            std::fs::read(s).map_err(|e| format!("the scenario file {s}: {e}"))
        })
        .map_err(|e| format!("{}: {e}", f.display()))?;
        lines.push(match outcome {
            Outcome::Valid(h) => format!(
                "valid    {}: {} / {}: {} ({} {}{})",
                f.display(),
                h.design,
                h.formation,
                h.obligations.join(", "),
                h.states,
                match h.obligations.first().map(String::as_str) {
                    Some(BISIMILAR) => "state pairs",
                    Some(DECOMPOSABLE) => "triples",
                    _ => "states",
                },
                if h.supervisor {
                    format!(
                        ", under the supervisor it carries, from every initial state but {} \
                         excluded",
                        h.excluded
                    )
                } else if h.quotient {
                    ", observer and quotient projections".to_string()
                } else {
                    String::new()
                }
            ),
            Outcome::Invalid(i) => {
                all = false;
                format!("INVALID  {}: {i}", f.display())
            }
        });
    }
    for l in lines {
        writeln!(out, "{l}").map_err(|e| e.to_string())?;
    }
    Ok(all)
}
