//! The file formats on random automata and modules (issue 13, "round trips"), and the known
//! answers of the `.wmod` files under `crates/cli/tests/data/`.
//!
//! Round trip: every random automaton, and every random module of several components, survives
//! `write` then `parse` in every format unchanged up to the renaming of states. States are given
//! unique names first, so "up to renaming" is checked exactly: a format may reorder states (`.fsm`
//! puts the initial state first) but must keep names, events with their flags, initial and
//! marked states and transitions.

use std::collections::BTreeSet;

use des::arbitrary::{Params, automaton};
use des::compose::sync;
use des::control::{is_controllable, supcon};
use des::format::{cif, faudes, fsm, json, wmod};
use des::nonblocking::is_nonblocking;
use des::{Alphabet, Automaton, AutomatonBuilder, Component, Kind, Module, StateId};
use proptest::prelude::*;

/// What must survive a round trip: the automaton with states identified by name and events by
/// name, in no particular order.
#[derive(Debug, PartialEq, Eq)]
struct Shape {
    events: BTreeSet<(String, bool, bool)>,
    states: BTreeSet<String>,
    initial: BTreeSet<String>,
    marked: BTreeSet<String>,
    transitions: BTreeSet<(String, String, String)>,
}

fn shape(a: &Automaton) -> Shape {
    let name = |q: StateId| a.state_name(q).expect("named states").to_string();
    Shape {
        events: a
            .alphabet()
            .events()
            .iter()
            .map(|e| (e.name.clone(), e.controllable, e.observable))
            .collect(),
        states: a.states().map(name).collect(),
        initial: a.initial().iter().map(|&q| name(q)).collect(),
        marked: a.marked_states().map(name).collect(),
        transitions: a
            .transitions()
            .map(|(s, e, t)| (name(s), a.alphabet().name(e).to_string(), name(t)))
            .collect(),
    }
}

/// The same automaton with states named `q0`, `q1`, ... (valid in every format).
fn named(a: &Automaton, name: &str) -> Automaton {
    let names = a
        .states()
        .map(|q| Some(format!("q{}", q.index())))
        .collect();
    a.clone().with_state_names(names).with_name(name)
}

/// The same automaton without the events on no transition (`.fsm` has no event list).
fn used_events_only(a: &Automaton) -> Automaton {
    let mut used = vec![false; a.alphabet().len()];
    a.transitions().for_each(|(_, e, _)| used[e.index()] = true);
    let alphabet = Alphabet::from_events(
        a.alphabet()
            .events()
            .iter()
            .zip(&used)
            .filter(|(_, u)| **u)
            .map(|(e, _)| e.clone()),
    );
    let mut b = AutomatonBuilder::new(a.name(), alphabet);
    for q in a.states() {
        let s = b.add_state(a.state_name(q).map(str::to_string));
        b.set_marked(s, a.is_marked(q));
    }
    for &q in a.initial() {
        b.add_initial(q);
    }
    for (s, e, t) in a.transitions() {
        let id = b.alphabet().get(a.alphabet().name(e)).expect("used");
        b.add_transition(s, id, t);
    }
    b.build()
}

/// Random automata over a pool whose every fourth event is unobservable (`cif` has none).
fn params(unobservable: bool, deterministic: bool) -> Params {
    let mut p = if deterministic {
        Params::deterministic(5, 6)
    } else {
        Params::nondeterministic(5, 6)
    };
    if unobservable {
        let mut pool = p.pool.clone();
        for e in pool.clone().ids().filter(|e| e.index() % 4 == 3) {
            pool.set_observable(e, false);
        }
        p.pool = pool;
    }
    p
}

fn kinds() -> impl Strategy<Value = Kind> {
    prop::sample::select(Kind::ALL.to_vec())
}

fn module(unobservable: bool) -> impl Strategy<Value = Module> {
    prop::collection::vec((automaton(params(unobservable, false)), kinds()), 1..=4).prop_map(
        |parts| {
            let components = parts
                .into_iter()
                .enumerate()
                .map(|(i, (a, kind))| Component {
                    kind,
                    automaton: named(&a, &format!("C{i}")),
                })
                .collect();
            Module::new("random_module", components).expect("one pool, distinct names")
        },
    )
}

