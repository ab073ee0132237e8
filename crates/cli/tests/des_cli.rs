//! End-to-end tests of the `des` binary: every command on small files with known answers, the
//! `--json` shapes, and the bad-input contract (exit 2, one line on stderr naming the file and
//! line, no output file).

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{data, des};

use serde_json::Value;

/// A fresh path in the temporary directory, unique to this process and test.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("des-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// Runs a command that must succeed and returns its standard output.
fn ok(args: &[&str]) -> String {
    let o = des(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "des {args:?} failed: {}",
        stderr(&o)
    );
    stdout(&o)
}

/// Runs a command with `--json` that must succeed and returns the one JSON object it prints.
fn ok_json(args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let out = ok(&all);
    assert_eq!(out.lines().count(), 1, "one JSON object on one line: {out}");
    serde_json::from_str(&out).unwrap()
}

/// Runs a command that must fail as bad input: exit 2, one line on stderr containing `needle`.
fn bad(args: &[&str], needle: &str) -> String {
    let o = des(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "des {args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("des: "), "{err}");
    assert!(err.contains(needle), "'{err}' lacks '{needle}'");
    assert!(!err.contains("panicked"), "{err}");
    assert!(stdout(&o).is_empty(), "nothing on stdout: {}", stdout(&o));
    err
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn info_text_and_json() {
    let text = ok(&["info", &data("m1.gen")]);
    assert_eq!(
        text,
        "name: M1\nstates: 2\nevents: 2 (1 controllable, 0 unobservable)\ntransitions: 2\n\
         initial: 1\nmarked: 1\naccessible: 2\ncoaccessible: 2\ndeterministic: yes\n"
    );
    let v = ok_json(&["info", &data("branching.json")]);
    assert_eq!(v["states"], 5);
    assert_eq!(v["events"], 3);
    assert_eq!(v["transitions"], 4);
    assert_eq!(v["initial"], 1);
    assert_eq!(v["marked"], 2);
    assert_eq!(v["deterministic"], false);
    assert!(
        v["nondeterminism"]
            .as_str()
            .unwrap()
            .contains("two successors")
    );
    // A file without an initial state is a valid file: info describes it.
    let v = ok_json(&["info", &data("no_initial.gen")]);
    assert_eq!(
        (v["initial"].as_u64(), v["deterministic"].as_bool()),
        (Some(0), Some(false))
    );
}

#[test]
fn sync_of_the_two_machines() {
    let out = temp("m1m2.gen");
    let text = ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&out)]);
    assert_eq!(
        text,
        format!(
            "wrote {}: 4 states, 4 events, 8 transitions\n",
            out.display()
        )
    );
    let v = ok_json(&["info", s(&out)]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(4), Some(8))
    );
    assert_eq!(v["marked"], 1);
    let gen_text = std::fs::read_to_string(&out).unwrap();
    assert!(gen_text.contains("I|I s1 W|I"), "{gen_text}");
    // Three operands, and --json on an output command.
    let out3 = temp("m1m2b.json");
    let v = ok_json(&[
        "sync",
        &data("m1.gen"),
        &data("m2.gen"),
        &data("buffer.gen"),
        "-o",
        s(&out3),
    ]);
    assert_eq!(v["output"], s(&out3));
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(8), Some(12))
    );
    assert_eq!(v["deterministic"], true);
}

#[test]
fn product_keeps_common_events_only() {
    let out = temp("prod.json");
    let v = ok_json(&[
        "product",
        &data("m1.gen"),
        &data("buffer.gen"),
        "-o",
        s(&out),
    ]);
    // Common events: f1 only; M1 cannot do f1 from I, so the product is one state.
    assert_eq!(
        (v["states"].as_u64(), v["events"].as_u64()),
        (Some(1), Some(1))
    );
    assert_eq!(v["transitions"], 0);
}

