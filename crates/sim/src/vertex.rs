//! The exact vertex-condition check of every region controller (DESIGN.md section 5,
//! obligation 7; the conditions of MATH.md 1.5, after Belta & Habets 2006).
//!
//! For each region and each available controller the stored vertex values are tested:
//! - `C0`: every edge inward at its vertices (invariance, non-strict);
//! - an exit controller: the exit coordinate strictly monotone at all four vertices (finite exit
//!   time `<= width / min speed`) and the blocked edges *strictly* inward at their vertices, so a
//!   trajectory starting inside leaves through an interior point of the chosen edge;
//! - the speed bound `A^2 + r_{i+1}^2 B^2 <= u_max^2`, `A = max |w_r(v)|`, `B = max |w_theta(v)|`.
//!
//! The sign tests are exact on the stored `f64` values (no trigonometry is involved: the vertex
//! values are what the simulator interpolates). The speed bound is evaluated with a margin that
//! covers the rounding of its four floating-point operations, so "holds" is sound.

use std::fmt;

use des::Verdict;
use formation::{Partition, Region};
use serde::Serialize;

use crate::controller::{Controller, Gains, Law};
use crate::multiaffine::{Cell, Polar};

/// A failed vertex condition: where, which controller, which vertex, and what failed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VertexViolation {
    /// The region whose controller fails.
    pub region: Region,
    /// The failing controller.
    pub controller: Controller,
    /// The vertex (`0..=3` for `v0..v3`, MATH.md 1.3) where the condition fails; for the speed
    /// bound, the vertex with the largest `w_r^2 + r_{i+1}^2 w_theta^2`.
    pub vertex: usize,
    /// The failed condition with the offending value.
    pub condition: String,
}

impl fmt::Display for VertexViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "region {}, controller {}, vertex v{}: {}",
            self.region, self.controller, self.vertex, self.condition
        )
    }
}

/// The result of checking every controller of every region.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VertexReport {
    /// The number of regions checked.
    pub regions: usize,
    /// The number of (region, controller) laws checked (`Cr-` in ring 1 and `Cr+` in the outer
    /// ring do not exist and are not counted).
    pub laws: usize,
    /// The number of individual conditions evaluated.
    pub conditions: usize,
    /// The number of laws with at least one failed condition.
    pub failed_laws: usize,
    /// The largest guaranteed exit time over all exit controllers, in seconds
    /// (`width / min speed`, MATH.md 1.5); infinite when some exit speed is not positive.
    pub max_exit_time: f64,
    /// Holds, or violated with the first failure in region order, then controller order.
    pub verdict: Verdict<VertexViolation>,
}

/// Checks every controller of every region of `partition` against its vertex conditions and the
/// speed bound `u_max` (obligation 7).
pub fn check_all(partition: &Partition, u_max: f64, gains: &Gains) -> VertexReport {
    let mut report = VertexReport {
        regions: 0,
        laws: 0,
        conditions: 0,
        failed_laws: 0,
        max_exit_time: 0.0,
        verdict: Verdict::Holds,
    };
    for region in partition.regions() {
        report.regions += 1;
        let cell = Cell::of(partition, region);
        for controller in Controller::ALL {
            let Ok(law) = Law::new(&cell, partition.rings(), controller, gains) else {
                continue;
            };
            report.laws += 1;
            let outcome = check_law(&cell, controller, &law, u_max);
            report.conditions += outcome.conditions;
            if let Some(t) = outcome.exit_time {
                report.max_exit_time = report.max_exit_time.max(t);
            }
            if let Some(v) = outcome.violation {
                report.failed_laws += 1;
                if report.verdict.holds() {
                    report.verdict = Verdict::Violated(v);
                }
            }
        }
    }
    if !(u_max.is_finite() && u_max > 0.0) {
        report.verdict = Verdict::Unknown(format!("u_max must be a positive number, got {u_max}"));
    }
    report
}

/// The outcome of checking one law.
#[derive(Clone, Debug, PartialEq)]
pub struct LawCheck {
    /// The number of conditions evaluated.
    pub conditions: usize,
    /// The guaranteed exit time bound of an exit controller (`None` for `C0`).
    pub exit_time: Option<f64>,
    /// The first failed condition, if any.
    pub violation: Option<VertexViolation>,
}

/// Which sign a vertex value must have.
#[derive(Clone, Copy)]
enum Sign {
    Pos,
    Neg,
    NonNeg,
    NonPos,
}

impl Sign {
    fn holds(self, x: f64) -> bool {
        match self {
            Sign::Pos => x > 0.0,
            Sign::Neg => x < 0.0,
            Sign::NonNeg => x >= 0.0,
            Sign::NonPos => x <= 0.0,
        }
    }

