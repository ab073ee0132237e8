//! The paper's scenario (section VI) flown under both designs: both followers reach ring 1 in
//! both formations, the second formation raises an alarm that is handled, the trace is a path of
//! the verified closed loop, and the followers never come within `d_safe`.

use formation::scenario::{Design as DesignName, Scenario};
use sim::design::FormationDesign;
use sim::flight::Flight;
use sim::scenario::SimulationSpec;
use sim::{Controller, Event, fly, trace};

fn flight(design: DesignName) -> Flight {
    let params = SimulationSpec::paper()
        .flight_params(&Scenario::paper())
        .unwrap();
    fly(&params, &FormationDesign(design)).unwrap()
}

fn names(f: &Flight, phase: usize) -> Vec<String> {
    f.phase_events(phase)
        .iter()
        .filter(|e| !matches!(e.event, Event::Detect { .. } | Event::Command { .. }))
        .map(|e| e.event.name())
        .collect()
}

fn common_checks(f: &Flight, design: DesignName) {
    assert!(f.anomalies.is_empty(), "{:?}", f.anomalies);
    for (p, s) in f.phases.iter().enumerate() {
        for k in 0..2 {
            assert!(
                s.reach[k].is_some(),
                "follower {} in formation {}",
                k + 1,
                p + 1
            );
        }
    }
    let v = trace::check(f, &FormationDesign(design));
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
    // The first formation starts as an alarm pair (d_alarm = 15 m), the second raises
    // Ca_12F: follower 2 enters follower 1's alarm zone, as in the paper. The corrected design
    // never stops anyone: it steers by its plan until the pair is clear.
    assert_eq!(names(&f, 0), ["Ca_12N", "Clr_12"]);
    assert_eq!(names(&f, 1), ["Ca_12F", "Clr_12"]);
}

#[test]
fn the_paper_design_stops_turns_and_releases() {
    let f = flight(DesignName::Paper);
    common_checks(&f, DesignName::Paper);
    let second = names(&f, 1);
    assert_eq!(
        &second[..4],
        ["Ca_12F", "Stop_2", "Clr_12", "R_12"],
        "{second:?}"
    );
    // Between the stop and the release, follower 1 turns anticlockwise and follower 2 only
    // hovers (K_C, section IV-B).
    let events = f.phase_events(1);
    let stop = events
        .iter()
        .position(|e| e.event.name() == "Stop_2")
        .unwrap();
    let release = events
        .iter()
        .position(|e| e.event.name() == "R_12")
        .unwrap();
    let during: Vec<Event> = events[stop..release].iter().map(|e| e.event).collect();
    assert!(during.contains(&Event::Command {
        k: 1,
        controller: Controller::ThetaPlus
    }));
    assert!(!during.iter().any(
        |e| matches!(e, Event::Command { k: 2, controller } if *controller != Controller::C0)
    ));
    assert!(
        !during
            .iter()
            .any(|e| matches!(e, Event::Detect { k: 2, .. }))
    );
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
        k: 1,
        l: 2,
        front: false,
    };
    match trace::check(&f, &FormationDesign(DesignName::Corrected)) {
        sim::TraceVerdict::Inconsistent(d) => {
            assert_eq!((d.phase, d.event.as_str()), (1, "Ca_12N"));
            assert!(d.allowed.contains(&"Ca_12F".to_string()), "{:?}", d.allowed);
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
