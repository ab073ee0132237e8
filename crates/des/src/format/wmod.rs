//! Supremica / Waters modules (`.wmod`, XML in the namespace
//! `http://waters.sourceforge.net/xsd/module`) of plain automata, read and written as a
//! [`Module`] (issue 13; format described in `docs/des.md`).
//!
//! What is read:
//! - `EventDecl` of `Kind` `CONTROLLABLE`, `UNCONTROLLABLE` (with `Observable="false"` for an
//!   unobservable event) or `PROPOSITION`; the proposition `:accepting` marks the nodes that
//!   carry it in their `EventList`;
//! - `SimpleComponent` of `Kind` `PLANT`, `SPEC`, `SUPERVISOR` or `PROPERTY`, whose `Graph` holds
//!   `SimpleNode`s (`Initial="true"` makes a node initial) and `Edge`s with one or more
//!   `SimpleIdentifier` labels in their `LabelBlock`;
//! - the `LabelBlock` of a `Graph`: its events are in the component's alphabet without any edge,
//!   so the component blocks them (Waters's blocked events).
//!
//! As in Waters, a component's alphabet is the events of its edges and its blocked events: any
//! other event of the module is outside it and so left free (self-looped) in the composition; and
//! a component that neither marks a node with `:accepting` nor blocks `:accepting` has all its
//! states marked. Geometry and comments are ignored.
//!
//! Refused, with the construct and the component named: variables (`VariableComponent`), guards
//! and actions (`GuardActionBlock`), `ForeachComponent`, `Instance`, parameters and constants
//! (`ConstantAliasList`, `ParameterBinding`, `Scope` on an event), event arrays (`RangeList`,
//! `IndexedIdentifier`), aliases, node groups (`GroupNode`), and propositions other than
//! `:accepting` on nodes.
//!
//! The document is first read as plain XML with `quick-xml`'s namespace-aware reader (well-formed
//! XML, the root `Module` in the Waters namespace; errors carry their line), then deserialized
//! into the types below with `quick-xml`'s serde support.
//!
//! Writing lays the nodes out on a circle, declares `:accepting` and every event once, merges the
//! transitions between two nodes into one `Edge` with several labels, and blocks `:accepting` in
//! components without a marked state, so `parse(write(m))` is `m` with every state named.

use std::collections::{BTreeMap, HashMap};

use quick_xml::events::{BytesDecl, Event as XmlEvent};
use quick_xml::name::ResolveResult;
use quick_xml::reader::NsReader;
use quick_xml::writer::Writer;
use serde::Deserialize;
use serde::de::IgnoredAny;

use crate::alphabet::{Alphabet, Event};
use crate::automaton::{Automaton, AutomatonBuilder};
use crate::error::{DesError, Result};
use crate::format::names::unique_state_names;
use crate::id::StateId;
use crate::module::{Component, Kind, Module};

/// The namespace of Waters modules.
pub const NAMESPACE: &str = "http://waters.sourceforge.net/xsd/module";
/// The namespace of Waters's base elements (`B:Comment`).
pub const BASE_NAMESPACE: &str = "http://waters.sourceforge.net/xsd/base";
/// The marking proposition.
pub const ACCEPTING: &str = ":accepting";

#[derive(Deserialize)]
struct XModule {
    #[serde(rename = "@Name", default)]
    name: Option<String>,
    #[serde(rename = "ConstantAliasList", default)]
    constants: XList<XNamed>,
    #[serde(rename = "EventAliasList", default)]
    aliases: XList<XNamed>,
    #[serde(rename = "EventDeclList", default)]
    events: XList<XEventDecl>,
    #[serde(rename = "ComponentList", default)]
    components: XList<XComponent>,
}

#[derive(Deserialize)]
#[serde(bound = "T: Deserialize<'de>")]
struct XList<T> {
    #[serde(rename = "$value", default)]
    items: Vec<T>,
}

impl<T> Default for XList<T> {
    fn default() -> Self {
        XList { items: Vec::new() }
    }
}

#[derive(Deserialize)]
struct XEventDecl {
    #[serde(rename = "@Kind")]
    kind: String,
    #[serde(rename = "@Name")]
    name: String,
    #[serde(rename = "@Observable", default)]
    observable: Option<bool>,
    #[serde(rename = "@Scope", default)]
    scope: Option<String>,
    #[serde(rename = "RangeList", default)]
    ranges: Option<IgnoredAny>,
}

