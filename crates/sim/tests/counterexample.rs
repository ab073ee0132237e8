//! Counterexample flights on the paper's scenario: the closed-loop counterexamples `verify`
//! finds for the paper's design, found again and flown from the points of closest approach of
//! their initial regions. Their classifications are pinned, and the classification's laws are
//! checked on hand-made scripts (a wrong detection diverges, an event that never comes
//! diverges, a separation above `d_safe` is spurious).

use des::Verdict;
use std::sync::OnceLock;

use formation::design::DesignName;
use formation::obligation::Obligation;
use formation::obligations::closed_loop_counterexamples;
use formation::scenario::Scenario;
use formation::witness::Witness;
use formation::{Point, Region};
use sim::counterexample::{
    Classification, CounterexampleFlight, Ending, LAPS, Script, ScriptStep, fly_script,
};
use sim::design::FormationDesign;
use sim::flight::FlightParams;
use sim::scenario::SimulationSpec;
use sim::{Controller, Event, trace};

fn params() -> FlightParams {
    SimulationSpec::paper()
        .flight_params(&Scenario::paper())
        .unwrap()
}

fn desired(formation: &str) -> Vec<Point> {
    let s = Scenario::paper();
    let f = s.formations.iter().find(|f| f.name == formation).unwrap();
    f.offsets.iter().map(|o| Point::new(o[0], o[1])).collect()
}

/// The paper design's closed-loop rows of `formation`, explored once per test run.
fn rows(formation: &str) -> &'static [(Obligation, Verdict<Witness>)] {
    type Rows = Vec<(Obligation, Verdict<Witness>)>;
    static ROWS: [OnceLock<Rows>; 2] = [OnceLock::new(), OnceLock::new()];
    let i = usize::from(formation == "phase2");
    ROWS[i].get_or_init(|| {
        closed_loop_counterexamples(&Scenario::paper(), &DesignName::Paper, formation, 0, None)
            .unwrap()
    })
}

/// The paper design's counterexample of `obligation` in `formation`, flown; with the witness's
/// event names `verify` prints.
fn flown(
    obligation: Obligation,
    formation: &str,
    ending: Ending,
) -> (CounterexampleFlight, Vec<String>) {
    let Some((_, Verdict::Violated(witness))) =
        rows(formation).iter().find(|(n, _)| *n == obligation)
    else {
        panic!("{obligation} ({formation}) is not violated");
    };
    let script = Script::of_witness(witness, ending).unwrap();
    let design = FormationDesign::builtin(&DesignName::Paper).expect("a built-in design");
    let cx = fly_script(&params(), &desired(formation), &script, &design).unwrap();
    let events = witness.steps.iter().map(|s| s.event.clone()).collect();
    (cx, events)
}

fn witness_of(obligation: Obligation) -> Witness {
    match rows("phase1").iter().find(|(n, _)| *n == obligation) {
        Some((_, Verdict::Violated(w))) => w.clone(),
        _ => panic!("{obligation} holds"),
    }
}

