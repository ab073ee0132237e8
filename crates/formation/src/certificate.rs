//! Certificates of the closed-loop rows of obligation 6 and of obligation 5 (issue 15; the
//! format is `docs/certificates.md`): what `verify --certificates` writes for a design and
//! formation whose rows hold, so that crate `certify` can establish them again without the
//! engine's searches.
//!
//! A certificate is one header line naming the format, then one JSON line ([`Header`]: the
//! scenario file and its SHA-256, the design, the formation, the rows it certifies and the
//! counts), then a zlib stream of LEB128 numbers ([`encode_entries`]):
//! - for obligation 6 ([`fn@write`]), the reachable states of the closed loop in increasing order
//!   as deltas, then, when `nonblocking` is certified, each state's distance to the formation,
//!   then, when `convergence` is, each state's convergence rank, in the states' order; the
//!   states and ranks come from [`checker::evidence`]; for the synthesized design
//!   ([`write_synthesized`]), on its plant under the team supervisor, the supervisor's rank of
//!   every state follows, then the initial states it excludes;
//! - for obligation 5 ([`write_bisimilar`]), the pairs of the centralized closed loop's state
//!   and the decentralized one's (its closed loop's words, then its local supervisors' word:
//!   three to six words), in increasing order; they come from
//!   [`checker::lockstep::lockstep_relation`], the lockstep of the row itself.

use std::io::{Read as _, Write as _};

use checker::Packed;
use checker::evidence::evidence;
use checker::lockstep::lockstep_relation;
use serde::{Deserialize, Serialize};
use sha2::Digest as _;

use des::Automaton;

use crate::closedloop::{ClosedLoop, Decentralized};
use crate::corrected::Plan;
use crate::design::file::{FileDesign, Kind, Template};
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::obligation::Obligation;
use crate::partition::Partition;
use crate::split;
use crate::synthesis::Synthesized;

/// The first line of every certificate (the format and its version).
pub const MAGIC: &str = "aviary-certificate 1";

/// The certificate's header (its second line, JSON).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// The scenario file, as `verify` was given it.
    pub scenario: String,
    /// The SHA-256 of the scenario file's bytes, lowercase hex.
    pub scenario_sha256: String,
    /// The design.
    pub design: String,
    /// The formation.
    pub formation: String,
    /// The rows certified, by obligation name (those of [`Obligation::CLOSED_LOOP`] that hold).
    pub obligations: Vec<String>,
    /// The number of states.
    pub states: u64,
    /// Whether the distances to the formation follow the states (`nonblocking`).
    pub distance: bool,
    /// Whether the convergence ranks follow (`convergence`).
    pub rank: bool,
    /// The words of each entry of the list: 1 to 4 for the states of a closed loop (obligation
    /// 6: its packed state's words), 3 to 6 for the state pairs of obligation 5 (the
    /// centralized closed loop's state, then the decentralized closed loop's words and its local
    /// supervisors' word), 4 for obligation 3's triples. Written only when it is not 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub width: u64,
    /// For obligation 3 (width 4): the number of sets of supervisor states in the table that
    /// follows the entries. Written only when it is not 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub sets: u64,
    /// For the synthesized design: the team supervisor's rank of every state follows the
    /// states' other lists, and the initial states it excludes end the list of numbers before
    /// any design files. Written only when it is set.
    #[serde(default, skip_serializing_if = "is_false")]
    pub supervisor: bool,
    /// For the synthesized design: the number of initial states the supervisor excludes (from
    /// which no supervisor exists, the `synthesis` row says). Written only when it is not 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub excluded: u64,
    /// For obligation 3 of a design whose pair supervisors are automata: the triples of the
    /// quotient form follow those of the observer form, each with its pair's index plus the
    /// number of pairs. Written only when it is set.
    #[serde(default, skip_serializing_if = "is_false")]
    pub quotient: bool,
    /// For a design from files (issue 17): the sizes in bytes of its templates, which end the
    /// body, so that the certificate is checked against them. Written only for such a design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_files: Option<Embedded>,
}

/// The sizes of a design from files' templates at the end of a certificate's body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Embedded {
    /// The pair supervisor's, in bytes.
    pub pair_supervisor: u64,
    /// The follower module's, when the design has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follower_module: Option<u64>,
}

