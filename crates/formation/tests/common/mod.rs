//! What several integration tests of `formation` share: the small two-follower geometry whose
//! counts they pin (`docs/synthesis.md`, "small geometry": 30,930 plant states; the corrected
//! closed loop's 1,712 states).

use formation::{Geometry, Partition, Point};

/// Two followers 36 m apart, 20 m horizons, 3 rings of 6.7 m and 8 sectors: the largest region
/// is 15.3 m across, so `d_alarm` = 17 m and `d_safe` = 1 m are valid (an alarm comes before a
/// collision).
pub fn small() -> Geometry {
    let p = Partition::new(20.0, 4, 9).unwrap();
    assert!(17.0 - 1.0 > p.max_diameter());
    Geometry::new(
        p,
        vec![Point::new(0.0, 0.0), Point::new(36.0, 0.0)],
        1.0,
        17.0,
    )
}
