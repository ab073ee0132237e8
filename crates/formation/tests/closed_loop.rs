//! End-to-end tests of the formation models on small partitions: a broken supervisor collides,
//! decentralized and centralized closed loops agree (obligation 5) for the paper's design and
//! for the corrected one (whose `K_C'` decomposes, obligation 3), the corrected design holds,
//! pinned state counts, and snapshots of the reconstructed automata.

mod common;
use common::small;

use des::Verdict;
use des::decompose::{Agents, Options as DcOptions, Projection};
use formation::closedloop::{
    ClosedLoop, PairSupervisor, Tuples, all_safe_tuples, lockstep, lockstep_locals,
};
use formation::corrected::Plan;
use formation::design::DesignName as Design;
use formation::models::{
    Names, abstract_plant, ignoring_collision_avoidance, paper_collision_avoidance, reach_keep,
    refined_plant,
};
use formation::obligations::{check_closed_loop, closed_loop_witness};
use formation::split::{self, KcPrime, Sharing};
use formation::{Geometry, Partition, Point, Region};
use proptest::prelude::*;

fn closed(g: &Geometry, sups: Vec<PairSupervisor>) -> ClosedLoop {
    let initial = all_safe_tuples(g);
    ClosedLoop::new(g.clone(), sups, &initial).unwrap()
}

/// The supervisor of every pair of a pairwise design.
fn pair_supervisors(design: Design, g: &Geometry) -> Vec<PairSupervisor> {
    design
        .builtin()
        .expect("a built-in design")
        .pair_supervisors(g)
        .expect("a pairwise design")
}

#[test]
fn a_supervisor_that_never_stops_anyone_collides() {
    let g = small();
    let names = Names::new(2);
    let broken = ignoring_collision_avoidance(&names, 0, 1, g.partition());
    let cl = closed(&g, vec![PairSupervisor::Centralized(broken)]);
    let report = check_closed_loop(&cl, 1, None, None).unwrap();
    let Some(Verdict::Violated(c)) = report.invariant("collision-free") else {
        panic!("expected a collision");
    };
    let last = *c.raw_states.last().unwrap();
    let (k, l) = cl
        .collision(last)
        .expect("the trace ends in a collision pair");
    let pos = cl.positions(last);
    assert!(g.is_collision(k, pos[k].0, l, pos[l].0));
    // Shortest: no earlier state of the trace is a collision.
    assert!(
        c.raw_states[..c.raw_states.len() - 1]
            .iter()
            .all(|&s| cl.collision(s).is_none())
    );
    let w = closed_loop_witness(&cl, c, c.detail.clone().unwrap_or_default());
    insta::assert_yaml_snapshot!("broken_supervisor_counterexample", w);
}

#[test]
fn the_paper_design_collides_and_the_corrected_one_holds_on_a_small_partition() {
    let g = small();
    let paper = closed(&g, pair_supervisors(Design::Paper, &g));
    let r = check_closed_loop(&paper, 1, None, None).unwrap();
    assert!(r.invariant("collision-free").unwrap().is_violated());
    let corrected = closed(&g, pair_supervisors(Design::Corrected, &g));
    let r = check_closed_loop(&corrected, 1, None, None).unwrap();
    assert!(r.invariant("collision-free").unwrap().holds());
    assert!(r.deadlock.holds());
    assert!(r.nonblocking.as_ref().unwrap().holds());
    assert!(r.convergence.as_ref().unwrap().holds());
    assert!(r.invariant("closed-loop-controllable").unwrap().holds());
}

#[test]
fn pinned_state_counts_of_the_small_closed_loops() {
    let g = small();
    let counts: Vec<(u64, u64)> = [Design::Paper, Design::Corrected]
        .iter()
        .map(|d| {
            let cl = closed(&g, pair_supervisors(d.clone(), &g));
            let r = check_closed_loop(&cl, 1, None, None).unwrap();
            (r.stats.states, r.stats.transitions)
        })
        .collect();
    insta::assert_debug_snapshot!("small_state_counts", counts);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let g = small();
    let cl = closed(&g, pair_supervisors(Design::Paper, &g));
    let one = check_closed_loop(&cl, 1, None, None).unwrap();
    let two = check_closed_loop(&cl, 2, None, None).unwrap();
    assert_eq!(one.stats.states, two.stats.states);
    assert_eq!(one.stats.transitions, two.stats.transitions);
    let len = |r: &checker::Report| {
        r.invariant("collision-free")
            .unwrap()
            .witness()
            .map(|c| c.len())
    };
    assert_eq!(len(&one), len(&two));
}

