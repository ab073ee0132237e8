//! The polar partition of the paper's section III (MATH.md 1.1, DESIGN.md section 4).
//!
//! Around each follower's desired position a disc of radius `R_m` is cut by the circles
//! `r_i = R_m (i-1)/(n_r-1)`, `i = 1..n_r`, and the rays `theta_j = 2 pi (j-1)/(n_theta-1)`,
//! `j = 1..n_theta`, into `(n_r-1)(n_theta-1)` regions
//! `R_ij = {(r, theta) : r_i <= r <= r_{i+1}, theta_j <= theta <= theta_{j+1}}`.
//! [`Region`] numbers rings and sectors from 1 like the paper; ring 1 is the "first circle" (the
//! formation is reached there) and the sector index wraps around (`C_theta^+` from the last
//! sector leads to sector 1).
//!
//! Coordinates here are *relative to the desired position*, in the frame that moves with the
//! leader (the paper's equation 2). [`crate::geometry`] places the partitions of several followers
//! in one leader frame.
//!
//! API summary (stable, used by the simulator): [`Partition::new`], [`Partition::bounds`],
//! [`Partition::centroid`], [`Partition::locate`], [`Partition::neighbour`],
//! [`Partition::neighbours`], [`Partition::index`] / [`Partition::region`] (dense region numbers),
//! [`Direction`] (the four exit commands).

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::error::FormationError;

/// A point of the plane (metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// The first coordinate.
    pub x: f64,
    /// The second coordinate.
    pub y: f64,
}

impl Point {
    /// The point `(x, y)`.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The point at radius `r` and angle `theta` around `centre`.
    pub fn polar(centre: Point, r: f64, theta: f64) -> Self {
        Self::new(centre.x + r * theta.cos(), centre.y + r * theta.sin())
    }

    /// The Euclidean distance to `other`.
    pub fn dist(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// The dot product of two vectors.
    pub fn dot(self, other: Point) -> f64 {
        self.x * other.x + self.y * other.y
    }

    /// The cross product (z component) of two vectors.
    pub fn cross(self, other: Point) -> f64 {
        self.x * other.y - self.y * other.x
    }

    /// The length of the vector.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
}

impl std::ops::Sub for Point {
    type Output = Point;
    /// The difference `self - other` as a vector.
    fn sub(self, other: Point) -> Point {
        Point::new(self.x - other.x, self.y - other.y)
    }
}

impl std::ops::Add for Point {
    type Output = Point;
    /// The sum `self + other`.
    fn add(self, other: Point) -> Point {
        Point::new(self.x + other.x, self.y + other.y)
    }
}

/// A region `R_ij` of a partition: ring `i` in `1..n_r` and sector `j` in `1..n_theta`
/// (1-based, like the paper).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Region {
    /// The ring `i` (1 is the first circle, around the desired position).
    pub ring: usize,
    /// The sector `j` (1 starts at angle 0, counting anticlockwise).
    pub sector: usize,
}

impl Region {
    /// The region `R_{ring,sector}`.
    pub const fn new(ring: usize, sector: usize) -> Self {
        Self { ring, sector }
    }

    /// Whether the region is in ring 1, the first circle (the paper's `D_M`: the formation is
    /// reached there).
    pub const fn is_first_circle(self) -> bool {
        self.ring == 1
    }
}

impl std::fmt::Display for Region {
    /// Prints `(i,j)`, as in the paper's detection events `d_{i,j}`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({},{})", self.ring, self.sector)
    }
}

/// The four exit commands of a region (the paper's `C_r^+`, `C_r^-`, `C_theta^+`, `C_theta^-`):
/// the edge `E_r^+`, `E_r^-`, `E_theta^+` or `E_theta^-` the follower leaves by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Direction {
    /// `Cr+`: outwards, to ring `i+1`.
    RadialOut,
    /// `Cr-`: inwards, to ring `i-1`.
    RadialIn,
    /// `Ct+`: anticlockwise, to sector `j+1` (wrapping).
    AngularPlus,
    /// `Ct-`: clockwise, to sector `j-1` (wrapping).
    AngularMinus,
}

