//! Multi-affine interpolation on a polar cell (MATH.md 1.2-1.3, DESIGN.md section 7).
//!
//! A region `R_ij = [r_i, r_{i+1}] x [theta_j, theta_{j+1}]` of the paper's polar partition
//! (section III) is a rectangle in `p = (r, theta)`. The design input is the polar velocity
//! `w = (r', theta')`, chosen at the four vertices and interpolated bilinearly; the Cartesian
//! relative velocity is `u = w_r e_r + r w_theta e_theta` (MATH.md 1.2). Vertex order (the
//! paper's figure is missing; MATH.md 1.3 fixes it): `v0 = (r_i, theta_j)`,
//! `v1 = (r_{i+1}, theta_j)`, `v2 = (r_{i+1}, theta_{j+1})`, `v3 = (r_i, theta_{j+1})`.

use std::f64::consts::TAU;

use formation::{Partition, Region};

/// A polar velocity `w = (w_r, w_theta)`: `r'` in m/s and `theta'` in rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polar {
    /// The radial rate `r'`.
    pub r: f64,
    /// The angular rate `theta'`.
    pub theta: f64,
}

impl Polar {
    /// The polar velocity `(r, theta)`.
    pub const fn new(r: f64, theta: f64) -> Self {
        Self { r, theta }
    }
}

/// The bounds of one polar cell `R_ij`, in the frame centred at the follower's desired position.
///
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// The region `R_ij` (the paper's 1-based ring `i` and sector `j`).
    pub region: Region,
    /// `r_i`, the inner radius (0 in ring 1).
    pub r_lo: f64,
    /// `r_{i+1}`, the outer radius.
    pub r_hi: f64,
    /// `theta_j`, the first ray (radians, in `[0, 2 pi)`).
    pub theta_lo: f64,
    /// `theta_{j+1} = theta_j + delta_theta`.
    pub theta_hi: f64,
}

impl Cell {
    /// The cell of `region` in `partition`.
    pub fn of(partition: &Partition, region: Region) -> Cell {
        let b = partition.bounds(region);
        Cell {
            region,
            r_lo: b.r_lo,
            r_hi: b.r_hi,
            theta_lo: b.theta_lo,
            theta_hi: b.theta_hi,
        }
    }

    /// The radial width `delta_r`.
    pub fn dr(&self) -> f64 {
        self.r_hi - self.r_lo
    }

    /// The angular width `delta_theta`.
    pub fn dtheta(&self) -> f64 {
        self.theta_hi - self.theta_lo
    }

    /// The centre `(r_c, theta_c)` in polar coordinates.
    pub fn centre(&self) -> Polar {
        Polar::new(
            0.5 * (self.r_lo + self.r_hi),
            0.5 * (self.theta_lo + self.theta_hi),
        )
    }

    /// The vertices `v0..v3` as `(r, theta)`, in the documented order.
    pub fn vertices(&self) -> [Polar; 4] {
        [
            Polar::new(self.r_lo, self.theta_lo),
            Polar::new(self.r_hi, self.theta_lo),
            Polar::new(self.r_hi, self.theta_hi),
            Polar::new(self.r_lo, self.theta_hi),
        ]
    }

    /// The angle of `theta` measured from `theta_j`, in `[0, 2 pi)`, so that the cell is the
    /// range `[0, delta_theta]` whatever the wrap-around.
    pub fn angle_from_lo(&self, theta: f64) -> f64 {
        (theta - self.theta_lo).rem_euclid(TAU)
    }

    /// The normalized coordinates `(alpha, beta)` of a polar point (MATH.md 1.3); inside the
    /// cell both are in `[0, 1]`.
    pub fn normalized(&self, r: f64, theta: f64) -> (f64, f64) {
        let alpha = (r - self.r_lo) / self.dr();
        let mut d = self.angle_from_lo(theta);
        // Just below theta_j the offset wraps to nearly 2 pi: read it as a small negative angle.
        if d > 0.5 * (TAU + self.dtheta()) {
            d -= TAU;
        }
        (alpha, d / self.dtheta())
    }
}

/// The interpolation weights `lambda_0..lambda_3` at normalized coordinates `(alpha, beta)`
/// (MATH.md 1.3): `(1-a)(1-b)`, `a(1-b)`, `ab`, `(1-a)b`.
pub fn weights(alpha: f64, beta: f64) -> [f64; 4] {
    [
        (1.0 - alpha) * (1.0 - beta),
        alpha * (1.0 - beta),
        alpha * beta,
        (1.0 - alpha) * beta,
    ]
}

/// A multi-affine polar field on one cell: the vertex values `w(v0)..w(v3)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexField {
    /// The polar velocities at `v0..v3`.
    pub w: [Polar; 4],
}

