//! The discrete side of a flight: typed events with their names in the formation models, a
//! running composition of automata, and a follower's local supervisor (DESIGN.md sections 4
//! and 7).
//!
//! A [`Running`] set of automata executes an event when every automaton whose alphabet holds it
//! enables it, and leaves the others alone: the paper's Definition 2 (parallel composition),
//! run on the fly without building the product. The same type runs each follower's local
//! supervisor and replays traces on a closed loop given as automata.

use std::fmt;

use des::{Automaton, StateId};
use formation::Region;

use crate::controller::Controller;

/// One discrete event of the two-follower formation, typed (followers are 1-based like the
/// paper's indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Event {
    /// A region controller command of follower `k` (`C0_k`, `Cr+_k`, ...).
    Command {
        /// The follower.
        k: usize,
        /// The controller.
        controller: Controller,
    },
    /// The detection `d_k(i,j)`: follower `k` entered `region`.
    Detect {
        /// The follower.
        k: usize,
        /// The region entered.
        region: Region,
    },
    /// The alarm `Ca_kl F` / `Ca_kl N`: follower `l` entered follower `k`'s alarm zone.
    Alarm {
        /// The follower that handles the alarm.
        k: usize,
        /// The follower that entered the alarm zone.
        l: usize,
        /// Whether `l` lies in front of `k`'s path (`F`) or not (`N`).
        front: bool,
    },
    /// `Clr_kl`: the pair left the alarm pairs.
    Clear {
        /// The handler.
        k: usize,
        /// The other follower.
        l: usize,
    },
    /// `Stop_k`: follower `k` is held in the leader frame.
    Stop {
        /// The follower stopped.
        k: usize,
    },
    /// `R_kl`: follower `k` releases follower `l`.
    Release {
        /// The handler that releases.
        k: usize,
        /// The follower released.
        l: usize,
    },
}

impl Event {
    /// The event's name in the formation models (DESIGN.md section 4): `C0_1`, `Cr-_2`,
    /// `d_1(3,5)`, `Ca_12F`, `Ca_21N`, `Clr_12`, `Stop_2`, `R_12`.
    pub fn name(&self) -> String {
        self.to_string()
    }

    /// Parses a name written by [`Event::name`].
    pub fn parse(name: &str) -> Option<Event> {
        let follower = |s: &str| s.parse::<usize>().ok().filter(|&k| k >= 1);
        let pair = |s: &str| {
            let mut c = s.chars();
            let k = c.next()?.to_digit(10)? as usize;
            let l = c.next()?.to_digit(10)? as usize;
            (k >= 1 && l >= 1 && k != l).then_some((k, l))
        };
        if let Some(rest) = name.strip_prefix("d_") {
            let (k, region) = rest.split_once('(')?;
            let (i, j) = region.strip_suffix(')')?.split_once(',')?;
            return Some(Event::Detect {
                k: follower(k)?,
                region: Region::new(i.parse().ok()?, j.parse().ok()?),
            });
        }
        if let Some(rest) = name.strip_prefix("Ca_") {
            let (digits, side) = rest.split_at(rest.len().checked_sub(1)?);
            let (k, l) = pair(digits).filter(|_| digits.len() == 2)?;
            let front = match side {
                "F" => true,
                "N" => false,
                _ => return None,
            };
            return Some(Event::Alarm { k, l, front });
        }
        if let Some(rest) = name.strip_prefix("Clr_") {
            let (k, l) = pair(rest).filter(|_| rest.len() == 2)?;
            return Some(Event::Clear { k, l });
        }
        if let Some(rest) = name.strip_prefix("Stop_") {
            return Some(Event::Stop { k: follower(rest)? });
        }
        if let Some(rest) = name.strip_prefix("R_") {
            let (k, l) = pair(rest).filter(|_| rest.len() == 2)?;
            return Some(Event::Release { k, l });
        }
        let (c, k) = name.rsplit_once('_')?;
        Some(Event::Command {
            k: follower(k)?,
            controller: Controller::from_label(c)?,
        })
    }
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Event::Command { k, controller } => write!(f, "{controller}_{k}"),
            Event::Detect { k, region } => write!(f, "d_{k}({},{})", region.ring, region.sector),
            Event::Alarm { k, l, front } => {
                write!(f, "Ca_{k}{l}{}", if *front { "F" } else { "N" })
            }
            Event::Clear { k, l } => write!(f, "Clr_{k}{l}"),
            Event::Stop { k } => write!(f, "Stop_{k}"),
            Event::Release { k, l } => write!(f, "R_{k}{l}"),
        }
    }
}