#[test]
fn trim_removes_the_blocking_state() {
    let out = temp("trimmed.json");
    let v = ok_json(&["trim", &data("blocking.json"), "-o", s(&out)]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(2), Some(2))
    );
    assert_eq!(ok(&["nonblocking", s(&out)]), "true\n");
}

#[test]
fn determinize_and_minimize() {
    let det = temp("det.gen");
    let v = ok_json(&["determinize", &data("branching.json"), "-o", s(&det)]);
    assert_eq!(v["deterministic"], true);
    assert_eq!(v["states"], 4);
    assert_eq!(ok(&["equal", &data("branching.json"), s(&det)]), "true\n");
    let min = temp("min.json");
    let v = ok_json(&["minimize", &data("loop.json"), "-o", s(&min)]);
    // a* with every state marked: one state with a self-loop.
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(1), Some(1))
    );
    assert_eq!(ok(&["equal", &data("loop.json"), s(&min)]), "true\n");
}

#[test]
fn project_observer_and_quotient() {
    let plant = temp("plant.gen");
    ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&plant)]);
    let p1 = temp("p1.json");
    let v = ok_json(&["project", s(&plant), "--events", "s1,f1", "-o", s(&p1)]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(2), Some(2))
    );
    assert_eq!(v["projection"], "observer");
    assert_eq!(v["forms_agree"], true);
    assert_eq!(ok(&["equal", s(&p1), &data("m1.gen")]), "true\n");
    // Where the forms differ: erasing u merges 0, 1 and 2 (0 -u-> 1 <-u- 2), so the quotient
    // generates 'c' at once; the observer needs 'a' first.
    let q = temp("q.json");
    let v = ok_json(&[
        "project",
        &data("diverge.json"),
        "--events",
        "a,c",
        "--quotient",
        "-o",
        s(&q),
    ]);
    assert_eq!(v["projection"], "quotient");
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(2), Some(2))
    );
    assert_eq!(v["forms_agree"], false);
    assert_eq!(v["difference"]["word"], serde_json::json!(["c"]));
    let o = temp("o.json");
    let text = ok(&[
        "project",
        &data("diverge.json"),
        "--events",
        "a,c",
        "-o",
        s(&o),
    ]);
    assert!(text.contains("forms_agree: false"), "{text}");
    assert!(text.contains("3 states, 2 events, 2 transitions"), "{text}");
    let eq = ok(&["equal", s(&q), s(&o)]);
    assert!(eq.starts_with("false\n"), "{eq}");
}

#[test]
fn nonblocking_with_a_path() {
    assert_eq!(ok(&["nonblocking", &data("m1.gen")]), "true\n");
    let text = ok(&["nonblocking", &data("blocking.json")]);
    assert_eq!(
        text,
        "false\nstate 'stuck' is reachable and no marked state is reachable from it\n\
         path: home -go-> away -fail-> stuck\n"
    );
    let v = ok_json(&["nonblocking", &data("blocking.json")]);
    assert_eq!(v["result"], false);
    assert_eq!(v["verdict"], "violated");
    assert_eq!(v["witness"]["events"], serde_json::json!(["go", "fail"]));
    assert!(v["reason"].as_str().unwrap().contains("stuck"));
    let v = ok_json(&["nonblocking", &data("m1.gen")]);
    assert_eq!(
        v,
        serde_json::json!({"result": true, "verdict": "holds", "witness": null, "reason": null})
    );
}

#[test]
fn equal_with_a_shortest_witness() {
    assert_eq!(ok(&["equal", &data("m1.gen"), &data("m1.gen")]), "true\n");
    let text = ok(&["equal", &data("branching.json"), &data("merged.json")]);
    assert_eq!(text, "true\n");
    let v = ok_json(&["equal", &data("m1.gen"), &data("m2.gen")]);
    assert_eq!(v["result"], false);
    assert_eq!(v["verdict"], "violated");
    assert_eq!(v["witness"]["language"], "generated");
    assert_eq!(v["witness"]["word"].as_array().unwrap().len(), 1);
    let text = ok(&["equal", &data("m1.gen"), &data("m2.gen")]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "false");
    assert!(lines.iter().any(|l| l.starts_with("witness: s")), "{text}");
}

