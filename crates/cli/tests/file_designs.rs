//! Designs from automaton files (issue 17), end to end: the paper's design exported by
//! `verify --export` and read back as a file design gives the built-in design's rows on every
//! model; the worked example of docs/verify.md is what its comments say and verifies as its file
//! expects; a design that never stops the other follower collides; a `.wmod` pair supervisor
//! reads as its `.gen`; `simulate --design` flies a file design; bad files are one line, exit 2,
//! and nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod support;
use support::assert_in_order;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(bin: &str, args: &[&str]) -> Output {
    Command::new(bin)
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

fn verify(args: &[&str]) -> Output {
    run(env!("CARGO_BIN_EXE_verify"), args)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("aviary-file-designs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}{}", text(&o.stdout), text(&o.stderr)))
}

/// `model` (a scenario's text) with its designs replaced by the one design from files `name`
/// with these files, and no expectations.
fn with_file_design(model: &str, name: &str, files: &[(&str, &str)]) -> String {
    let mut t: toml::Table = toml::from_str(model).unwrap();
    t.remove("expect");
    t.insert("designs".into(), toml::Value::Array(vec![name.into()]));
    let mut table = toml::Table::new();
    for (k, v) in files {
        table.insert((*k).into(), (*v).into());
    }
    let mut design = toml::Table::new();
    design.insert(name.into(), table.into());
    t.insert("design".into(), design.into());
    toml::to_string(&t).unwrap()
}

/// What a row says, without the design's name, its note, its time and its expectation.
fn essence(row: &Value) -> Value {
    let mut r = row.clone();
    let m = r.as_object_mut().unwrap();
    for k in ["design", "note", "seconds", "expected", "meets_expectation"] {
        m.remove(k);
    }
    r
}

/// The synthesized design's exported local supervisors (`synthesized-<formation>-P<k>.gen`)
/// read back with `des`: deterministic from each of their initial states (one per root), all
/// marked, with the sizes that the `decomposable` row
/// of `proofs/<stem>.json` reports for them.
fn synthesized_locals_read_back(stem: &str, files: &Path) {
    let proofs: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join(format!("proofs/{stem}.json"))).unwrap(),
    )
    .unwrap();
    let rows: Vec<&Value> = proofs["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["design"] == "synthesized" && r["obligation"] == "decomposable")
        .collect();
    assert!(
        !rows.is_empty(),
        "{stem}: no decomposable row of the synthesized design"
    );
    for row in rows {
        let formation = row["formation"].as_str().unwrap();
        let note = row["note"].as_str().unwrap();
        for k in 1..=2 {
            let path = files.join(format!("synthesized-{formation}-P{k}.gen"));
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let a = des::format::faudes::parse(&text).unwrap();
            // One initial state per root; deterministic from each.
            assert!(
                note.contains(&format!("{} roots", a.initial().len())),
                "{note}"
            );
            assert!(
                a.with_initial(&a.initial()[..1]).is_deterministic(),
                "{}",
                path.display()
            );
            assert_eq!(a.num_marked(), a.num_states());
            let size = format!(
                "P_{k}(K) {} states, {} transitions",
                a.num_states(),
                a.num_transitions()
            );
            assert!(
                note.contains(&size),
                "{stem} {formation}: {size} not in {note}"
            );
        }
    }
}

