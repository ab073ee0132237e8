//! The proof obligations of DESIGN.md section 5 as a typed enum, [`Obligation`]: one variant per
//! row of `verify`'s table, with its section-5 number, its name and its place in the table.
//!
//! This is the one table of the obligations; the README, `docs/verify.md`, `SOUNDNESS.md` and
//! `ARCHITECTURE.md` link here.
//!
//! | # | name | what is checked |
//! |---|---|---|
//! | 1 | `kf-controllable` | `K_Fk` controllable w.r.t. `L(A_k)` and `L(G_k)` (every initial region) |
//! | 2 | `kc-controllable` | paper: `K_C` w.r.t. `L(A_k \|\| A_l)`; corrected: `K_C'` in the refined closed loop |
//! | 3 | `decomposable` | paper: DC1-DC4 and `A_C ≅ P_1(A_C) \|\| P_2(A_C)`, both projection forms; corrected: `K_C' ≅ P_k(K_C') \|\| P_l(K_C')` from every initial pair ([`crate::split`]); synthesized: `K ≅ P_1(K) \|\| .. \|\| P_N(K)` from every root, with the observations found ([`crate::decentralize`]) |
//! | 4 | `nonconflicting` | `A_1 \|\| .. \|\| A_Fk .. \|\| A_C` nonblocking (Lemma 4); corrected: the refined closed loop nonblocking |
//! | 5 | `bisimilar` | decentralized closed loop bisimilar to the centralized one (Theorem 1); corrected: the refined closed loops in lockstep ([`crate::closedloop::lockstep_locals`]); synthesized: the plant with the local supervisors in lockstep with `K` ([`crate::decentralize::direct`]) |
//! | 6 | `synthesis` | synthesized design only: the team supervisor exists for some initial tuple (the fixpoints of [`crate::synthesis`], the excluded tuples), and every state the corrected design reaches lies in its domain |
//! | 6 | `collision-free`, `deadlock-free`, `nonblocking`, `convergence`, `closed-loop-controllable` | the refined closed loop with the monitor, from every initial tuple that is not a collision (the synthesized design: that it does not exclude) |
//! | 7 | `vertex-conditions` | region controllers' vertex conditions (from the simulator) |
//!
//! Names are parsed with [`str::parse`] (an unknown name is an [`UnknownObligation`] that lists
//! the known ones) and (de)serialized by name, so a scenario's `[expect.<design>]` table and the
//! proof files use the same words.

use std::fmt;
use std::str::FromStr;

/// One row of the obligation table (see the module documentation), in table order: the
/// derived order is the table's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Obligation {
    /// 1: the reaching-and-keeping modules `K_Fk` are controllable.
    KfControllable,
    /// 2: the collision avoidance is controllable.
    KcControllable,
    /// 3: the collision avoidance is decomposable into local supervisors.
    Decomposable,
    /// 4: the modular supervisors are nonconflicting with the plants (Lemma 4).
    Nonconflicting,
    /// 5: the decentralized closed loop is bisimilar to the centralized one (Theorem 1).
    Bisimilar,
    /// 6 (synthesized design): the team supervisor exists, and contains the corrected design.
    Synthesis,
    /// 6: no reachable collision pair in the refined closed loop.
    CollisionFree,
    /// 6: no reachable deadlock in the refined closed loop.
    DeadlockFree,
    /// 6: the formation stays reachable in the refined closed loop.
    Nonblocking,
    /// 6: no reachable cycle outside the formation other than `C0` self-loops.
    Convergence,
    /// 6: no supervisor disables an uncontrollable event the plants or the monitor offer.
    ClosedLoopControllable,
    /// 7: the region controllers satisfy their vertex conditions (section 7).
    VertexConditions,
}

impl Obligation {
    /// Every obligation, in table order.
    pub const ALL: [Obligation; 12] = [
        Obligation::KfControllable,
        Obligation::KcControllable,
        Obligation::Decomposable,
        Obligation::Nonconflicting,
        Obligation::Bisimilar,
        Obligation::Synthesis,
        Obligation::CollisionFree,
        Obligation::DeadlockFree,
        Obligation::Nonblocking,
        Obligation::Convergence,
        Obligation::ClosedLoopControllable,
        Obligation::VertexConditions,
    ];

    /// The obligations decided on the refined closed loop (obligation 6), in table order.
    pub const CLOSED_LOOP: [Obligation; 5] = [
        Obligation::CollisionFree,
        Obligation::DeadlockFree,
        Obligation::Nonblocking,
        Obligation::Convergence,
        Obligation::ClosedLoopControllable,
    ];