#[test]
fn convert_round_trips() {
    let json = temp("m1.json");
    let gen_file = temp("m1-back.gen");
    let dot = temp("m1.dot");
    ok(&["convert", &data("m1.gen"), "-o", s(&json)]);
    ok(&["convert", s(&json), "-o", s(&gen_file)]);
    ok(&["convert", &data("m1.gen"), "-o", s(&dot)]);
    assert_eq!(
        std::fs::read_to_string(&gen_file).unwrap(),
        std::fs::read_to_string(&json)
            .map(|j| des::format::faudes::write(&des::format::json::parse(&j).unwrap()).unwrap())
            .unwrap()
    );
    assert_eq!(ok(&["equal", &data("m1.gen"), s(&gen_file)]), "true\n");
    let dot_text = std::fs::read_to_string(&dot).unwrap();
    assert!(dot_text.starts_with("digraph \"M1\""), "{dot_text}");
    // Conversion keeps an automaton without initial state as it is.
    let noinit = temp("noinit.json");
    ok(&["convert", &data("no_initial.gen"), "-o", s(&noinit)]);
    assert_eq!(ok_json(&["info", s(&noinit)])["initial"], 0);
}

#[test]
fn bad_input_contract() {
    let out = temp("never.gen");
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec!["trim".into(), data("bad_syntax.gen")],
            format!("{}:3: ", data("bad_syntax.gen")),
        ),
        (
            vec!["trim".into(), data("unknown_state.gen")],
            format!("{}:8: unknown state 'z'", data("unknown_state.gen")),
        ),
        (
            vec!["trim".into(), data("unknown_event.gen")],
            format!("{}:6: unknown event 'b'", data("unknown_event.gen")),
        ),
        (
            vec!["trim".into(), data("no_initial.gen")],
            format!(
                "{}: automaton 'noinit' has no initial state",
                data("no_initial.gen")
            ),
        ),
        (
            vec!["minimize".into(), data("branching.json")],
            format!(
                "{}: automaton 'branching' is not deterministic",
                data("branching.json")
            ),
        ),
        (
            vec!["trim".into(), data("bad_syntax.json")],
            format!("{}:4: ", data("bad_syntax.json")),
        ),
        (
            vec!["trim".into(), data("unknown_state.json")],
            format!("{}:6: unknown state 'w'", data("unknown_state.json")),
        ),
        (
            vec![
                "project".into(),
                data("m1.gen"),
                "--events".into(),
                "s1,zz".into(),
            ],
            format!("{}: --events names unknown event 'zz'", data("m1.gen")),
        ),
        (
            vec!["sync".into(), data("m1.gen"), data("no_initial.gen")],
            format!("{}: ", data("no_initial.gen")),
        ),
        (
            vec!["trim".into(), data("missing.gen")],
            format!("{}: cannot read", data("missing.gen")),
        ),
        (
            vec!["trim".into(), data("m1.gen").replace(".gen", ".txt")],
            "unknown file extension".into(),
        ),
    ];
    for (args, needle) in cases {
        let mut all: Vec<&str> = args.iter().map(String::as_str).collect();
        if all[0] != "sync" || all.len() > 2 {
            all.extend(["-o", s(&out)]);
        }
        bad(&all, &needle);
        assert!(!out.exists(), "des {all:?} left an output file");
    }
    // Boolean commands obey the same contract.
    bad(
        &["nonblocking", &data("unknown_event.gen")],
        &format!("{}:6:", data("unknown_event.gen")),
    );
    bad(
        &["nonblocking", &data("no_initial.gen"), "--json"],
        "no initial state",
    );
    bad(&["equal", &data("bad_syntax.json"), &data("m1.gen")], ":4:");
    // An event name libFAUDES cannot take: the .gen output is refused, JSON is fine.
    let odd = temp("odd-event.json");
    std::fs::write(
        &odd,
        r#"{"events": ["two words"], "states": [{"initial": true}], "transitions": [[0, "two words", 0]]}"#,
    )
    .unwrap();
    let odd_gen = temp("odd-event.gen");
    bad(
        &["convert", s(&odd), "-o", s(&odd_gen)],
        &format!(
            "{}: event name 'two words' cannot be written",
            odd_gen.display()
        ),
    );
    assert!(!odd_gen.exists());
    ok(&["convert", s(&odd), "-o", s(&temp("odd-event-copy.json"))]);
    // An unwritable output format, and a .dot input.
    bad(
        &["trim", &data("m1.gen"), "-o", s(&temp("x.svg"))],
        "unknown file extension",
    );
    bad(
        &["info", &data("m1.gen").replace(".gen", ".dot")],
        "output-only",
    );
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec!["sync", "-o", "x.gen"],
        vec!["trim"],
        vec!["trim", "a.gen"],
        vec!["frobnicate"],
        vec!["project", "a.gen", "-o", "b.gen"],
    ] {
        let o = des(&args);
        assert_eq!(o.status.code(), Some(2), "des {args:?}");
    }
    assert_eq!(des(&["--help"]).status.code(), Some(0));
}

