//! Property test: from random initial offsets inside the control horizon (not a collision pair),
//! the corrected design's flight is consistent with the verified closed loop and collision-free
//! (DESIGN.md section 7; issue 6).

use formation::design::DesignName;
use formation::scenario::Scenario;
use formation::{Point, Region};
use proptest::prelude::*;
use sim::design::FormationDesign;
use sim::scenario::SimulationSpec;
use sim::{Phase, fly, trace};

/// A polar offset strictly inside the horizon and off the partition's circles and rays.
fn offset() -> impl Strategy<Value = Point> {
    (0.3f64..49.7, 0.0f64..std::f64::consts::TAU)
        .prop_map(|(r, t)| Point::polar(Point::new(0.0, 0.0), r, t))
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 6,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_starts_fly_consistently_and_never_collide(a in offset(), b in offset()) {
        let scenario = Scenario::paper();
        let mut params = SimulationSpec::paper().flight_params(&scenario).unwrap();
        let desired = params.phases[0].desired.clone();
        let geometry = scenario.geometry(&scenario.formations[0]).unwrap();
        let p = params.partition;
        let (ra, rb): (Region, Region) = (p.locate(a).unwrap(), p.locate(b).unwrap());
        prop_assume!(!geometry.is_collision(0, ra, 1, rb));
        params.phases = vec![Phase { start: 0.0, desired, initial: Some(vec![a, b]) }];
        params.end_time = 150.0;
        let design = FormationDesign::builtin(&DesignName::Corrected).expect("a built-in design");
        let flight = fly(&params, &design).unwrap();
        let verdict = trace::check(&flight, &design);
        prop_assert!(verdict.is_consistent(), "{verdict}");
        prop_assert!(flight.anomalies.is_empty(), "{:?}", flight.anomalies);
        prop_assert!(
            flight.min_separation.0 > params.d_safe,
            "min separation {:?} from {ra} / {rb}", flight.min_separation
        );
    }
}
