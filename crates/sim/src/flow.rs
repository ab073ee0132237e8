//! Fixed-step integration of `x' = V_rel(x)` inside one cell and exact location of the crossing
//! out of it (DESIGN.md section 7: RK4, crossings by bisection to a tolerance).
//!
//! A crossing is located by bisecting the length of the last RK4 step: the step of length `s`
//! from the step's start is inside the cell for `s = lo` and outside for `s = hi`; the interval
//! is halved until it is shorter than the time tolerance. The reported crossing point is the
//! first point found outside, so the follower is in the new region when its detection fires.

use std::f64::consts::TAU;

use crate::controller::{Edge, Law};
use crate::multiaffine::{Cell, to_polar};

/// One classical Runge-Kutta step of length `h` of `x' = f(x)`.
pub fn rk4_step(f: impl Fn([f64; 2]) -> [f64; 2], x: [f64; 2], h: f64) -> [f64; 2] {
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    let k1 = f(x);
    let k2 = f(add(x, k1, h / 2.0));
    let k3 = f(add(x, k2, h / 2.0));
    let k4 = f(add(x, k3, h));
    [
        x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

/// The edge of `cell` beyond which the relative position `x` lies, or `None` when `x` is in the
/// cell. When `x` is beyond two edges (a corner), the one it is farther beyond, in units of the
/// cell's width in that coordinate.
pub fn outside(cell: &Cell, x: [f64; 2]) -> Option<Edge> {
    let (r, theta) = to_polar(x);
    let mut best: Option<(f64, Edge)> = None;
    let mut consider = |excess: f64, edge: Edge| {
        if excess > 0.0 && best.is_none_or(|(e, _)| excess > e) {
            best = Some((excess, edge));
        }
    };
    consider((cell.r_lo - r) / cell.dr(), Edge::RInner);
    consider((r - cell.r_hi) / cell.dr(), Edge::ROuter);
    // Angles only mean something away from the apex of ring 1.
    if r > 0.0 {
        let d = cell.angle_from_lo(theta);
        let w = cell.dtheta();
        if d > w {
            let above = d - w;
            let below = TAU - d;
            if above < below {
                consider(above / w, Edge::ThetaHi);
            } else {
                consider(below / w, Edge::ThetaLo);
            }
        }
    }
    best.map(|(_, e)| e)
}

/// A located crossing: after `dt` seconds of the step the follower is at `x`, beyond `edge`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The time from the step's start to the crossing (within the tolerance, from above).
    pub dt: f64,
    /// The first position found beyond the edge.
    pub x: [f64; 2],
    /// The edge crossed.
    pub edge: Edge,
}

/// Bisects the RK4 step of length `h` from `x0` (inside `cell`) whose end lies outside, down to
/// the time tolerance `tol`.
pub fn locate_crossing(cell: &Cell, law: &Law, x0: [f64; 2], h: f64, tol: f64) -> Crossing {
    let f = |x: [f64; 2]| law.velocity(cell, x);
    let mut lo = 0.0;
    let mut hi = h;
    let mut x_hi = rk4_step(f, x0, h);
    let mut edge = outside(cell, x_hi).unwrap_or(Edge::ROuter);
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        let x = rk4_step(f, x0, mid);
        match outside(cell, x) {
            Some(e) => {
                hi = mid;
                x_hi = x;
                edge = e;
            }
            None => lo = mid,
        }
    }
    Crossing {
        dt: hi,
        x: x_hi,
        edge,
    }
}

/// Flies `law` from `x0` (inside `cell`) with step `h` until it leaves the cell or `t_max`
/// passes; returns the crossing with `dt` counted from the start, or `None` when it stayed.
pub fn fly_until_exit(
    cell: &Cell,
    law: &Law,
    x0: [f64; 2],
    h: f64,
    tol: f64,
    t_max: f64,
) -> Option<Crossing> {
    let f = |x: [f64; 2]| law.velocity(cell, x);
    let mut x = x0;
    let mut t = 0.0;
    while t < t_max {
        let next = rk4_step(f, x, h);
        if outside(cell, next).is_some() {
            let c = locate_crossing(cell, law, x, h, tol);
            return Some(Crossing { dt: t + c.dt, ..c });
        }
        x = next;
        t += h;
    }
    None
}