#[test]
fn supcon_of_the_small_factory() {
    let plant = temp("factory-plant.gen");
    ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&plant)]);
    let sup = temp("factory-sup.gen");
    let v = ok_json(&["supcon", s(&plant), &data("buffer.gen"), "-o", s(&sup)]);
    // The known answer (libFAUDES's syn_1_simple protocol): 6 states, 8 transitions.
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(6), Some(8))
    );
    assert_eq!(v["supervisor_exists"], true);
    assert_eq!(ok(&["controllable", s(&plant), s(&sup)]), "true\n");
    assert_eq!(ok(&["nonblocking", s(&sup)]), "true\n");
    // A spec that forbids f1 for ever: with M1 the supervisor disables s1 (one state, no
    // transition); with the buffer as plant, f1 is uncontrollable at once: no supervisor.
    let never = temp("never-f1.json");
    std::fs::write(
        &never,
        r#"{"events": ["f1"], "states": [{"initial": true, "marked": true}]}"#,
    )
    .unwrap();
    let idle = temp("idle-sup.json");
    let v = ok_json(&["supcon", &data("m1.gen"), s(&never), "-o", s(&idle)]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(1), Some(0))
    );
    let empty = temp("empty-sup.json");
    let text = ok(&["supcon", &data("buffer.gen"), s(&never), "-o", s(&empty)]);
    assert!(
        text.contains(": 0 states") && text.contains("supervisor_exists: false"),
        "{text}"
    );
    // A spec event the plant lacks is bad input about the spec.
    let out = temp("never-written.gen");
    bad(
        &["supcon", s(&plant), &data("blocking.json"), "-o", s(&out)],
        &format!("{}: event 'go'", data("blocking.json")),
    );
    bad(
        &[
            "supcon",
            &data("branching.json"),
            &data("buffer.gen"),
            "-o",
            s(&out),
        ],
        "is not deterministic",
    );
    assert!(!out.exists());
}

#[test]
fn controllable_with_a_witness() {
    let plant = temp("ctrl-plant.gen");
    ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&plant)]);
    let text = ok(&["controllable", s(&plant), &data("buffer.gen")]);
    assert_eq!(
        text,
        "false\nafter 's1 f1 s1' the plant (at W|I) can do the uncontrollable 'f1', which the \
         specification (at F) disables\nstring: s1 f1 s1\nevent: f1\n"
    );
    let v = ok_json(&["controllable", s(&plant), &data("buffer.gen")]);
    assert_eq!(v["result"], false);
    assert_eq!(v["verdict"], "violated");
    assert_eq!(
        v["witness"]["string"],
        serde_json::json!(["s1", "f1", "s1"])
    );
    assert_eq!(v["witness"]["event"], "f1");
    assert!(v["reason"].is_string());
    bad(
        &["controllable", &data("m1.gen"), &data("unknown_event.gen")],
        &format!("{}:6:", data("unknown_event.gen")),
    );
    bad(
        &["controllable", &data("branching.json"), &data("m1.gen")],
        &format!(
            "{}: automaton 'branching' is not deterministic",
            data("branching.json")
        ),
    );
}