/// Initial tuples the partition does not have, or of the wrong width, are an error (the
/// tuples are encoded in parallel blocks: one bad tuple among thousands still fails the build),
/// and the same tuples in two orders give the same initial states.
#[test]
fn bad_initial_tuples_are_an_error_and_good_ones_are_encoded_in_order() {
    let g = small();
    let sups = pair_supervisors(Design::Corrected, &g);
    // Repeated, so that they take several blocks of 4,096.
    let once = all_safe_tuples(&g);
    let good = Tuples::from_flat(2, once.flat().repeat(4096 / once.len() + 2));
    assert!(good.len() > 4096);
    let mut flat = good.flat().to_vec();
    let at = flat.len() - 3;
    flat[at] = Region { ring: 9, sector: 1 };
    let bad = Tuples::from_flat(2, flat);
    let e = ClosedLoop::new(g.clone(), sups.clone(), &bad).unwrap_err();
    assert!(
        e.to_string()
            .contains("an initial tuple needs 2 regions of the partition"),
        "{e}"
    );
    let threes = good.flat().len() / 3 * 3;
    let wide = Tuples::from_flat(3, good.flat()[..threes].to_vec());
    let e = ClosedLoop::new(g.clone(), sups.clone(), &wide).unwrap_err();
    assert!(e.to_string().contains("needs 2 regions"), "{e}");
    let cl = ClosedLoop::new(g.clone(), sups.clone(), &good).unwrap();
    let one_by_one: Vec<u64> = good
        .iter()
        .map(|t| cl.initial_state_of(t).unwrap())
        .collect();
    assert_eq!(cl.initial_states(), &one_by_one[..]);
}

#[test]
fn a_state_budget_gives_unknown_not_a_crash() {
    let g = small();
    let cl = closed(&g, pair_supervisors(Design::Corrected, &g));
    let r = check_closed_loop(&cl, 1, Some(100), None).unwrap();
    assert!(matches!(r.nonblocking, Some(Verdict::Unknown(_))));
}

/// The local supervisors `P_k(K_C)` of the paper's design in one projection form.
fn locals(g: &Geometry, form: Projection) -> (des::Automaton, des::Automaton) {
    let names = Names::new(2);
    let p = g.partition();
    let kc = paper_collision_avoidance(&names, 0, 1, p);
    let sets: Vec<Vec<String>> = (0..2)
        .map(|k| {
            names
                .local_events(k, p)
                .into_iter()
                .map(|e| e.name)
                .filter(|e| kc.alphabet().contains(e))
                .collect()
        })
        .collect();
    let agents = Agents::new(&kc, &sets).unwrap();
    let mut l = des::decompose::local_automata(&kc, &agents, form, &DcOptions::default()).unwrap();
    let b = l.pop().unwrap();
    (l.pop().unwrap(), b)
}