/// The automata of a design from files, embedded in its certificates: each template as it was
/// read, in the JSON form of `des::format::json`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DesignFiles {
    /// The pair supervisor's template.
    pub pair_supervisor: String,
    /// The follower module's template, when the design has one.
    pub follower_module: Option<String>,
}

impl DesignFiles {
    /// The templates of `design`.
    pub fn of(design: &FileDesign) -> Self {
        Self {
            pair_supervisor: des::format::json::write(design.pair.automaton()),
            follower_module: design
                .module
                .as_ref()
                .map(|m| des::format::json::write(m.automaton())),
        }
    }

    /// The design `name` they describe on partition `p` (`Err` with what is wrong).
    pub fn design(&self, name: &str, p: &Partition) -> Result<FileDesign, String> {
        let template = |text: &str, kind: Kind| -> Result<Template, String> {
            let a = des::format::json::parse(text).map_err(|e| e.to_string())?;
            Template::new(kind, a, p).map_err(|e| e.message)
        };
        let pair = template(&self.pair_supervisor, Kind::Pair)?;
        let module = self
            .follower_module
            .as_deref()
            .map(|m| template(m, Kind::Module))
            .transpose()?;
        FileDesign::new(name, pair, module).map_err(|e| e.message)
    }
}

/// The certificate `bytes` (as this module writes them) with `files` embedded: their sizes in
/// the header, their bytes at the end of the body, one LEB128 number per byte (a design from
/// files' rows).
pub fn embed(bytes: &[u8], files: &DesignFiles) -> Vec<u8> {
    let first = bytes
        .iter()
        .position(|&b| b == b'\n')
        .expect("the magic line")
        + 1;
    let second = first
        + bytes[first..]
            .iter()
            .position(|&b| b == b'\n')
            .expect("the header line");
    let mut header: Header =
        serde_json::from_slice(&bytes[first..second]).expect("a header this module wrote");
    let mut body = Vec::new();
    flate2::read::ZlibDecoder::new(&bytes[second + 1..])
        .read_to_end(&mut body)
        .expect("a body this module wrote");
    let texts = [Some(&files.pair_supervisor), files.follower_module.as_ref()];
    for text in texts.iter().flatten() {
        for &b in text.as_bytes() {
            leb128(&mut body, u64::from(b));
        }
    }
    header.design_files = Some(Embedded {
        pair_supervisor: files.pair_supervisor.len() as u64,
        follower_module: files.follower_module.as_ref().map(|m| m.len() as u64),
    });
    framed(&header, &body)
}

/// The magic line, `header` and the compressed `body`.
fn framed(header: &Header, body: &[u8]) -> Vec<u8> {
    let mut out = format!(
        "{MAGIC}\n{}\n",
        serde_json::to_string(header).expect("a header serializes")
    )
    .into_bytes();
    let mut z = flate2::write::ZlibEncoder::new(&mut out, flate2::Compression::best());
    z.write_all(body)
        .and_then(|()| z.finish().map(|_| ()))
        .expect("compressing into memory does not fail");
    out
}

fn is_false(x: &bool) -> bool {
    !*x
}

fn is_zero(x: &u64) -> bool {
    *x == 0
}

fn one() -> u64 {
    1
}

fn is_one(x: &u64) -> bool {
    *x == 1
}

/// Obligation 5, certified alone by a relation of state pairs (width 3 to 6); the other
/// certificates are of the closed-loop rows of obligation 6 (a reachable set, with ranks) and
/// of obligation 3 ([`SPLIT`]).
pub const RELATION: Obligation = Obligation::Bisimilar;

/// Obligation 3, certified alone by the triples of the direct test (width 4): the corrected
/// design's ([`write_decomposable`]), the paper's and a file design's
/// ([`write_decomposable_automata`]).
pub const SPLIT: Obligation = Obligation::Decomposable;

impl Header {
    /// The header of a certificate of `obligations` for `design` on `formation` of the scenario
    /// file `source` (its path as given and its bytes); the counts, flags and width are set by
    /// [`encode_entries`].
    fn of(
        (scenario, bytes): (&str, &[u8]),
        design: &str,
        formation: &str,
        obligations: Vec<String>,
    ) -> Self {
        Self {
            scenario: scenario.to_string(),
            scenario_sha256: sha256_hex(bytes),
            design: design.to_string(),
            formation: formation.to_string(),
            obligations,
            states: 0,
            distance: false,
            rank: false,
            width: 1,
            sets: 0,
            supervisor: false,
            excluded: 0,
            quotient: false,
            design_files: None,
        }
    }
}

