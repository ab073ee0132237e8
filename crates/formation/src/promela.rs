//! The refined closed loop of [`crate::closedloop`] in Promela, so that SPIN counts its states
//! independently of the engine (DESIGN.md section 8: peers on the same files).
//!
//! The automata of the closed loop (the plants `G_k`, the modules `K_Fk`, the paper's `K_C`
//! or its local supervisors) are written as [`checker::promela`] writes a composition: one
//! global variable per component holding its state index, one `d_step` per event whose guard
//! is the conjunction of the participants' enabling conditions. The two Rust components are
//! written from their tables, independently of their Rust code:
//!
//! - the **geometry monitor** of a pair (nine statuses: quiet, alarm at `k` or `l`, one of four
//!   alarms or two `Clr` pending) takes part in every detection: a detection is enabled only
//!   while no monitor has an event pending (alarms and `Clr` are urgent), and it moves the
//!   monitor by the pair's alarm and in-front tables ([`Geometry::is_alarm`],
//!   [`Geometry::in_front`]) read at the pair's regions after the detection, written out as
//!   disjunctions over the other follower's region;
//! - the corrected design's **`K_C'`** (an alarm-seen flag) allows a move command when the other
//!   follower of the pair is not crossing and [`Plan::permits`] allows it at the pair's regions,
//!   written out as a disjunction over the region pairs it permits; it refuses stop requests
//!   and releases and sets its flag on the pair's alarms.
//!
//! The **priority rule** (stop requests preempt detections, [`checker::CompositionBuilder::priority`])
//! is a conjunct of every detection's guard: the negation of every stop request's own guard.
//! So the urgency rules are expressed exactly, as guards, without SPIN's `priority` (which
//! orders processes, not transitions) and without `provided` clauses (one process is enough).
//!
//! As in [`checker::promela`], the only control location where SPIN stores states is the loop
//! head, so **SPIN's "states, stored" is the closed loop's reachable state count plus one**
//! (the start of the process, before it picks one of the initial tuples). Generate the
//! verifier with `spin -a -o2` (SPIN would otherwise drop a variable that is never read).

use std::fmt::Write as _;

use des::{Automaton, StateId};

use crate::closedloop::monitor::{
    ACTIVE_KL, ACTIVE_LK, CLR_KL, CLR_LK, PEND_KL_F, PEND_KL_N, PEND_LK_F, PEND_LK_N, QUIET,
};
use crate::closedloop::{ClosedLoop, PairSupervisor};
use crate::corrected::Plan;
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::RefinedLayout;
use crate::partition::Direction;

/// Which urgency rules are written: both, as in the closed loop, or one left out (a planted
/// bug, to show that the SPIN count notices it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Urgency {
    /// Pending alarms and `Clr` block detections, and stop requests preempt them.
    Both,
    /// Detections ignore stop requests.
    NoStopPriority,
    /// Detections ignore pending alarms and `Clr`.
    NoAlarmUrgency,
}

/// The Promela type wide enough for `n` state indices.
fn var_type(n: usize) -> &'static str {
    if n <= 256 {
        "byte"
    } else if n <= 32_768 {
        "short"
    } else {
        "int"
    }
}

