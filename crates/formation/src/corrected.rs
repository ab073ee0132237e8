//! The corrected collision avoidance of this project (DESIGN.md section 4, "What to expect"):
//! a supervisor for each pair that knows where both followers are.
//!
//! The paper's `K_C` fails because the handler does not know where the held follower is. The
//! corrected design `K_C'` of a pair `{k, l}` observes both followers' commands and detections
//! (they are shared between the pair's local supervisors; the paper shares only `Ex`), so each
//! local supervisor knows the region pair and whether the other follower is crossing. Its rules:
//!
//! 1. *One mover at a time:* a follower may start a crossing only while the other is not
//!    crossing.
//! 2. *Free flight far apart:* until the pair's first alarm, and while the pair is not an alarm
//!    pair, the commands of `K_Fk` pass unchanged. One crossing from a pair that is not an alarm
//!    pair cannot reach a collision pair, because `d_alarm - d_safe` exceeds every region's
//!    diameter (checked on load).
//! 3. *Planned manoeuvres near each other:* once an alarm has been raised for the pair, each
//!    step follows a shortest plan, over region pairs that are not collision pairs, to the pair
//!    of first circles ([`Plan`], a breadth-first search backwards from the goal), one follower
//!    moving at a time. A planned step strictly decreases the distance to the goal, so the
//!    manoeuvre ends; the plan never enters a collision pair.
//!
//! It never requests `Stop` nor releases: holding is replaced by rule 1 (the other follower is
//! simply not commanded). Since no release comes, the followers' `K_Fk` stay free after the
//! alarm and the plan steers them.

use crate::geometry::Geometry;
use crate::partition::{Direction, Partition, Region};

/// A shortest collision-free plan for one pair of followers over region pairs: for every pair
/// `(r_k, r_l)` from which the pair of first circles can be reached through region pairs that
/// are not collision pairs, the distance (in crossings) and the first step.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// `dist[i_k * n + i_l]`, `u32::MAX` when unreachable or a collision pair.
    dist: Vec<u32>,
    regions: usize,
}

impl Plan {
    /// The plan of followers `k`, `l` (0-based) of `g`.
    pub fn new(g: &Geometry, k: usize, l: usize) -> Self {
        let p = g.partition();
        let n = p.num_regions();
        let mut dist = vec![u32::MAX; n * n];
        let safe = |a: usize, b: usize| !g.is_collision(k, p.region(a), l, p.region(b));
        let mut queue = std::collections::VecDeque::new();
        for a in (0..n).filter(|&a| p.region(a).is_first_circle()) {
            for b in (0..n).filter(|&b| p.region(b).is_first_circle()) {
                if safe(a, b) {
                    dist[a * n + b] = 0;
                    queue.push_back((a, b));
                }
            }
        }
        while let Some((a, b)) = queue.pop_front() {
            let here = dist[a * n + b];
            // Neighbourhood is symmetric: the predecessors of (a, b) are its neighbours.
            let ra = p.region(a);
            let rb = p.region(b);
            let mut visit = |x: usize, y: usize| {
                if dist[x * n + y] == u32::MAX && safe(x, y) {
                    dist[x * n + y] = here + 1;
                    queue.push_back((x, y));
                }
            };
            for (_, na) in p.neighbours(ra) {
                visit(p.index(na), b);
            }
            for (_, nb) in p.neighbours(rb) {
                visit(a, p.index(nb));
            }
        }
        Self { dist, regions: n }
    }

    /// The number of crossings from `(rk, rl)` to the goal, `None` when the goal cannot be
    /// reached without a collision pair (or the pair is one).
    pub fn distance(&self, p: &Partition, rk: Region, rl: Region) -> Option<u32> {
        let d = self.dist[p.index(rk) * self.regions + p.index(rl)];
        (d != u32::MAX).then_some(d)
    }

    /// The first step from `(rk, rl)`: which follower moves (0 for `k`, 1 for `l`) and where;
    /// `None` at the goal or where no plan exists. Ties are broken by follower `k` first, then by
    /// the order `Cr+, Cr-, Ct+, Ct-`.
    pub fn next(&self, p: &Partition, rk: Region, rl: Region) -> Option<(usize, Direction)> {
        let here = self.distance(p, rk, rl)?;
        if here == 0 {
            return None;
        }
        for (d, nk) in p.neighbours(rk) {
            if self.distance(p, nk, rl) == Some(here - 1) {
                return Some((0, d));
            }
        }
        for (d, nl) in p.neighbours(rl) {
            if self.distance(p, rk, nl) == Some(here - 1) {
                return Some((1, d));
            }
        }
        None
    }

    /// The rule of `K_C'` for a move command: whether follower `who` (0 for `k`, 1 for `l`) may
    /// start a crossing in direction `dir` from the pair `(rk, rl)`, given whether an alarm of
    /// the pair has been seen (rules 2 and 3 of the module docs; rule 1, one mover at a time,
    /// and the plant's own conditions are checked by the caller). `geometry` is the pair's,
    /// with `k`, `l` its follower indices.
    #[allow(clippy::too_many_arguments)]
    pub fn permits(
        &self,
        geometry: &Geometry,
        k: usize,
        l: usize,
        rk: Region,
        rl: Region,
        seen: bool,
        who: usize,
        dir: Direction,
    ) -> bool {
        if !seen && !geometry.is_alarm(k, rk, l, rl) {
            return true;
        }
        self.next(geometry.partition(), rk, rl) == Some((who, dir))
    }

    /// The number of region pairs with a plan (not collision pairs, goal reachable).
    pub fn covered(&self) -> usize {
        self.dist.iter().filter(|&&d| d != u32::MAX).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::partition::Point;

    #[test]
    fn plan_steps_decrease_and_avoid_collisions() {
        let p = Partition::new(20.0, 5, 9).unwrap();
        let g = Geometry::new(
            p,
            vec![Point::new(0.0, 0.0), Point::new(12.0, 0.0)],
            1.0,
            8.0,
        );
        let plan = Plan::new(&g, 0, 1);
        assert!(plan.covered() > 0);
        for a in p.regions() {
            for b in p.regions() {
                if let Some(d) = plan.distance(&p, a, b) {
                    assert!(!g.is_collision(0, a, 1, b));
                    if let Some((who, dir)) = plan.next(&p, a, b) {
                        let (na, nb) = if who == 0 {
                            (p.neighbour(a, dir).unwrap(), b)
                        } else {
                            (a, p.neighbour(b, dir).unwrap())
                        };
                        assert_eq!(plan.distance(&p, na, nb), Some(d - 1));
                    } else {
                        assert_eq!(d, 0);
                    }
                }
            }
        }
    }
}