#[test]
fn bisim_tells_branching_from_language() {
    // a.b + a.c and a.(b + c): the same languages, not bisimilar.
    assert_eq!(
        ok(&["equal", &data("branching.json"), &data("merged.json")]),
        "true\n"
    );
    let text = ok(&["bisim", &data("branching.json"), &data("merged.json")]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "false");
    assert!(lines[1].starts_with("not bisimilar: "), "{text}");
    assert!(
        lines.contains(&"trace: a c") || lines.contains(&"trace: a b"),
        "{text}"
    );
    let v = ok_json(&["bisim", &data("branching.json"), &data("merged.json")]);
    assert_eq!(
        (v["result"].as_bool(), v["verdict"].as_str()),
        (Some(false), Some("violated"))
    );
    assert_eq!(v["witness"]["trace"].as_array().unwrap().len(), 2);
    assert_eq!(ok(&["bisim", &data("m1.gen"), &data("m1.gen")]), "true\n");
    // The determinized automaton is bisimilar to the merged one.
    let det = temp("bisim-det.json");
    ok(&["determinize", &data("branching.json"), "-o", s(&det)]);
    assert_eq!(ok(&["bisim", s(&det), &data("merged.json")]), "true\n");
    // Marking: loop.json marks every state; an unmarked copy is bisimilar only without --marking.
    let unmarked = temp("loop-unmarked.json");
    let text = std::fs::read_to_string(data("loop.json")).unwrap();
    std::fs::write(&unmarked, text.replace(", \"marked\": true", "")).unwrap();
    assert_eq!(ok(&["bisim", &data("loop.json"), s(&unmarked)]), "true\n");
    let text = ok(&["bisim", "--marking", &data("loop.json"), s(&unmarked)]);
    assert!(
        text.starts_with("false\n") && text.contains("marked"),
        "{text}"
    );
}

#[test]
fn reads_files_written_by_libfaudes() {
    // libFAUDES writes `name#index` states after SupCon: the same supervisor as ours.
    let v = ok_json(&["info", &data("libfaudes_supcon.gen")]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(6), Some(8))
    );
    assert_eq!(v["name"], "SupCon((M1||M2),(Buffer))");
    let plant = temp("lf-plant.gen");
    ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&plant)]);
    let sup = temp("lf-sup.gen");
    ok(&["supcon", s(&plant), &data("buffer.gen"), "-o", s(&sup)]);
    assert_eq!(
        ok(&["equal", s(&sup), &data("libfaudes_supcon.gen")]),
        "true\n"
    );
    assert_eq!(
        ok(&["bisim", s(&sup), &data("libfaudes_supcon.gen")]),
        "true\n"
    );
    // <Consecutive> ranges with a gap: states 1-29, 31, 32-59; a chain 1 -a-> ... -a-> 59 -b-> 1
    // broken at 30.
    let v = ok_json(&["info", &data("libfaudes_consecutive.gen")]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(58), Some(57))
    );
    assert_eq!(
        (v["accessible"].as_u64(), v["unobservable"].as_u64()),
        (Some(29), Some(1))
    );
}

// Modules and the formats of issue 13: .wmod, .fsm, CIF.