impl Direction {
    /// All four directions in the order `Cr+, Cr-, Ct+, Ct-`.
    pub const ALL: [Direction; 4] = [
        Direction::RadialOut,
        Direction::RadialIn,
        Direction::AngularPlus,
        Direction::AngularMinus,
    ];

    /// The command's name without the follower index: `Cr+`, `Cr-`, `Ct+` or `Ct-`.
    pub fn command(self) -> &'static str {
        match self {
            Direction::RadialOut => "Cr+",
            Direction::RadialIn => "Cr-",
            Direction::AngularPlus => "Ct+",
            Direction::AngularMinus => "Ct-",
        }
    }

    /// The position of this direction in [`Direction::ALL`].
    pub fn index(self) -> usize {
        match self {
            Direction::RadialOut => 0,
            Direction::RadialIn => 1,
            Direction::AngularPlus => 2,
            Direction::AngularMinus => 3,
        }
    }
}

/// The bounds of a region in polar coordinates around the desired position:
/// `r_lo <= r <= r_hi`, `theta_lo <= theta <= theta_hi` (radians, `0 <= theta_lo < 2 pi`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CellBounds {
    /// The inner radius `r_i` (0 in ring 1).
    pub r_lo: f64,
    /// The outer radius `r_{i+1}`.
    pub r_hi: f64,
    /// The first angle `theta_j`.
    pub theta_lo: f64,
    /// The last angle `theta_{j+1}`.
    pub theta_hi: f64,
}

impl CellBounds {
    /// The region's diameter: the largest distance between two of its points (attained between
    /// two of the four corners, or across the outer arc when the sector is wide).
    pub fn diameter(&self) -> f64 {
        let o = Point::new(0.0, 0.0);
        let dth = self.theta_hi - self.theta_lo;
        let corners = [
            Point::polar(o, self.r_lo, self.theta_lo),
            Point::polar(o, self.r_hi, self.theta_lo),
            Point::polar(o, self.r_hi, self.theta_hi),
            Point::polar(o, self.r_lo, self.theta_hi),
        ];
        let mut d: f64 = 0.0;
        for a in &corners {
            for b in &corners {
                d = d.max(a.dist(*b));
            }
        }
        // A sector wider than a half-turn would contain antipodal points of the outer arc.
        if dth >= std::f64::consts::PI {
            d = d.max(2.0 * self.r_hi);
        }
        d
    }
}

/// The polar partition `(R_m, n_r, n_theta)` of one follower's control horizon.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Partition {
    r_max: f64,
    n_r: usize,
    n_theta: usize,
}

impl Partition {
    /// The partition with radius `r_max` (`R_m`), `n_r` circles and `n_theta` rays (the paper's
    /// parameters: `n_r - 1` rings and `n_theta - 1` sectors).
    ///
    /// Needs `R_m > 0` finite, `n_r >= 2` (at least one ring) and `n_theta >= 4` (at least three
    /// sectors, so every sector is convex in angle, narrower than a half-turn).
    pub fn new(r_max: f64, n_r: usize, n_theta: usize) -> Result<Self, FormationError> {
        if !(r_max.is_finite() && r_max > 0.0) {
            return Err(FormationError::Parameter(format!(
                "R_m must be a positive number, got {r_max}"
            )));
        }
        if n_r < 2 {
            return Err(FormationError::Parameter(format!(
                "n_r must be at least 2 (one ring), got {n_r}"
            )));
        }
        if n_theta < 4 {
            return Err(FormationError::Parameter(format!(
                "n_theta must be at least 4 (three sectors), got {n_theta}"
            )));
        }
        if (n_r - 1).saturating_mul(n_theta - 1) > 1 << 20 {
            return Err(FormationError::Parameter(format!(
                "a partition of {} x {} regions is too large",
                n_r - 1,
                n_theta - 1
            )));
        }
        Ok(Self {
            r_max,
            n_r,
            n_theta,
        })
    }

    /// `R_m`, the radius of the control horizon.
    pub fn r_max(&self) -> f64 {
        self.r_max
    }

    /// `n_r`, the number of circles (rings + 1).
    pub fn n_r(&self) -> usize {
        self.n_r
    }

