//! The closed loop on `checker::Composition` against the hand-written one it replaces, on every
//! reachable state of random small partitions, both designs, N = 2 and 3: the same successors
//! (as sets of event name and component tuple; the composition lists them in event order, the
//! old one in plant order), the same predecessors among the reachable states, marking,
//! collisions, controllability violations and state names, and the same checker results.

use std::collections::{BTreeSet, HashMap, VecDeque};

use checker::{Checker, Invariant, Model};
use formation::closedloop::{ClosedLoop, PairSupervisor, all_safe_tuples};
use formation::closedloop_legacy as legacy;
use formation::obligations::pair_supervisors;
use formation::scenario::Design;
use formation::{Geometry, Partition, Point};
use proptest::prelude::*;

fn old_sups(s: &[PairSupervisor]) -> Vec<legacy::PairSupervisor> {
    s.iter()
        .map(|x| match x {
            PairSupervisor::Centralized(a) => legacy::PairSupervisor::Centralized(a.clone()),
            PairSupervisor::Decentralized(ab) => legacy::PairSupervisor::Decentralized(ab.clone()),
            PairSupervisor::Corrected(p) => legacy::PairSupervisor::Corrected(p.clone()),
        })
        .collect()
}

type Succ = BTreeSet<(String, Vec<u32>)>;

fn compare(g: &Geometry, design: Design) -> Result<usize, TestCaseError> {
    let initial = all_safe_tuples(g);
    let sups = pair_supervisors(design, g);
    let old = legacy::ClosedLoop::new(g.clone(), old_sups(&sups), &initial).unwrap();
    let new = ClosedLoop::new(g.clone(), sups, &initial).unwrap();
    let comp = new.composition();
    let to_new = |s: u64| comp.encode(&old.digits(s)).unwrap();
    // Every reachable state of the old loop, with its successors.
    let mut seen: HashMap<u64, Succ> = HashMap::new();
    let mut queue: VecDeque<u64> = old.initial_states().iter().copied().collect();
    prop_assert_eq!(
        old.initial_states()
            .iter()
            .map(|&s| to_new(s))
            .collect::<Vec<_>>(),
        new.initial_states().to_vec()
    );
    let mut preds: HashMap<Vec<u32>, BTreeSet<Vec<u32>>> = HashMap::new();
    let mut buf = Vec::new();
    while let Some(s) = queue.pop_front() {
        if seen.contains_key(&s) {
            continue;
        }
        buf.clear();
        old.successors(s, &mut buf);
        let succ: Succ = buf
            .iter()
            .map(|&(l, t)| (old.label_name(l), old.digits(t)))
            .collect();
        for &(_, t) in &buf {
            preds
                .entry(old.digits(t))
                .or_default()
                .insert(old.digits(s));
            queue.push_back(t);
        }
        seen.insert(s, succ);
    }
    let reachable: BTreeSet<Vec<u32>> = seen.keys().map(|&s| old.digits(s)).collect();
    for (&s, succ) in &seen {
        let x = to_new(s);
        buf.clear();
        new.successors(x, &mut buf);
        let mine: Succ = buf
            .iter()
            .map(|&(l, t)| (new.label_name(l), comp.decode(t)))
            .collect();
        prop_assert_eq!(&mine, succ, "successors of {}", old.state_name(s));
        prop_assert_eq!(new.is_marked(x), old.is_marked(s));
        prop_assert_eq!(new.collision(x), old.collision(s));
        prop_assert_eq!(
            new.disabled_uncontrollable(x).is_some(),
            old.disabled_uncontrollable(s).is_some()
        );
        prop_assert_eq!(new.state_name(x), old.state_name(s));
        let mut p = Vec::new();
        prop_assert!(new.predecessors(x, &mut p));
        let got: BTreeSet<Vec<u32>> = p
            .iter()
            .map(|&q| comp.decode(q))
            .filter(|t| reachable.contains(t))
            .collect();
        let want = preds.get(&old.digits(s)).cloned().unwrap_or_default();
        prop_assert_eq!(got, want, "predecessors of {}", old.state_name(s));
    }
    // The checker's results on both.
    let a = summary(&old, old.hover_labels(), |s| old.collision(s).is_some());
    let b = summary(&new, new.hover_labels(), |s| new.collision(s).is_some());
    prop_assert_eq!(a, b);
    Ok(seen.len())
}

fn summary<M: Model>(m: &M, hover: Vec<u32>, bad: impl Fn(u64) -> bool + Send + Sync) -> String {
    let r = Checker::new(m)
        .threads(1)
        .invariant(Invariant::new("collision-free", bad))
        .nonblocking()
        .convergence(hover)
        .run()
        .unwrap();
    let len =
        |v: Option<&checker::PropertyVerdict>| v.map(|v| (v.word(), v.witness().map(|w| w.len())));
    format!(
        "{} {} {} deadlock {:?} collision {:?} nonblocking {:?} convergence {:?}",
        r.stats.states,
        r.stats.transitions,
        r.stats.depth,
        len(Some(&r.deadlock)),
        len(r.invariant("collision-free")),
        len(r.nonblocking.as_ref()),
        len(r.convergence.as_ref()),
    )
}

fn geometry(n: usize, n_r: usize, n_theta: usize, dist: f64, angle: f64) -> Geometry {
    let p = Partition::new(20.0, n_r, n_theta).unwrap();
    let d_safe = 1.0;
    let d_alarm = d_safe + p.max_diameter() + 0.5;
    let offsets = (0..n)
        .map(|k| {
            let a = angle + k as f64 * std::f64::consts::TAU / n as f64;
            Point::new(dist * a.cos(), dist * a.sin())
        })
        .collect();
    Geometry::new(p, offsets, d_safe, d_alarm)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]
    #[test]
    fn the_composition_is_the_old_closed_loop_for_two_followers(
        n_r in 2usize..5,
        n_theta in 4usize..9,
        dist in 3.0..25.0f64,
        angle in 0.0..std::f64::consts::TAU,
        corrected in any::<bool>(),
    ) {
        let g = geometry(2, n_r, n_theta, dist, angle);
        let design = if corrected { Design::Corrected } else { Design::Paper };
        compare(&g, design)?;
    }

    #[test]
    fn the_composition_is_the_old_closed_loop_for_three_followers(
        n_theta in 4usize..6,
        dist in 8.0..25.0f64,
        angle in 0.0..std::f64::consts::TAU,
        corrected in any::<bool>(),
    ) {
        let g = geometry(3, 2, n_theta, dist, angle);
        let design = if corrected { Design::Corrected } else { Design::Paper };
        compare(&g, design)?;
    }
}