#[derive(Deserialize)]
enum XComponent {
    SimpleComponent(XSimple),
    VariableComponent(XNamed),
    ForeachComponent(XNamed),
    Instance(XNamed),
    #[serde(other)]
    Other,
}

/// Any element, read whole. Decorations (geometry, colours) are read into this rather than
/// skipped: quick-xml's deserializer leaks one level of its namespace nesting counter (a `u16`)
/// per skipped subtree, which panics in debug builds after 65,535 of them.
#[derive(Deserialize)]
struct XAny {
    #[serde(rename = "$value", default)]
    _children: Vec<XAny>,
}

#[derive(Deserialize)]
struct XNamed {
    #[serde(rename = "@Name", default)]
    name: Option<String>,
}

#[derive(Deserialize)]
struct XSimple {
    #[serde(rename = "@Kind")]
    kind: String,
    #[serde(rename = "@Name")]
    name: String,
    #[serde(rename = "Graph")]
    graph: XGraph,
}

#[derive(Deserialize)]
struct XGraph {
    #[serde(rename = "LabelBlock", default)]
    blocked: XList<XLabel>,
    #[serde(rename = "NodeList", default)]
    nodes: XList<XNode>,
    #[serde(rename = "EdgeList", default)]
    edges: XList<XEdgeItem>,
}

#[derive(Deserialize)]
enum XNode {
    SimpleNode(XSimpleNode),
    GroupNode(XNamed),
    #[serde(other)]
    Other,
}

#[derive(Deserialize)]
struct XSimpleNode {
    #[serde(rename = "@Name")]
    name: String,
    #[serde(rename = "@Initial", default)]
    initial: bool,
    #[serde(rename = "EventList", default)]
    propositions: XList<XLabel>,
    #[serde(rename = "PointGeometry", default)]
    _point: Option<XAny>,
    #[serde(rename = "InitialArrowGeometry", default)]
    _arrow: Option<XAny>,
    #[serde(rename = "LabelGeometry", default)]
    _label: Option<XAny>,
}

#[derive(Deserialize)]
enum XEdgeItem {
    Edge(XEdge),
    #[serde(other)]
    Other,
}

#[derive(Deserialize)]
struct XEdge {
    #[serde(rename = "@Source")]
    source: String,
    #[serde(rename = "@Target")]
    target: String,
    #[serde(rename = "LabelBlock", default)]
    labels: XList<XLabel>,
    #[serde(rename = "GuardActionBlock", default)]
    guards: Option<IgnoredAny>,
    #[serde(rename = "SplineGeometry", default)]
    _spline: Option<XAny>,
    #[serde(rename = "StartPointGeometry", default)]
    _start: Option<XAny>,
    #[serde(rename = "EndPointGeometry", default)]
    _end: Option<XAny>,
}