    /// `n_theta`, the number of rays counting `theta = 2 pi` (sectors + 1).
    pub fn n_theta(&self) -> usize {
        self.n_theta
    }

    /// The number of rings, `n_r - 1`.
    pub fn rings(&self) -> usize {
        self.n_r - 1
    }

    /// The number of sectors, `n_theta - 1`.
    pub fn sectors(&self) -> usize {
        self.n_theta - 1
    }

    /// The number of regions, `(n_r - 1)(n_theta - 1)`.
    pub fn num_regions(&self) -> usize {
        self.rings() * self.sectors()
    }

    /// The ring width `Delta r = R_m / (n_r - 1)`.
    pub fn dr(&self) -> f64 {
        self.r_max / self.rings() as f64
    }

    /// The sector angle `Delta theta = 2 pi / (n_theta - 1)`.
    pub fn dtheta(&self) -> f64 {
        TAU / self.sectors() as f64
    }

    /// The radius `r_i` of circle `i` (1-based, `r_1 = 0`, `r_{n_r} = R_m`).
    pub fn radius(&self, i: usize) -> f64 {
        self.dr() * (i as f64 - 1.0)
    }

    /// The angle `theta_j` of ray `j` (1-based, `theta_1 = 0`).
    pub fn angle(&self, j: usize) -> f64 {
        self.dtheta() * (j as f64 - 1.0)
    }

    /// Whether `region` is a region of this partition.
    pub fn contains(&self, region: Region) -> bool {
        (1..=self.rings()).contains(&region.ring) && (1..=self.sectors()).contains(&region.sector)
    }

    /// The dense number of `region`, ring-major: `(ring-1) * sectors + (sector-1)`.
    pub fn index(&self, region: Region) -> usize {
        debug_assert!(self.contains(region));
        (region.ring - 1) * self.sectors() + (region.sector - 1)
    }

    /// The region with dense number `index` (inverse of [`Partition::index`]).
    pub fn region(&self, index: usize) -> Region {
        debug_assert!(index < self.num_regions());
        Region::new(index / self.sectors() + 1, index % self.sectors() + 1)
    }

    /// All regions in dense-number order.
    pub fn regions(&self) -> impl ExactSizeIterator<Item = Region> + Clone + use<> {
        let p = *self;
        (0..p.num_regions()).map(move |i| p.region(i))
    }

    /// The polar bounds of `region`.
    pub fn bounds(&self, region: Region) -> CellBounds {
        CellBounds {
            r_lo: self.radius(region.ring),
            r_hi: self.radius(region.ring + 1),
            theta_lo: self.angle(region.sector),
            theta_hi: self.angle(region.sector + 1),
        }
    }

    /// The area centroid of `region`, relative to the desired position.
    ///
    /// For an annular sector `[r1, r2] x [t1, t2]` it lies on the bisecting ray at radius
    /// `(2/3) (r2^3 - r1^3)/(r2^2 - r1^2) * sin(h)/h`, `h = (t2 - t1)/2`.
    pub fn centroid(&self, region: Region) -> Point {
        let b = self.bounds(region);
        let h = (b.theta_hi - b.theta_lo) / 2.0;
        let radial =
            2.0 / 3.0 * (b.r_hi.powi(3) - b.r_lo.powi(3)) / (b.r_hi.powi(2) - b.r_lo.powi(2));
        let r = radial * h.sin() / h;
        Point::polar(Point::new(0.0, 0.0), r, b.theta_lo + h)
    }

    /// The region containing the relative position `p` (MATH.md 1.1 cell lookup), or `None`
    /// when `p` lies outside the control horizon (`r > R_m`). Points on a boundary go to the
    /// region with the larger index, except on the outer circle, which belongs to the last ring.
    pub fn locate(&self, p: Point) -> Option<Region> {
        let r = p.norm();
        if !r.is_finite() || r > self.r_max {
            return None;
        }
        let ring = ((r / self.dr()).floor() as usize + 1).min(self.rings());
        let theta = p.y.atan2(p.x).rem_euclid(TAU);
        let sector = ((theta / self.dtheta()).floor() as usize + 1).min(self.sectors());
        Some(Region::new(ring, sector))
    }