fn rounded(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// Every trace event was flown, in order, and the flight replays on the verified closed loop.
fn reproduced(cx: &CounterexampleFlight, witness: &[String]) {
    assert!(cx.departure.is_none(), "{:?}", cx.departure);
    let flown: Vec<&str> = cx.steps.iter().map(|s| s.event.as_str()).collect();
    assert_eq!(&flown[..witness.len()], witness);
    assert!(cx.steps.iter().all(|s| s.time.is_some()));
    let v = trace::check(
        &cx.flight,
        &FormationDesign::builtin(&DesignName::Paper).expect("a built-in design"),
    );
    assert!(v.is_consistent(), "{v}");
    assert!(cx.flight.anomalies.is_empty(), "{:?}", cx.flight.anomalies);
}

#[test]
fn the_paper_collision_is_real_in_phase1_and_spurious_in_phase2() {
    // The handler turns anticlockwise into the region of the follower it stopped, and on. In
    // phase 1 the UAVs pass closer than d_safe = 3 m while in the collision pair; in phase 2
    // they stay 4.76 m apart until the handler leaves it.
    for (formation, initial, separation, class) in [
        (
            "phase1",
            [Region::new(6, 19), Region::new(1, 1)],
            2.35,
            Classification::Real,
        ),
        (
            "phase2",
            [Region::new(9, 2), Region::new(1, 1)],
            4.76,
            Classification::Spurious,
        ),
    ] {
        let (cx, witness) = flown(Obligation::CollisionFree, formation, Ending::Collision);
        assert_eq!(cx.script.initial, initial, "{formation}");
        assert_eq!(witness.len(), 4, "{witness:?}");
        assert_eq!(&witness[..3], ["Ca_12F", "Stop_2", "Ct+_1"]);
        reproduced(&cx, &witness);
        assert_eq!(cx.classification, class, "{formation}");
        assert_eq!(rounded(cx.min_separation.0), separation, "{formation}");
        // The followers start inside their initial regions.
        let p = &cx.flight.params.partition;
        for (start, region) in cx.start.iter().zip(initial) {
            assert_eq!(p.locate(*start), Some(region));
        }
    }
}

#[test]
fn the_paper_convergence_lasso_circles_in_the_air() {
    let (cx, witness) = flown(Obligation::Convergence, "phase1", Ending::Trace);
    let start = cx.script.loop_start.unwrap();
    reproduced(&cx, &witness);
    assert_eq!(cx.classification, Classification::Real);
    // The prefix once and the cycle LAPS times.
    assert_eq!(cx.steps.len(), start + LAPS * (witness.len() - start));
}

#[test]
fn the_paper_blocking_state_does_not_reach_the_formation() {
    let (cx, witness) = flown(Obligation::Nonblocking, "phase1", Ending::Blocking);
    assert!(witness.is_empty());
    assert_eq!(cx.classification, Classification::Real);
    let last = cx.flight.samples.last().unwrap();
    assert!(
        last.time >= sim::counterexample::BLOCKING_FLIGHT - 0.1,
        "{}",
        last.time
    );
    assert!(
        cx.flight
            .samples
            .iter()
            .all(|s| s.regions.iter().any(|r| r.ring > 1))
    );
}

#[test]
fn a_formation_that_does_not_exist_is_an_error() {
    let e = closed_loop_counterexamples(&Scenario::paper(), &DesignName::Paper, "phase9", 0, None)
        .err()
        .unwrap();
    assert!(e.to_string().contains("no formation 'phase9'"), "{e}");
    let names: Vec<Obligation> = rows("phase1").iter().map(|(n, _)| *n).collect();
    assert_eq!(names, Obligation::CLOSED_LOOP);
    // A witness without its typed path (not from the closed loop) is refused.
    let mut w = witness_of(Obligation::CollisionFree);
    w.path.clear();
    assert!(Script::of_witness(&w, Ending::Collision).is_err());
}

/// A hand-made script on the first formation: follower 1 starts in `(5,17)`, follower 2 far
/// away in `(5,1)` (no alarm), and follower 1 moves in radially.
fn radial_script(detected: Region) -> Script {
    let f2 = Region::new(5, 1);
    Script {
        initial: vec![Region::new(5, 17), f2],
        steps: vec![
            ScriptStep {
                event: Event::Command {
                    k: 1,
                    controller: Controller::RMinus,
                },
                regions: vec![Region::new(5, 17), f2],
            },
            ScriptStep {
                event: Event::Detect {
                    k: 1,
                    region: detected,
                },
                regions: vec![detected, f2],
            },
        ],
        loop_start: None,
        ending: Ending::Collision,
    }
}

#[test]
fn a_detection_the_flight_does_not_make_diverges_there() {
    let design = FormationDesign::builtin(&DesignName::Paper).expect("a built-in design");
    let cx = fly_script(
        &params(),
        &desired("phase1"),
        &radial_script(Region::new(5, 18)),
        &design,
    )
    .unwrap();
    assert_eq!(cx.classification, Classification::Diverged);
    let d = cx.departure.unwrap();
    assert_eq!((d.index, d.expected.as_str()), (1, "d_1(5,18)"));
    assert_eq!(d.happened.as_deref(), Some("d_1(4,17)"));
    assert!(cx.steps[0].time.is_some() && cx.steps[1].time.is_none());
}

#[test]
fn an_event_that_never_comes_diverges_at_the_end_of_the_bounded_flight() {
    let design = FormationDesign::builtin(&DesignName::Paper).expect("a built-in design");
    let mut script = radial_script(Region::new(4, 17));
    // No command: follower 2 hovers, its detection never comes, nothing else happens.
    script.steps = vec![ScriptStep {
        event: Event::Detect {
            k: 2,
            region: Region::new(4, 1),
        },
        regions: vec![Region::new(5, 17), Region::new(4, 1)],
    }];
    let cx = fly_script(&params(), &desired("phase1"), &script, &design).unwrap();
    assert_eq!(cx.classification, Classification::Diverged);
    let d = cx.departure.unwrap();
    assert_eq!((d.index, d.happened), (0, None));
    assert!(d.time >= sim::counterexample::WAIT_PER_EVENT, "{}", d.time);
}

#[test]
fn a_reproduced_collision_is_real_or_spurious_by_the_real_separation() {
    let design = FormationDesign::builtin(&DesignName::Paper).expect("a built-in design");
    let script = radial_script(Region::new(4, 17));
    let base = params();
    let cx = fly_script(&base, &desired("phase1"), &script, &design).unwrap();
    assert!(cx.departure.is_none(), "{:?}", cx.departure);
    let d = cx.min_separation.0;
    assert!(d > base.d_safe, "{d}");
    assert_eq!(cx.classification, Classification::Spurious);
    // The same flight judged against a d_safe above its minimum separation is real.
    let strict = FlightParams {
        d_safe: d + 1.0,
        ..base
    };
    let cx = fly_script(&strict, &desired("phase1"), &script, &design).unwrap();
    assert_eq!(cx.classification, Classification::Real);
}