#[derive(Deserialize)]
enum XLabel {
    SimpleIdentifier(XNamed),
    IndexedIdentifier(IgnoredAny),
    QualifiedIdentifier(IgnoredAny),
    LabelGeometry(#[allow(dead_code)] XAny),
    #[serde(other)]
    Other,
}

fn err(message: impl Into<String>) -> DesError {
    DesError::Format {
        line: None,
        message: message.into(),
    }
}

fn line_of(text: &str, byte: u64) -> usize {
    let end = (byte as usize).min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Reads the document as namespace-aware XML: well-formed, with a root `Module` in
/// [`NAMESPACE`].
fn check_xml(text: &str) -> Result<()> {
    let mut reader = NsReader::from_str(text);
    let mut root_seen = false;
    loop {
        let at = reader.buffer_position();
        let event = match reader.read_resolved_event() {
            Ok((ResolveResult::Bound(ns), ev)) => {
                (String::from_utf8_lossy(ns.as_ref()).into_owned(), ev)
            }
            Ok((_, ev)) => (String::new(), ev),
            Err(e) => {
                return Err(DesError::Format {
                    line: Some(line_of(text, reader.error_position())),
                    message: format!("not well-formed XML: {e}"),
                });
            }
        };
        match event {
            (found, XmlEvent::Start(start) | XmlEvent::Empty(start)) if !root_seen => {
                root_seen = true;
                let line = Some(line_of(text, at));
                let local = String::from_utf8_lossy(start.local_name().as_ref()).into_owned();
                if local != "Module" {
                    return Err(DesError::Format {
                        line,
                        message: format!("the root element is <{local}>, not a Waters <Module>"),
                    });
                }
                if found != NAMESPACE {
                    return Err(DesError::Format {
                        line,
                        message: format!(
                            "<Module> is in namespace '{found}', not the Waters module namespace '{NAMESPACE}'"
                        ),
                    });
                }
            }
            (_, XmlEvent::Eof) if !root_seen => return Err(err("no <Module> element")),
            (_, XmlEvent::Eof) => return Ok(()),
            _ => {}
        }
    }
}

/// The events a module declares, by name: `Some(event)` for an event, `None` for a
/// proposition.
type Declarations = HashMap<String, Option<Event>>;

fn declarations(module: &str, decls: &[XEventDecl]) -> Result<(Declarations, Vec<String>)> {
    let mut out = Declarations::new();
    let mut order = Vec::new();
    for d in decls {
        if d.scope.is_some() || d.ranges.is_some() {
            let what = if d.scope.is_some() {
                "is a parameter (Scope)"
            } else {
                "is an event array (RangeList)"
            };
            return Err(err(format!(
                "module '{module}': event '{}' {what}, which plain automata cannot express",
                d.name
            )));
        }
        let event = match d.kind.as_str() {
            "CONTROLLABLE" | "UNCONTROLLABLE" => Some(Event {
                name: d.name.clone(),
                controllable: d.kind == "CONTROLLABLE",
                observable: d.observable.unwrap_or(true),
            }),
            "PROPOSITION" => None,
            other => {
                return Err(err(format!(
                    "module '{module}': event '{}' has unknown Kind '{other}' (expected CONTROLLABLE, UNCONTROLLABLE or PROPOSITION)",
                    d.name
                )));
            }
        };
        if out.insert(d.name.clone(), event).is_some() {
            return Err(err(format!(
                "module '{module}': event '{}' is declared twice",
                d.name
            )));
        }
        order.push(d.name.clone());
    }
    Ok((out, order))
}

/// The identifier names of a label block; anything else is refused.
fn identifiers<'a>(labels: &'a [XLabel], component: &str, place: &str) -> Result<Vec<&'a str>> {
    let mut out = Vec::new();
    for l in labels {
        match l {
            XLabel::SimpleIdentifier(XNamed { name: Some(n) }) => out.push(n.as_str()),
            XLabel::LabelGeometry(_) => {}
            XLabel::IndexedIdentifier(_) => {
                return Err(err(format!(
                    "component '{component}': {place} uses an IndexedIdentifier (an event array), which plain automata cannot express"
                )));
            }
            XLabel::QualifiedIdentifier(_) => {
                return Err(err(format!(
                    "component '{component}': {place} uses a QualifiedIdentifier (an instance's event), which plain automata cannot express"
                )));
            }
            _ => {
                return Err(err(format!(
                    "component '{component}': {place} has a label that is not a SimpleIdentifier with a Name"
                )));
            }
        }
    }
    Ok(out)
}

fn kind_of(x: &XSimple) -> Result<Kind> {
    match x.kind.as_str() {
        "PLANT" => Ok(Kind::Plant),
        "SPEC" => Ok(Kind::Spec),
        "SUPERVISOR" => Ok(Kind::Supervisor),
        "PROPERTY" => Ok(Kind::Property),
        other => Err(err(format!(
            "component '{}' has unknown Kind '{other}' (expected PLANT, SPEC, SUPERVISOR or PROPERTY)",
            x.name
        ))),
    }
}

