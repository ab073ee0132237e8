//! The paper's scenario (section VI) flown under both designs, with the continuous formation
//! switch: the second formation starts where the first left the followers. The trace is a path
//! of the verified closed loops of both formations, across the switch, and the followers never
//! come within `d_safe`. The corrected design reaches both formations; the paper's design stops
//! follower 1 after the switch and circles follower 2 around its formation for good (the
//! convergence counterexample of `verify`, flown).

use formation::Region;
use formation::design::DesignName;
use formation::scenario::Scenario;
use sim::design::FormationDesign;
use sim::flight::Flight;
use sim::scenario::SimulationSpec;
use sim::{Controller, Event, fly, trace};

fn flight(design: DesignName) -> Flight {
    let params = SimulationSpec::paper()
        .flight_params(&Scenario::paper())
        .unwrap();
    fly(
        &params,
        &FormationDesign::builtin(&design).expect("a built-in design"),
    )
    .unwrap()
}

fn names(f: &Flight, phase: usize) -> Vec<String> {
    f.phase_events(phase)
        .iter()
        .filter(|e| !matches!(e.event, Event::Detect { .. } | Event::Command { .. }))
        .map(|e| e.event.name())
        .collect()
}

/// Each follower's reach time in each formation, rounded to 0.1 s.
fn reach(f: &Flight) -> Vec<Vec<Option<f64>>> {
    f.phases
        .iter()
        .map(|s| {
            s.reach
                .iter()
                .map(|t| t.map(|t| (t * 10.0).round() / 10.0))
                .collect()
        })
        .collect()
}

/// The time of the first alarm of formation `p`, rounded to 0.1 s.
fn first_alarm(f: &Flight, p: usize) -> f64 {
    let t = f
        .phase_events(p)
        .iter()
        .find(|e| matches!(e.event, Event::Alarm { .. }))
        .unwrap()
        .time;
    (t * 10.0).round() / 10.0
}

fn common_checks(f: &Flight, design: DesignName) {
    assert!(f.anomalies.is_empty(), "{:?}", f.anomalies);
    // The switch keeps the followers where they were: no transit, no jump.
    let switch = f.phases[1].switch.as_ref().unwrap();
    assert_eq!((switch.time, switch.transit), (50.0, None));
    assert_eq!(f.phases[1].start, 50.0);
    for (k, o) in switch.offsets.iter().enumerate() {
        assert_eq!(*o, f.phases[1].initial_offsets[k]);
    }
    let v = trace::check(
        f,
        &FormationDesign::builtin(&design).expect("a built-in design"),
    );
    assert!(v.is_consistent(), "{v}");
    assert!(
        f.min_separation.0 > f.params.d_safe,
        "{:?}",
        f.min_separation
    );
    // The initial regions of the paper's offsets (DESIGN.md section 4 worked example).
    let start: Vec<String> = f.phases[0]
        .initial_regions
        .iter()
        .map(|r| r.to_string())
        .collect();
    assert_eq!(start, ["(9,17)", "(4,16)"]);
}

#[test]
fn the_corrected_design_handles_the_second_formation_by_its_plan() {
    let f = flight(DesignName::Corrected);
    common_checks(&f, DesignName::Corrected);
    // The first formation starts as an alarm pair (d_alarm = 15 m); after the switch follower 1
    // enters follower 2's alarm zone (the paper reports an alarm at 55.8 s). The corrected
    // design never stops anyone: it steers by its plan until the pair is clear.
    assert_eq!(names(&f, 0), ["Ca_12N", "Clr_12"]);
    assert_eq!(names(&f, 1), ["Ca_21F", "Clr_21"]);
    assert_eq!(first_alarm(&f, 1), 56.7);
    // The switch found the followers in (10,3) and (5,22) of the new partitions.
    let second: Vec<String> = f.phases[1]
        .initial_regions
        .iter()
        .map(|r| r.to_string())
        .collect();
    assert_eq!(second, ["(10,3)", "(5,22)"]);
    assert_eq!(
        reach(&f),
        [[Some(29.0), Some(38.8)], [Some(36.1), Some(45.9)]]
    );
}

#[test]
fn the_paper_design_stops_one_follower_and_circles_the_other_after_the_switch() {
    let f = flight(DesignName::Paper);
    common_checks(&f, DesignName::Paper);
    // The first formation: stop, release, both reach ring 1.
    assert_eq!(names(&f, 0), ["Ca_12N", "Stop_2", "Clr_12", "R_12"]);
    // After the switch follower 1 enters follower 2's alarm zone in front; follower 2 stops it
    // and turns anticlockwise (K_C, section IV-B) around its own desired position in ring 3,
    // and the pair never leaves the alarm pairs: no release, no formation.
    assert_eq!(names(&f, 1), ["Ca_21F", "Stop_1"]);
    assert_eq!(first_alarm(&f, 1), 55.1);
    assert_eq!(reach(&f), [[Some(29.0), Some(23.1)], [None, None]]);
    let events = f.phase_events(1);
    let stop = events
        .iter()
        .position(|e| e.event.name() == "Stop_1")
        .unwrap();
    let after: Vec<Event> = events[stop..].iter().map(|e| e.event).collect();
    assert!(
        !after
            .iter()
            .any(|e| matches!(e, Event::Detect { k: 1, .. }))
    );
    let circling: Vec<Region> = after
        .iter()
        .filter_map(|e| match e {
            Event::Detect { k: 2, region } => Some(*region),
            _ => None,
        })
        .collect();
    assert!(circling.len() >= 20, "{circling:?}");
    assert!(circling.iter().all(|r| r.ring == 3), "{circling:?}");
    assert!(after.iter().all(|e| !matches!(
        e,
        Event::Command { k: 2, controller } if *controller != Controller::ThetaPlus
    )));
}

#[test]
fn the_replay_rejects_an_alarm_the_monitor_would_not_raise() {
    // Flip the second formation's alarm from "in front" to "not in front": the verified closed
    // loop's monitor raises Ca_12F there, so the replay must stop at exactly that event.
    let mut f = flight(DesignName::Corrected);
    let at = f
        .events
        .iter()
        .position(|e| e.phase == 1 && matches!(e.event, Event::Alarm { .. }))
        .unwrap();
    f.events[at].event = Event::Alarm {
        k: 2,
        l: 1,
        front: false,
    };
    match trace::check(
        &f,
        &FormationDesign::builtin(&DesignName::Corrected).expect("a built-in design"),
    ) {
        sim::TraceVerdict::Inconsistent(d) => {
            assert_eq!((d.phase, d.event.as_str()), (1, "Ca_21N"));
            assert!(d.allowed.contains(&"Ca_21F".to_string()), "{:?}", d.allowed);
            // The alarm is urgent: no detection may come first.
            assert!(
                !d.allowed.iter().any(|e| e.starts_with("d_")),
                "{:?}",
                d.allowed
            );
        }
        v => panic!("{v}"),
    }
}