/// Automata run side by side as their parallel composition, one current state each.
#[derive(Clone, Debug)]
pub struct Running {
    automata: Vec<Automaton>,
    states: Vec<StateId>,
}

/// Why a [`Running`] composition cannot start.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("automaton '{automaton}' has no single initial state")]
pub struct NoInitialState {
    /// The automaton's name.
    pub automaton: String,
}

impl Running {
    /// Starts every automaton in its initial state; each must be deterministic at least in its
    /// initial state (the first successor is taken on every event).
    pub fn new(automata: Vec<Automaton>) -> Result<Running, NoInitialState> {
        let states = automata
            .iter()
            .map(|a| {
                a.initial_state().ok_or_else(|| NoInitialState {
                    automaton: a.name().to_string(),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Running { automata, states })
    }

    /// The automata.
    pub fn automata(&self) -> &[Automaton] {
        &self.automata
    }

    /// Whether some automaton has the event in its alphabet.
    pub fn knows(&self, event: &str) -> bool {
        self.automata.iter().any(|a| a.alphabet().contains(event))
    }

    /// The first automaton that has `event` in its alphabet but does not enable it now.
    pub fn blocker(&self, event: &str) -> Option<&Automaton> {
        self.automata
            .iter()
            .zip(&self.states)
            .find(|(a, q)| {
                a.alphabet()
                    .get(event)
                    .is_some_and(|e| a.successor(**q, e).is_none())
            })
            .map(|(a, _)| a)
    }

    /// Whether the composition enables `event` (every automaton that knows it enables it).
    pub fn enables(&self, event: &str) -> bool {
        self.blocker(event).is_none()
    }

    /// Executes `event` if enabled; returns whether it was.
    pub fn step(&mut self, event: &str) -> bool {
        if !self.enables(event) {
            return false;
        }
        for (a, q) in self.automata.iter().zip(self.states.iter_mut()) {
            if let Some(e) = a.alphabet().get(event) {
                *q = a.successor(*q, e).expect("checked by enables");
            }
        }
        true
    }

    /// The names of the events the composition enables now, sorted.
    pub fn enabled(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .automata
            .iter()
            .flat_map(|a| a.alphabet().names().map(str::to_string))
            .filter(|n| self.enables(n))
            .collect();
        names.sort();
        names.dedup();
        names
    }

    /// The current state labels, one per automaton.
    pub fn state_labels(&self) -> Vec<String> {
        self.automata
            .iter()
            .zip(&self.states)
            .map(|(a, q)| a.state_label(*q))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use des::automaton::from_lists;

    use super::*;

    #[test]
    fn names_round_trip() {
        let events = [
            Event::Command {
                k: 1,
                controller: Controller::RMinus,
            },
            Event::Command {
                k: 2,
                controller: Controller::C0,
            },
            Event::Detect {
                k: 2,
                region: Region::new(10, 32),
            },
            Event::Alarm {
                k: 1,
                l: 2,
                front: true,
            },
            Event::Alarm {
                k: 2,
                l: 1,
                front: false,
            },
            Event::Clear { k: 2, l: 1 },
            Event::Stop { k: 2 },
            Event::Release { k: 1, l: 2 },
        ];
        let names: Vec<String> = events.iter().map(Event::name).collect();
        assert_eq!(
            names,
            [
                "Cr-_1",
                "C0_2",
                "d_2(10,32)",
                "Ca_12F",
                "Ca_21N",
                "Clr_21",
                "Stop_2",
                "R_12"
            ]
        );
        for (e, n) in events.iter().zip(&names) {
            assert_eq!(Event::parse(n).as_ref(), Some(e), "{n}");
        }
        for bad in [
            "", "C9_1", "d_1(3)", "Ca_12X", "Ca_11F", "R_1", "Stop_0", "Cr-_x",
        ] {
            assert_eq!(Event::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn running_synchronizes_shared_events_only() {
        let a = from_lists("A", &[("0", "s", "1"), ("1", "a", "0")], &["0"], &[], &[]);
        let b = from_lists("B", &[("0", "b", "1"), ("1", "s", "0")], &["0"], &[], &[]);
        let mut r = Running::new(vec![a, b]).unwrap();
        assert!(!r.enables("s"), "B must do b first");
        assert_eq!(r.blocker("s").map(|x| x.name()), Some("B"));
        assert_eq!(r.enabled(), ["b"]);
        assert!(r.step("b"));
        assert!(r.step("s"));
        assert_eq!(r.state_labels(), ["1", "0"]);
        assert!(!r.step("s"));
        assert!(
            r.enables("unknown"),
            "no automaton constrains a foreign event"
        );
        assert!(!r.knows("unknown"));
    }
}