/// The component's alphabet: its blocked events and the labels of its edges, in module order.
fn component_events(x: &XSimple, decls: &Declarations, order: &[String]) -> Result<Alphabet> {
    let c = &x.name;
    let mut used: HashMap<&str, ()> = HashMap::new();
    for name in identifiers(&x.graph.blocked.items, c, "the graph's LabelBlock")? {
        if !decls.contains_key(name) {
            return Err(err(format!(
                "component '{c}': blocked event '{name}' is not declared in EventDeclList"
            )));
        }
        used.insert(name, ());
    }
    for item in &x.graph.edges.items {
        let XEdgeItem::Edge(e) = item else { continue };
        let place = format!("the edge from '{}' to '{}'", e.source, e.target);
        for name in identifiers(&e.labels.items, c, &place)? {
            match decls.get(name) {
                Some(Some(_)) => {}
                Some(None) => {
                    return Err(err(format!(
                        "component '{c}': {place} is labelled with the proposition '{name}'"
                    )));
                }
                None => {
                    return Err(err(format!(
                        "component '{c}': {place} is labelled '{name}', which is not declared in EventDeclList"
                    )));
                }
            }
            used.insert(name, ());
        }
    }
    Ok(Alphabet::from_events(order.iter().filter_map(|n| {
        used.contains_key(n.as_str())
            .then(|| decls[n].clone())
            .flatten()
    })))
}

fn component(x: &XSimple, decls: &Declarations, order: &[String]) -> Result<Component> {
    let c = &x.name;
    let kind = kind_of(x)?;
    let alphabet = component_events(x, decls, order)?;
    let blocks_accepting =
        identifiers(&x.graph.blocked.items, c, "the graph's LabelBlock")?.contains(&ACCEPTING);
    let mut b = AutomatonBuilder::new(c.clone(), alphabet);
    let mut index: HashMap<&str, StateId> = HashMap::new();
    let mut any_accepting = blocks_accepting;
    for item in &x.graph.nodes.items {
        let node = match item {
            XNode::SimpleNode(n) => n,
            XNode::GroupNode(g) => {
                return Err(err(format!(
                    "component '{c}': node group '{}' (GroupNode) is not supported: write its edges on each node",
                    g.name.as_deref().unwrap_or("")
                )));
            }
            XNode::Other => {
                return Err(err(format!(
                    "component '{c}': NodeList holds an element that is not a SimpleNode"
                )));
            }
        };
        if index.contains_key(node.name.as_str()) {
            return Err(err(format!(
                "component '{c}': node '{}' is declared twice",
                node.name
            )));
        }
        let q = b.add_state(Some(node.name.clone()));
        index.insert(&node.name, q);
        if node.initial {
            b.add_initial(q);
        }
        let place = format!("node '{}'", node.name);
        for p in identifiers(&node.propositions.items, c, &place)? {
            match decls.get(p) {
                Some(None) if p == ACCEPTING => {
                    b.set_marked(q, true);
                    any_accepting = true;
                }
                Some(None) => {
                    return Err(err(format!(
                        "component '{c}': {place} carries the proposition '{p}': only {ACCEPTING} is supported"
                    )));
                }
                Some(Some(_)) => {
                    return Err(err(format!(
                        "component '{c}': {place} lists the event '{p}' where propositions belong"
                    )));
                }
                None => {
                    return Err(err(format!(
                        "component '{c}': {place} carries '{p}', which is not declared in EventDeclList"
                    )));
                }
            }
        }
    }
    add_edges(&mut b, x, &index)?;
    if !any_accepting {
        for q in 0..b.num_states() {
            b.set_marked(StateId::new(q), true);
        }
    }
    Ok(Component {
        kind,
        automaton: b.build(),
    })
}

fn add_edges(b: &mut AutomatonBuilder, x: &XSimple, index: &HashMap<&str, StateId>) -> Result<()> {
    let c = &x.name;
    let node = |n: &str, end: &str| {
        index.get(n).copied().ok_or_else(|| {
            err(format!(
                "component '{c}': an edge's {end} '{n}' is not a node of the graph"
            ))
        })
    };
    for item in &x.graph.edges.items {
        let e = match item {
            XEdgeItem::Edge(e) => e,
            XEdgeItem::Other => {
                return Err(err(format!(
                    "component '{c}': EdgeList holds an element that is not an Edge"
                )));
            }
        };
        let (s, t) = (node(&e.source, "Source")?, node(&e.target, "Target")?);
        if e.guards.is_some() {
            return Err(err(format!(
                "component '{c}': the edge from '{}' to '{}' has guards or actions (GuardActionBlock), which plain automata cannot express",
                e.source, e.target
            )));
        }
        let place = format!("the edge from '{}' to '{}'", e.source, e.target);
        let labels = identifiers(&e.labels.items, c, &place)?;
        if labels.is_empty() {
            return Err(err(format!("component '{c}': {place} has no label")));
        }
        for name in labels {
            let id = b.alphabet().require(name)?;
            b.add_transition(s, id, t);
        }
    }
    Ok(())
}