fn same_modules(m: &Module, back: &Module) {
    assert_eq!(back.components().len(), m.components().len());
    for (c, d) in m.components().iter().zip(back.components()) {
        assert_eq!((d.name(), d.kind), (c.name(), c.kind));
        assert_eq!(
            shape(&d.automaton),
            shape(&c.automaton),
            "component {}",
            c.name()
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn automata_survive_gen_json_and_wmod(a in automaton(params(true, false))) {
        let a = named(&a, "random");
        let gen_back = faudes::parse(&faudes::write(&a).unwrap()).unwrap();
        prop_assert_eq!(shape(&gen_back), shape(&a));
        let json_back = json::parse(&json::write(&a)).unwrap();
        prop_assert_eq!(shape(&json_back), shape(&a));
        let m = wmod::parse(&wmod::write(&Module::single(a.clone())).unwrap()).unwrap();
        prop_assert_eq!(shape(&m.components()[0].automaton), shape(&a));
    }

    #[test]
    fn automata_survive_fsm(a in automaton(params(true, true))) {
        let a = used_events_only(&named(&a, "random"));
        let back = fsm::parse(&fsm::write(&a).unwrap(), "random").unwrap();
        prop_assert_eq!(shape(&back), shape(&a));
    }

    #[test]
    fn automata_survive_cif(a in automaton(params(false, false))) {
        let a = named(&a, "random");
        let m = cif::parse(&cif::write(&Module::single(a.clone())).unwrap(), "random").unwrap();
        prop_assert_eq!(shape(&m.components()[0].automaton), shape(&a));
    }

    #[test]
    fn modules_survive_wmod(m in module(true)) {
        same_modules(&m, &wmod::parse(&wmod::write(&m).unwrap()).unwrap());
    }

    #[test]
    fn modules_survive_cif(m in module(false)) {
        let back = cif::parse(&cif::write(&m).unwrap(), m.name()).unwrap();
        prop_assert_eq!(back.name(), m.name());
        same_modules(&m, &back);
    }
}

fn data(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cli/tests/data")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn plant_and_spec(m: &Module) -> (Automaton, Automaton) {
    let plants: Vec<&Automaton> = m.of_kind(Kind::Plant).collect();
    let specs: Vec<&Automaton> = m.of_kind(Kind::Spec).collect();
    (sync(&plants), sync(&specs))
}

#[test]
fn the_small_factory_module_has_the_known_supervisor() {
    let m = wmod::parse(&data("factory.wmod")).unwrap();
    let names: Vec<_> = m.components().iter().map(|c| (c.name(), c.kind)).collect();
    assert_eq!(
        names,
        [
            ("M1", Kind::Plant),
            ("M2", Kind::Plant),
            ("Buffer", Kind::Spec)
        ]
    );
    let (plant, spec) = plant_and_spec(&m);
    let s = supcon(&plant, &spec).unwrap();
    assert_eq!((s.num_states(), s.num_transitions()), (6, 8));
    assert!(!is_controllable(&plant, &spec).unwrap().holds());
}

#[test]
fn the_transfer_line_module_is_the_pinned_family() {
    let m = wmod::parse(&data("transfer_line.wmod")).unwrap();
    assert_eq!(m.components().len(), 19);
    let line = des::families::transfer_line(10);
    for (c, a) in m.components().iter().zip(&line) {
        assert_eq!(shape(&c.automaton), shape(a), "{}", a.name());
        let kind = if a.name().starts_with('M') {
            Kind::Plant
        } else {
            Kind::Spec
        };
        assert_eq!(c.kind, kind);
    }
}

/// The transfer line of 4 machines from the module: the supervisor's counted size
/// `2 * 3^(n-1)` states (as in `control`'s unit test), nonblocking.
#[test]
fn a_shorter_transfer_line_module_has_the_counted_supervisor() {
    let m = wmod::parse(&data("transfer_line.wmod")).unwrap();
    let keep = ["M1", "B1", "M2", "B2", "M3", "B3", "M4"];
    let parts = m
        .components()
        .iter()
        .filter(|c| keep.contains(&c.name()))
        .cloned()
        .collect();
    let (plant, spec) = plant_and_spec(&Module::new("line4", parts).unwrap());
    let s = supcon(&plant, &spec).unwrap();
    assert_eq!(s.num_states(), 2 * 27);
    assert!(is_nonblocking(&s).holds());
}

/// The Supremica-style module: geometry, a comment, an unused `:forbidden`, a property that
/// blocks `b1`, a supervisor with a two-label self-loop. Answers counted by hand in
/// `docs/des.md`'s terms: the supervisor of M1 (with breakdown) and M2 under the buffer keeps
/// the 8 states where machine 1 is not working in front of a full buffer, with 13 transitions.
#[test]
fn the_breakdown_module_reads_blocked_events_and_has_the_counted_supervisor() {
    let m = wmod::parse(&data("breakdown.wmod")).unwrap();
    let never = &m.get("NeverBreaks").unwrap().automaton;
    assert_eq!(never.alphabet().names().collect::<Vec<_>>(), ["b1"]);
    assert_eq!((never.num_transitions(), never.num_marked()), (0, 1));
    let repairs = m.get("Repairs").unwrap();
    assert_eq!(repairs.kind, Kind::Supervisor);
    assert_eq!(repairs.automaton.num_transitions(), 2);
    let (plant, spec) = plant_and_spec(&m);
    assert_eq!(plant.num_states(), 6);
    let s = supcon(&plant, &spec).unwrap();
    assert_eq!((s.num_states(), s.num_transitions()), (8, 13));
    let all: Vec<&Automaton> = m.components().iter().map(|c| &c.automaton).collect();
    let closed = sync(&all);
    assert_eq!((closed.num_states(), closed.num_transitions()), (8, 12));
}

fn wmod_error(text: &str) -> String {
    wmod::parse(text).unwrap_err().to_string()
}

const HEAD: &str = r#"<Module Name="m" xmlns="http://waters.sourceforge.net/xsd/module">"#;

fn module_text(body: &str) -> String {
    format!("{HEAD}\n{body}\n</Module>\n")
}

fn one_component(graph: &str) -> String {
    module_text(&format!(
        r#"<EventDeclList><EventDecl Kind="CONTROLLABLE" Name="a"/><EventDecl Kind="PROPOSITION" Name=":accepting"/></EventDeclList>
<ComponentList><SimpleComponent Kind="PLANT" Name="G"><Graph>{graph}</Graph></SimpleComponent></ComponentList>"#
    ))
}

#[test]
fn bad_modules_are_refused_naming_the_construct_and_the_component() {
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{HEAD}\n<EventDeclList>\n</Module>"),
            "line 3: not well-formed XML",
        ),
        (
            r#"<Module Name="m" xmlns="http://example.org/other"/>"#.into(),
            "not the Waters module namespace",
        ),
        (r#"<Automaton/>"#.into(), "not a Waters <Module>"),
        (
            module_text(r#"<EventDeclList><EventDecl Kind="FORCIBLE" Name="a"/></EventDeclList>"#),
            "event 'a' has unknown Kind 'FORCIBLE'",
        ),
        (
            module_text(
                r#"<ComponentList><SimpleComponent Kind="OBSERVER" Name="G"><Graph/></SimpleComponent></ComponentList>"#,
            ),
            "component 'G' has unknown Kind 'OBSERVER'",
        ),
        (
            one_component(
                r#"<NodeList><SimpleNode Name="p"/></NodeList><EdgeList><Edge Source="p" Target="q"><LabelBlock><SimpleIdentifier Name="a"/></LabelBlock></Edge></EdgeList>"#,
            ),
            "component 'G': an edge's Target 'q' is not a node of the graph",
        ),
        (
            one_component(
                r#"<NodeList><SimpleNode Name="p"/></NodeList><EdgeList><Edge Source="p" Target="p"><LabelBlock><SimpleIdentifier Name="b"/></LabelBlock></Edge></EdgeList>"#,
            ),
            "labelled 'b', which is not declared",
        ),
        (
            one_component(
                r#"<NodeList><SimpleNode Name="p"/></NodeList><EdgeList><Edge Source="p" Target="p"><LabelBlock><SimpleIdentifier Name="a"/></LabelBlock><GuardActionBlock><Guards/></GuardActionBlock></Edge></EdgeList>"#,
            ),
            "component 'G': the edge from 'p' to 'p' has guards or actions (GuardActionBlock)",
        ),
        (
            one_component(r#"<NodeList><GroupNode Name="all"/></NodeList>"#),
            "component 'G': node group 'all' (GroupNode)",
        ),
        (
            module_text(
                r#"<ComponentList><VariableComponent Name="x"><VariableRange/></VariableComponent></ComponentList>"#,
            ),
            "component 'x' is a variable (VariableComponent)",
        ),
        (
            module_text(r#"<ComponentList><ForeachComponent Name="i"/></ComponentList>"#),
            "component 'i' is a foreach block (ForeachComponent)",
        ),
        (
            module_text(
                r#"<ComponentList><Instance Name="sub" ModuleName="other"/></ComponentList>"#,
            ),
            "component 'sub' is an instance of another module (Instance)",
        ),
        (
            module_text(r#"<ConstantAliasList><ConstantAlias Name="N"/></ConstantAliasList>"#),
            "module 'm': 'N' is a constant or parameter (ConstantAliasList)",
        ),
        (
            module_text(
                r#"<EventDeclList><EventDecl Kind="CONTROLLABLE" Name="a" Scope="REQUIRED_PARAMETER"/></EventDeclList>"#,
            ),
            "event 'a' is a parameter (Scope)",
        ),
        (
            module_text(
                r#"<EventDeclList><EventDecl Kind="CONTROLLABLE" Name="a"><RangeList/></EventDecl></EventDeclList>"#,
            ),
            "event 'a' is an event array (RangeList)",
        ),
    ];
    let cases = cases.into_iter().chain([(
        module_text(r#"<EventAliasList><EventAlias Name="both"/></EventAliasList>"#),
        "module 'm': 'both' is an event alias (EventAliasList)",
    )]);
    for (text, needle) in cases {
        let e = wmod_error(&text);
        assert!(e.contains(needle), "'{e}' lacks '{needle}' for\n{text}");
    }
}

#[test]
fn empty_alias_lists_and_unknown_decorations_are_accepted() {
    let text = module_text(
        r#"<B:Comment xmlns:B="http://waters.sourceforge.net/xsd/base">hello</B:Comment>
<ConstantAliasList/><EventAliasList/>
<EventDeclList><EventDecl Kind="UNCONTROLLABLE" Name="a" Observable="false"><ColorGeometry/></EventDecl></EventDeclList>
<ComponentList><SimpleComponent Kind="SPEC" Name="G"><Graph Deterministic="false"><NodeList><SimpleNode Name="p" Initial="true"><PointGeometry><Point X="1" Y="2"/></PointGeometry></SimpleNode></NodeList>
<EdgeList><Edge Source="p" Target="p"><LabelBlock><SimpleIdentifier Name="a"/><LabelGeometry Anchor="NW"><Point X="0" Y="0"/></LabelGeometry></LabelBlock><StartPointGeometry><Point X="1" Y="2"/></StartPointGeometry></Edge></EdgeList></Graph></SimpleComponent></ComponentList>"#,
    );
    let m = wmod::parse(&text).unwrap();
    let a = &m.components()[0].automaton;
    assert_eq!((a.num_states(), a.num_transitions()), (1, 1));
    assert!(!a.alphabet().is_observable(a.alphabet().get("a").unwrap()));
}

#[test]
fn a_component_without_accepting_has_every_state_marked_and_blocking_it_marks_none() {
    let free = one_component(
        r#"<NodeList><SimpleNode Name="p" Initial="true"/><SimpleNode Name="q"/></NodeList>"#,
    );
    let a = wmod::parse(&free).unwrap().into_automata().remove(0);
    assert_eq!(a.num_marked(), 2);
    let blocked = one_component(
        r#"<LabelBlock><SimpleIdentifier Name=":accepting"/></LabelBlock><NodeList><SimpleNode Name="p" Initial="true"/></NodeList>"#,
    );
    let a = wmod::parse(&blocked).unwrap().into_automata().remove(0);
    assert_eq!(a.num_marked(), 0);
    assert!(a.alphabet().is_empty(), "a proposition is not an event");
}

#[test]
fn bad_cif_is_refused_with_its_line() {
    let cases = [
        (
            "plant automaton A:\n  location p:\n    initial;\n    edge a goto p;\nend\n",
            4,
            "event 'a' is not declared",
        ),
        (
            "event a;\nplant automaton A:\n  disc int x;\nend\n",
            3,
            "'disc' is outside the CIF subset",
        ),
        (
            "event a;\nplant automaton A:\n  location p:\n    edge a when true goto p;\nend\n",
            4,
            "expected ';', found 'when'",
        ),
        (
            "event a;\nplant automaton A:\n  location p:\n    edge a goto q;\nend\n",
            4,
            "location 'q' is not a location of 'A'",
        ),
        (
            "event a;\ngroup g:\nend\n",
            2,
            "'group' is outside the CIF subset",
        ),
        ("event a;\nplant automaton A:\nend\n", 3, "has no location"),
        ("event a, a;\n", 1, "declared twice"),
        ("input bool b = true;\n", 1, "outside the CIF subset"),
        (
            "event a;\nplant automaton A:\n  location p: initial; x := 1;\nend\n",
            3,
            "outside the CIF subset",
        ),
    ];
    for (text, line, needle) in cases {
        let e = cif::parse(text, "m").unwrap_err();
        let des::DesError::Format {
            line: Some(l),
            message,
        } = &e
        else {
            panic!("{e}")
        };
        assert!(
            message.contains(needle) && *l == line,
            "'{e}' (line {l}) lacks '{needle}' at line {line}"
        );
    }
}

#[test]
fn cif_reads_keywords_escaped_comments_and_self_loops() {
    let text = "// a comment\ncontrollable $initial; /* block\ncomment */ uncontrollable u;\n\
                requirement automaton $plant:\n  location $end:\n    initial; marked;\n    edge $initial, u;\nend\n";
    let m = cif::parse(text, "m").unwrap();
    let c = &m.components()[0];
    assert_eq!((c.name(), c.kind), ("plant", Kind::Spec));
    assert_eq!(c.automaton.num_transitions(), 2);
    assert_eq!(c.automaton.state_name(StateId::new(0)), Some("end"));
    let back = cif::write(&m).unwrap();
    assert!(back.contains("requirement automaton $plant:"), "{back}");
    assert!(back.contains("edge $initial, u goto $end;"), "{back}");
}

/// More than 2^16 nodes with geometry, whose skipped subtrees once overflowed quick-xml's
/// namespace nesting counter (a panic in debug builds, fixed in quick-xml 0.39).
#[test]
fn a_module_with_more_than_65536_nodes_reads_back() {
    let n = 70_000;
    let mut b = AutomatonBuilder::new(
        "ring",
        Alphabet::from_events([des::Event::controllable("a")]),
    );
    b.add_states(n);
    b.add_initial(StateId::new(0));
    b.set_marked(StateId::new(0), true);
    for q in 0..n {
        b.add_transition(
            StateId::new(q),
            des::EventId::new(0),
            StateId::new((q + 1) % n),
        );
    }
    let ring = b.build();
    let m = wmod::parse(&wmod::write(&Module::single(ring)).unwrap()).unwrap();
    let a = &m.components()[0].automaton;
    assert_eq!(
        (a.num_states(), a.num_transitions(), a.num_marked()),
        (n, n, 1)
    );
}
