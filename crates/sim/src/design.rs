//! The designs of the formation models, flown: [`FormationDesign`] runs what a
//! `formation::design::Design` gives for each follower (its automata in synchrony, and the rest
//! of its local supervisor when that is not an automaton) and replays the trace on the design's
//! verified closed loop (`Design::replay`: the model `verify` explores for obligation 6),
//! started from the phase's initial pair of regions.

use std::sync::Arc;

use formation::design::{DesignName, LocalRule, Replayed};
use formation::scenario::Scenario;
use formation::{FormationError, Geometry, Region};

use crate::discrete::Running;
use crate::flight::{Design, DesignError, LocalSupervisor, Replay};

/// A design of the formation models (built in, or from files).
#[derive(Clone)]
pub struct FormationDesign(Arc<dyn formation::design::Design>);

impl FormationDesign {
    /// The design.
    pub fn new(design: Arc<dyn formation::design::Design>) -> Self {
        Self(design)
    }

    /// The design `name` of `scenario` (a design from files must be attached to it).
    pub fn of(scenario: &Scenario, name: &DesignName) -> Result<Self, FormationError> {
        scenario.design(name).map(Self)
    }

    /// The built-in design `name` (`None` for a design from files).
    pub fn builtin(name: &DesignName) -> Option<Self> {
        name.builtin()?;
        Scenario::paper().design(name).ok().map(Self)
    }

    /// The design's name.
    pub fn name(&self) -> &str {
        self.0.name()
    }
}

impl std::fmt::Debug for FormationDesign {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("FormationDesign")
            .field(&self.0.name())
            .finish()
    }
}

impl Design for FormationDesign {
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Box<dyn LocalSupervisor>>, DesignError> {
        if geometry.followers() != 2 || initial.len() != 2 {
            return Err(DesignError::Followers {
                given: geometry.followers().max(initial.len()),
            });
        }
        let locals = self
            .0
            .local_supervisors(geometry, initial)
            .map_err(DesignError::Local)?;
        let mut out: Vec<Box<dyn LocalSupervisor>> = Vec::new();
        for local in locals {
            let own = Running::new(local.automata)?;
            out.push(match local.rule {
                None => Box::new(own),
                Some(rule) => Box::new(Ruled { own, rule }),
            });
        }
        Ok(out)
    }

    fn closed_loop(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Box<dyn Replay>, DesignError> {
        let replayed = self
            .0
            .replay(geometry.clone(), initial)
            .map_err(DesignError::ClosedLoop)?;
        Ok(Box::new(Verified(replayed)))
    }
}

/// A follower's local supervisor that is not only automata: its own automata (`G_k`, `K_Fk`)
/// and the design's rule over the events it observes.
struct Ruled {
    own: Running,
    rule: Box<dyn LocalRule>,
}

impl LocalSupervisor for Ruled {
    fn knows(&self, event: &str) -> bool {
        self.own.knows(event) || self.rule.observes(event)
    }

    fn enables(&self, event: &str) -> bool {
        self.own.enables(event) && self.rule.permits(event)
    }

    fn step(&mut self, event: &str) -> bool {
        if !self.enables(event) {
            return false;
        }
        if self.own.knows(event) {
            self.own.step(event);
        }
        self.rule.step(event);
        true
    }

    fn blocker(&self, event: &str) -> Option<String> {
        match self.own.blocker(event) {
            Some(a) => Some(a.name().to_string()),
            None if !self.enables(event) => Some(self.rule.name()),
            None => None,
        }
    }
}

/// The design's verified closed loop, replayed from one state (`Design::replay`).
struct Verified(Box<dyn Replayed>);

impl Replay for Verified {
    fn step(&mut self, event: &str) -> bool {
        self.0.step(event)
    }

    fn enabled(&self) -> Vec<String> {
        self.0.enabled()
    }
}