/// Parses a Waters module of plain automata.
pub fn parse(text: &str) -> Result<Module> {
    check_xml(text)?;
    let x: XModule = quick_xml::de::from_str(text)
        .map_err(|e| err(format!("not a Waters module of plain automata: {e}")))?;
    let module = x.name.unwrap_or_else(|| "module".to_string());
    if let Some(c) = x.constants.items.first() {
        return Err(err(format!(
            "module '{module}': '{}' is a constant or parameter (ConstantAliasList), which plain automata cannot express",
            c.name.as_deref().unwrap_or("")
        )));
    }
    if let Some(a) = x.aliases.items.first() {
        return Err(err(format!(
            "module '{module}': '{}' is an event alias (EventAliasList), which is not supported",
            a.name.as_deref().unwrap_or("")
        )));
    }
    let (decls, order) = declarations(&module, &x.events.items)?;
    let mut components = Vec::new();
    for c in &x.components.items {
        let (what, name) = match c {
            XComponent::SimpleComponent(s) => {
                components.push(component(s, &decls, &order)?);
                continue;
            }
            XComponent::VariableComponent(n) => ("a variable (VariableComponent)", &n.name),
            XComponent::ForeachComponent(n) => ("a foreach block (ForeachComponent)", &n.name),
            XComponent::Instance(n) => ("an instance of another module (Instance)", &n.name),
            XComponent::Other => ("an element that is not a SimpleComponent", &None),
        };
        return Err(err(format!(
            "module '{module}': component '{}' is {what}, which plain automata cannot express",
            name.as_deref().unwrap_or("")
        )));
    }
    Module::new(module, components).map_err(|e| err(e.to_string()))
}

fn kind_name(k: Kind) -> &'static str {
    match k {
        Kind::Plant => "PLANT",
        Kind::Spec => "SPEC",
        Kind::Supervisor => "SUPERVISOR",
        Kind::Property => "PROPERTY",
    }
}

fn io(e: std::io::Error) -> DesError {
    DesError::Invalid(format!("cannot render XML: {e}"))
}

/// Writes a module; an event named like a proposition (starting with `:`) cannot be written.
pub fn write(m: &Module) -> Result<String> {
    let events = m.events();
    if let Some(e) = events.iter().find(|e| e.name.starts_with(':')) {
        return Err(DesError::Invalid(format!(
            "event '{}' cannot be written to .wmod: names starting with ':' are propositions",
            e.name
        )));
    }
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(XmlEvent::Decl(BytesDecl::new(
        "1.0",
        Some("UTF-8"),
        Some("yes"),
    )))
    .map_err(io)?;
    w.create_element("Module")
        .with_attribute(("Name", m.name()))
        .with_attribute(("xmlns", NAMESPACE))
        .with_attribute(("xmlns:B", BASE_NAMESPACE))
        .write_inner_content(|w| {
            w.create_element("EventDeclList").write_inner_content(|w| {
                for e in &events {
                    let kind = if e.controllable {
                        "CONTROLLABLE"
                    } else {
                        "UNCONTROLLABLE"
                    };
                    let mut el = w
                        .create_element("EventDecl")
                        .with_attribute(("Kind", kind))
                        .with_attribute(("Name", e.name.as_str()));
                    if !e.observable {
                        el = el.with_attribute(("Observable", "false"));
                    }
                    el.write_empty()?;
                }
                w.create_element("EventDecl")
                    .with_attribute(("Kind", "PROPOSITION"))
                    .with_attribute(("Name", ACCEPTING))
                    .write_empty()?;
                Ok(())
            })?;
            w.create_element("ComponentList").write_inner_content(|w| {
                for c in m.components() {
                    write_component(w, c)?;
                }
                Ok(())
            })?;
            Ok(())
        })
        .map_err(io)?;
    let mut out =
        String::from_utf8(w.into_inner()).map_err(|e| DesError::Invalid(e.to_string()))?;
    out.push('\n');
    Ok(out)
}

