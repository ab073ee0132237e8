//! SPIN counts the states of the refined closed loop ([`formation::promela`]) of a small
//! partition, for both designs with two followers, and must store exactly the engine's
//! reachable states plus one (the process's start, before it picks an initial tuple). The
//! closed loop without one of its urgency rules (stop requests preempt detections; pending
//! alarms and `Clr` block them) is another model, and SPIN's count then differs. Skips with a
//! printed reason only where `spin` or a C compiler is missing.

mod common;
use common::small;

use std::path::Path;

use formation::Geometry;
use formation::closedloop::{ClosedLoop, PairSupervisor, all_safe_tuples};
use formation::design::DesignName as Design;
use formation::obligations::check_closed_loop;
use formation::promela::{Urgency, export};

/// Runs SPIN's breadth-first search on `model`; returns the states stored.
fn spin_states(dir: &Path, model: &str) -> u64 {
    oracle::spin::states_stored(dir, model).unwrap_or_else(|e| panic!("{e}"))
}

/// The supervisor of every pair of a pairwise design.
fn pair_supervisors(design: Design, g: &Geometry) -> Vec<PairSupervisor> {
    design
        .builtin()
        .expect("a built-in design")
        .pair_supervisors(g)
        .expect("a pairwise design")
}

/// (engine's reachable states, SPIN's stored states) of `design` on `g`.
fn counts(dir: &Path, g: &Geometry, design: Design, urgency: Urgency) -> (u64, u64) {
    let sups = pair_supervisors(design, g);
    let cl = ClosedLoop::new(g.clone(), sups.clone(), &all_safe_tuples(g)).unwrap();
    let ours = check_closed_loop(&cl, 1, None, None).unwrap().stats.states;
    let pml = export(&cl, &sups, urgency).unwrap();
    (ours, spin_states(dir, &pml))
}

#[test]
fn spin_stores_the_closed_loops_states() {
    if !oracle::spin::for_tests() {
        return;
    }
    let base = std::env::temp_dir().join(format!("aviary-spin-cl-{}", std::process::id()));
    let g = small();
    let paper = counts(&base.join("paper"), &g, Design::Paper, Urgency::Both);
    let corrected = counts(
        &base.join("corrected"),
        &g,
        Design::Corrected,
        Urgency::Both,
    );
    eprintln!("(engine, SPIN) states: paper {paper:?}, corrected {corrected:?}");
    assert_eq!(paper, (2509, 2509 + 1));
    assert_eq!(corrected, (1712, 1712 + 1));
    // Without either urgency rule SPIN explores another model. The paper's K_C stops
    // followers, and detections the stops preempt now happen; both designs raise alarms, and
    // detections that a pending alarm or Clr blocks now happen.
    for (dir, design, urgency) in [
        ("no-stops", Design::Paper, Urgency::NoStopPriority),
        ("no-alarms-paper", Design::Paper, Urgency::NoAlarmUrgency),
        (
            "no-alarms-corrected",
            Design::Corrected,
            Urgency::NoAlarmUrgency,
        ),
    ] {
        let (ours, spin) = counts(&base.join(dir), &g, design.clone(), urgency);
        eprintln!("{dir}: engine {ours}, SPIN {spin}");
        assert_ne!(
            spin,
            ours + 1,
            "{urgency:?} made no difference for {design:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&base);
}
