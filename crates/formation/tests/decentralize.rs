//! The synthesized design decentralized (issue 11, "Decentralization"): on the small geometry
//! of `tests/synthesis.rs`, the observations each follower needs, obligations 3 and 5, the
//! local supervisors' sizes (pinned), and laws of the direct test: the broadcast always holds,
//! the paper's sharing does not, and every kept observation's witness is a string of the
//! supervised closed loop replayed by the engine's own successor function.

mod common;
use common::small;

use checker::{Config, Model, Packed};
use des::Verdict;
use formation::Direction;
use formation::closedloop::all_safe_tuples;
use formation::decentralize::direct::{Node, Team};
use formation::decentralize::explicit::{Explicit, TooLarge};
use formation::decentralize::locals::materialize;
use formation::decentralize::{Events, Observations, Observed, decentralize};
use formation::synthesis::{Synthesized, synthesize_on};
use formation::witness::Witness;

/// The string of `w` replayed on `team`'s supervised closed loop by its successor function
/// (not `Explicit`): every event taken from the initial state of the witness's regions.
fn replays<S: Packed>(team: &Synthesized<S>, w: &Witness) -> bool {
    let cl = team.closed_loop();
    let plant = team.plant();
    let mut init = Vec::new();
    cl.init_states(&mut init);
    let Some(mut s) = init.into_iter().find(|&s| {
        let regions: Vec<String> = plant
            .positions(s)
            .iter()
            .map(|(r, _)| r.to_string())
            .collect();
        Some(regions.join(" / ")) == w.initial
    }) else {
        return false;
    };
    for step in &w.steps {
        let mut out = Vec::new();
        cl.successors(s, &mut out);
        match out
            .iter()
            .find(|&&(l, _)| plant.label_name_of(l) == step.event)
        {
            Some(&(_, t)) => s = t,
            None => return false,
        }
    }
    true
}

fn check<S: Packed>(team: &Synthesized<S>) {
    let (d, _) = decentralize(team, &Config::default()).unwrap().unwrap();
    // The trials one after the other (one thread) find the same, to the witnesses and counts,
    // as the trials run two at a time.
    let one = Config {
        threads: 1,
        ..Config::default()
    };
    let (sequential, _) = decentralize(team, &one).unwrap().unwrap();
    assert_eq!(format!("{sequential:?}"), format!("{d:?}"));
    assert_eq!(d.k, (1964, 3304, 572));
    assert!(d.direct.0.holds());
    assert!(d.bisimilar.0.holds());
    assert_eq!((d.direct.1, d.direct.2), (3096, 5028));
    assert_eq!(
        d.observations.summary(),
        "UAV1 observes nothing of the others; UAV2 observes d_1(*), C0_1, Cr-_1"
    );
    assert_eq!(d.dropped.len(), 9);
    let needed: Vec<(usize, Observed)> =
        d.needed.iter().map(|x| (x.follower, x.observed)).collect();
    assert_eq!(
        needed,
        vec![
            (1, Observed::Detections(0)),
            (1, Observed::Hover(0)),
            (1, Observed::Move(0, Direction::RadialIn)),
        ]
    );
    for x in &d.needed {
        let Verdict::Violated(w) = &x.without else {
            panic!("{} kept without a witness", x.observed)
        };
        assert!(replays(team, w), "{}: {w:?}", x.observed);
        assert!(w.summary.starts_with("the team allows"), "{}", w.summary);
    }
    let sizes: Vec<(u64, u64)> = d.locals.iter().map(|l| (l.states, l.transitions)).collect();
    assert_eq!(sizes, vec![(1162, 1328), (1964, 3304)]);
}

#[test]
fn the_synthesized_supervisor_on_the_small_geometry_decentralizes() {
    let g = small();
    let team = synthesize_on(g.clone(), &all_safe_tuples(&g), &Config::default()).unwrap();
    formation::with_width!(&team, s => check(s));
}

fn laws<S: Packed>(team: &Synthesized<S>) {
    let plant = team.plant();
    let k = Explicit::explore(&team.closed_loop(), None, None).unwrap();
    assert_eq!(k.len(), 1964);
    // A state budget and a limit (the memory budget's form) stop the table, each with its own
    // reason; a limit asked every 1,000 states stops at the first multiple where it says so.
    let at = |n| Explicit::explore(&team.closed_loop(), n, None).map(|k| k.len());
    assert_eq!(at(Some(1964)), Ok(1964));
    assert_eq!(at(Some(1963)), Err(TooLarge::States(1964)));
    let limit = des::lockstep::Limit::new(1000, |met| (met >= 1000).then(|| format!("{met}")));
    assert_eq!(
        Explicit::explore(&team.closed_loop(), None, Some(limit)).map(|k| k.len()),
        Err(TooLarge::Limit("1000".into()))
    );
    let events = Events::new(
        plant.alphabet(),
        plant.names(),
        plant.geometry().partition(),
    )
    .unwrap();
    let run = |obs: &Observations| {
        let mut t = Team::new(&k, obs.mask(&events));
        let roots: Vec<Node> = k.roots().iter().map(|&q| t.root(q)).collect();
        des::lockstep::Search::default().run(&mut t, roots)
    };
    // Everything broadcast: every projection is K itself, and the team is K.
    let all = Observations::broadcast(2);
    assert_eq!(all.count(), 12);
    assert_eq!(run(&all).end, des::lockstep::End::Agrees);
    for m in all.mask(&events) {
        let (size, a) = materialize(&k, m, Some((plant.alphabet(), "P".into())));
        assert_eq!((size.states, size.transitions), (1964, 3304));
        assert_eq!(a.unwrap().num_states(), 1964);
    }
    // The paper's sharing (own events and the pair's): not decomposable, at once.
    let native = run(&Observations::native(2));
    let des::lockstep::End::Differs { trace, .. } = native.end else {
        panic!("the paper's sharing decomposes the synthesized supervisor")
    };
    assert!(trace.len() <= 1, "{trace:?}");
    // Flown with those local supervisors, the plant does what the team supervisor forbids.
    let controls = formation::synthesis::controls(plant);
    let mut t = Team::new(&k, Observations::native(2).mask(&events)).flown(plant, &controls);
    let roots: Vec<Node> = k.roots().iter().map(|&q| t.root(q)).collect();
    let flown = des::lockstep::Search::default().run(&mut t, roots);
    assert!(matches!(flown.end, des::lockstep::End::Differs { .. }));
}

#[test]
fn broadcast_decomposes_and_the_papers_sharing_does_not() {
    let g = small();
    let team = synthesize_on(g.clone(), &all_safe_tuples(&g), &Config::default()).unwrap();
    formation::with_width!(&team, s => laws(s));
}