type XmlWriter = Writer<Vec<u8>>;

fn write_component(w: &mut XmlWriter, c: &Component) -> std::io::Result<()> {
    let a = &c.automaton;
    let names = unique_state_names(a, "S", |_| true);
    w.create_element("SimpleComponent")
        .with_attribute(("Kind", kind_name(c.kind)))
        .with_attribute(("Name", a.name()))
        .write_inner_content(|w| {
            let mut graph = w.create_element("Graph");
            if !a.is_deterministic() {
                graph = graph.with_attribute(("Deterministic", "false"));
            }
            graph.write_inner_content(|w| {
                let mut on_edge = vec![false; a.alphabet().len()];
                for (_, e, _) in a.transitions() {
                    on_edge[e.index()] = true;
                }
                let mut blocked: Vec<&str> = a
                    .alphabet()
                    .ids()
                    .filter(|e| !on_edge[e.index()])
                    .map(|e| a.alphabet().name(e))
                    .collect();
                if a.num_marked() == 0 {
                    blocked.push(ACCEPTING);
                }
                if !blocked.is_empty() {
                    w.create_element("LabelBlock")
                        .write_inner_content(|w| identifiers_xml(w, &blocked))?;
                }
                if a.num_states() > 0 {
                    w.create_element("NodeList")
                        .write_inner_content(|w| write_nodes(w, a, &names))?;
                }
                if a.num_transitions() > 0 {
                    w.create_element("EdgeList")
                        .write_inner_content(|w| write_edges(w, a, &names))?;
                }
                Ok(())
            })?;
            Ok(())
        })?;
    Ok(())
}

fn identifiers_xml(w: &mut XmlWriter, names: &[&str]) -> std::io::Result<()> {
    for n in names {
        w.create_element("SimpleIdentifier")
            .with_attribute(("Name", *n))
            .write_empty()?;
    }
    Ok(())
}

/// The nodes, on a circle of radius growing with their number.
fn write_nodes(w: &mut XmlWriter, a: &Automaton, names: &[String]) -> std::io::Result<()> {
    let n = a.num_states();
    let radius = (24.0 * n as f64 / std::f64::consts::PI).max(64.0);
    for q in a.states() {
        let angle = 2.0 * std::f64::consts::PI * q.index() as f64 / n as f64;
        let x = (radius + 32.0 + radius * angle.cos()).round() as i64;
        let y = (radius + 32.0 + radius * angle.sin()).round() as i64;
        let mut el = w
            .create_element("SimpleNode")
            .with_attribute(("Name", names[q.index()].as_str()));
        if a.is_initial(q) {
            el = el.with_attribute(("Initial", "true"));
        }
        el.write_inner_content(|w| {
            if a.is_marked(q) {
                w.create_element("EventList")
                    .write_inner_content(|w| identifiers_xml(w, &[ACCEPTING]))?;
            }
            w.create_element("PointGeometry").write_inner_content(|w| {
                w.create_element("Point")
                    .with_attribute(("X", x.to_string().as_str()))
                    .with_attribute(("Y", y.to_string().as_str()))
                    .write_empty()?;
                Ok(())
            })?;
            Ok(())
        })?;
    }
    Ok(())
}

/// One `Edge` per pair of nodes, labelled with all the events between them.
fn write_edges(w: &mut XmlWriter, a: &Automaton, names: &[String]) -> std::io::Result<()> {
    let mut pairs: BTreeMap<(StateId, StateId), Vec<&str>> = BTreeMap::new();
    for (s, e, t) in a.transitions() {
        pairs.entry((s, t)).or_default().push(a.alphabet().name(e));
    }
    for ((s, t), labels) in pairs {
        w.create_element("Edge")
            .with_attribute(("Source", names[s.index()].as_str()))
            .with_attribute(("Target", names[t.index()].as_str()))
            .write_inner_content(|w| {
                w.create_element("LabelBlock")
                    .write_inner_content(|w| identifiers_xml(w, &labels))?;
                Ok(())
            })?;
    }
    Ok(())
}
