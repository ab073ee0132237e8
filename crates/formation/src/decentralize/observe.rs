//! What a follower's local supervisor observes (the event sets `E_k` of the paper's Theorem 1,
//! extended by communication): its own events and its pairs' events always, plus the
//! observations it is given ([`Observed`]): another follower's detections, `C0`, a move command,
//! or the events of a pair it is not in.

use std::collections::BTreeSet;
use std::fmt;

use rustc_hash::FxHashMap;

use crate::design::pairs;
use crate::error::FormationError;
use crate::models::Names;
use crate::partition::{Direction, Partition};

/// One observation beyond a follower's own events and its pairs' events.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Observed {
    /// The alarms, `Clr` events, stops and releases of the pair `(a, b)`, `a < b`.
    PairEvents(usize, usize),
    /// Every detection `d_l(i,j)` of follower `l`.
    Detections(usize),
    /// `C0_l`.
    Hover(usize),
    /// The move command of follower `l` in a direction.
    Move(usize, Direction),
}

impl fmt::Display for Observed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Observed::PairEvents(a, b) => write!(f, "the events of pair {}-{}", a + 1, b + 1),
            Observed::Detections(l) => write!(f, "d_{}(*)", l + 1),
            Observed::Hover(l) => write!(f, "C0_{}", l + 1),
            Observed::Move(l, d) => write!(f, "{}_{}", d.command(), l + 1),
        }
    }
}

/// Whose event a label is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Owner {
    /// Follower `k`'s own event, and the observation that gives it to the others.
    Own(usize, Observed),
    /// An event of the pair `(a, b)`.
    Pair(usize, usize),
}

/// The owner of every label of a closed loop's alphabet.
#[derive(Clone, Debug)]
pub struct Events {
    owner: Vec<Owner>,
    followers: usize,
}

impl Events {
    /// The owners of `alphabet`'s events, named by `names` over partition `p`; an event that
    /// is no follower's and no pair's is an error.
    pub fn new(
        alphabet: &des::Alphabet,
        names: &Names,
        p: &Partition,
    ) -> Result<Self, FormationError> {
        let n = names.followers();
        let mut by_name: FxHashMap<String, Owner> = FxHashMap::default();
        for k in 0..n {
            for d in Direction::ALL {
                by_name.insert(names.command(k, d), Owner::Own(k, Observed::Move(k, d)));
            }
            by_name.insert(names.hover(k), Owner::Own(k, Observed::Hover(k)));
            for r in p.regions() {
                by_name.insert(
                    names.detection(k, r),
                    Owner::Own(k, Observed::Detections(k)),
                );
            }
        }
        for (a, b) in pairs(n) {
            for e in names.pair_events(a, b) {
                by_name.insert(e.name, Owner::Pair(a, b));
            }
        }
        let owner = alphabet
            .ids()
            .map(|e| {
                by_name.get(alphabet.name(e)).copied().ok_or_else(|| {
                    FormationError::Parameter(format!(
                        "event {} is no follower's and no pair's",
                        alphabet.name(e)
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            owner,
            followers: n,
        })
    }

    /// The number of followers.
    pub fn followers(&self) -> usize {
        self.followers
    }

    /// The number of labels.
    pub fn len(&self) -> usize {
        self.owner.len()
    }

    /// Whether the alphabet is empty.
    pub fn is_empty(&self) -> bool {
        self.owner.is_empty()
    }

    /// The follower that owns `label` and may decide it, when it is a follower's own event
    /// (commands, `C0`, detections); `None` for a pair's event.
    pub fn follower_of(&self, label: u32) -> Option<usize> {
        match self.owner[label as usize] {
            Owner::Own(k, _) => Some(k),
            Owner::Pair(..) => None,
        }
    }

    /// Whether follower `k` sees `label` whatever it is given: its own events and those of
    /// its pairs.
    fn native(&self, k: usize, label: u32) -> bool {
        match self.owner[label as usize] {
            Owner::Own(o, _) => o == k,
            Owner::Pair(a, b) => a == k || b == k,
        }
    }

    /// The observation that gives `label` to a follower it is not native to.
    fn observation(&self, label: u32) -> Observed {
        match self.owner[label as usize] {
            Owner::Own(_, o) => o,
            Owner::Pair(a, b) => Observed::PairEvents(a, b),
        }
    }
}

/// What every follower observes beyond its native events.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Observations {
    given: Vec<BTreeSet<Observed>>,
}

impl Observations {
    /// Every follower observes every other's events and every pair's: the team broadcasts
    /// everything, and each local supervisor sees what the team supervisor sees.
    pub fn broadcast(n: usize) -> Self {
        let all = |k: usize| {
            let mut s = BTreeSet::new();
            for l in (0..n).filter(|&l| l != k) {
                s.insert(Observed::Detections(l));
                s.insert(Observed::Hover(l));
                for d in Direction::ALL {
                    s.insert(Observed::Move(l, d));
                }
            }
            for (a, b) in pairs(n) {
                if a != k && b != k {
                    s.insert(Observed::PairEvents(a, b));
                }
            }
            s
        };
        Self {
            given: (0..n).map(all).collect(),
        }
    }

    /// Only the native events: each follower its own and its pairs' (the paper's sharing).
    pub fn native(n: usize) -> Self {
        Self {
            given: vec![BTreeSet::new(); n],
        }
    }

    /// These observations without `o` for follower `k`.
    pub fn without(&self, k: usize, o: Observed) -> Self {
        let mut out = self.clone();
        out.given[k].remove(&o);
        out
    }

    /// The observations follower `k` is given, in order.
    pub fn given(&self, k: usize) -> impl Iterator<Item = Observed> + '_ {
        self.given[k].iter().copied()
    }

    /// The number of observations given, over all followers.
    pub fn count(&self) -> usize {
        self.given.iter().map(BTreeSet::len).sum()
    }

    /// `mask[k][label]`: whether follower `k` observes `label`.
    pub fn mask(&self, events: &Events) -> Vec<Vec<bool>> {
        (0..self.given.len())
            .map(|k| {
                (0..events.len() as u32)
                    .map(|l| events.native(k, l) || self.given[k].contains(&events.observation(l)))
                    .collect()
            })
            .collect()
    }

    /// One line: each follower's observations (`UAV1: d_2(*), C0_2; UAV2: none`).
    pub fn summary(&self) -> String {
        self.given
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let list: Vec<String> = s.iter().map(Observed::to_string).collect();
                format!(
                    "UAV{} observes {}",
                    k + 1,
                    if list.is_empty() {
                        "nothing of the others".to_string()
                    } else {
                        list.join(", ")
                    }
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    }
}
