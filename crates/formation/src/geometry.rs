//! Geometry of regions of several followers in one leader frame (DESIGN.md section 4,
//! "Geometry"): the exact minimum distance between two annular sectors with different centres,
//! collision pairs (`dmin < d_safe`), alarm pairs (`dmin < d_alarm`) and the front / not-in-front
//! classification behind the paper's alarms `Ca_klF` / `Ca_klN`.
//!
//! ## The exact distance
//! An annular sector `S = c + {(r, t) : r1 <= r <= r2, t1 <= t <= t2}` (`t2 - t1 < pi`) is
//! compact and simply connected; its boundary is the outer arc, the inner arc (a point when
//! `r1 = 0`) and two radial segments. For two sectors `A`, `B`:
//! - if the boundaries meet, or one sector contains a corner of the other (containment), the
//!   distance is 0;
//! - otherwise the sets are disjoint and the minimum is attained between two boundary points, so
//!   it is the minimum over pairs of boundary pieces of the exact piece distances below.
//!
//! Piece distances, each exact:
//! - point to segment: orthogonal projection clamped to the segment;
//! - segment to segment: 0 when they intersect, else the least of the four endpoint-to-segment
//!   distances;
//! - point to arc: `| |p-c| - R |` when the direction of `p` lies in the arc's angular range, else
//!   the nearer arc endpoint;
//! - segment to arc: the arc endpoints to the segment, and, on the part of the segment inside the
//!   arc's wedge (a convex cone, clipped exactly), `| |p-c| - R |` minimised: 0 when the part
//!   crosses the circle, else from its nearest point to `c` (outside) or farthest (inside);
//! - arc to arc: 0 when the circles meet at a point inside both ranges; else the endpoints of each
//!   arc to the other arc, and the interior critical pairs, which lie on the line of centres.
//!
//! The tables measure every region of one follower against every region of another, so two
//! bounds skip work without changing a bit of the result: enclosing circles of the sectors
//! (disjoint circles: no containment to test) and of the pieces (circles farther apart than
//! the best distance so far: that pair cannot be nearer).

use std::f64::consts::{PI, TAU};
use std::ops::{Add, Sub};

use rayon::prelude::*;

use crate::partition::{CellBounds, Partition, Point, Region};

/// Tolerance for angular range membership and intersection tests (radians / metres). Distances
/// are reported exactly otherwise; the tolerance only decides touching configurations.
const EPS: f64 = 1e-9;

/// An annular sector placed in the leader frame: a region of one follower's partition around
/// that follower's desired offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sector {
    /// The centre (the follower's desired position in the leader frame).
    pub centre: Point,
    /// The polar bounds around the centre.
    pub bounds: CellBounds,
}

#[derive(Clone, Copy, Debug)]
struct Segment {
    a: Point,
    b: Point,
}

#[derive(Clone, Copy, Debug)]
struct Arc {
    c: Point,
    r: f64,
    t1: f64,
    t2: f64,
    /// Its ends, `arc_end(t1)` and `arc_end(t2)`, and the unit vectors at `t1` and `t2`,
    /// computed once ([`Arc::new`]): the piece distances read them for every pair of sectors.
    e1: Point,
    e2: Point,
    u1: Point,
    u2: Point,
}

