//! The rows every design shares, which do not depend on the collision avoidance: obligation 1
//! (`K_Fk` controllable, on the abstract and the refined plants) and obligation 7 (the region
//! controllers' vertex conditions, from the simulator's check). Each is computed for the first
//! design and copied for the others.

use std::time::Instant;

use des::{Automaton, Verdict};

use super::Ctx;
use crate::design::{Design, DesignName, Finding};
use crate::error::FormationError;
use crate::models::{abstract_plant, refined_plant};
use crate::obligation::Obligation;
use crate::partition::Region;
use crate::witness::controllability_witness;

/// monitor may do at any time), over every state of `G_k` and without an initial state: the
/// plant of obligation 1 from region `r` is it started in `r`'s idle state and restricted to
/// what is accessible from there ([`plant_from`]).
fn plant_in_context(cx: &Ctx, k: usize) -> Automaton {
    let g = refined_plant(&cx.input.names, k, &cx.input.partition, &[]);
    let local = cx.input.names.local_events(k, &cx.input.partition);
    let mut alphabet = g.alphabet().clone();
    let extra: Vec<_> = local
        .iter()
        .filter(|e| !alphabet.contains(&e.name))
        .cloned()
        .collect();
    for e in &extra {
        alphabet.insert(e.clone());
    }
    let ids: Vec<des::EventId> = g
        .alphabet()
        .ids()
        .map(|e| alphabet.get(g.alphabet().name(e)).expect("copied"))
        .collect();
    let extra: Vec<des::EventId> = extra
        .iter()
        .map(|e| alphabet.get(&e.name).expect("added"))
        .collect();
    let mut b = des::AutomatonBuilder::new(g.name(), alphabet);
    b.add_states(g.num_states());
    for q in g.states() {
        b.set_state_name(q, g.state_name(q).map(str::to_string));
        b.set_marked(q, g.is_marked(q));
        for edge in g.edges(q) {
            b.add_transition(q, ids[edge.event.index()], edge.target);
        }
        for &e in &extra {
            b.add_transition(q, e, q);
        }
    }
    b.build()
}

/// The plant of obligation 1 from region `r`: [`plant_in_context`] started in `r`'s idle state
/// `start`, restricted to what is accessible from there (state numbers keep their order, so
/// every search over it meets states and events as over a plant built from `r` alone).
fn plant_from(full: &Automaton, start: des::StateId) -> Automaton {
    let g = full.with_initial(&[start]);
    let keep = des::reach::accessible_mask(&g);
    if keep.iter().all(|&x| x) {
        g
    } else {
        g.restrict(&keep).0
    }
}

/// Obligation 1 for `design`: its `K_Fk` ([`Design::module`]) against `L(A_k)` (both initial
/// states) and against `L(G_k)` in context from every region. Shared by the designs with the
/// paper's `K_Fk`; a design with its own module has its own row.
pub(super) fn kf_controllable(
    cx: &mut Ctx,
    name: &DesignName,
    design: &dyn Design,
) -> Result<(), FormationError> {
    if !design.own_module() && cx.reuse_shared(Obligation::KfControllable, name) {
        return Ok(());
    }
    let t = Instant::now();
    let workers = cx.input.pool()?;
    let n = cx.input.names.followers();
    let mut states = 0u64;
    let mut transitions = 0u64;
    let mut verdict = Verdict::Holds;
    'all: for k in 0..n {
        let a = abstract_plant(&cx.input.names, k, &cx.input.partition);
        for start in [false, true] {
            let spec = design.module(&cx.input.names, k, &cx.input.partition, start);
            states += (a.num_states() * spec.num_states()) as u64;
            transitions += a.num_transitions() as u64;
            if let Verdict::Violated(w) = des::control::is_controllable(&a, &spec)? {
                let mut w = controllability_witness(&w);
                w.summary = format!("K_F{} w.r.t. L(A_{}): {}", k + 1, k + 1, w.summary);
                verdict = Verdict::Violated(w);
                break 'all;
            }
        }
        let specs = [
            design.module(&cx.input.names, k, &cx.input.partition, false),
            design.module(&cx.input.names, k, &cx.input.partition, true),
        ];
        // The regions are checked in parallel and their results read in order: the counts and
        // the first violation are those of checking them one after the other.
        let full = plant_in_context(cx, k);
        let layout = crate::models::RefinedLayout { n, k };
        let regions: Vec<(Region, des::StateId)> = cx
            .input
            .partition
            .regions()
            .map(|r| {
                let idle = layout.state(&cx.input.partition, r, crate::models::Mode::Idle);
                (r, des::StateId::new(idle))
            })
            .collect();
        let checks = workers.install(|| {
            use rayon::prelude::*;
            regions
                .par_iter()
                .map(|&(r, start)| {
                    let g = plant_from(&full, start);
                    let spec = &specs[usize::from(r.is_first_circle())];
                    let v = des::control::is_controllable(&g, spec);
                    (g.num_states() as u64, g.num_transitions() as u64, v)
                })
                .collect::<Vec<_>>()
        });
        for ((r, _), (s, tr, v)) in regions.iter().zip(checks) {
            states += s;
            transitions += tr;
            if let Verdict::Violated(w) = v? {
                let mut w = controllability_witness(&w);
                w.summary = format!(
                    "K_F{} w.r.t. L(G_{}) from {}: {}",
                    k + 1,
                    k + 1,
                    r,
                    w.summary
                );
                verdict = Verdict::Violated(w);
                break 'all;
            }
        }
    }
    let note = format!(
        "{}K_Fk against A_k (both initial states) and against G_k from each of the {} regions",
        if design.own_module() {
            "the design's own "
        } else {
            ""
        },
        cx.input.partition.num_regions()
    );
    cx.push(
        name,
        Finding::new(
            Obligation::KfControllable,
            None,
            verdict,
            (states, transitions),
            t.elapsed().as_secs_f64(),
            note,
        ),
    );
    if !design.own_module() {
        cx.share_last();
    }
    Ok(())
}

/// Obligation 7 for `design`: the simulator's vertex-condition check, when it is linked.
pub(super) fn vertex_conditions(cx: &mut Ctx, design: &DesignName) {
    if cx.reuse_shared(Obligation::VertexConditions, design) {
        return;
    }
    let t = Instant::now();
    let (verdict, count) = match cx.options.vertex_conditions {
        Some(check) => check(cx.scenario),
        None => (
            Verdict::Unknown(
                "vertex checks not built (the simulator's check is not linked)".into(),
            ),
            0,
        ),
    };
    cx.push(
        design,
        Finding::new(
            Obligation::VertexConditions,
            None,
            verdict,
            (count, 0),
            t.elapsed().as_secs_f64(),
            "Belta-Habets vertex conditions of every region controller (DESIGN.md section 7)"
                .into(),
        ),
    );
    cx.share_last();
}