/// A thread pool of `config.threads` threads, for the searches that write certificates.
fn pool(config: &checker::Config) -> Result<rayon::ThreadPool, FormationError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| FormationError::Parameter(format!("no thread pool: {e}")))
}

/// The SHA-256 of `bytes`, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Appends `x` as LEB128.
fn leb128(out: &mut Vec<u8>, mut x: u64) {
    loop {
        let byte = (x & 0x7f) as u8;
        x >>= 7;
        if x == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// The certificate of the rows `holds` (closed-loop obligations that hold) of `cl`, the closed
/// loop of `design` on `formation` of the scenario file `scenario` (its path as given and its
/// bytes). The evidence is found again by the engine under `config` (its thread count and
/// budgets; the rows' verdicts do not depend on them). An error when the evidence does not
/// bear out a row the engine reported as holding.
pub fn write<S: Packed>(
    cl: &ClosedLoop<S>,
    source: (&str, &[u8]),
    design: &str,
    formation: &str,
    holds: &[Obligation],
    config: &checker::Config,
) -> Result<Vec<u8>, FormationError> {
    let found = Found::of(cl, &cl.hover_labels(), (design, formation), holds, config)?;
    let header = Header::of(source, design, formation, found.certified.clone());
    Ok(found.encode(header, &[]))
}

/// The certificate of the rows `holds` of the synthesized design on `formation`: those of
/// [`fn@write`] for the plant under the team supervisor, with the supervisor itself (its rank of
/// every listed state: with the plant's successor function, that is the supervised closed loop,
/// [`crate::synthesis::convergent_rule`]) and the initial states it excludes.
pub fn write_synthesized<S: Packed>(
    team: &Synthesized<S>,
    source: (&str, &[u8]),
    formation: &str,
    holds: &[Obligation],
    config: &checker::Config,
) -> Result<Vec<u8>, FormationError> {
    let design = "synthesized";
    let plant = team.plant();
    let syn = team.synthesis();
    let found = Found::of(
        &team.closed_loop(),
        &plant.hover_labels(),
        (design, formation),
        holds,
        config,
    )?;
    let mut tail = Vec::with_capacity(found.order.len());
    for &i in &found.order {
        let r = syn.rank(found.states[i]);
        if r == crate::synthesis::NO_RANK {
            return Err(FormationError::Parameter(format!(
                "no certificate for {design} / {formation}: the supervised closed loop reaches a \
                 state outside the supervisor's domain: {}",
                plant.describe(found.states[i])
            )));
        }
        tail.push(u64::from(r));
    }
    let mut excluded: Vec<Vec<u64>> = syn
        .excluded(checker::synthesis::Supervisor::Convergent)
        .into_iter()
        .map(|s| words(&s))
        .collect();
    excluded.sort_unstable();
    tail.extend(excluded.iter().flatten());
    let mut header = Header::of(source, design, formation, found.certified.clone());
    header.supervisor = true;
    header.excluded = excluded.len() as u64;
    Ok(found.encode(header, &tail))
}

/// A state's words in order (the certificate's order of states of any width).
fn words<S: Packed>(s: &S) -> Vec<u64> {
    (0..S::WORDS).map(|w| s.word(w)).collect()
}

/// The evidence of a closed loop's rows, found again by the engine, in the certificate's order.
struct Found<S> {
    /// The rows certified, by name.
    certified: Vec<String>,
    /// The reachable states, as the engine sorted them.
    states: Vec<S>,
    /// The certificate's order of `states`: by their words in order (which need not be the
    /// order `Packed` states compare in).
    order: Vec<usize>,
    /// Each state's distance to the formation (`nonblocking`), in `states`' order.
    distance: Option<Vec<u32>>,
    /// Each state's convergence rank (`convergence`), in `states`' order.
    rank: Option<Vec<u32>>,
}

impl<S: Packed> Found<S> {
    /// The evidence of `model`'s rows `holds` (`hover`: its self-loops exempt from convergence),
    /// an error naming `design / formation` when it does not bear out a row.
    fn of<M: checker::Model<State = S>>(
        model: &M,
        hover: &[u32],
        (design, formation): (&str, &str),
        holds: &[Obligation],
        config: &checker::Config,
    ) -> Result<Self, FormationError> {
        let certified: Vec<Obligation> = Obligation::CLOSED_LOOP
            .into_iter()
            .filter(|o| holds.contains(o))
            .collect();
        let distance = certified.contains(&Obligation::Nonblocking);
        let rank = certified.contains(&Obligation::Convergence);
        let e = evidence(model, hover, distance || rank, config)?;
        let missing = |what: &str| {
            FormationError::Parameter(format!("no certificate for {design} / {formation}: {what}"))
        };
        if let Some(why) = &e.incomplete {
            return Err(missing(why));
        }
        if distance && e.distance.is_none() {
            return Err(missing(
                "nonblocking holds but a state has no path to the formation",
            ));
        }
        if rank && e.rank.is_none() {
            return Err(missing(
                "convergence holds but a cycle stays outside the formation",
            ));
        }
        let mut order: Vec<usize> = (0..e.states.len()).collect();
        if S::WORDS > 1 {
            order.sort_by_cached_key(|&i| words(&e.states[i]));
        }
        Ok(Self {
            certified: certified.iter().map(|o| o.name().to_string()).collect(),
            states: e.states,
            order,
            distance: e.distance.filter(|_| distance),
            rank: e.rank.filter(|_| rank),
        })
    }

    /// The certificate under `header`: the states' words in the certificate's order, the
    /// distances and ranks along, then `tail`.
    fn encode(&self, header: Header, tail: &[u64]) -> Vec<u8> {
        let words: Vec<u64> = self
            .order
            .iter()
            .flat_map(|&i| words(&self.states[i]))
            .collect();
        let along = |l: &Option<Vec<u32>>| {
            l.as_ref().map(|l| {
                self.order
                    .iter()
                    .map(|&i| u64::from(l[i]))
                    .collect::<Vec<_>>()
            })
        };
        let (distance, rank) = (along(&self.distance), along(&self.rank));
        encode_entries(
            header,
            S::WORDS,
            &words,
            distance.as_deref(),
            rank.as_deref(),
            tail,
        )
    }
}

/// The certificate of obligation 5 for `design` on `formation`: the state pairs of `central`
/// and `decentral` (the design's [`crate::design::Design::decentralized`]) flown in lockstep
/// from every initial tuple, found again by the engine's lockstep on `config.threads` threads.
/// An error when the lockstep does not hold (the row the engine reported as holding is not
/// borne out).
pub fn write_bisimilar<S: Packed>(
    central: &ClosedLoop,
    decentral: &Decentralized<S>,
    (scenario, bytes): (&str, &[u8]),
    design: &str,
    formation: &str,
    config: &checker::Config,
) -> Result<Vec<u8>, FormationError> {
    let map = crate::closedloop::decentralized_translation(central, decentral);
    let pool = pool(config)?;
    let (found, pairs) =
        pool.install(|| lockstep_relation(central, decentral, &|l| map[l as usize], None));
    if !found.verdict.holds() {
        return Err(FormationError::Parameter(format!(
            "no certificate for {design} / {formation} {}: the lockstep is {}",
            RELATION.name(),
            found.verdict.word()
        )));
    }
    // An entry: the centralized state, the decentralized closed loop's words, its local
    // supervisors' word; sorted by the words in order.
    let mut entries: Vec<Vec<u64>> = pairs
        .into_iter()
        .map(|(x, (y, v))| {
            let mut e = vec![x];
            e.extend(words(&y));
            e.push(v);
            e
        })
        .collect();
    entries.sort_unstable();
    let header = Header::of(
        (scenario, bytes),
        design,
        formation,
        vec![RELATION.name().to_string()],
    );
    Ok(encode_entries(
        header,
        S::WORDS + 2,
        &entries.concat(),
        None,
        None,
        &[],
    ))
}

/// The certificate of obligation 3 for the corrected design on `formation` (geometry `g`): for
/// every pair `(k, l)`, in pair order, the triples of the direct test `K_C' ≅ P_k(K_C') ||
/// P_l(K_C')` from every root, with the move commands shared ([`split::direct_relation`], the
/// search of the row, on `config.threads` threads). An entry is the pair's index, the state of
/// `K_C'` and the indices of the two projections' sets in the table of sets that follows the
/// entries, in increasing order (each set: its size, then its states in increasing order, the
/// first as the delta from the previous set's first, each further one as the delta from the
/// previous state). An error when the test does not hold.
pub fn write_decomposable(
    g: &Geometry,
    (scenario, bytes): (&str, &[u8]),
    formation: &str,
    config: &checker::Config,
) -> Result<Vec<u8>, FormationError> {
    let pool = pool(config)?;
    let fail = |why: String| {
        FormationError::Parameter(format!(
            "no certificate for corrected / {formation} {}: {why}",
            SPLIT.name()
        ))
    };
    let mut found: Vec<(usize, split::Triple)> = Vec::new();
    for (i, (k, l)) in crate::design::pairs(g.followers()).into_iter().enumerate() {
        let plan = Plan::new(g, k, l);
        let kc = split::KcPrime::new(g, &plan, k, l)
            .ok_or_else(|| fail("the partition has too many regions".into()))?;
        let sharing = split::Sharing::moves(kc.alphabet());
        let roots = split::roots(g, k, l);
        let (outcome, triples) =
            pool.install(|| split::direct_relation(&kc, &sharing, &roots, None));
        if !outcome.verdict.holds() {
            return Err(fail(format!(
                "the direct test of K_C'{}{} is {}",
                k + 1,
                l + 1,
                outcome.verdict.word()
            )));
        }
        found.extend(triples.into_iter().map(|t| (i, t)));
    }
    Ok(encode_triples(
        Header::of(
            (scenario, bytes),
            "corrected",
            formation,
            vec![SPLIT.name().to_string()],
        ),
        &found,
    ))
}

/// The certificate of obligation 3 for a design whose pair supervisors are automata (the
/// paper's design `A_C`, or a design from files; `design` its name), on `formation`: for every
/// pair `(k, l)`, in pair order, the pairs of the direct test `A_C ≅ P_k(A_C) || P_l(A_C)`
/// (`des::decompose::direct_relation`, the search of the row's direct test) in the observer
/// form, each as the state of `A_C` and the two observer states' sets of `A_C` states, then
/// in the quotient form, each local state as its class of `A_C` states, with the pair's index
/// plus the number of pairs (`header.quotient`): the format of [`write_decomposable`].
/// DC1-DC4, which the row decides too, are not in it. `pairs` gives each pair's `A_C` and its
/// two agents (`crate::design::paper::pair_agents`). An error when a test does not hold, or
/// when an `A_C` has unreachable states (`certify` takes the quotient's classes over all of its
/// states, the row over the reachable ones).
pub fn write_decomposable_automata(
    (scenario, bytes): (&str, &[u8]),
    design: &str,
    formation: &str,
    pairs: &[(Automaton, des::decompose::Agents)],
) -> Result<Vec<u8>, FormationError> {
    use des::decompose::Projection;
    let mut found: Vec<(usize, split::Triple)> = Vec::new();
    for (f, form) in [Projection::Observer, Projection::Quotient]
        .into_iter()
        .enumerate()
    {
        for (i, (kc, agents)) in pairs.iter().enumerate() {
            let relation = des::decompose::direct_relation(
                kc,
                agents,
                form,
                &des::decompose::Options::default(),
            )?
            .ok_or_else(|| {
                FormationError::Parameter(format!(
                    "no certificate for {design} / {formation} {}: the direct test of {} does \
                     not hold in the {} form",
                    SPLIT.name(),
                    kc.name(),
                    form.word()
                ))
            })?;
            // certify takes the quotient's classes over every state of A_C, des over its
            // reachable ones: they agree when every state is reachable (in a pair).
            let mut reached: Vec<u32> = relation.pairs.iter().map(|p| p.0.as_u32()).collect();
            reached.sort_unstable();
            reached.dedup();
            if reached.len() != kc.num_states() {
                return Err(FormationError::Parameter(format!(
                    "no certificate for {design} / {formation} {}: {} has {} unreachable \
                     state(s), whose quotient classes certify does not take apart",
                    SPLIT.name(),
                    kc.name(),
                    kc.num_states() - reached.len()
                )));
            }
            let set = |side: usize, j: usize| -> Vec<u32> {
                relation.sets[side][j].iter().map(|q| q.as_u32()).collect()
            };
            let part = f * pairs.len() + i;
            found.extend(
                relation
                    .pairs
                    .iter()
                    .map(|(q, js)| (part, (q.as_u32(), set(0, js[0]), set(1, js[1])))),
            );
        }
    }
    let mut header = Header::of(
        (scenario, bytes),
        design,
        formation,
        vec![SPLIT.name().to_string()],
    );
    header.quotient = true;
    Ok(encode_triples(header, &found))
}

/// Obligation 3's certificate of the triples `found` (each with its pair's index) under
/// `header`: the entries, then the table of sets.
fn encode_triples(mut header: Header, found: &[(usize, split::Triple)]) -> Vec<u8> {
    // The table of sets, sorted, and each triple by the indices of its sets.
    let mut sets: Vec<&[u32]> = found
        .iter()
        .flat_map(|(_, (_, a, b))| [a.as_slice(), b.as_slice()])
        .collect();
    sets.sort_unstable();
    sets.dedup();
    let index = |set: &[u32]| sets.binary_search(&set).expect("a listed set") as u64;
    let mut entries: Vec<[u64; 4]> = found
        .iter()
        .map(|(i, (q, a, b))| [*i as u64, u64::from(*q), index(a), index(b)])
        .collect();
    entries.sort_unstable();
    let mut tail = Vec::new();
    let mut first = 0u64;
    for set in &sets {
        tail.push(set.len() as u64);
        let mut last = 0u64;
        for (j, &x) in set.iter().enumerate() {
            let x = u64::from(x);
            tail.push(if j == 0 {
                x.wrapping_sub(first)
            } else {
                x - last
            });
            if j == 0 {
                first = x;
            }
            last = x;
        }
    }
    header.sets = sets.len() as u64;
    encode_entries(header, 4, entries.as_flattened(), None, None, &tail)
}

/// The certificate of `states` (which should be strictly increasing) with the given lists,
/// under `header`, whose counts and flags are set from them: the format of the module
/// documentation. A decreasing step is written as its wrapping delta, which a reader rejects
/// (the tests write such certificates on purpose).
pub fn encode(
    header: Header,
    states: &[u64],
    distance: Option<&[u64]>,
    rank: Option<&[u64]>,
) -> Vec<u8> {
    encode_entries(header, 1, states, distance, rank, &[])
}

/// Zigzag: a signed difference as an unsigned number, small for small magnitudes.
fn zigzag(x: i64) -> u64 {
    ((x << 1) ^ (x >> 63)) as u64
}

/// The certificate of a list of entries of `width` words each (`words`, entry after entry, in
/// increasing lexicographic order), with the given lists: the first word of each entry as its
/// delta from the previous entry's, every other word as the zigzag of its difference from the
/// previous entry's same word (for width 1, [`encode`]); then `tail`'s numbers as they are.
pub fn encode_entries(
    mut header: Header,
    width: usize,
    words: &[u64],
    distance: Option<&[u64]>,
    rank: Option<&[u64]>,
    tail: &[u64],
) -> Vec<u8> {
    header.width = width as u64;
    header.states = (words.len() / width) as u64;
    header.distance = distance.is_some();
    header.rank = rank.is_some();
    let mut body = Vec::with_capacity(words.len() * 3);
    let mut last = vec![0u64; width];
    for entry in words.chunks_exact(width) {
        leb128(&mut body, entry[0].wrapping_sub(last[0]));
        for j in 1..width {
            leb128(&mut body, zigzag(entry[j].wrapping_sub(last[j]) as i64));
        }
        last.copy_from_slice(entry);
    }
    for list in [distance, rank, Some(tail)].into_iter().flatten() {
        for &x in list {
            leb128(&mut body, x);
        }
    }
    framed(&header, &body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leb128_is_little_endian_base_128() {
        let mut v = Vec::new();
        for x in [0u64, 1, 127, 128, 300, u64::MAX] {
            leb128(&mut v, x);
        }
        assert_eq!(
            v,
            [
                0, 1, 127, 0x80, 1, 0xac, 2, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
                1
            ]
        );
        assert_eq!([0, -1, 1, -2, i64::MIN].map(zigzag), [0, 1, 2, 3, u64::MAX]);
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