/// Two followers on a random small partition (`R_m` 20 m, `d_safe` 1 m, `d_alarm` just above
/// the largest region), the second `dist(partition, d_alarm)` metres away at `angle`.
fn two_followers(
    n_r: usize,
    n_theta: usize,
    dist: impl Fn(&Partition, f64) -> f64,
    angle: f64,
) -> Geometry {
    let p = Partition::new(20.0, n_r, n_theta).unwrap();
    let d_safe = 1.0;
    let d_alarm = d_safe + p.max_diameter() + 0.5;
    let dist = dist(&p, d_alarm);
    Geometry::new(
        p,
        vec![
            Point::new(0.0, 0.0),
            Point::new(dist * angle.cos(), dist * angle.sin()),
        ],
        d_safe,
        d_alarm,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    /// Obligation 5 on random small partitions: the refined closed loop with the local
    /// supervisors `P_1(K_C)`, `P_2(K_C)` behaves exactly like the one with `K_C`.
    #[test]
    fn decentralized_and_centralized_closed_loops_agree(
        n_r in 2usize..4,
        n_theta in 4usize..8,
        gap in 0.0..20.0f64,
        angle in 0.0..std::f64::consts::TAU,
    ) {
        // First circles at least d_alarm apart; horizons overlapping when gap is small.
        let g = two_followers(n_r, n_theta, |p, d_alarm| 2.0 * p.dr() + d_alarm + gap, angle);
        let central = closed(&g, pair_supervisors(Design::Paper, &g));
        for form in [Projection::Observer, Projection::Quotient] {
            let (a, b) = locals(&g, form);
            prop_assume!(a.is_deterministic() && b.is_deterministic());
            let decentral = closed(&g, vec![PairSupervisor::Decentralized(Box::new((a, b)))]);
            let (v, _) = lockstep(&central, &decentral, None);
            prop_assert!(v.holds(), "{:?}", v);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    /// Obligations 3 and 5 for the corrected design on random small partitions: `K_C'` equals
    /// the synchronous product of its projections from every initial pair when the move
    /// commands are shared, the hand-written local
    /// supervisors are those projections, and the closed loop flown with them behaves exactly
    /// like the one with `K_C'`.
    #[test]
    fn the_corrected_design_decomposes_and_its_local_supervisors_fly_the_same(
        n_r in 2usize..5,
        n_theta in 4usize..9,
        dist in 5.0..40.0f64,
        angle in 0.0..std::f64::consts::TAU,
    ) {
        let g = two_followers(n_r, n_theta, |_, _| dist, angle);
        let plan = Plan::new(&g, 0, 1);
        let kc = KcPrime::new(&g, &plan, 0, 1).unwrap();
        let roots: Vec<(Region, Region)> =
            all_safe_tuples(&g).into_iter().map(|t| (t[0], t[1])).collect();
        prop_assume!(!roots.is_empty());
        let out = split::direct_test(&kc, &Sharing::moves(kc.alphabet()), &roots, true, None);
        prop_assert!(out.verdict.holds(), "{:?}", out.verdict);
        let central = closed(&g, pair_supervisors(Design::Corrected, &g));
        let (v, pairs, _) = lockstep_locals(&central, &Sharing::moves, None).unwrap();
        prop_assert!(v.holds(), "{:?}", v);
        prop_assert!(pairs >= central.initial_states().len() as u64);
    }
}

#[test]
fn local_supervisors_that_do_not_see_each_others_commands_fly_differently() {
    let g = small();
    let central = closed(&g, pair_supervisors(Design::Corrected, &g));
    let (v, _, _) = lockstep_locals(&central, &Sharing::paper, None).unwrap();
    let Verdict::Violated(d) = v else {
        panic!("the paper's sharing flew like K_C': {v:?}")
    };
    // A second mover: the other follower's supervisor did not see the first command.
    assert!(d.detail.contains("only the local supervisors"), "{d:?}");
    assert!(!d.events.is_empty());
    let (v, _, _) = lockstep_locals(&central, &Sharing::moves, None).unwrap();
    assert!(v.holds(), "{v:?}");
}

#[test]
fn the_corrected_design_of_three_followers_flies_the_same_decentralized() {
    // Three followers on the small partition, far enough apart that every pair is safe in
    // its first circles.
    let p = Partition::new(20.0, 4, 9).unwrap();
    let g = Geometry::new(
        p,
        vec![
            Point::new(0.0, 0.0),
            Point::new(36.0, 0.0),
            Point::new(18.0, 31.0),
        ],
        1.0,
        17.0,
    );
    let central = closed(&g, pair_supervisors(Design::Corrected, &g));
    let (v, pairs, _) = lockstep_locals(&central, &Sharing::moves, None).unwrap();
    assert!(v.holds(), "{v:?}");
    let r = check_closed_loop(&central, 1, None, None).unwrap();
    assert_eq!(pairs, r.stats.states);
}

#[test]
fn lockstep_finds_a_difference() {
    let g = small();
    let names = Names::new(2);
    let paper = closed(&g, pair_supervisors(Design::Paper, &g));
    let broken = closed(
        &g,
        vec![PairSupervisor::Centralized(ignoring_collision_avoidance(
            &names,
            0,
            1,
            g.partition(),
        ))],
    );
    let (v, _) = lockstep(&paper, &broken, None);
    assert!(v.is_violated());
}

fn tiny() -> Partition {
    Partition::new(10.0, 3, 4).unwrap()
}

#[test]
fn snapshots_of_the_reconstructed_automata() {
    let p = tiny();
    let names = Names::new(2);
    insta::assert_snapshot!(
        "abstract_plant_A1_gen",
        des::format::faudes::write(&abstract_plant(&names, 0, &p)).unwrap()
    );
    insta::assert_snapshot!(
        "refined_plant_G2_dot",
        des::format::dot::write(&des::reach::accessible(&refined_plant(
            &names,
            1,
            &p,
            &[Region::new(2, 1)]
        )))
    );
    insta::assert_snapshot!(
        "reach_keep_KF1_dot",
        des::format::dot::write(&reach_keep(&names, 0, &p, false))
    );
    insta::assert_snapshot!(
        "collision_avoidance_KC_gen",
        des::format::faudes::write(&paper_collision_avoidance(&names, 0, 1, &p)).unwrap()
    );
}
