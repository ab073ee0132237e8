//! The region controllers `C0`, `Cr+`, `Cr-`, `Ct+`, `Ct-` of every region (the paper's
//! section III; the recipe of MATH.md 1.6, the innermost ring's special cases of MATH.md 1.7).
//!
//! Every controller is a choice of the polar velocity at the four vertices of its cell:
//! - `C0` converges to the cell centre: `w(v) = (k_r (r_c - r_v), k_theta (theta_c - theta_v))`,
//!   so every edge is strictly inward; in ring 1 it is the Cartesian `u = -k x` (radial, towards
//!   the desired position, never reaching it in finite time);
//! - `Cr+` / `Cr-` move radially at `+-a` and centre in angle, `Ct+` / `Ct-` turn at `+-b` and
//!   centre in radius: the exit coordinate is strictly monotone, the blocked edges strictly
//!   inward (MATH.md 1.5, "exactly one edge").
//!
//! The gains are speeds in m/s ([`Gains`]); the per-cell rates follow from them so that the
//! speed bound `A^2 + r_{i+1}^2 B^2 <= u_max^2` holds in every cell when the speeds fit the budget.
//! `Cr-` does not exist in ring 1 and `Cr+` is never available in the outer ring (it would leave
//! the control horizon): asking for them is an error, not a field.

use std::fmt;

use formation::{Direction, Partition, Region};
use serde::{Deserialize, Serialize};

use crate::multiaffine::{Cell, Polar, VertexField, to_cartesian, to_polar};

/// One of the paper's five region controllers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Controller {
    /// `C0`: keep the region invariant.
    C0,
    /// `Cr+`: exit through the outer arc `E_r^+`.
    RPlus,
    /// `Cr-`: exit through the inner arc `E_r^-`.
    RMinus,
    /// `Ct+`: exit through the ray `E_theta^+` (anticlockwise).
    ThetaPlus,
    /// `Ct-`: exit through the ray `E_theta^-` (clockwise).
    ThetaMinus,
}

impl Controller {
    /// All five controllers, `C0` first.
    pub const ALL: [Controller; 5] = [
        Controller::C0,
        Controller::RPlus,
        Controller::RMinus,
        Controller::ThetaPlus,
        Controller::ThetaMinus,
    ];

    /// The paper's name without the follower index: `C0`, `Cr+`, `Cr-`, `Ct+`, `Ct-`.
    pub fn label(self) -> &'static str {
        match self {
            Controller::C0 => "C0",
            Controller::RPlus => "Cr+",
            Controller::RMinus => "Cr-",
            Controller::ThetaPlus => "Ct+",
            Controller::ThetaMinus => "Ct-",
        }
    }

    /// The controller called `label` (see [`Controller::label`]).
    pub fn from_label(label: &str) -> Option<Controller> {
        Controller::ALL.into_iter().find(|c| c.label() == label)
    }

    /// The exit controller of a move command.
    pub fn of_direction(dir: Direction) -> Controller {
        match dir {
            Direction::RadialOut => Controller::RPlus,
            Direction::RadialIn => Controller::RMinus,
            Direction::AngularPlus => Controller::ThetaPlus,
            Direction::AngularMinus => Controller::ThetaMinus,
        }
    }

    /// The move command of an exit controller, `None` for `C0`.
    pub fn direction(self) -> Option<Direction> {
        match self {
            Controller::C0 => None,
            Controller::RPlus => Some(Direction::RadialOut),
            Controller::RMinus => Some(Direction::RadialIn),
            Controller::ThetaPlus => Some(Direction::AngularPlus),
            Controller::ThetaMinus => Some(Direction::AngularMinus),
        }
    }

    /// The exit edge of an exit controller, `None` for `C0`.
    pub fn exit_edge(self) -> Option<Edge> {
        match self {
            Controller::C0 => None,
            Controller::RPlus => Some(Edge::ROuter),
            Controller::RMinus => Some(Edge::RInner),
            Controller::ThetaPlus => Some(Edge::ThetaHi),
            Controller::ThetaMinus => Some(Edge::ThetaLo),
        }
    }
}

impl fmt::Display for Controller {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// One of the four edges of a cell (MATH.md 1.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Edge {
    /// `E_r^-`: the inner arc `r = r_i` (vertices `v0`, `v3`; a point in ring 1).
    RInner,
    /// `E_r^+`: the outer arc `r = r_{i+1}` (vertices `v1`, `v2`).
    ROuter,
    /// `E_theta^-`: the ray `theta = theta_j` (vertices `v0`, `v1`).
    ThetaLo,
    /// `E_theta^+`: the ray `theta = theta_{j+1}` (vertices `v3`, `v2`).
    ThetaHi,
}

impl Edge {
    /// The paper's name of the edge.
    pub fn label(self) -> &'static str {
        match self {
            Edge::RInner => "E_r-",
            Edge::ROuter => "E_r+",
            Edge::ThetaLo => "E_theta-",
            Edge::ThetaHi => "E_theta+",
        }
    }

    /// The direction of the neighbour a crossing of this edge enters.
    pub fn direction(self) -> Direction {
        match self {
            Edge::ROuter => Direction::RadialOut,
            Edge::RInner => Direction::RadialIn,
            Edge::ThetaHi => Direction::AngularPlus,
            Edge::ThetaLo => Direction::AngularMinus,
        }
    }
}

