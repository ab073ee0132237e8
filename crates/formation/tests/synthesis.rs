//! The synthesized design on the small two-follower geometry of `tests/closed_loop.rs`: pinned
//! figures of the synthesis, every obligation-6 property of the supervised closed loop decided
//! by the engine, the convergent supervisor inside the supremal one transition by transition,
//! and the plant of synthesis without modules or priority.

mod common;
use common::small;

use checker::synthesis::{NO_RANK, Supervisor};
use checker::{Checker, Config, Invariant, Model};
use formation::closedloop::{AnyClosedLoop, all_safe_tuples};
use formation::synthesis::{AnySynthesized, synthesize_on};

fn config(threads: usize) -> Config {
    Config {
        threads,
        ..Config::default()
    }
}

#[test]
fn the_plant_of_synthesis_has_only_plants_and_monitors() {
    let g = small();
    let init = all_safe_tuples(&g);
    let AnyClosedLoop::Narrow(plant) = AnyClosedLoop::plant(g, &init).unwrap() else {
        panic!("one word");
    };
    let names: Vec<&str> = plant.composition().component_names().collect();
    assert_eq!(names, ["G_1", "G_2", "monitor12"]);
    // Without the priority rule, a stop and a detection are both enabled while moving.
    let s = plant.initial_states()[0];
    let mut succ = Vec::new();
    plant.successors(s, &mut succ);
    assert!(
        succ.iter()
            .any(|&(l, _)| plant.label_name(l).starts_with("Stop"))
    );
}

#[test]
fn synthesized_design_on_the_small_geometry() {
    let g = small();
    let init = all_safe_tuples(&g);
    for threads in [1, 2] {
        let AnySynthesized::Narrow(s) = synthesize_on(g.clone(), &init, &config(threads)).unwrap()
        else {
            panic!("one word");
        };
        let st = &s.synthesis().stats;
        assert!(s.synthesis().incomplete.is_none());
        assert_eq!(
            (
                st.plant_states,
                st.plant_transitions,
                st.bad_states,
                st.supremal_states,
                st.ranked_states,
                st.levels
            ),
            PINNED
        );
        assert_eq!(s.excluded(Supervisor::Convergent).len(), EXCLUDED);
        let plant = s.plant();
        let cl = s.closed_loop();
        let r = Checker::new(&cl)
            .config(config(threads))
            .nonblocking()
            .convergence(plant.hover_labels())
            .invariant(Invariant::new("collision", |x| {
                plant.collision(x).is_some()
            }))
            .run()
            .unwrap();
        assert_eq!(r.stats.states, SUPERVISED.0);
        assert_eq!(r.stats.transitions, SUPERVISED.1);
        assert!(r.deadlock.holds());
        assert!(r.nonblocking.as_ref().unwrap().holds());
        assert!(r.convergence.as_ref().unwrap().holds());
        assert!(r.invariant("collision").unwrap().holds());
        // The supremal supervisor is nonblocking and safe, and allows circling.
        let sup = s.supremal_closed_loop();
        let r = Checker::new(&sup)
            .config(config(threads))
            .nonblocking()
            .convergence(plant.hover_labels())
            .invariant(Invariant::new("collision", |x| {
                plant.collision(x).is_some()
            }))
            .run()
            .unwrap();
        assert!(r.nonblocking.as_ref().unwrap().holds());
        assert!(r.invariant("collision").unwrap().holds());
        assert!(r.convergence.as_ref().unwrap().is_violated());
    }
}