/// What a component of the closed loop is, for the export.
enum Part<'a> {
    /// An automaton.
    Automaton(&'a Automaton),
    /// The monitor of pair `(k, l)`.
    Monitor(usize, usize),
    /// `K_C'` of pair `(k, l)`.
    Corrected(usize, usize, &'a Plan),
}

/// One participant's share of an event: its guard, and its effect (empty when none).
struct Share {
    guard: String,
    body: String,
}

/// The Promela model of the closed loop `cl`, built with `supervisors` (the pair supervisors it
/// was built from, one per pair in lexicographic order).
pub fn export(
    cl: &ClosedLoop,
    supervisors: &[PairSupervisor],
    urgency: Urgency,
) -> Result<String, FormationError> {
    let c = cl.composition();
    let g = cl.geometry();
    let n = g.followers();
    let names = cl.names();
    // Components in the closed loop's order: plants, modules, then per pair its monitor and
    // its supervisor components.
    let mut parts: Vec<Part> = Vec::new();
    for i in 0..2 * n {
        parts.push(Part::Automaton(automaton(c, i)?));
    }
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|k| (k + 1..n).map(move |l| (k, l)))
        .collect();
    if supervisors.len() != pairs.len() {
        return Err(FormationError::Parameter(format!(
            "{} pair supervisors for {} pairs",
            supervisors.len(),
            pairs.len()
        )));
    }
    let mut monitors = Vec::new();
    for (&(k, l), sup) in pairs.iter().zip(supervisors) {
        monitors.push(parts.len());
        parts.push(Part::Monitor(k, l));
        match sup {
            PairSupervisor::Centralized(_) => {
                parts.push(Part::Automaton(automaton(c, parts.len())?));
            }
            PairSupervisor::Decentralized(_) => {
                parts.push(Part::Automaton(automaton(c, parts.len())?));
                parts.push(Part::Automaton(automaton(c, parts.len())?));
            }
            PairSupervisor::Corrected(plan) => parts.push(Part::Corrected(k, l, plan)),
            PairSupervisor::Team => {
                return Err(FormationError::Parameter(
                    "a team supervisor (the synthesized design) is a table over the whole \
                     closed loop's states, not exported to Promela"
                        .into(),
                ));
            }
        }
    }
    if parts.len() != c.len() {
        return Err(FormationError::Parameter(format!(
            "the closed loop has {} components, its supervisors make {}",
            c.len(),
            parts.len()
        )));
    }
    let layouts: Vec<RefinedLayout> = (0..n).map(|k| RefinedLayout { n, k }).collect();
    let p = g.partition();
    let region_of = |k: usize| format!("(c{k} / {})", layouts[k].modes());
    let mode_of = |k: usize| format!("(c{k} % {})", layouts[k].modes());
    // Event kinds read by the Rust components.
    let detection = |name: &str| -> Option<(usize, usize)> {
        (0..n).find_map(|f| {
            p.regions()
                .position(|r| names.detection(f, r) == name)
                .map(|i| (f, i))
        })
    };
    let share = |i: usize, name: &str| -> Option<Share> {
        match &parts[i] {
            Part::Automaton(a) => automaton_share(a, i, name),
            Part::Monitor(k, l) => {
                let (k, l) = (*k, *l);
                if let Some((f, x)) = detection(name) {
                    let quiet: Vec<String> = monitors
                        .iter()
                        .map(|m| format!("c{m} < {PEND_KL_F}"))
                        .collect();
                    let guard = if urgency == Urgency::NoAlarmUrgency {
                        "true".to_string()
                    } else {
                        format!("({})", quiet.join(" && "))
                    };
                    if f != k && f != l {
                        return Some(Share {
                            guard,
                            body: String::new(),
                        });
                    }
                    return Some(Share {
                        guard,
                        body: monitor_body(g, i, (k, l), f, x, &region_of),
                    });
                }
                let pending = (0..6).find(|&e| pending_name(names, k, l, e) == name)?;
                let status = PEND_KL_F + pending as u32;
                let next = match status {
                    PEND_KL_F | PEND_KL_N => ACTIVE_KL,
                    PEND_LK_F | PEND_LK_N => ACTIVE_LK,
                    _ => QUIET,
                };
                Some(Share {
                    guard: format!("c{i} == {status}"),
                    body: format!("c{i} = {next}"),
                })
            }
            Part::Corrected(k, l, plan) => {
                let (k, l) = (*k, *l);
                for (side, f) in [k, l].into_iter().enumerate() {
                    for d in Direction::ALL {
                        if names.command(f, d) == name {
                            let other = [l, k][side];
                            return Some(Share {
                                guard: format!(
                                    "!({m} >= 1 && {m} <= 4) && {}",
                                    permits(g, plan, (k, l), side, d, i, &region_of),
                                    m = mode_of(other)
                                ),
                                body: String::new(),
                            });
                        }
                    }
                }
                for (h, o) in [(k, l), (l, k)] {
                    if name == names.stop(h, o) || name == names.release(h, o) {
                        return Some(Share {
                            guard: "false".into(),
                            body: String::new(),
                        });
                    }
                    if [true, false].iter().any(|&f| names.alarm(h, o, f) == name) {
                        return Some(Share {
                            guard: "true".into(),
                            body: format!("c{i} = 1"),
                        });
                    }
                }
                None
            }
        }
    };
    // Every event: the conjunction of its participants' guards, and their effects.
    let events: Vec<(String, Vec<Share>)> = c
        .alphabet()
        .ids()
        .map(|e| {
            let name = c.alphabet().name(e).to_string();
            let shares = (0..parts.len()).filter_map(|i| share(i, &name)).collect();
            (name, shares)
        })
        .collect();
    let guard_of = |shares: &[Share]| -> String {
        shares
            .iter()
            .map(|s| s.guard.clone())
            .collect::<Vec<_>>()
            .join(" && ")
    };
    let stops: Vec<String> = pairs
        .iter()
        .flat_map(|&(k, l)| [names.stop(k, l), names.stop(l, k)])
        .collect();
    let urgent: Vec<String> = events
        .iter()
        .filter(|(name, _)| stops.contains(name))
        .map(|(_, shares)| format!("({})", guard_of(shares)))
        .collect();

    let mut out = String::new();
    let _ = writeln!(
        out,
        "/* The refined closed loop ({} components) exported by aviary's formation crate: one\n   \
         process, one d_step per event; SPIN stores the closed loop's reachable states and\n   \
         the process's start. */",
        c.len()
    );
    let component_names: Vec<&str> = c.component_names().collect();
    let sizes: Vec<usize> = parts
        .iter()
        .map(|x| match x {
            Part::Automaton(a) => a.num_states(),
            Part::Monitor(..) => 9,
            Part::Corrected(..) => 2,
        })
        .collect();
    for (i, name) in component_names.iter().enumerate() {
        let _ = writeln!(
            out,
            "{} c{i} = 0; /* {}: {} states */",
            var_type(sizes[i]),
            name.replace("*/", "* /"),
            sizes[i]
        );
    }
    out.push_str("\nactive proctype closed_loop() {\n  if\n");
    for &s in c.initial_states() {
        let t = c.decode(s);
        let assign: Vec<String> = t
            .iter()
            .enumerate()
            .map(|(i, q)| format!("c{i} = {q}"))
            .collect();
        let _ = writeln!(out, "  :: d_step {{ {} }}", assign.join("; "));
    }
    out.push_str("  fi;\nend:\n  do\n");
    for (name, shares) in &events {
        let mut guard = guard_of(shares);
        if urgency != Urgency::NoStopPriority && detection(name).is_some() && !urgent.is_empty() {
            guard = format!("{guard} && !({})", urgent.join(" || "));
        }
        let body: Vec<&str> = shares
            .iter()
            .map(|s| s.body.as_str())
            .filter(|b| !b.is_empty())
            .collect();
        let body = if body.is_empty() {
            "skip".to_string()
        } else {
            body.join("; ")
        };
        let _ = writeln!(
            out,
            "  :: d_step {{ {guard} -> {body} }} /* {} */",
            name.replace("*/", "* /")
        );
    }
    out.push_str("  od\n}\n");
    Ok(out)
}