impl VertexField {
    /// The interpolated polar velocity `sum_m lambda_m(alpha, beta) w(v_m)`.
    pub fn eval_normalized(&self, alpha: f64, beta: f64) -> Polar {
        let l = weights(alpha, beta);
        let mut out = Polar::new(0.0, 0.0);
        for (lm, wm) in l.iter().zip(&self.w) {
            out.r += lm * wm.r;
            out.theta += lm * wm.theta;
        }
        out
    }

    /// The interpolated polar velocity at the polar point `(r, theta)` of `cell`.
    pub fn eval(&self, cell: &Cell, r: f64, theta: f64) -> Polar {
        let (a, b) = cell.normalized(r, theta);
        self.eval_normalized(a, b)
    }
}

/// Maps a polar velocity at `(r, theta)` back to Cartesian: `u = w_r e_r + r w_theta e_theta`
/// (MATH.md 1.2).
pub fn to_cartesian(r: f64, theta: f64, w: Polar) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [w.r * c - r * w.theta * s, w.r * s + r * w.theta * c]
}

/// The polar coordinates `(r, theta)` of a Cartesian point, `theta` in `[0, 2 pi)`.
pub fn to_polar(x: [f64; 2]) -> (f64, f64) {
    (x[0].hypot(x[1]), x[1].atan2(x[0]).rem_euclid(TAU))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> Cell {
        Cell {
            region: Region::new(3, 5),
            r_lo: 10.0,
            r_hi: 15.0,
            theta_lo: 0.8,
            theta_hi: 1.1,
        }
    }

    #[test]
    fn weights_sum_to_one_and_are_nonnegative() {
        for i in 0..=20 {
            for j in 0..=20 {
                let l = weights(i as f64 / 20.0, j as f64 / 20.0);
                assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-15);
                assert!(l.iter().all(|&x| x >= 0.0));
            }
        }
    }

    #[test]
    fn vertex_values_are_reproduced() {
        let c = cell();
        let f = VertexField {
            w: [
                Polar::new(1.0, -2.0),
                Polar::new(3.0, 0.5),
                Polar::new(-4.0, 7.0),
                Polar::new(0.25, -0.125),
            ],
        };
        for (m, v) in c.vertices().iter().enumerate() {
            assert_eq!(f.eval(&c, v.r, v.theta), f.w[m], "vertex v{m}");
        }
    }

    #[test]
    fn affine_fields_are_reproduced_exactly() {
        let c = cell();
        // w(r, theta) = (2 + 0.5 r - 3 theta, -1 + 0.1 r + 4 theta)
        let g = |p: Polar| {
            Polar::new(
                2.0 + 0.5 * p.r - 3.0 * p.theta,
                -1.0 + 0.1 * p.r + 4.0 * p.theta,
            )
        };
        let f = VertexField {
            w: c.vertices().map(g),
        };
        for i in 0..=10 {
            for j in 0..=10 {
                let r = c.r_lo + c.dr() * i as f64 / 10.0;
                let th = c.theta_lo + c.dtheta() * j as f64 / 10.0;
                let got = f.eval(&c, r, th);
                let want = g(Polar::new(r, th));
                assert!((got.r - want.r).abs() < 1e-12, "{got:?} vs {want:?}");
                assert!(
                    (got.theta - want.theta).abs() < 1e-12,
                    "{got:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn normalized_coordinates_handle_the_wrap() {
        let last = Cell {
            region: Region::new(2, 32),
            r_lo: 5.0,
            r_hi: 10.0,
            theta_lo: TAU - 0.2,
            theta_hi: TAU,
        };
        let (a, b) = last.normalized(7.5, 0.0);
        assert!((a - 0.5).abs() < 1e-15 && (b - 1.0).abs() < 1e-12);
        let (_, b) = last.normalized(7.5, TAU - 0.1);
        assert!((b - 0.5).abs() < 1e-12);
        // Slightly past theta_{j+1} (wrapped to a small angle) reads as beta > 1.
        let (_, b) = last.normalized(7.5, 0.02);
        assert!(b > 1.0 && b < 1.2);
        // Slightly below theta_j reads as beta < 0.
        let (_, b) = last.normalized(7.5, TAU - 0.21);
        assert!(b < 0.0 && b > -0.1);
    }

    #[test]
    fn cartesian_map_is_the_polar_jacobian() {
        let (r, th) = (12.0, 0.7);
        let w = Polar::new(0.3, -0.02);
        let u = to_cartesian(r, th, w);
        // Finite-difference the polar curve p + w dt.
        let dt = 1e-6;
        let x0 = [r * th.cos(), r * th.sin()];
        let (r1, t1) = (r + w.r * dt, th + w.theta * dt);
        let x1 = [r1 * t1.cos(), r1 * t1.sin()];
        for k in 0..2 {
            assert!(((x1[k] - x0[k]) / dt - u[k]).abs() < 1e-5);
        }
        let (rr, tt) = to_polar(x0);
        assert!((rr - r).abs() < 1e-12 && (tt - th).abs() < 1e-12);
    }
}
