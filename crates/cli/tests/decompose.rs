//! End-to-end tests of `des decompose` (issue 3): the witness reports on the choice
//! counterexample and the diamond, the JSON shape, the local automata written with `-o`, and the
//! bad-input contract (exit 2, one line on stderr naming the file, nothing written).

mod common;

use std::path::{Path, PathBuf};

use common::des;

use serde_json::Value;

// The two automata of the README and docs/decompose.md examples, shared with `des_docs.rs`.
const CHOICE: &str = include_str!("data/choice.gen");
const DIAMOND: &str = include_str!("data/diamond.gen");

const NONDETERMINISTIC: &str = "<Generator name=\"nd\">
<Alphabet> a </Alphabet>
<States> q0 q1 q2 </States>
<TransRel>
q0 a q1
q0 a q2
</TransRel>
<InitStates> q0 </InitStates>
<MarkedStates> </MarkedStates>
</Generator>
";

/// A fresh directory for one test.
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("des-decompose-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn ok(args: &[&str]) -> String {
    let o = des(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "des {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// Runs a command that must fail with exit 2 and one line on stderr; returns that line.
fn bad(args: &[&str]) -> String {
    let o = des(args);
    assert_eq!(o.status.code(), Some(2), "des {args:?} should fail");
    assert!(o.stdout.is_empty(), "no output on bad input");
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    err.trim_end().to_string()
}

#[test]
fn choice_counterexample_report() {
    let d = dir("choice");
    let a = write(&d, "choice.gen", CHOICE);
    let out = ok(&["decompose", &a, "--agent", "a", "--agent", "b"]);
    assert!(out.contains("DC1 (choice)        violated: at state q0"));
    assert!(out.contains("direct (observer)   violated: A ≇ P1(A) || P2(A): the team can do a b"));
    insta::assert_snapshot!("choice", out);
}

#[test]
fn diamond_report_and_local_automata() {
    let d = dir("diamond");
    let a = write(&d, "diamond.gen", DIAMOND);
    let out_dir = d.join("locals");
    let o = out_dir.display().to_string();
    let out = ok(&[
        "decompose",
        &a,
        "--agent",
        "a",
        "--agent",
        "b",
        "--quotient",
        "-o",
        &o,
    ]);
    for i in [1, 2] {
        let p = out_dir.join(format!("agent{i}.gen"));
        let local = des::format::faudes::parse(&std::fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(local.name(), format!("P{i}(diamond)"));
        assert_eq!((local.num_states(), local.num_transitions()), (2, 1));
        assert_eq!(local.alphabet().len(), 1);
        assert!(local.is_deterministic());
    }
    // The report without the temporary paths.
    let report: String = out
        .lines()
        .filter(|l| !l.starts_with("wrote "))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(out.lines().filter(|l| l.starts_with("wrote ")).count(), 2);
    insta::assert_snapshot!("diamond_quotient", report);
}

#[test]
fn json_has_one_verdict_object_per_check() {
    let d = dir("json");
    let a = write(&d, "choice.gen", CHOICE);
    let out = ok(&["--json", "decompose", &a, "--agent", "a", "--agent", "b"]);
    assert_eq!(out.lines().count(), 1);
    let v: Value = serde_json::from_str(&out).unwrap();
    let word = |k: &str| v[k]["verdict"].as_str().unwrap().to_string();
    assert_eq!(word("dc1"), "violated");
    assert_eq!(word("dc2"), "holds");
    assert_eq!(word("dc3"), "violated");
    assert_eq!(word("dc4"), "holds");
    assert_eq!(word("direct"), "violated");
    for k in ["dc1", "dc2", "dc3", "dc4", "direct"] {
        let o = v[k].as_object().unwrap();
        assert!(
            o.contains_key("witness") && o.contains_key("reason"),
            "{k}: {o:?}"
        );
    }
    assert_eq!(v["dc1"]["witness"]["state"], "q0");
    assert_eq!(
        v["dc1"]["witness"]["missing"],
        serde_json::json!([["a", "b"], ["b", "a"]])
    );
    assert_eq!(
        v["direct"]["witness"]["trace"],
        serde_json::json!(["a", "b"])
    );
    assert_eq!(v["direct"]["witness"]["direction"], "team_only");
    assert_eq!(
        v["dc4"]["reason"],
        "the observer projections are deterministic, so DC4 holds trivially"
    );
    assert_eq!(v["projection"], "observer");
    assert_eq!(v["conditions_hold"], false);
    assert_eq!(v["decomposable"], false);
    assert_eq!(v["automaton"]["states"], 3);
    assert_eq!(v["locals"][0]["states"], 2);
    assert_eq!(v["agents"], serde_json::json!([["a"], ["b"]]));
    // The diamond decomposes, in both forms.
    let b = write(&d, "diamond.gen", DIAMOND);
    let out = ok(&[
        "--json",
        "decompose",
        &b,
        "--agent",
        "a",
        "--agent",
        "b",
        "--quotient",
    ]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["direct"]["verdict"], "holds");
    assert_eq!(v["direct_observer"]["verdict"], "holds");
    assert_eq!(v["decomposable"], true);
    assert_eq!(v["projection"], "quotient");
}

#[test]
fn agents_file_and_json_output_format() {
    let d = dir("file");
    let a = write(&d, "diamond.gen", DIAMOND);
    let agents = write(
        &d,
        "agents.txt",
        "# one agent per line\na\n\nb   # the second\n",
    );
    let o = d.join("out").display().to_string();
    let via_file = ok(&[
        "decompose",
        &a,
        "--agents",
        &agents,
        "-o",
        &o,
        "--format",
        "json",
    ]);
    let via_flags = ok(&["decompose", &a, "--agent", "a", "--agent", "b"]);
    let strip = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| !l.starts_with("wrote "))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(strip(&via_file), strip(&via_flags));
    let text = std::fs::read_to_string(d.join("out/agent2.json")).unwrap();
    let local = des::format::json::parse(&text).unwrap();
    assert_eq!(local.alphabet().names().collect::<Vec<_>>(), vec!["b"]);
}

#[test]
fn bad_input_is_one_line_and_writes_nothing() {
    let d = dir("bad");
    let a = write(&d, "choice.gen", CHOICE);
    let nd = write(&d, "nd.gen", NONDETERMINISTIC);
    let o = d.join("never").display().to_string();
    let line = bad(&["decompose", &a, "--agent", "a", "-o", &o]);
    assert_eq!(
        line,
        format!(
            "des: {a}: event 'b' of 'choice' is in no agent's event set (decomposition needs E = E_1 ∪ ... ∪ E_n)"
        )
    );
    let line = bad(&["decompose", &nd, "--agent", "a", "-o", &o]);
    assert!(
        line.starts_with(&format!("des: {nd}: automaton 'nd' is not deterministic")),
        "{line}"
    );
    let line = bad(&["decompose", &a, "--agent", "a,zz", "--agent", "b"]);
    assert_eq!(
        line,
        format!("des: {a}: agent 1 names unknown event 'zz' (the alphabet of 'choice' is: a, b)")
    );
    let agents = write(&d, "agents.txt", "a\n\nb, zz\n");
    let line = bad(&["decompose", &a, "--agents", &agents]);
    assert_eq!(
        line,
        format!(
            "des: {agents}:3: agent 2 names unknown event 'zz' (the alphabet of 'choice' is: a, b)"
        )
    );
    let empty = write(&d, "empty.txt", "# nothing\n");
    let line = bad(&["decompose", &a, "--agents", &empty]);
    assert_eq!(
        line,
        format!("des: {empty}: no agent event set in the file")
    );
    bad(&["decompose", &a]);
    bad(&[
        "decompose",
        &a,
        "--agent",
        "a",
        "--agent",
        "b",
        "--format",
        "xml",
        "-o",
        &o,
    ]);
    assert!(!Path::new(&o).exists(), "no output on bad input");
}