/// Component `i` of the composition as an automaton.
fn automaton(c: &checker::Composition, i: usize) -> Result<&Automaton, FormationError> {
    c.automaton(i).ok_or_else(|| {
        FormationError::Parameter(format!(
            "component {i} of the closed loop is not an automaton"
        ))
    })
}

/// The share of automaton `a` (component `i`) in event `name`, `None` when it does not take
/// part. The closed loop's automata are deterministic.
fn automaton_share(a: &Automaton, i: usize, name: &str) -> Option<Share> {
    let le = a.alphabet().get(name)?;
    let edges: Vec<(StateId, StateId)> = a
        .states()
        .flat_map(|q| a.edges_on(q, le).iter().map(move |x| (q, x.target)))
        .collect();
    if edges.is_empty() {
        return Some(Share {
            guard: "false".into(),
            body: String::new(),
        });
    }
    let sources: Vec<String> = edges.iter().map(|(q, _)| format!("c{i} == {q}")).collect();
    let moves: Vec<String> = edges
        .iter()
        .filter(|(q, t)| q != t)
        .map(|(q, t)| format!(":: c{i} == {q} -> c{i} = {t}"))
        .collect();
    Some(Share {
        guard: format!("({})", sources.join(" || ")),
        body: if moves.is_empty() {
            String::new()
        } else {
            format!("if {} :: else fi", moves.join(" "))
        },
    })
}