    /// The neighbour of `region` across the edge that command `dir` exits by, or `None` when
    /// there is none: no `Cr-` from ring 1 (its inner edge is the desired position itself) and
    /// no `Cr+` from the outer ring (that would leave the control horizon). Sectors wrap.
    pub fn neighbour(&self, region: Region, dir: Direction) -> Option<Region> {
        let s = self.sectors();
        match dir {
            Direction::RadialOut => {
                (region.ring < self.rings()).then(|| Region::new(region.ring + 1, region.sector))
            }
            Direction::RadialIn => {
                (region.ring > 1).then(|| Region::new(region.ring - 1, region.sector))
            }
            Direction::AngularPlus => Some(Region::new(region.ring, region.sector % s + 1)),
            Direction::AngularMinus => {
                Some(Region::new(region.ring, (region.sector + s - 2) % s + 1))
            }
        }
    }

    /// The neighbours of `region` with the command that reaches each, in the order of
    /// [`Direction::ALL`].
    pub fn neighbours(&self, region: Region) -> impl Iterator<Item = (Direction, Region)> + '_ {
        Direction::ALL
            .into_iter()
            .filter_map(move |d| self.neighbour(region, d).map(|n| (d, n)))
    }

    /// The largest region diameter of the partition (attained in the outer ring).
    pub fn max_diameter(&self) -> f64 {
        self.bounds(Region::new(self.rings(), 1)).diameter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(n_theta: usize) -> Partition {
        Partition::new(50.0, 11, n_theta).unwrap()
    }

    #[test]
    fn counts_and_radii_follow_the_paper() {
        let p = paper(17);
        assert_eq!(p.num_regions(), 160);
        assert_eq!(p.radius(1), 0.0);
        assert!((p.radius(11) - 50.0).abs() < 1e-12);
        assert!((p.dr() - 5.0).abs() < 1e-12);
        assert!((p.angle(17) - TAU).abs() < 1e-12);
    }

    #[test]
    fn design_worked_diameters() {
        // DESIGN.md section 4: 19.5 m at 17 sectors, 10.6 m at 33 sectors.
        assert!((paper(17).max_diameter() - 19.5).abs() < 0.05);
        assert!((paper(33).max_diameter() - 10.6).abs() < 0.05);
    }

    #[test]
    fn sector_wraps_and_rings_stop() {
        let p = paper(33);
        let last = Region::new(3, 32);
        assert_eq!(
            p.neighbour(last, Direction::AngularPlus),
            Some(Region::new(3, 1))
        );
        assert_eq!(
            p.neighbour(Region::new(3, 1), Direction::AngularMinus),
            Some(last)
        );
        assert_eq!(p.neighbour(Region::new(1, 5), Direction::RadialIn), None);
        assert_eq!(p.neighbour(Region::new(10, 5), Direction::RadialOut), None);
        assert_eq!(p.neighbours(Region::new(1, 1)).count(), 3);
        assert_eq!(p.neighbours(Region::new(5, 1)).count(), 4);
    }

    #[test]
    fn index_round_trips() {
        let p = paper(17);
        for (i, r) in p.regions().enumerate() {
            assert_eq!(p.index(r), i);
            assert_eq!(p.region(i), r);
        }
    }

    #[test]
    fn locate_finds_the_cell_of_its_centroid() {
        let p = paper(33);
        for r in p.regions() {
            assert_eq!(p.locate(p.centroid(r)), Some(r), "{r}");
        }
        assert_eq!(p.locate(Point::new(50.1, 0.0)), None);
        assert_eq!(p.locate(Point::new(50.0, 0.0)), Some(Region::new(10, 1)));
        // The paper's first initial offset (-41.9, -0.9): ring 9, just below the negative x axis.
        assert_eq!(p.locate(Point::new(-41.9, -0.9)), Some(Region::new(9, 17)));
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(Partition::new(50.0, 1, 17).is_err());
        assert!(Partition::new(50.0, 11, 3).is_err());
        assert!(Partition::new(-1.0, 11, 17).is_err());
        assert!(Partition::new(f64::NAN, 11, 17).is_err());
    }
}