#[test]
fn convergent_supervisor_lies_inside_the_supremal_one() {
    let g = small();
    let init = all_safe_tuples(&g);
    let AnySynthesized::Narrow(s) = synthesize_on(g, &init, &config(2)).unwrap() else {
        panic!("one word");
    };
    let syn = s.synthesis();
    let (cl, sup) = (s.closed_loop(), s.supremal_closed_loop());
    let mut stack = Vec::new();
    cl.init_states(&mut stack);
    let mut seen: std::collections::HashSet<u64> = stack.iter().copied().collect();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    while let Some(x) = stack.pop() {
        assert!(syn.supremal(x) && syn.rank(x) != NO_RANK);
        a.clear();
        b.clear();
        cl.successors(x, &mut a);
        sup.successors(x, &mut b);
        for t in &a {
            // A stop the convergent supervisor enables preempts detections the supremal one
            // may keep; every other transition is the supremal one's too.
            assert!(
                b.contains(t) || cl.label_name(t.0).starts_with("Stop"),
                "{t:?}"
            );
            if seen.insert(t.1) {
                stack.push(t.1);
            }
        }
    }
}

/// Plant states, plant transitions, bad states, supremal states, ranked states, levels.
const PINNED: (u64, u64, u64, u64, u64, u32) = (30_930, 159_440, 200, 30_730, 30_730, 14);
/// Initial tuples excluded by the convergent supervisor.
const EXCLUDED: usize = 0;
/// States and transitions of the supervised closed loop.
const SUPERVISED: (u64, u64) = (1_964, 3_304);

/// Every state the corrected design reaches on the small geometry lies in the synthesized
/// domain (the corrected design holds obligation 6 there); the two designs' permissiveness,
/// pinned: the synthesized loop reaches more states, the corrected one enables more commands
/// per state.
#[test]
fn the_corrected_design_stays_inside_the_synthesized_domain() {
    use formation::closedloop::{ClosedLoop, PairSupervisor};
    use formation::corrected::Plan;
    let g = small();
    let init = all_safe_tuples(&g);
    let AnySynthesized::Narrow(s) = synthesize_on(g.clone(), &init, &config(2)).unwrap() else {
        panic!("one word");
    };
    let corrected = ClosedLoop::new(
        g.clone(),
        vec![PairSupervisor::Corrected(Plan::new(&g, 0, 1))],
        &init,
    )
    .unwrap();
    let r = Checker::new(&corrected)
        .config(config(2))
        .invariant(s.outside(&corrected))
        .run()
        .unwrap();
    assert_eq!(r.stats.states, 1_712);
    assert!(r.invariants[0].1.holds());
    let names = *s.plant().names();
    let ours = formation::synthesis::permissiveness(
        &s.closed_loop(),
        s.plant().alphabet(),
        &names,
        &config(1),
    )
    .unwrap()
    .unwrap();
    let theirs =
        formation::synthesis::permissiveness(&corrected, corrected.alphabet(), &names, &config(1))
            .unwrap()
            .unwrap();
    assert_eq!((ours.states, ours.transitions), SUPERVISED);
    assert_eq!(theirs.states, 1_712);
    let commands = |p: formation::synthesis::Permissiveness| {
        (p.commands_per_state * p.states as f64).round() as u64
    };
    assert_eq!((commands(ours), commands(theirs)), (1_676, 2_202));
}

/// The paper's design leaves the synthesized domain on the small geometry (it reaches states
/// from which no supervisor can avoid a collision and force the formation): the containment
/// check finds it, with a shortest trace.
#[test]
fn the_papers_design_leaves_the_synthesized_domain() {
    use formation::design::DesignName;
    let g = small();
    let init = all_safe_tuples(&g);
    let AnySynthesized::Narrow(s) = synthesize_on(g.clone(), &init, &config(2)).unwrap() else {
        panic!("one word");
    };
    let paper = DesignName::Paper
        .builtin()
        .expect("a built-in design")
        .narrow_closed_loop(g, &init)
        .unwrap();
    let r = Checker::new(&paper)
        .config(config(2))
        .invariant(s.outside(&paper))
        .run()
        .unwrap();
    let c = r.invariants[0].1.witness().expect("violated");
    assert_eq!(c.len(), OUTSIDE_TRACE);
}

/// Events of the shortest trace of the paper's design out of the synthesized domain.
const OUTSIDE_TRACE: usize = 4;