    fn text(self) -> &'static str {
        match self {
            Sign::Pos => "> 0",
            Sign::Neg => "< 0",
            Sign::NonNeg => ">= 0",
            Sign::NonPos => "<= 0",
        }
    }
}

/// One sign test: component (`true` = radial), vertex, sign, and why.
type Test = (bool, usize, Sign, &'static str);

/// The sign tests of a controller (MATH.md 1.5, with strictly inward blocked edges for the exit
/// controllers).
fn sign_tests(controller: Controller) -> Vec<Test> {
    use Sign::*;
    let inner = "inner arc E_r- inward";
    let outer = "outer arc E_r+ inward";
    let lo = "ray E_theta- inward";
    let hi = "ray E_theta+ inward";
    match controller {
        Controller::C0 => vec![
            (true, 1, NonPos, outer),
            (true, 2, NonPos, outer),
            (true, 0, NonNeg, inner),
            (true, 3, NonNeg, inner),
            (false, 0, NonNeg, lo),
            (false, 1, NonNeg, lo),
            (false, 3, NonPos, hi),
            (false, 2, NonPos, hi),
        ],
        Controller::RPlus | Controller::RMinus => {
            let (s, why) = if controller == Controller::RPlus {
                (Pos, "r strictly increasing (exit E_r+)")
            } else {
                (Neg, "r strictly decreasing (exit E_r-)")
            };
            let mut t: Vec<Test> = (0..4).map(|m| (true, m, s, why)).collect();
            t.extend([
                (false, 0, Pos, "ray E_theta- strictly inward"),
                (false, 1, Pos, "ray E_theta- strictly inward"),
                (false, 3, Neg, "ray E_theta+ strictly inward"),
                (false, 2, Neg, "ray E_theta+ strictly inward"),
            ]);
            t
        }
        Controller::ThetaPlus | Controller::ThetaMinus => {
            let (s, why) = if controller == Controller::ThetaPlus {
                (Pos, "theta strictly increasing (exit E_theta+)")
            } else {
                (Neg, "theta strictly decreasing (exit E_theta-)")
            };
            let mut t: Vec<Test> = (0..4).map(|m| (false, m, s, why)).collect();
            t.extend([
                (true, 1, Neg, "outer arc E_r+ strictly inward"),
                (true, 2, Neg, "outer arc E_r+ strictly inward"),
                (true, 0, Pos, "inner arc E_r- strictly inward"),
                (true, 3, Pos, "inner arc E_r- strictly inward"),
            ]);
            t
        }
    }
}

/// Checks one law in one cell: its sign conditions, then the speed bound.
pub fn check_law(cell: &Cell, controller: Controller, law: &Law, u_max: f64) -> LawCheck {
    let w = law.vertex_values(cell);
    let violation = |vertex, condition| VertexViolation {
        region: cell.region,
        controller,
        vertex,
        condition,
    };
    let mut out = LawCheck {
        conditions: 0,
        exit_time: exit_time(cell, controller, &w),
        violation: None,
    };
    for (radial, m, sign, why) in sign_tests(controller) {
        out.conditions += 1;
        let x = if radial { w[m].r } else { w[m].theta };
        if !sign.holds(x) {
            let name = if radial { "w_r" } else { "w_theta" };
            out.violation = Some(violation(
                m,
                format!("{name}(v{m}) = {x} must be {} ({why})", sign.text()),
            ));
            return out;
        }
    }
    out.conditions += 1;
    let a = w.iter().map(|p| p.r.abs()).fold(0.0, f64::max);
    let b = w.iter().map(|p| p.theta.abs()).fold(0.0, f64::max);
    let lhs = a * a + cell.r_hi * cell.r_hi * b * b;
    // Four roundings on the left, one on the right: a relative margin of 8 ulp covers them.
    let eps = 8.0 * f64::EPSILON;
    let fits = lhs.is_finite() && lhs * (1.0 + eps) <= u_max * u_max * (1.0 - eps);
    if !fits {
        let speed2 = |p: &Polar| p.r * p.r + cell.r_hi * cell.r_hi * p.theta * p.theta;
        let m = (0..4).fold(0, |best, m| {
            if speed2(&w[m]) > speed2(&w[best]) {
                m
            } else {
                best
            }
        });
        out.violation = Some(violation(
            m,
            format!(
                "speed bound A^2 + r_(i+1)^2 B^2 = {lhs:.6} exceeds u_max^2 = {:.6} \
                 (A = {a:.6}, B = {b:.6}, r_(i+1) = {})",
                u_max * u_max,
                cell.r_hi
            ),
        ));
    }
    out
}

/// The guaranteed exit time `width / min speed` of an exit controller (MATH.md 1.5).
fn exit_time(cell: &Cell, controller: Controller, w: &[Polar; 4]) -> Option<f64> {
    let (width, speeds): (f64, Vec<f64>) = match controller {
        Controller::C0 => return None,
        Controller::RPlus => (cell.dr(), w.iter().map(|p| p.r).collect()),
        Controller::RMinus => (cell.dr(), w.iter().map(|p| -p.r).collect()),
        Controller::ThetaPlus => (cell.dtheta(), w.iter().map(|p| p.theta).collect()),
        Controller::ThetaMinus => (cell.dtheta(), w.iter().map(|p| -p.theta).collect()),
    };
    let min = speeds.into_iter().fold(f64::INFINITY, f64::min);
    Some(if min > 0.0 {
        width / min
    } else {
        f64::INFINITY
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Partition {
        Partition::new(50.0, 11, 33).unwrap()
    }

    #[test]
    fn the_recipe_satisfies_every_condition() {
        let p = paper();
        let g = Gains::with_margin(&p, 1.5, 0.9);
        let r = check_all(&p, 1.5, &g);
        assert!(r.verdict.holds(), "{:?}", r.verdict);
        assert_eq!(r.regions, 320);
        // 5 controllers everywhere, minus Cr- in ring 1 and Cr+ in ring 10.
        assert_eq!(r.laws, 320 * 5 - 32 - 32);
        assert_eq!(r.conditions, r.laws * 9);
        assert_eq!(r.failed_laws, 0);
        // Radial exits take dr / a = 5 / (0.9 * 1.5 / sqrt 2); turning at the outer ring takes
        // dtheta / b = dtheta r_11 / (0.9 * 1.5 / sqrt 2).
        let s = 0.9 * 1.5 / std::f64::consts::SQRT_2;
        let turn = p.dtheta() * 50.0 / s;
        assert!((r.max_exit_time - turn).abs() < 1e-9, "{}", r.max_exit_time);
    }

    #[test]
    fn too_fast_hover_gain_is_caught_in_ring_one() {
        let p = paper();
        let mut g = Gains::with_margin(&p, 1.5, 0.9);
        g.hover_gain = 0.31; // k r_2 = 1.55 > 1.5
        let r = check_all(&p, 1.5, &g);
        let v = r.verdict.witness().expect("violated");
        assert_eq!(v.region, Region::new(1, 1));
        assert_eq!(v.controller, Controller::C0);
        assert_eq!(v.vertex, 1, "{v}");
        assert!(v.condition.contains("speed bound"), "{v}");
        assert_eq!(r.failed_laws, 32);
    }

    #[test]
    fn too_strong_centring_is_caught_first_in_ring_two() {
        // exit^2 + centre^2 = 0.82 u^2 fits every exit law, but C0 outside ring 1 needs
        // 2 centre^2 <= u^2 and ring 1's C0 is the contraction: the first failure is C0 in (2,1).
        let p = paper();
        let g = Gains {
            exit_speed: 0.1,
            centre_speed: 0.9,
            hover_gain: 0.1,
        };
        let r = check_all(&p, 1.0, &g);
        let v = r.verdict.witness().expect("violated");
        assert_eq!(
            (v.region, v.controller, v.vertex),
            (Region::new(2, 1), Controller::C0, 0)
        );
        assert_eq!(r.failed_laws, 9 * 32);
    }

    #[test]
    fn zero_exit_speed_breaks_strict_monotonicity() {
        let p = paper();
        let g = Gains {
            exit_speed: 0.0,
            centre_speed: 0.5,
            hover_gain: 0.1,
        };
        let r = check_all(&p, 1.0, &g);
        let v = r.verdict.witness().expect("violated");
        assert_eq!(
            (v.region, v.controller, v.vertex),
            (Region::new(1, 1), Controller::RPlus, 0)
        );
        assert!(v.condition.starts_with("w_r(v0) = 0 must be > 0"), "{v}");
        assert!(r.max_exit_time.is_infinite());
    }

    #[test]
    fn wrong_sign_vertex_value_is_named() {
        let p = paper();
        let cell = Cell::of(&p, Region::new(4, 7));
        let g = Gains::with_margin(&p, 1.5, 0.9);
        let Law::MultiAffine(mut f) = Law::new(&cell, 10, Controller::ThetaMinus, &g).unwrap()
        else {
            panic!("Ct- is multi-affine outside ring 1");
        };
        f.w[2].r = 0.0; // the outer arc is no longer strictly inward at v2
        let c = check_law(&cell, Controller::ThetaMinus, &Law::MultiAffine(f), 1.5);
        let v = c.violation.expect("violated");
        assert_eq!(v.vertex, 2);
        assert!(
            v.condition.contains("outer arc E_r+ strictly inward"),
            "{v}"
        );
    }

    #[test]
    fn nonpositive_speed_limit_is_unknown() {
        let p = paper();
        let g = Gains::with_margin(&p, 1.5, 0.9);
        assert!(matches!(
            check_all(&p, 0.0, &g).verdict,
            Verdict::Unknown(_)
        ));
    }
}