#[test]
fn info_of_a_module_lists_its_components() {
    let v = ok_json(&["info", &data("breakdown.wmod")]);
    assert_eq!(v["name"], "breakdown");
    let rows: Vec<(String, String, u64, u64, u64, u64, u64)> = v["components"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let n = |k: &str| c[k].as_u64().unwrap();
            let name = c["name"].as_str().unwrap().to_string();
            let kind = c["kind"].as_str().unwrap().to_string();
            (
                name,
                kind,
                n("states"),
                n("events"),
                n("transitions"),
                n("initial"),
                n("marked"),
            )
        })
        .collect();
    let row = |n: &str, k: &str, s, e, t, i, m| (n.to_string(), k.to_string(), s, e, t, i, m);
    assert_eq!(
        rows,
        [
            row("M1", "plant", 3, 4, 4, 1, 1),
            row("M2", "plant", 2, 2, 2, 1, 1),
            row("Buffer", "spec", 2, 2, 2, 1, 1),
            row("NeverBreaks", "property", 1, 1, 0, 1, 1),
            row("Repairs", "supervisor", 1, 2, 2, 1, 1),
        ]
    );
    assert_eq!(v.as_object().unwrap().len(), 2, "name and components only");
    let text = ok(&["info", &data("factory.wmod")]);
    assert_eq!(text.lines().count(), 5, "{text}");
    assert!(
        text.starts_with("module: factory\ncomponent  kind"),
        "{text}"
    );
    // A selected component is an automaton.
    assert_eq!(
        ok_json(&["info", &format!("{}#M1", data("factory.wmod"))])["name"],
        "M1"
    );
}

#[test]
fn check_explores_every_component_of_a_module() {
    let v = ok_json(&["check", &data("transfer_line.wmod")]);
    assert_eq!(v["components"], 19);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(524_288), Some(2_883_584))
    );
    assert_eq!(v["nonblocking"]["verdict"], "holds");
    // The property blocks the breakdown, so machine 1 never breaks: 8 states, 12 transitions.
    let v = ok_json(&["check", &data("breakdown.wmod")]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(8), Some(12))
    );
    assert_eq!(v["deadlock"]["verdict"], "holds");
}

#[test]
fn supcon_of_a_module_takes_plants_and_specs_by_kind() {
    let out = temp("factory_sup.gen");
    let v = ok_json(&["supcon", &data("factory.wmod"), "-o", s(&out)]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(6), Some(8))
    );
    let out = temp("breakdown_sup.cif");
    let v = ok_json(&["supcon", &data("breakdown.wmod"), "-o", s(&out)]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(8), Some(13))
    );
    assert_eq!(ok(&["nonblocking", s(&out)]), "true\n");
    assert_eq!(
        ok_json(&["info", s(&out)])["components"][0]["kind"],
        "supervisor"
    );
    // The same supervisor from the components selected one by one.
    let plant = temp("breakdown_plant.json");
    let m = data("breakdown.wmod");
    ok(&[
        "sync",
        &format!("{m}#M1"),
        &format!("{m}#M2"),
        "-o",
        s(&plant),
    ]);
    let sup = temp("breakdown_sup.json");
    ok(&["supcon", s(&plant), &format!("{m}#Buffer"), "-o", s(&sup)]);
    assert_eq!(ok(&["equal", s(&out), s(&sup)]), "true\n");
    // The ten-machine transfer line: the counted supervisor of `des::control`'s unit test,
    // 2 * 3^9 states and 2*3^8 + 9*2*3^8 + 3^9 + 8*2*3^7 + 3^8 transitions.
    let out = temp("line_sup.json");
    let v = ok_json(&["supcon", &data("transfer_line.wmod"), "-o", s(&out)]);
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(39_366), Some(192_456))
    );
    assert_eq!(ok(&["nonblocking", s(&out)]), "true\n");
    let x = temp("nothing.gen");
    bad(
        &["supcon", &data("m1.gen"), "-o", s(&x)],
        "no component of kind spec",
    );
    assert!(!x.exists());
}

