//! Alphabets: events with their controllable and observable flags (the paper's section III:
//! `E = E_c ∪ E_uc`, all events observable unless said otherwise).
//!
//! Events are shared between automata *by name*: composing two automata unifies their alphabets
//! with [`Alphabet::union`], and every algorithm that relates two automata maps events by name.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::error::{DesError, Result};
use crate::id::EventId;

/// One event of an alphabet.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Event {
    /// The event's name, its identity across automata.
    pub name: String,
    /// Whether a supervisor may disable it (`E_c`).
    #[serde(default)]
    pub controllable: bool,
    /// Whether a supervisor sees it.
    #[serde(default = "yes")]
    pub observable: bool,
}

fn yes() -> bool {
    true
}

impl Event {
    /// An uncontrollable, observable event.
    pub fn uncontrollable(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            controllable: false,
            observable: true,
        }
    }

    /// A controllable, observable event.
    pub fn controllable(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            controllable: true,
            observable: true,
        }
    }
}

/// An ordered set of events with dense [`EventId`]s.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Alphabet {
    events: Vec<Event>,
    index: HashMap<String, EventId>,
}

impl Alphabet {
    /// The empty alphabet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Builds an alphabet from events; a repeated name keeps its first declaration.
    pub fn from_events(events: impl IntoIterator<Item = Event>) -> Self {
        let mut a = Self::new();
        for e in events {
            a.insert(e);
        }
        a
    }

    /// Adds an event, or returns the existing id of an event of that name (its flags unchanged).
    pub fn insert(&mut self, event: Event) -> EventId {
        if let Some(&id) = self.index.get(&event.name) {
            return id;
        }
        let id = EventId::new(self.events.len());
        self.index.insert(event.name.clone(), id);
        self.events.push(event);
        id
    }

    /// The id of the event called `name`.
    pub fn get(&self, name: &str) -> Option<EventId> {
        self.index.get(name).copied()
    }

    /// The id of the event called `name`, or an [`DesError::UnknownEvent`] error.
    pub fn require(&self, name: &str) -> Result<EventId> {
        self.get(name).ok_or_else(|| DesError::UnknownEvent {
            event: name.to_string(),
            context: String::new(),
        })
    }

    /// Whether an event of that name exists.
    pub fn contains(&self, name: &str) -> bool {
        self.index.contains_key(name)
    }

    /// The event with this id.
    pub fn event(&self, id: EventId) -> &Event {
        &self.events[id.index()]
    }

    /// The name of the event with this id.
    pub fn name(&self, id: EventId) -> &str {
        &self.events[id.index()].name
    }

    /// Whether the event is controllable.
    pub fn is_controllable(&self, id: EventId) -> bool {
        self.events[id.index()].controllable
    }

    /// Whether the event is observable.
    pub fn is_observable(&self, id: EventId) -> bool {
        self.events[id.index()].observable
    }

    /// Sets the controllable flag of an event.
    pub fn set_controllable(&mut self, id: EventId, controllable: bool) {
        self.events[id.index()].controllable = controllable;
    }

    /// Sets the observable flag of an event.
    pub fn set_observable(&mut self, id: EventId, observable: bool) {
        self.events[id.index()].observable = observable;
    }

    /// The number of events.
    pub fn len(&self) -> usize {
        self.events.len()
    }

    /// Whether there are no events.
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
    }

    /// All event ids in order.
    pub fn ids(&self) -> impl ExactSizeIterator<Item = EventId> + Clone + use<> {
        (0..self.events.len()).map(EventId::new)
    }

    /// All events in id order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// All event names in id order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.events.iter().map(|e| e.name.as_str())
    }

    /// The union of several alphabets, in order of first appearance, with for every operand the
    /// map from its event ids to the union's.
    ///
    /// Flags are merged symmetrically so that composition is commutative: an event is
    /// controllable when some operand declares it controllable, and unobservable when some
    /// operand declares it unobservable.
    pub fn union<'a>(
        alphabets: impl IntoIterator<Item = &'a Alphabet>,
    ) -> (Alphabet, Vec<Vec<EventId>>) {
        let mut out = Alphabet::new();
        let mut maps = Vec::new();
        for a in alphabets {
            let mut map = Vec::with_capacity(a.len());
            for e in &a.events {
                let id = out.insert(e.clone());
                let merged = &mut out.events[id.index()];
                merged.controllable |= e.controllable;
                merged.observable &= e.observable;
                map.push(id);
            }
            maps.push(map);
        }
        (out, maps)
    }

    /// The ids (in this alphabet) of the events whose names are in `names`; unknown names are an
    /// error.
    pub fn ids_of<'n>(&self, names: impl IntoIterator<Item = &'n str>) -> Result<Vec<EventId>> {
        names.into_iter().map(|n| self.require(n)).collect()
    }

    /// The events of this alphabet whose names are in `other`, as a membership mask over this
    /// alphabet's ids.
    pub fn mask_of(&self, other: &Alphabet) -> Vec<bool> {
        self.events
            .iter()
            .map(|e| other.contains(&e.name))
            .collect()
    }
}
