//! The synthesized design flown (issue 11, "`simulate --design synthesized` flies it"): each
//! follower runs its plant `G_k` and its local supervisor `P_k(K)` with the observations
//! `verify` finds, on `models/paper17.toml` with follower 2 starting where the pair is not a
//! collision. No anomaly, both followers reach the first formation, the followers never come
//! within `d_safe`, and the trace is a path of the plant under the team supervisor.

use formation::design::DesignName;
use formation::scenario::Scenario;
use sim::design::FormationDesign;
use sim::scenario::SimulationSpec;
use sim::{fly, trace};

#[test]
fn the_synthesized_design_flies_and_its_trace_replays() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/paper17.toml");
    let text = std::fs::read_to_string(path).unwrap();
    // In the file, the phase-1 initial regions are a collision pair, which synthesis excludes.
    let text = text.replace(
        "initial = [[-41.9, -0.9], [-17.5, 0.5]]",
        "initial = [[-41.9, -0.9], [20.0, -25.0]]",
    );
    let scenario = Scenario::parse(&text).unwrap();
    let params = SimulationSpec::paper().flight_params(&scenario).unwrap();
    let design = FormationDesign::builtin(&DesignName::Synthesized).unwrap();
    let f = fly(&params, &design).unwrap();
    assert!(f.anomalies.is_empty(), "{:?}", f.anomalies);
    let start: Vec<String> = f.phases[0]
        .initial_regions
        .iter()
        .map(|r| r.to_string())
        .collect();
    assert_eq!(start, ["(9,9)", "(7,14)"]);
    assert!(
        f.phases[0].reach.iter().all(Option::is_some),
        "{:?}",
        f.phases[0].reach
    );
    assert!(
        f.min_separation.0 > f.params.d_safe,
        "{:?}",
        f.min_separation
    );
    let v = trace::check(&f, &design);
    assert!(v.is_consistent(), "{v}");
}