impl Arc {
    fn new(c: Point, r: f64, t1: f64, t2: f64) -> Self {
        Self {
            c,
            r,
            t1,
            t2,
            e1: Point::polar(c, r, t1),
            e2: Point::polar(c, r, t2),
            u1: Point::new(t1.cos(), t1.sin()),
            u2: Point::new(t2.cos(), t2.sin()),
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Piece {
    Seg(Segment),
    Arc(Arc),
}

impl Sector {
    /// Region `region` of `partition`, centred at `centre`.
    pub fn of(partition: &Partition, centre: Point, region: Region) -> Self {
        Self {
            centre,
            bounds: partition.bounds(region),
        }
    }

    fn corner(&self, r: f64, t: f64) -> Point {
        Point::polar(self.centre, r, t)
    }

    fn corners(&self) -> [Point; 4] {
        let b = &self.bounds;
        [
            self.corner(b.r_lo, b.theta_lo),
            self.corner(b.r_hi, b.theta_lo),
            self.corner(b.r_hi, b.theta_hi),
            self.corner(b.r_lo, b.theta_hi),
        ]
    }

    fn pieces(&self) -> Vec<Piece> {
        let b = &self.bounds;
        let [p0, p1, p2, p3] = self.corners();
        let mut v = vec![
            Piece::Seg(Segment { a: p0, b: p1 }),
            Piece::Seg(Segment { a: p3, b: p2 }),
            Piece::Arc(Arc::new(self.centre, b.r_hi, b.theta_lo, b.theta_hi)),
        ];
        if b.r_lo > 0.0 {
            v.push(Piece::Arc(Arc::new(
                self.centre,
                b.r_lo,
                b.theta_lo,
                b.theta_hi,
            )));
        }
        v
    }

    /// Whether the point lies in the sector (closed, with a tiny tolerance).
    pub fn contains(&self, p: Point) -> bool {
        let d = p.sub(self.centre);
        let r = d.norm();
        let b = &self.bounds;
        if r < b.r_lo - EPS || r > b.r_hi + EPS {
            return false;
        }
        r <= EPS || in_range(d.y.atan2(d.x), b.theta_lo, b.theta_hi)
    }
}

/// Whether angle `t` lies in the anticlockwise range `[t1, t2]` (`t2 - t1 < 2 pi`).
fn in_range(t: f64, t1: f64, t2: f64) -> bool {
    let off = (t - t1).rem_euclid(TAU);
    off <= (t2 - t1) + EPS || off >= TAU - EPS
}

fn point_segment(p: Point, s: Segment) -> f64 {
    let d = s.b.sub(s.a);
    let len2 = d.dot(d);
    if len2 == 0.0 {
        return p.dist(s.a);
    }
    let t = (p.sub(s.a).dot(d) / len2).clamp(0.0, 1.0);
    p.dist(Point::new(s.a.x + t * d.x, s.a.y + t * d.y))
}

fn segments_intersect(s: Segment, u: Segment) -> bool {
    let o = |a: Point, b: Point, c: Point| b.sub(a).cross(c.sub(a));
    let d1 = o(u.a, u.b, s.a);
    let d2 = o(u.a, u.b, s.b);
    let d3 = o(s.a, s.b, u.a);
    let d4 = o(s.a, s.b, u.b);
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

fn segment_segment(s: Segment, u: Segment) -> f64 {
    if segments_intersect(s, u) {
        return 0.0;
    }
    point_segment(s.a, u)
        .min(point_segment(s.b, u))
        .min(point_segment(u.a, s))
        .min(point_segment(u.b, s))
}

fn arc_end(a: Arc, t: f64) -> Point {
    Point::polar(a.c, a.r, t)
}

fn point_arc(p: Point, a: Arc) -> f64 {
    let d = p.sub(a.c);
    let n = d.norm();
    if n > 0.0 && in_range(d.y.atan2(d.x), a.t1, a.t2) {
        return (n - a.r).abs();
    }
    if n == 0.0 {
        return a.r;
    }
    p.dist(a.e1).min(p.dist(a.e2))
}

/// The parameter interval `[lo, hi]` of `s.a + t (s.b - s.a)`, `t` in `[0, 1]`, inside the
/// wedge of `a` (the cone at `a.c` between the rays at `t1` and `t2`, convex since the range is
/// below a half-turn), or `None` when the segment misses it.
fn clip_to_wedge(s: Segment, a: Arc) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let d = s.b.sub(s.a);
    let (e1, e2) = (a.u1, a.u2);
    // Half-planes: cross(e1, p - c) >= 0 and cross(p - c, e2) >= 0.
    for (f0, f1) in [
        (e1.cross(s.a.sub(a.c)), e1.cross(d)),
        (s.a.sub(a.c).cross(e2), d.cross(e2)),
    ] {
        // f0 + t f1 >= 0
        if f1.abs() < 1e-15 {
            if f0 < -EPS {
                return None;
            }
        } else if f1 > 0.0 {
            lo = lo.max(-f0 / f1);
        } else {
            hi = hi.min(-f0 / f1);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

fn segment_arc(s: Segment, a: Arc) -> f64 {
    let mut best = point_segment(a.e1, s).min(point_segment(a.e2, s));
    if let Some((lo, hi)) = clip_to_wedge(s, a) {
        let d = s.b.sub(s.a);
        let at = |t: f64| Point::new(s.a.x + t * d.x, s.a.y + t * d.y);
        let (u, v) = (at(lo), at(hi));
        let (fu, fv) = (u.dist(a.c), v.dist(a.c));
        // Nearest point to the centre on [u, v].
        let near = point_segment(a.c, Segment { a: u, b: v });
        let far = fu.max(fv);
        let inside = if near <= a.r && a.r <= far {
            0.0
        } else if far < a.r {
            a.r - far
        } else {
            near - a.r
        };
        best = best.min(inside);
    }
    best
}

fn arc_arc(a: Arc, b: Arc) -> f64 {
    let mut best = point_arc(a.e1, b)
        .min(point_arc(a.e2, b))
        .min(point_arc(b.e1, a))
        .min(point_arc(b.e2, a));
    let dc = b.c.sub(a.c);
    let l = dc.norm();
    if l < EPS {
        // Concentric: the radial gap where the ranges overlap.
        let mid = (b.t1 + b.t2) / 2.0;
        if in_range(a.t1, b.t1, b.t2) || in_range(b.t1, a.t1, a.t2) || in_range(mid, a.t1, a.t2) {
            best = best.min((a.r - b.r).abs());
        }
        return best;
    }
    // Circle intersections.
    if l <= a.r + b.r + EPS && l + EPS >= (a.r - b.r).abs() {
        let x = (l * l + a.r * a.r - b.r * b.r) / (2.0 * l);
        let h = (a.r * a.r - x * x).max(0.0).sqrt();
        let ux = Point::new(dc.x / l, dc.y / l);
        let base = Point::new(a.c.x + x * ux.x, a.c.y + x * ux.y);
        for sgn in [-1.0, 1.0] {
            let p = Point::new(base.x - sgn * h * ux.y, base.y + sgn * h * ux.x);
            let pa = p.sub(a.c);
            let pb = p.sub(b.c);
            if in_range(pa.y.atan2(pa.x), a.t1, a.t2) && in_range(pb.y.atan2(pb.x), b.t1, b.t2) {
                return 0.0;
            }
        }
    }
    // Critical pairs on the line of centres.
    let phi = dc.y.atan2(dc.x);
    for ta in [phi, phi + PI] {
        if !in_range(ta, a.t1, a.t2) {
            continue;
        }
        let p = arc_end(a, ta);
        for tb in [phi, phi + PI] {
            if in_range(tb, b.t1, b.t2) {
                best = best.min(p.dist(arc_end(b, tb)));
            }
        }
    }
    best
}

fn piece_distance(p: Piece, q: Piece) -> f64 {
    match (p, q) {
        (Piece::Seg(s), Piece::Seg(u)) => segment_segment(s, u),
        (Piece::Seg(s), Piece::Arc(a)) | (Piece::Arc(a), Piece::Seg(s)) => segment_arc(s, a),
        (Piece::Arc(a), Piece::Arc(b)) => arc_arc(a, b),
    }
}

/// The exact minimum distance between two annular sectors (0 when they overlap).
pub fn min_distance(a: &Sector, b: &Sector) -> f64 {
    min_distance_of(&Outline::of(a), &Outline::of(b))
}

/// A circle that encloses a set: its centre and radius.
#[derive(Clone, Copy, Debug)]
struct Disc {
    c: Point,
    r: f64,
}

/// How far apart two enclosing circles must be before [`min_distance_of`] trusts them: far
/// above the rounding of the distances (metres) and above [`EPS`], the tolerance of the
/// containment test, so that what it skips could not have changed the result.
const MARGIN: f64 = 1e-6;

impl Disc {
    /// The smallest distance between the sets, given their enclosing circles, is above `d`
    /// (squared distances: no square root).
    fn apart_by(self, other: Disc, d: f64) -> bool {
        let gap = d + MARGIN + self.r + other.r;
        let (dx, dy) = (self.c.x - other.c.x, self.c.y - other.c.y);
        dx * dx + dy * dy > gap * gap
    }

    /// A circle around the piece. An arc's points are farthest from its midpoint at its ends,
    /// and a segment's from its midpoint at its ends.
    fn of_piece(p: Piece) -> Self {
        match p {
            Piece::Seg(s) => {
                let c = Point::new((s.a.x + s.b.x) / 2.0, (s.a.y + s.b.y) / 2.0);
                Disc {
                    c,
                    r: c.dist(s.a).max(c.dist(s.b)),
                }
            }
            Piece::Arc(a) => {
                let c = Point::polar(a.c, a.r, (a.t1 + a.t2) / 2.0);
                Disc {
                    c,
                    r: c.dist(a.e1).max(c.dist(a.e2)),
                }
            }
        }
    }

    /// A circle around the sector, centred on its bisector at the middle radius: along each
    /// arc of the sector the distance from there grows towards the arc's ends, and along each
    /// radial edge it is convex, so the farthest points are corners.
    fn of_sector(s: &Sector, corners: &[Point; 4]) -> Self {
        let b = &s.bounds;
        let c = Point::polar(
            s.centre,
            (b.r_lo + b.r_hi) / 2.0,
            (b.theta_lo + b.theta_hi) / 2.0,
        );
        Disc {
            c,
            r: corners.iter().map(|&p| c.dist(p)).fold(0.0, f64::max),
        }
    }
}

/// A sector with its corners, boundary pieces and enclosing circles computed once (the
/// tables of [`Geometry::new`] measure each sector against every region of the other
/// follower).
struct Outline<'a> {
    sector: &'a Sector,
    corners: [Point; 4],
    pieces: Vec<Piece>,
    disc: Disc,
    discs: Vec<Disc>,
}

impl<'a> Outline<'a> {
    fn of(sector: &'a Sector) -> Self {
        let corners = sector.corners();
        let pieces = sector.pieces();
        Self {
            sector,
            corners,
            disc: Disc::of_sector(sector, &corners),
            discs: pieces.iter().map(|&p| Disc::of_piece(p)).collect(),
            pieces,
        }
    }
}

/// [`min_distance`] of two outlined sectors. The containment test is skipped when the
/// sectors' circles lie apart, and a pair of pieces whose circles lie farther apart than the
/// best distance found so far is not measured: neither could change the minimum, which is
/// the same as measuring every pair (`pruning_changes_no_distance`).
fn min_distance_of(a: &Outline, b: &Outline) -> f64 {
    min_distance_pruned(a, b, true)
}

/// [`min_distance_of`], with the pruning or without it.
fn min_distance_pruned(a: &Outline, b: &Outline, prune: bool) -> f64 {
    if !(prune && a.disc.apart_by(b.disc, 0.0))
        && (a.corners.iter().any(|&p| b.sector.contains(p))
            || b.corners.iter().any(|&p| a.sector.contains(p)))
    {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for (&p, &dp) in a.pieces.iter().zip(&a.discs) {
        for (&q, &dq) in b.pieces.iter().zip(&b.discs) {
            if !(prune && dp.apart_by(dq, best)) {
                best = best.min(piece_distance(p, q));
            }
        }
    }
    best
}

/// The geometry of a team: one partition shared by every follower, each follower's desired
/// offset in the leader frame, and the two thresholds. Tables of `dmin` between every pair of
/// regions of every pair of followers are precomputed.
#[derive(Clone, Debug)]
pub struct Geometry {
    partition: Partition,
    offsets: Vec<Point>,
    d_safe: f64,
    d_alarm: f64,
    /// `dmin[pair(k, l)][ik * n + il]` for `k < l`.
    dmin: Vec<Vec<f64>>,
    /// The centroid of each region relative to its follower's desired position, by index.
    centroids: Vec<Point>,
}

impl Geometry {
    /// The geometry of followers at desired `offsets` (leader frame) sharing `partition`.
    /// Parameters are not validated here; [`crate::scenario`] does that on load.
    pub fn new(partition: Partition, offsets: Vec<Point>, d_safe: f64, d_alarm: f64) -> Self {
        let n = partition.num_regions();
        let mut dmin = Vec::new();
        for k in 0..offsets.len() {
            for l in k + 1..offsets.len() {
                let sk: Vec<Sector> = partition
                    .regions()
                    .map(|r| Sector::of(&partition, offsets[k], r))
                    .collect();
                let sl: Vec<Sector> = partition
                    .regions()
                    .map(|r| Sector::of(&partition, offsets[l], r))
                    .collect();
                let ok: Vec<Outline> = sk.iter().map(Outline::of).collect();
                let ol: Vec<Outline> = sl.iter().map(Outline::of).collect();
                // Rows in parallel (on the current rayon pool), each the same computation.
                let mut table = vec![0.0; n * n];
                table
                    .par_chunks_mut(n.max(1))
                    .zip(&ok)
                    .for_each(|(row, a)| {
                        for (x, b) in row.iter_mut().zip(&ol) {
                            *x = min_distance_of(a, b);
                        }
                    });
                dmin.push(table);
            }
        }
        let centroids = partition.regions().map(|r| partition.centroid(r)).collect();
        Self {
            partition,
            offsets,
            d_safe,
            d_alarm,
            dmin,
            centroids,
        }
    }

    /// The shared partition.
    pub fn partition(&self) -> &Partition {
        &self.partition
    }

    /// The number of followers.
    pub fn followers(&self) -> usize {
        self.offsets.len()
    }

    /// The desired offsets in the leader frame.
    pub fn offsets(&self) -> &[Point] {
        &self.offsets
    }

    /// `d_safe`: region pairs closer than this are collision pairs.
    pub fn d_safe(&self) -> f64 {
        self.d_safe
    }

    /// `d_alarm`: region pairs closer than this are alarm pairs.
    pub fn d_alarm(&self) -> f64 {
        self.d_alarm
    }

    fn pair_index(&self, k: usize, l: usize) -> usize {
        debug_assert!(k < l && l < self.offsets.len());
        let n = self.offsets.len();
        k * (2 * n - k - 1) / 2 + (l - k - 1)
    }

    /// The exact minimum distance between region `rk` of follower `k` and region `rl` of
    /// follower `l` (0-based follower indices, `k != l`).
    pub fn dmin(&self, k: usize, rk: Region, l: usize, rl: Region) -> f64 {
        let p = &self.partition;
        if k < l {
            self.dmin[self.pair_index(k, l)][p.index(rk) * p.num_regions() + p.index(rl)]
        } else {
            self.dmin[self.pair_index(l, k)][p.index(rl) * p.num_regions() + p.index(rk)]
        }
    }

    /// Whether the pair is a collision pair (`dmin < d_safe`).
    pub fn is_collision(&self, k: usize, rk: Region, l: usize, rl: Region) -> bool {
        self.dmin(k, rk, l, rl) < self.d_safe
    }

    /// Whether the pair is an alarm pair (`dmin < d_alarm`).
    pub fn is_alarm(&self, k: usize, rk: Region, l: usize, rl: Region) -> bool {
        self.dmin(k, rk, l, rl) < self.d_alarm
    }

    /// The centroid of region `r` of follower `k` in the leader frame.
    pub fn centroid(&self, k: usize, r: Region) -> Point {
        self.offsets[k].add(self.centroids[self.partition.index(r)])
    }

    /// Whether follower `l` in `rl` lies *in front* of follower `k` in `rk`: the angle between
    /// `k`'s direction to its desired position and the direction from `k` to `l`, both from
    /// region centroids, is below 90 degrees (DESIGN.md section 4; the paper's `Ca_klF`).
    pub fn in_front(&self, k: usize, rk: Region, l: usize, rl: Region) -> bool {
        let ck = self.centroid(k, rk);
        let to_goal = self.offsets[k].sub(ck);
        let to_other = self.centroid(l, rl).sub(ck);
        to_goal.dot(to_other) > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Dense sampling of a sector: a grid in `(r, theta)`, boundary included.
    fn samples(s: &Sector, n: usize) -> Vec<Point> {
        let b = &s.bounds;
        let mut v = Vec::with_capacity((n + 1) * (n + 1));
        for i in 0..=n {
            let r = b.r_lo + (b.r_hi - b.r_lo) * i as f64 / n as f64;
            for j in 0..=n {
                let t = b.theta_lo + (b.theta_hi - b.theta_lo) * j as f64 / n as f64;
                v.push(Point::polar(s.centre, r, t));
            }
        }
        v
    }

    /// The largest distance from any point of the sector to the nearest grid sample.
    fn spacing(s: &Sector, n: usize) -> f64 {
        let b = &s.bounds;
        let dr = (b.r_hi - b.r_lo) / n as f64;
        let arc = b.r_hi * (b.theta_hi - b.theta_lo) / n as f64;
        dr.hypot(arc)
    }

    fn sampled(a: &Sector, b: &Sector, n: usize) -> f64 {
        let pa = samples(a, n);
        let pb = samples(b, n);
        let mut best = f64::INFINITY;
        for p in &pa {
            for q in &pb {
                best = best.min(p.dist(*q));
            }
        }
        best
    }

    fn sector_strategy() -> impl Strategy<Value = Sector> {
        (
            -30.0..30.0f64,
            -30.0..30.0f64,
            2usize..8,
            4usize..12,
            0usize..7,
            0usize..11,
            5.0..40.0f64,
        )
            .prop_map(|(x, y, n_r, n_theta, i, j, rm)| {
                let p = Partition::new(rm, n_r, n_theta).unwrap();
                let r = Region::new(i % p.rings() + 1, j % p.sectors() + 1);
                Sector::of(&p, Point::new(x, y), r)
            })
    }

    proptest! {
        #[test]
        fn exact_distance_agrees_with_dense_sampling(a in sector_strategy(), b in sector_strategy()) {
            let n = 40;
            let exact = min_distance(&a, &b);
            let s = sampled(&a, &b, n);
            prop_assert!(s >= exact - 1e-7, "sampled {s} below exact {exact}");
            let slack = spacing(&a, n) + spacing(&b, n);
            prop_assert!(s <= exact + slack + 1e-7, "sampled {s} far above exact {exact} (slack {slack})");
        }

        #[test]
        fn distance_is_symmetric(a in sector_strategy(), b in sector_strategy()) {
            prop_assert!((min_distance(&a, &b) - min_distance(&b, &a)).abs() < 1e-9);
        }
    }

    proptest! {
        #[test]
        fn pruning_changes_no_distance(a in sector_strategy(), b in sector_strategy()) {
            let (oa, ob) = (Outline::of(&a), Outline::of(&b));
            let pruned = min_distance_pruned(&oa, &ob, true);
            let full = min_distance_pruned(&oa, &ob, false);
            prop_assert_eq!(pruned.to_bits(), full.to_bits());
        }
    }

    proptest! {
        /// The bound the pruning trusts, checked directly: no two pieces, and no two sectors,
        /// are nearer than their circles are apart (`apart_by` of their distance is false).
        #[test]
        fn enclosing_circles_bound_the_distances(a in sector_strategy(), b in sector_strategy()) {
            let (oa, ob) = (Outline::of(&a), Outline::of(&b));
            for (&p, &dp) in oa.pieces.iter().zip(&oa.discs) {
                for (&q, &dq) in ob.pieces.iter().zip(&ob.discs) {
                    let d = piece_distance(p, q);
                    prop_assert!(!dp.apart_by(dq, d), "pieces {p:?} and {q:?} at {d}");
                }
            }
            let d = min_distance_pruned(&oa, &ob, false);
            prop_assert!(!oa.disc.apart_by(ob.disc, d), "sectors at {d}");
        }
    }

    #[test]
    fn pruning_changes_no_distance_in_the_paper_tables() {
        // Every region pair of the paper's phase 1, against the measurement of every piece.
        let s = crate::scenario::Scenario::paper();
        let f = s.formations.iter().find(|f| f.name == "phase1").unwrap();
        let g = s.geometry(f).unwrap();
        let p = g.partition();
        let sectors = |k: usize| -> Vec<Sector> {
            p.regions()
                .map(|r| Sector::of(p, g.offsets()[k], r))
                .collect()
        };
        let (s0, s1) = (sectors(0), sectors(1));
        let (o0, o1): (Vec<Outline>, Vec<Outline>) = (
            s0.iter().map(Outline::of).collect(),
            s1.iter().map(Outline::of).collect(),
        );
        let mut pruned = 0;
        for (i, a) in o0.iter().enumerate() {
            for (j, b) in o1.iter().enumerate() {
                let full = min_distance_pruned(a, b, false);
                assert_eq!(
                    g.dmin(0, p.region(i), 1, p.region(j)).to_bits(),
                    full.to_bits(),
                    "regions {i} and {j}"
                );
                pruned += a.disc.apart_by(b.disc, 0.0) as usize;
            }
        }
        // Most pairs lie apart: the containment test is skipped for them.
        assert!(pruned > o0.len() * o1.len() / 2, "{pruned} pairs apart");
    }

    #[test]
    fn known_answers() {
        let p = Partition::new(10.0, 3, 5).unwrap(); // rings of 5 m, quarter sectors
        let o = Point::new(0.0, 0.0);
        let a = Sector::of(&p, o, Region::new(2, 1)); // r in [5,10], first quadrant
        // Same partition shifted by 30 along x: nearest points (10,0) and (25,0) of ring 2 sector 2
        // (second quadrant around (30,0)): its corner at r = 5 on the ray at 90 deg is (30,5);
        // the ray at 180 deg gives the segment (20..25, 0).
        let b = Sector::of(&p, Point::new(30.0, 0.0), Region::new(2, 2));
        assert!((min_distance(&a, &b) - 10.0).abs() < 1e-9);
        // Overlap: identical sectors.
        assert_eq!(min_distance(&a, &a), 0.0);
        // Containment: a ring-2 sector of a partition twice as large contains a small one.
        let big = Partition::new(40.0, 3, 5).unwrap();
        let outer = Sector::of(&big, o, Region::new(2, 1));
        let inner = Sector::of(&p, Point::new(12.0, 12.0), Region::new(1, 1));
        assert_eq!(min_distance(&outer, &inner), 0.0);
        // Arc to arc across the line of centres: outer arcs of two discs' ring 2 facing each other.
        let c = Sector::of(&p, Point::new(25.0, 0.0), Region::new(2, 3)); // third quadrant
        let d = Sector::of(&p, Point::new(25.0, 0.0), Region::new(2, 2)); // second quadrant
        assert!((min_distance(&a, &c) - 5.0).abs() < 1e-9);
        assert!((min_distance(&a, &d) - 5.0).abs() < 1e-9);
    }

    #[test]
    fn paper_phase1_ring1_distance() {
        // DESIGN.md section 4: desired positions 31.2 m apart, ring-1 regions within 21.2 m.
        let p = Partition::new(50.0, 11, 33).unwrap();
        let g = Geometry::new(
            p,
            vec![Point::new(12.0, 10.0), Point::new(-12.0, -10.0)],
            3.0,
            15.0,
        );
        let mut best = f64::INFINITY;
        for a in p.regions().filter(|r| r.is_first_circle()) {
            for b in p.regions().filter(|r| r.is_first_circle()) {
                best = best.min(g.dmin(0, a, 1, b));
            }
        }
        assert!((best - 21.24).abs() < 0.01, "{best}");
        assert!((g.offsets()[0].dist(g.offsets()[1]) - 31.24).abs() < 0.01);
    }

    #[test]
    fn front_classification() {
        let p = Partition::new(50.0, 11, 33).unwrap();
        let g = Geometry::new(
            p,
            vec![Point::new(0.0, 0.0), Point::new(20.0, 0.0)],
            3.0,
            15.0,
        );
        // Follower 1 far out on the positive x axis heads back towards the origin: follower 2 in
        // ring 1 around (20, 0) lies on that path, follower 2 far out beyond follower 1 does not.
        let k = Region::new(10, 1);
        assert!(g.in_front(0, k, 1, Region::new(1, 1)));
        assert!(!g.in_front(0, k, 1, Region::new(10, 1)));
    }
}