#[cfg(test)]
mod tests {
    use formation::{Partition, Region};

    use super::*;
    use crate::controller::{Controller, Gains};

    fn sample_points(cell: &Cell) -> Vec<[f64; 2]> {
        let mut out = Vec::new();
        for &a in &[0.03, 0.3, 0.5, 0.8, 0.97] {
            for &b in &[0.03, 0.25, 0.5, 0.75, 0.97] {
                let r = cell.r_lo + a * cell.dr();
                let th = cell.theta_lo + b * cell.dtheta();
                out.push([r * th.cos(), r * th.sin()]);
            }
        }
        out
    }

    #[test]
    fn every_exit_controller_leaves_by_its_edge() {
        let p = Partition::new(50.0, 11, 33).unwrap();
        let g = Gains::with_margin(&p, 1.5, 0.9);
        let regions: Vec<Region> = p
            .regions()
            .filter(|r| (r.sector * 7 + r.ring) % 5 == 0)
            .collect();
        assert!(regions.len() >= 60);
        let mut flights = 0;
        for region in regions {
            let cell = Cell::of(&p, region);
            for controller in Controller::ALL.into_iter().skip(1) {
                let Ok(law) = Law::new(&cell, p.rings(), controller, &g) else {
                    continue;
                };
                let bound = crate::vertex::check_law(&cell, controller, &law, 1.5)
                    .exit_time
                    .unwrap();
                for x0 in sample_points(&cell) {
                    let c = fly_until_exit(&cell, &law, x0, 0.05, 1e-9, bound + 1.0)
                        .unwrap_or_else(|| panic!("{controller} stayed in {region}"));
                    assert_eq!(
                        Some(c.edge),
                        controller.exit_edge(),
                        "{controller} in {region}"
                    );
                    assert!(
                        c.dt <= bound + 1e-6,
                        "{controller} in {region}: {} > {bound}",
                        c.dt
                    );
                    // The crossing lands in the neighbour the command names.
                    let next = p
                        .neighbour(region, controller.direction().unwrap())
                        .unwrap();
                    let found = p.locate(formation::Point::new(c.x[0], c.x[1]));
                    assert_eq!(found, Some(next), "{controller} in {region} from {x0:?}");
                    flights += 1;
                }
            }
        }
        assert!(flights > 5000, "{flights}");
    }

    #[test]
    fn c0_keeps_every_sampled_start_inside() {
        let p = Partition::new(50.0, 11, 17).unwrap();
        let g = Gains::with_margin(&p, 1.5, 0.9);
        for region in p.regions().step_by(7) {
            let cell = Cell::of(&p, region);
            let law = Law::new(&cell, p.rings(), Controller::C0, &g).unwrap();
            for x0 in sample_points(&cell) {
                assert_eq!(
                    fly_until_exit(&cell, &law, x0, 0.1, 1e-9, 120.0),
                    None,
                    "{region}"
                );
            }
        }
    }

    #[test]
    fn crossing_time_is_located_to_the_tolerance() {
        // Radial Cr- at constant speed a from r = 12.5 in ring 3 (r in [10, 15]): 2.5 / a.
        let p = Partition::new(50.0, 11, 33).unwrap();
        let g = Gains::with_margin(&p, 1.5, 0.9);
        let region = Region::new(3, 9);
        let cell = Cell::of(&p, region);
        let law = Law::new(&cell, p.rings(), Controller::RMinus, &g).unwrap();
        let th = cell.centre().theta;
        let x0 = [12.5 * th.cos(), 12.5 * th.sin()];
        let c = fly_until_exit(&cell, &law, x0, 0.1, 1e-10, 60.0).unwrap();
        let exact = 2.5 / g.exit_speed;
        assert!((c.dt - exact).abs() < 1e-8, "{} vs {exact}", c.dt);
        assert_eq!(c.edge, Edge::RInner);
    }
}