/// The controller gains, as speeds so that one set fits every cell (MATH.md 1.6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// The exit speed in m/s: `a` of `Cr+-` (`|w_r| = a`) and the tangential speed
    /// `r_{i+1} b` of `Ct+-` (`|w_theta| = b`).
    pub exit_speed: f64,
    /// The centring speed in m/s: the largest speed of the centring component at the vertices,
    /// `k_r delta_r / 2` (radial) and `r_{i+1} k_theta delta_theta / 2` (angular).
    pub centre_speed: f64,
    /// The gain `k` (1/s) of ring 1's `C0`, `u = -k x`; the speed bound needs `k r_2 <= u_max`.
    pub hover_gain: f64,
}

impl Gains {
    /// The recipe of MATH.md 1.6 with margin `eta`: exit and centring speeds
    /// `eta u_max / sqrt 2` each, and `k = eta u_max / r_2` in ring 1.
    pub fn with_margin(partition: &Partition, u_max: f64, eta: f64) -> Gains {
        Gains::with_split(partition, u_max, eta, 0.5)
    }

    /// The recipe of MATH.md 1.6 with margin `eta` and the share `exit_share` of the squared
    /// speed budget given to the exit component: exit speed `eta u_max sqrt(share)`, centring
    /// speed `eta u_max sqrt(1 - share)`, so that `exit^2 + centre^2 = (eta u_max)^2`; ring 1's
    /// `k = eta u_max / r_2`.
    pub fn with_split(partition: &Partition, u_max: f64, eta: f64, exit_share: f64) -> Gains {
        let budget = eta * u_max;
        Gains {
            exit_speed: budget * exit_share.sqrt(),
            centre_speed: budget * (1.0 - exit_share).sqrt(),
            hover_gain: budget / partition.radius(2),
        }
    }
}

/// Why a controller cannot be built in a cell.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ControllerError {
    /// The controller does not exist in this cell (`Cr-` in ring 1, `Cr+` in the outer ring).
    #[error("controller {controller} is not available in region {region}: {reason}")]
    Unavailable {
        /// The controller asked for.
        controller: Controller,
        /// The region.
        region: Region,
        /// Why.
        reason: &'static str,
    },
}

/// A controller instantiated in one cell: the relative-velocity law it flies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// A multi-affine polar field given by its vertex values.
    MultiAffine(VertexField),
    /// Ring 1's `C0`: the Cartesian `u = -k x` (polar `w = (-k r, 0)`).
    Contract {
        /// The gain `k` in 1/s.
        k: f64,
    },
}

impl Law {
    /// The controller `controller` in `cell` of a partition with `rings` rings, with `gains`.
    pub fn new(
        cell: &Cell,
        rings: usize,
        controller: Controller,
        gains: &Gains,
    ) -> Result<Law, ControllerError> {
        let unavailable = |reason| ControllerError::Unavailable {
            controller,
            region: cell.region,
            reason,
        };
        let c = cell.centre();
        let k_r = gains.centre_speed / (0.5 * cell.dr());
        let k_t = gains.centre_speed / (cell.r_hi * 0.5 * cell.dtheta());
        let centre_r = |v: Polar| k_r * (c.r - v.r);
        let centre_t = |v: Polar| k_t * (c.theta - v.theta);
        let field = |f: &dyn Fn(Polar) -> Polar| {
            Law::MultiAffine(VertexField {
                w: cell.vertices().map(f),
            })
        };
        Ok(match controller {
            Controller::C0 if cell.region.is_first_circle() => Law::Contract {
                k: gains.hover_gain,
            },
            Controller::C0 => field(&|v| Polar::new(centre_r(v), centre_t(v))),
            Controller::RPlus if cell.region.ring == rings => {
                return Err(unavailable("it would leave the control horizon"));
            }
            Controller::RPlus => field(&|v| Polar::new(gains.exit_speed, centre_t(v))),
            Controller::RMinus if cell.region.is_first_circle() => {
                return Err(unavailable("ring 1 has no inner edge"));
            }
            Controller::RMinus => field(&|v| Polar::new(-gains.exit_speed, centre_t(v))),
            Controller::ThetaPlus => {
                field(&|v| Polar::new(centre_r(v), gains.exit_speed / cell.r_hi))
            }
            Controller::ThetaMinus => {
                field(&|v| Polar::new(centre_r(v), -gains.exit_speed / cell.r_hi))
            }
        })
    }

    /// The polar vertex values `w(v0)..w(v3)` of the law (for ring 1's `C0`, those of
    /// `w = (-k r, 0)`, which it reproduces exactly).
    pub fn vertex_values(&self, cell: &Cell) -> [Polar; 4] {
        match self {
            Law::MultiAffine(f) => f.w,
            Law::Contract { k } => cell.vertices().map(|v| Polar::new(-k * v.r, 0.0)),
        }
    }

    /// The Cartesian relative velocity `V_rel` at the position `x` relative to the desired
    /// position (which lies in `cell`).
    pub fn velocity(&self, cell: &Cell, x: [f64; 2]) -> [f64; 2] {
        match self {
            Law::Contract { k } => [-k * x[0], -k * x[1]],
            Law::MultiAffine(f) => {
                let (r, th) = to_polar(x);
                to_cartesian(r, th, f.eval(cell, r, th))
            }
        }
    }
}