/// The name of the monitor's pending event `e` of pair `(k, l)`: `Ca_klF`, `Ca_klN`, `Ca_lkF`,
/// `Ca_lkN`, `Clr_kl`, `Clr_lk`.
fn pending_name(names: &crate::models::Names, k: usize, l: usize, e: usize) -> String {
    match e {
        0 => names.alarm(k, l, true),
        1 => names.alarm(k, l, false),
        2 => names.alarm(l, k, true),
        3 => names.alarm(l, k, false),
        4 => names.clear(k, l),
        _ => names.clear(l, k),
    }
}

/// `(expr == a || expr == b ..)` over `values`, `false` when empty.
fn one_of(expr: &str, values: impl Iterator<Item = usize>) -> String {
    let terms: Vec<String> = values.map(|v| format!("{expr} == {v}")).collect();
    if terms.is_empty() {
        "false".into()
    } else {
        format!("({})", terms.join(" || "))
    }
}

/// The monitor's effect (component `i`, pair `(k, l)`) on the detection of follower `f` in
/// region `x`: the other follower's region `y` decides, by the tables, whether the pair is an
/// alarm pair after it and who sees whom in front.
fn monitor_body(
    g: &Geometry,
    i: usize,
    (k, l): (usize, usize),
    f: usize,
    x: usize,
    region_of: &dyn Fn(usize) -> String,
) -> String {
    let p = g.partition();
    let other = if f == k { l } else { k };
    let pair = |y: usize| {
        let (a, b) = (p.region(x), p.region(y));
        if f == k { (a, b) } else { (b, a) }
    };
    let ys = || 0..p.num_regions();
    let alarm = one_of(
        &region_of(other),
        ys().filter(|&y| {
            let (rk, rl) = pair(y);
            g.is_alarm(k, rk, l, rl)
        }),
    );
    // The follower that did not move handles the alarm, `F` when the mover is in its front.
    let front = one_of(
        &region_of(other),
        ys().filter(|&y| {
            let (rk, rl) = pair(y);
            g.is_alarm(k, rk, l, rl)
                && if f == l {
                    g.in_front(k, rk, l, rl)
                } else {
                    g.in_front(l, rl, k, rk)
                }
        }),
    );
    let (pend_f, pend_n) = if f == l {
        (PEND_KL_F, PEND_KL_N)
    } else {
        (PEND_LK_F, PEND_LK_N)
    };
    format!(
        "if :: c{i} == {QUIET} && {front} -> c{i} = {pend_f} \
         :: c{i} == {QUIET} && {alarm} && !{front} -> c{i} = {pend_n} \
         :: c{i} == {ACTIVE_KL} && !{alarm} -> c{i} = {CLR_KL} \
         :: c{i} == {ACTIVE_LK} && !{alarm} -> c{i} = {CLR_LK} \
         :: else fi"
    )
}

/// `K_C'`'s rule (component `i`, alarm-seen flag) for the move of `side` in `d`: a disjunction
/// over the region pairs where [`Plan::permits`] allows it, for each value of the flag.
fn permits(
    g: &Geometry,
    plan: &Plan,
    (k, l): (usize, usize),
    side: usize,
    d: Direction,
    i: usize,
    region_of: &dyn Fn(usize) -> String,
) -> String {
    let p = g.partition();
    let flag = |seen: bool| {
        let rows: Vec<String> = p
            .regions()
            .enumerate()
            .filter_map(|(a, rk)| {
                let cols: Vec<usize> = p
                    .regions()
                    .enumerate()
                    .filter(|&(_, rl)| plan.permits(g, k, l, rk, rl, seen, side, d))
                    .map(|(b, _)| b)
                    .collect();
                (!cols.is_empty()).then(|| {
                    format!(
                        "({} == {a} && {})",
                        region_of(k),
                        one_of(&region_of(l), cols.into_iter())
                    )
                })
            })
            .collect();
        if rows.is_empty() {
            "false".to_string()
        } else {
            format!("({})", rows.join(" || "))
        }
    };
    format!(
        "((c{i} == 0 && {}) || (c{i} == 1 && {}))",
        flag(false),
        flag(true)
    )
}