#[test]
fn the_exported_paper_design_reads_back_with_the_builtin_rows_on_every_model() {
    let mut models: Vec<PathBuf> = std::fs::read_dir(root().join("models"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    models.sort();
    let mut checked = 0;
    for model in models {
        let stem = model.file_stem().unwrap().to_string_lossy().into_owned();
        let source = std::fs::read_to_string(&model).unwrap();
        let s: toml::Table = toml::from_str(&source).unwrap();
        let designs = s["designs"].as_array().unwrap();
        if !designs.iter().any(|d| d.as_str() == Some("paper")) {
            continue;
        }
        let dir = scratch(&format!("export-{stem}"));
        let o = verify(&["--export", dir.to_str().unwrap(), model.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let files = dir.join(&stem);
        for f in ["K_C.gen", "K_F.gen", "A_C1.gen", "A_C2.gen"] {
            assert!(files.join(f).is_file(), "{stem}: {f} not exported");
        }
        if designs.iter().any(|d| d.as_str() == Some("synthesized")) {
            synthesized_locals_read_back(&stem, &files);
        }
        // Both automata from files: the pair supervisor and the follower module.
        let rt = files.join("read-back.toml");
        std::fs::write(
            &rt,
            with_file_design(
                &source,
                "exported",
                &[
                    ("pair_supervisor", "K_C.gen"),
                    ("follower_module", "K_F.gen"),
                ],
            ),
        )
        .unwrap();
        let o = verify(&["--json", rt.to_str().unwrap()]);
        assert!(o.status.success(), "{stem}: {}", text(&o.stderr));
        let ours = json(&o);
        let proofs: Value = serde_json::from_str(
            &std::fs::read_to_string(root().join(format!("proofs/{stem}.json"))).unwrap(),
        )
        .unwrap();
        let paper: Vec<Value> = proofs["rows"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["design"] == "paper")
            .map(essence)
            .collect();
        let read: Vec<Value> = ours["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(essence)
            .collect();
        assert_eq!(read.len(), paper.len(), "{stem}: rows");
        for (a, b) in read.iter().zip(&paper) {
            let mut a = a.clone();
            // The proofs redact times; nothing else differs.
            if let Some(m) = a.as_object_mut() {
                m.retain(|k, _| b.get(k).is_some());
            }
            assert_eq!(&a, b, "{stem}: {}", b["obligation"]);
        }
        checked += 1;
    }
    assert!(
        checked >= 3,
        "paper, paper17 and three name the paper design"
    );
}

#[test]
fn the_worked_example_is_the_exported_kc_turning_clockwise() {
    let dir = scratch("clockwise");
    let o = verify(&["--export", dir.to_str().unwrap(), "models/paper.toml"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let exported = std::fs::read_to_string(dir.join("paper/K_C.gen")).unwrap();
    let edited = exported
        .replace(
            "<Generator name=\"K_C{k}{l}\"",
            "<Generator name=\"K_C{k}{l}-clockwise\"",
        )
        .replace(
            "\"{k}.turn\" Ct+_{k} \"{k}.turn-wait\"",
            "\"{k}.turn\" Ct-_{k} \"{k}.turn-wait\"",
        )
        .replace(
            "\"{l}.turn\" Ct+_{l} \"{l}.turn-wait\"",
            "\"{l}.turn\" Ct-_{l} \"{l}.turn-wait\"",
        );
    let changed = exported
        .lines()
        .zip(edited.lines())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(changed, 3, "the name and the two turn transitions");
    let committed =
        std::fs::read_to_string(root().join("models/examples/clockwise_kc.gen")).unwrap();
    assert!(
        committed == edited,
        "models/examples/clockwise_kc.gen drifted from the export"
    );
}

#[test]
fn the_examples_verify_as_their_files_expect() {
    let mut n = 0;
    for e in std::fs::read_dir(root().join("models/examples")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let o = verify(&["--json", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}: {}", p.display(), text(&o.stderr));
        let report = json(&o);
        assert_eq!(report["result"], true, "{}", p.display());
        let rows = report["rows"].as_array().unwrap();
        // Every row of the file design has an expectation.
        assert!(
            rows.iter()
                .filter(|r| r["design"] != "paper")
                .all(|r| !r["expected"].is_null()),
            "{}",
            p.display()
        );
        n += 1;
    }
    assert!(n >= 1);
}

#[test]
fn a_design_that_never_stops_the_other_follower_collides() {
    let o = verify(&[
        "--json",
        "--only",
        "collision-free",
        "crates/cli/tests/design_files/never_stops.toml",
    ]);
    let r = json(&o);
    let row = &r["rows"][0];
    assert_eq!(row["design"], "nostop");
    assert_eq!(row["verdict"]["verdict"], "violated", "{row}");
    let w = &row["verdict"]["witness"];
    assert!(
        w["summary"]
            .as_str()
            .unwrap()
            .starts_with("collision pair: UAV1 in"),
        "{w}"
    );
    assert!(
        w["last_state"].as_str().unwrap().contains("K_C12 free"),
        "{w}"
    );
    let steps: Vec<&str> = w["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["event"].as_str().unwrap())
        .collect();
    assert!(!steps.iter().any(|e| e.starts_with("Stop")), "{steps:?}");
}

#[test]
fn a_wmod_pair_supervisor_reads_as_its_gen() {
    let dir = scratch("wmod");
    let src = root().join("crates/cli/tests/design_files");
    let wmod = dir.join("never_stops.wmod");
    let o = run(
        env!("CARGO_BIN_EXE_des"),
        &[
            "convert",
            src.join("never_stops.gen").to_str().unwrap(),
            "--output",
            wmod.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let model = std::fs::read_to_string(src.join("never_stops.toml")).unwrap();
    let rows = |file: &str, dir: &Path| {
        let p = dir.join(format!("{file}.toml"));
        std::fs::write(
            &p,
            with_file_design(&model, "nostop", &[("pair_supervisor", file)]),
        )
        .unwrap();
        let o = verify(&["--json", "--only", "collision-free", p.to_str().unwrap()]);
        json(&o)["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(essence)
            .collect::<Vec<_>>()
    };
    std::fs::copy(src.join("never_stops.gen"), dir.join("never_stops.gen")).unwrap();
    let gen_rows = rows("never_stops.gen", &dir);
    assert_eq!(gen_rows.len(), 1);
    assert_eq!(rows("never_stops.wmod", &dir), gen_rows);
}

#[test]
fn simulate_flies_a_file_design_and_replays_it() {
    let o = run(
        env!("CARGO_BIN_EXE_simulate"),
        &[
            "models/examples/clockwise.toml",
            "--design",
            "clockwise",
            "--no-files",
            "--json",
        ],
    );
    let v = json(&o);
    assert_eq!(v["design"], "clockwise", "{v}");
    assert_eq!(v["trace"]["verdict"], "holds", "{v}");
    let o = run(
        env!("CARGO_BIN_EXE_simulate"),
        &["models/examples/clockwise.toml", "--design", "mine"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("unknown design 'mine'"));
}

/// `verify --write-proofs proofs scenario` refuses the scenario as bad input: exit 2, one line
/// on standard error containing `message`, nothing on standard output. Returns the line.
fn refused(scenario: &Path, proofs: &Path, message: &str) -> String {
    let o = verify(&[
        "--write-proofs",
        proofs.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{message}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(message), "{message}: {err}");
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    err
}

#[test]
fn bad_file_designs_are_one_line_exit_2_and_write_nothing() {
    let src = root().join("crates/cli/tests/design_files");
    let good = std::fs::read_to_string(src.join("never_stops.gen")).unwrap();
    let model = std::fs::read_to_string(src.join("never_stops.toml")).unwrap();
    // (the file changed, the message, the line at fault)
    let cases: [(String, &str, &str); 5] = [
        (
            good.replace("C0_{k}", "Foo_{k}"),
            "unknown event 'Foo_{k}'",
            "Foo_{k} +C+",
        ),
        (
            good.replace("C0_{k}", "C0_{m}"),
            "the placeholder {m} does not resolve",
            "C0_{m} +C+",
        ),
        (
            good.replace("C0_{k}", "C0_1"),
            "names a follower by number",
            "C0_1 +C+",
        ),
        (
            good.replacen("<States>\nfree\n", "<States>\nfree\nother\n", 1)
                .replacen(
                    "free C0_{k} free\n",
                    "free C0_{k} free\nfree C0_{k} other\n",
                    1,
                ),
            "is not deterministic",
            "free C0_{k} other",
        ),
        (
            good.replacen("<Alphabet>\n", "<Alphabet>\nd_{k}(12,1)\n", 1),
            "region (12,1) is not in the partition",
            "d_{k}(12,1)",
        ),
    ];
    let proofs = scratch("bad-proofs");
    for (i, (body, message, line)) in cases.iter().enumerate() {
        let dir = scratch(&format!("bad-{i}"));
        assert_ne!(body, &good);
        std::fs::write(dir.join("never_stops.gen"), body).unwrap();
        let scenario = dir.join("s.toml");
        std::fs::write(&scenario, &model).unwrap();
        let err = refused(&scenario, &proofs, message);
        let file = dir.join("never_stops.gen");
        let at = body.lines().position(|x| x == *line).unwrap() + 1;
        let expected = format!("{}:{at}: ", file.display());
        assert!(err.contains(&expected), "{expected} in {err}");
    }
    // Scenario-level problems: a design without its table, a table with a built-in's name, a
    // missing file.
    let dir = scratch("bad-scenario");
    std::fs::copy(src.join("never_stops.gen"), dir.join("never_stops.gen")).unwrap();
    for (from, to, message) in [
        (
            "designs = [\"nostop\"]",
            "designs = [\"nostop\", \"mine\"]",
            "unknown design 'mine'",
        ),
        (
            "[design.nostop]",
            "[design.paper]\npair_supervisor = \"x.gen\"\n[design.nostop]",
            "'paper' is a built-in design",
        ),
        (
            "pair_supervisor = \"never_stops.gen\"",
            "pair_supervisor = \"missing.gen\"",
            "missing.gen",
        ),
    ] {
        let scenario = dir.join("s.toml");
        let body = model.replacen(from, to, 1);
        assert_ne!(body, model);
        std::fs::write(&scenario, &body).unwrap();
        refused(&scenario, &proofs, message);
    }
    assert_eq!(
        std::fs::read_dir(&proofs).unwrap().count(),
        0,
        "nothing written"
    );
}

#[test]
fn the_worked_example_in_the_docs_is_what_verify_prints() {
    let doc = std::fs::read_to_string(root().join("docs/verify.md")).unwrap();
    let start = doc
        .find("$ verify models/examples/clockwise.toml")
        .expect("docs/verify.md shows the worked example");
    let block: Vec<&str> = doc[start..]
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with("```"))
        .collect();
    let o = verify(&["models/examples/clockwise.toml"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = support::redact_seconds(&text(&o.stdout));
    assert_in_order("docs/verify.md", &block, &out, "verify's output");
    let shown = block.iter().filter(|l| l.trim() != "...").count();
    assert!(shown >= 20, "{shown} lines checked");
}

/// A design from files is certified with its templates embedded in the certificates, and
/// `certify` checks the rows against them: the same certificate with the paper's `K_C` embedded
/// instead of the clockwise one is invalid.
#[test]
fn a_file_designs_certificates_carry_its_templates() {
    let dir = scratch("certificates");
    let o = verify(&[
        "--certificates",
        dir.to_str().unwrap(),
        "models/examples/clockwise.toml",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let ours = dir.join("clockwise-clockwise-phase1.cert");
    let bytes = std::fs::read(&ours).unwrap();
    let c = certify::read(&bytes).unwrap();
    let files = c.design_files.clone().expect("the templates are embedded");
    assert!(files.pair_supervisor.contains("Ct-"), "the clockwise K_C");
    // Only the clockwise design's certificates are checked here (the paper's are committed).
    for f in std::fs::read_dir(&dir).unwrap() {
        let f = f.unwrap().path();
        if !f.to_string_lossy().contains("clockwise-clockwise-phase1") {
            std::fs::remove_file(f).unwrap();
        }
    }
    let o = verify(&["--check-certificates", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    // The closed-loop rows, obligation 5 and obligation 3 (the clockwise A_C's direct test,
    // both projection forms).
    assert_eq!(text(&o.stdout).lines().count(), 3, "{}", text(&o.stdout));
    assert!(
        text(&o.stdout).contains(
            "clockwise / phase1: decomposable (36 triples, observer and quotient projections)"
        ),
        "{}",
        text(&o.stdout)
    );
    // Another pair supervisor in place of the clockwise one (one that never stops the other
    // follower): the closed loop differs.
    let mut header = c.header.clone();
    header.design_files = None;
    let plain =
        formation::certificate::encode(header, &c.states, c.distance.as_deref(), c.rank.as_deref());
    let never_stops =
        std::fs::read_to_string(root().join("crates/cli/tests/design_files/never_stops.gen"))
            .unwrap();
    let other = formation::certificate::DesignFiles {
        pair_supervisor: des::format::json::write(
            &des::format::faudes::parse(&never_stops).unwrap(),
        ),
        follower_module: None,
    };
    std::fs::write(&ours, formation::certificate::embed(&plain, &other)).unwrap();
    let o = verify(&["--check-certificates", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
    assert!(
        text(&o.stdout).contains("INVALID") && text(&o.stdout).contains("clockwise / phase1"),
        "{}",
        text(&o.stdout)
    );
    // No templates at all: bad input.
    std::fs::write(&ours, &plain).unwrap();
    let o = verify(&["--check-certificates", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("does not embed them"),
        "{}",
        text(&o.stderr)
    );
}
