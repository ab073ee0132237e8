//! Modules: a named list of automata with their roles, as Supremica/Waters (`.wmod`) and CIF
//! files hold them (issue 13).
//!
//! A module is the paper's setting in one file: plants `G_i` (Definition 1) and specifications
//! whose synchronous composition (Definition 2) is the closed loop, plus supervisors and
//! properties kept for the record. Components are distinct by name, and an event shared by two
//! components carries the same controllable and observable flags in both, because the module
//! formats declare each event once for the whole module.

use std::fmt;

use crate::alphabet::Event;
use crate::automaton::Automaton;
use crate::error::{DesError, Result};

/// The role of a component, Waters's `Kind` of a `SimpleComponent`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// The uncontrolled behaviour (`PLANT`; CIF `plant automaton`).
    Plant,
    /// A specification (`SPEC`; CIF `requirement automaton`).
    Spec,
    /// A supervisor (`SUPERVISOR`; CIF `supervisor automaton`).
    Supervisor,
    /// A property to verify (`PROPERTY`; CIF `automaton` without a kind).
    Property,
}

impl Kind {
    /// Every kind, in the order the module formats list them.
    pub const ALL: [Kind; 4] = [Kind::Plant, Kind::Spec, Kind::Supervisor, Kind::Property];

    /// The lower-case name `des` prints: `plant`, `spec`, `supervisor`, `property`.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Plant => "plant",
            Kind::Spec => "spec",
            Kind::Supervisor => "supervisor",
            Kind::Property => "property",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One automaton of a module and its role; its name is the automaton's name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Component {
    /// The role.
    pub kind: Kind,
    /// The automaton.
    pub automaton: Automaton,
}

impl Component {
    /// The component's name (its automaton's).
    pub fn name(&self) -> &str {
        self.automaton.name()
    }
}

/// A named list of components with distinct names and consistent event flags.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Module {
    name: String,
    components: Vec<Component>,
}

impl Module {
    /// A module of these components; two components of one name, or an event whose flags differ
    /// between two components, are an error.
    pub fn new(name: impl Into<String>, components: Vec<Component>) -> Result<Module> {
        let mut seen: std::collections::HashMap<&str, (&str, &Event)> = Default::default();
        for (i, c) in components.iter().enumerate() {
            if components[..i].iter().any(|d| d.name() == c.name()) {
                return Err(DesError::Invalid(format!(
                    "two components are named '{}'",
                    c.name()
                )));
            }
            for e in c.automaton.alphabet().events() {
                match seen.get(e.name.as_str()) {
                    Some((owner, first)) if *first != e => {
                        return Err(DesError::InconsistentEvent {
                            event: e.name.clone(),
                            detail: format!(
                                "{} in '{owner}' but {} in '{}'",
                                flags(first),
                                flags(e),
                                c.name()
                            ),
                        });
                    }
                    Some(_) => {}
                    None => {
                        seen.insert(&e.name, (c.name(), e));
                    }
                }
            }
        }
        Ok(Module {
            name: name.into(),
            components,
        })
    }

    /// The module of one automaton, a plant, named after it.
    pub fn single(a: Automaton) -> Module {
        Module {
            name: a.name().to_string(),
            components: vec![Component {
                kind: Kind::Plant,
                automaton: a,
            }],
        }
    }

    /// The module's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The components, in file order.
    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// The component of this name.
    pub fn get(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name() == name)
    }

    /// The automata of one kind, in file order.
    pub fn of_kind(&self, kind: Kind) -> impl Iterator<Item = &Automaton> + '_ {
        self.components
            .iter()
            .filter(move |c| c.kind == kind)
            .map(|c| &c.automaton)
    }

    /// The components' automata, in file order.
    pub fn into_automata(self) -> Vec<Automaton> {
        self.components.into_iter().map(|c| c.automaton).collect()
    }

    /// The events of all components, each once, in order of first appearance.
    pub fn events(&self) -> Vec<&Event> {
        let mut out: Vec<&Event> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for c in &self.components {
            for e in c.automaton.alphabet().events() {
                if seen.insert(e.name.as_str()) {
                    out.push(e);
                }
            }
        }
        out
    }
}

fn flags(e: &Event) -> String {
    format!(
        "{}{}",
        if e.controllable {
            "controllable"
        } else {
            "uncontrollable"
        },
        if e.observable { "" } else { " unobservable" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    fn comp(kind: Kind, a: Automaton) -> Component {
        Component { kind, automaton: a }
    }

    #[test]
    fn components_are_found_by_name_and_kind() {
        let m1 = from_lists("M1", &[("I", "s1", "W")], &["I"], &["I"], &["s1"]);
        let b = from_lists("B", &[("E", "s1", "F")], &["E"], &["E"], &["s1"]);
        let m = Module::new("f", vec![comp(Kind::Plant, m1), comp(Kind::Spec, b)]).unwrap();
        assert_eq!(m.get("B").unwrap().kind, Kind::Spec);
        assert_eq!(m.of_kind(Kind::Plant).count(), 1);
        assert_eq!(m.events().len(), 1);
    }

    #[test]
    fn duplicate_names_and_inconsistent_flags_are_refused() {
        let a = from_lists("A", &[("I", "e", "I")], &["I"], &["I"], &["e"]);
        let b = from_lists("A", &[("I", "e", "I")], &["I"], &["I"], &[]);
        let err = Module::new(
            "m",
            vec![comp(Kind::Plant, a.clone()), comp(Kind::Plant, a.clone())],
        );
        assert!(
            err.unwrap_err()
                .to_string()
                .contains("two components are named 'A'")
        );
        let err = Module::new(
            "m",
            vec![comp(Kind::Plant, a), comp(Kind::Spec, b.with_name("B"))],
        );
        assert_eq!(
            err.unwrap_err().to_string(),
            "event 'e' is controllable in 'A' but uncontrollable in 'B'"
        );
    }
}