#[test]
fn every_format_converts_to_every_other_and_back() {
    let m1 = data("m1.gen");
    for ext in ["gen", "json", "fsm", "wmod", "cif"] {
        let there = temp(&format!("m1_there.{ext}"));
        ok(&["convert", &m1, "-o", s(&there)]);
        for back_ext in ["gen", "json", "fsm", "wmod", "cif"] {
            let back = temp(&format!("m1_back_{ext}.{back_ext}"));
            ok(&["convert", s(&there), "-o", s(&back)]);
            assert_eq!(
                ok(&["equal", &m1, s(&back)]),
                "true\n",
                "{ext} -> {back_ext}"
            );
            assert_eq!(
                ok(&["controllable", s(&back), &m1]),
                "true\n",
                "{ext} -> {back_ext}"
            );
        }
    }
}

#[test]
fn a_module_converts_to_a_directory_and_to_another_module_format() {
    let dir = temp("factory_dir");
    let _ = std::fs::remove_dir_all(&dir);
    let out = ok(&[
        "convert",
        &data("factory.wmod"),
        "-o",
        &format!("{}/", dir.display()),
        "--format",
        "fsm",
    ]);
    assert_eq!(out.lines().count(), 3, "{out}");
    for name in ["M1", "M2", "Buffer"] {
        let part = dir.join(format!("{name}.fsm"));
        let selected = format!("{}#{name}", data("factory.wmod"));
        assert_eq!(ok(&["equal", s(&part), &selected]), "true\n", "{name}");
    }
    let cif = temp("factory.cif");
    ok(&["convert", &data("factory.wmod"), "-o", s(&cif)]);
    let back = temp("factory_back.wmod");
    ok(&["convert", s(&cif), "-o", s(&back)]);
    let v = ok_json(&["info", s(&back)]);
    let kinds: Vec<&str> = v["components"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["plant", "plant", "spec"]);
    let x = temp("factory_one.gen");
    bad(
        &["convert", &data("factory.wmod"), "-o", s(&x)],
        "select one as",
    );
    assert!(!x.exists());
    bad(
        &["info", &format!("{}#M9", data("factory.wmod"))],
        "no component named 'M9' (the components are: M1, M2, Buffer)",
    );
}

#[test]
fn bad_input_in_every_new_format() {
    let x = temp("never.gen");
    for (file, needle) in [
        ("bad_xml.wmod", "bad_xml.wmod:4: not well-formed XML"),
        (
            "bad_namespace.wmod",
            "bad_namespace.wmod:1: <Module> is in namespace",
        ),
        ("bad_kind.wmod", "component 'G' has unknown Kind 'OBSERVER'"),
        (
            "bad_edge.wmod",
            "component 'G': an edge's Target 'q' is not a node",
        ),
        (
            "variable.wmod",
            "component 'count' is a variable (VariableComponent)",
        ),
        ("bad.fsm", "bad.fsm:7: unknown target state 'X'"),
        ("bad.cif", "bad.cif:3: '[' is outside the CIF subset"),
    ] {
        bad(&["trim", &data(file), "-o", s(&x)], needle);
        bad(&["check", &data(file)], needle);
        assert!(!x.exists(), "{file}");
    }
    // What a format cannot hold is refused when writing, without an output file.
    let fsm = temp("blocked.fsm");
    bad(
        &[
            "convert",
            &format!("{}#NeverBreaks", data("breakdown.wmod")),
            "-o",
            s(&fsm),
        ],
        "event 'b1' is on no transition",
    );
    assert!(!fsm.exists());
    // A module that does not fit the directory's format leaves no file behind, not even the
    // components that would fit.
    let dir = temp("breakdown_parts");
    let _ = std::fs::remove_dir_all(&dir);
    let target = format!("{}/", dir.display());
    bad(
        &[
            "convert",
            &data("breakdown.wmod"),
            "-o",
            &target,
            "--format",
            "fsm",
        ],
        "event 'b1' is on no transition",
    );
    assert!(!dir.exists());
}