    /// The name, as `verify` prints it and `--only` and scenario files write it.
    pub fn name(self) -> &'static str {
        match self {
            Obligation::KfControllable => "kf-controllable",
            Obligation::KcControllable => "kc-controllable",
            Obligation::Decomposable => "decomposable",
            Obligation::Nonconflicting => "nonconflicting",
            Obligation::Bisimilar => "bisimilar",
            Obligation::Synthesis => "synthesis",
            Obligation::CollisionFree => "collision-free",
            Obligation::DeadlockFree => "deadlock-free",
            Obligation::Nonblocking => "nonblocking",
            Obligation::Convergence => "convergence",
            Obligation::ClosedLoopControllable => "closed-loop-controllable",
            Obligation::VertexConditions => "vertex-conditions",
        }
    }

    /// The number of the obligation in DESIGN.md section 5.
    pub fn number(self) -> u8 {
        match self {
            Obligation::KfControllable => 1,
            Obligation::KcControllable => 2,
            Obligation::Decomposable => 3,
            Obligation::Nonconflicting => 4,
            Obligation::Bisimilar => 5,
            Obligation::Synthesis
            | Obligation::CollisionFree
            | Obligation::DeadlockFree
            | Obligation::Nonblocking
            | Obligation::Convergence
            | Obligation::ClosedLoopControllable => 6,
            Obligation::VertexConditions => 7,
        }
    }

    /// The place of the obligation in the table (0-based).
    pub fn order(self) -> usize {
        self as usize
    }

    /// Whether the obligation is decided on the refined closed loop (one of
    /// [`Obligation::CLOSED_LOOP`]).
    pub fn is_closed_loop(self) -> bool {
        Self::CLOSED_LOOP.contains(&self)
    }

    /// Every name, in table order, joined by `, ` (for messages).
    pub fn known() -> String {
        Self::ALL.map(Obligation::name).join(", ")
    }
}

impl fmt::Display for Obligation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of the obligations; its message lists the known ones.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown obligation '{given}' (known: {})", Obligation::known())]
pub struct UnknownObligation {
    /// The name given.
    pub given: String,
}

impl FromStr for Obligation {
    type Err = UnknownObligation;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|o| o.name() == s)
            .ok_or_else(|| UnknownObligation {
                given: s.to_string(),
            })
    }
}

impl serde::Serialize for Obligation {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Obligation {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Name;
        impl serde::de::Visitor<'_> for Name {
            type Value = Obligation;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an obligation name")
            }

            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Obligation, E> {
                v.parse().map_err(E::custom)
            }
        }
        d.deserialize_str(Name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_numbers_and_order_are_the_tables() {
        let rows: Vec<(u8, &str)> = Obligation::ALL
            .iter()
            .map(|o| (o.number(), o.name()))
            .collect();
        assert_eq!(
            rows,
            [
                (1, "kf-controllable"),
                (2, "kc-controllable"),
                (3, "decomposable"),
                (4, "nonconflicting"),
                (5, "bisimilar"),
                (6, "synthesis"),
                (6, "collision-free"),
                (6, "deadlock-free"),
                (6, "nonblocking"),
                (6, "convergence"),
                (6, "closed-loop-controllable"),
                (7, "vertex-conditions"),
            ]
        );
        for (i, o) in Obligation::ALL.iter().enumerate() {
            assert_eq!(o.order(), i);
            assert_eq!(o.name().parse::<Obligation>(), Ok(*o));
        }
        let closed: Vec<Obligation> = Obligation::ALL
            .into_iter()
            .filter(|o| o.is_closed_loop())
            .collect();
        assert_eq!(closed, Obligation::CLOSED_LOOP);
    }

    #[test]
    fn an_unknown_name_lists_the_known_ones() {
        let e = "bogus".parse::<Obligation>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown obligation 'bogus' (known: kf-controllable, kc-controllable, decomposable, \
             nonconflicting, bisimilar, synthesis, collision-free, deadlock-free, nonblocking, convergence, \
             closed-loop-controllable, vertex-conditions)"
        );
    }

    #[test]
    fn serde_uses_the_name() {
        #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
        struct T {
            o: Obligation,
        }
        let t = T {
            o: Obligation::ClosedLoopControllable,
        };
        let text = toml::to_string(&t).unwrap();
        assert_eq!(text.trim(), "o = \"closed-loop-controllable\"");
        assert_eq!(toml::from_str::<T>(&text).unwrap(), t);
        let e = toml::from_str::<T>("o = \"bogus\"").unwrap_err();
        assert!(e.message().contains("unknown obligation 'bogus'"), "{e}");
    }
}
