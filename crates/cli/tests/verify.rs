//! End-to-end tests of the `verify` binary: the committed proofs are up to date, pinned state
//! counts of the paper model and the three-follower model, exit codes, and the table format.
//!
//! Regenerate the proofs with
//! `cargo run --release --bin verify -- --write-proofs proofs models/*.toml`; the printed report
//! of every model (times redacted) is an `insta` snapshot.

use std::path::{Path, PathBuf};
use std::process::Command;

mod support;
use support::redact_seconds;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn verify() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_verify"));
    c.current_dir(root());
    c
}

fn models() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("models"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("aviary-verify-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn committed_proofs_are_up_to_date() {
    let out = temp_dir("proofs");
    let models = models();
    assert!(
        models.len() >= 3,
        "models/ has the paper, paper17 and three scenarios"
    );
    let status = verify()
        .arg("--write-proofs")
        .arg(&out)
        .args(&models)
        .output()
        .unwrap();
    assert_eq!(
        status.status.code(),
        Some(0),
        "verify failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    // The printed report of every model (the table and each counterexample), one snapshot per
    // model: the output holds one report per model, each starting with its `scenario` line.
    let printed = String::from_utf8_lossy(&status.stdout);
    let mut reports: Vec<(String, String)> = Vec::new();
    for line in printed.lines() {
        if let Some(rest) = line.strip_prefix("scenario ") {
            let name = rest.split(':').next().unwrap_or_default().to_string();
            reports.push((name, String::new()));
        }
        if let Some((_, text)) = reports.last_mut() {
            text.push_str(line);
            text.push('\n');
        }
    }
    assert_eq!(reports.len(), models.len(), "one report per model");
    for (name, text) in &reports {
        insta::assert_snapshot!(format!("report_{name}"), redact_seconds(text));
    }
    for m in &models {
        let stem = m.file_stem().unwrap().to_string_lossy().into_owned();
        let fresh = std::fs::read_to_string(out.join(format!("{stem}.json"))).unwrap();
        let committed =
            std::fs::read_to_string(root().join(format!("proofs/{stem}.json"))).unwrap_or_default();
        assert!(
            fresh == committed,
            "proofs/{stem}.json is out of date: run \
             `cargo run --release --bin verify -- --write-proofs proofs models/*.toml`"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

fn rows(stem: &str) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(root().join(format!("proofs/{stem}.json"))).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["rows"].as_array().unwrap().clone()
}

fn states(rows: &[serde_json::Value], obligation: &str, design: &str, formation: &str) -> u64 {
    rows.iter()
        .find(|r| {
            r["obligation"] == obligation && r["design"] == design && r["formation"] == formation
        })
        .unwrap_or_else(|| panic!("{obligation} {design} {formation}"))["states"]
        .as_u64()
        .unwrap()
}

#[test]
fn pinned_state_counts_of_the_paper_and_three_follower_models() {
    let paper = rows("paper");
    assert_eq!(states(&paper, "collision-free", "paper", "phase1"), 510_592);
    assert_eq!(states(&paper, "collision-free", "paper", "phase2"), 489_152);
    assert_eq!(
        states(&paper, "collision-free", "corrected", "phase1"),
        328_345
    );
    assert_eq!(
        states(&paper, "collision-free", "corrected", "phase2"),
        322_433
    );
    // Obligation 3 for the corrected design: triples of the lockstep subset construction;
    // obligation 5: state pairs of the closed loops flown in lockstep (one per closed-loop state).
    assert_eq!(
        states(&paper, "decomposable", "corrected", "phase1"),
        2_935_786
    );
    assert_eq!(
        states(&paper, "decomposable", "corrected", "phase2"),
        2_989_224
    );
    assert_eq!(states(&paper, "bisimilar", "corrected", "phase1"), 328_345);
    assert_eq!(states(&paper, "bisimilar", "corrected", "phase2"), 322_433);
    let three = rows("three");
    assert_eq!(
        states(&three, "decomposable", "corrected", "triangle"),
        189_980
    );
    assert_eq!(
        states(&three, "bisimilar", "corrected", "triangle"),
        526_449
    );
    assert_eq!(
        states(&three, "collision-free", "paper", "triangle"),
        1_258_822
    );
    assert_eq!(
        states(&three, "collision-free", "corrected", "triangle"),
        526_449
    );
}

#[test]
fn the_paper_design_fails_with_a_short_collision_and_the_corrected_one_holds_everything() {
    let paper = rows("paper");
    for r in &paper {
        let v = r["verdict"]["verdict"].as_str().unwrap();
        if r["design"] == "corrected" {
            assert_eq!(v, "holds", "{r}");
        }
        if r["design"] == "paper" && r["obligation"] == "collision-free" {
            assert_eq!(v, "violated");
            let steps = r["verdict"]["witness"]["steps"].as_array().unwrap();
            assert!(steps.len() <= 10, "a short counterexample");
        }
    }
}

#[test]
fn the_paper_decomposition_row_has_a_verdict_for_each_condition() {
    let paper = rows("paper");
    let row = paper
        .iter()
        .find(|r| r["obligation"] == "decomposable" && r["design"] == "paper")
        .unwrap();
    for name in [
        "dc1",
        "dc2",
        "dc3",
        "dc4",
        "direct_observer",
        "direct_quotient",
    ] {
        assert_eq!(row[name]["verdict"], "holds", "{name}: {row}");
    }
    // Only the paper design's row rests on these conditions.
    let corrected = paper
        .iter()
        .find(|r| r["obligation"] == "decomposable" && r["design"] == "corrected")
        .unwrap();
    assert!(corrected.get("dc1").is_none(), "{corrected}");
}

#[test]
fn fly_adds_the_classification_to_the_collision_rows() {
    let dir = temp_dir("fly");
    let path = dir.join("paper-only.toml");
    // The paper's design alone: its designs list and expectations (the last table of the file
    // is `[expect.corrected]`).
    let text = std::fs::read_to_string(root().join("models/paper.toml")).unwrap();
    let (text, corrected) = text.split_once("[expect.corrected]").unwrap();
    assert!(
        !corrected.contains("\n["),
        "[expect.corrected] must be the last table"
    );
    let text = text.replace(
        "designs = [\"paper\", \"corrected\"]",
        "designs = [\"paper\"]",
    );
    std::fs::write(&path, text).unwrap();
    let out = verify()
        .arg(&path)
        .args(["--only", "collision-free", "--fly", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let notes: Vec<&str> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["note"].as_str().unwrap())
        .collect();
    assert_eq!(notes.len(), 2);
    assert!(
        notes[0].ends_with(
            "flown (simulate --counterexample collision-free:phase1): real, min separation 2.35 m"
        ),
        "{}",
        notes[0]
    );
    assert!(
        notes[1].ends_with(
            "flown (simulate --counterexample collision-free:phase2): spurious, min separation 4.76 m"
        ),
        "{}",
        notes[1]
    );
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let out = verify().arg("models/no-such-file.toml").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("no-such-file.toml"));

    let dir = temp_dir("bad");
    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(root().join("models/paper.toml"))
        .unwrap()
        .replace("n_r = 11\n", "n_r = 1\n");
    std::fs::write(&bad, text).unwrap();
    let out = verify().arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("n_r"), "{err}");
    assert!(out.stdout.is_empty(), "no partial output");

    let out = verify().args(["--only", "bogus"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unmet_expectation_exits_1() {
    let dir = temp_dir("mismatch");
    let m = dir.join("flipped.toml");
    let text = std::fs::read_to_string(root().join("models/three.toml"))
        .unwrap()
        .replacen(
            "kc-controllable = \"holds\"",
            "kc-controllable = \"violated\"",
            1,
        );
    std::fs::write(&m, text).unwrap();
    let out = verify()
        .arg(&m)
        .args(["--only", "kc-controllable", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["result"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_table_shows_counterexamples_in_the_papers_vocabulary() {
    let dir = temp_dir("small");
    let m = dir.join("small.toml");
    std::fs::write(
        &m,
        r#"
name = "small"
designs = ["paper"]
[partition]
r_max = 20.0
n_r = 4
n_theta = 9
[safety]
d_safe = 1.0
d_alarm = 17.0
u_max = 1.5
[[formation]]
name = "f"
offsets = [[0.0, 0.0], [36.0, 0.0]]
initial = [[10.0, 0.0], [-10.0, 0.0]]
[expect.paper]
collision-free = "violated"
"#,
    )
    .unwrap();
    let out = verify()
        .arg(&m)
        .args(["--only", "collision-free", "--threads", "1"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    insta::assert_snapshot!("small_table", redact_seconds(&text));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn max_states_bounds_every_search_of_the_corrected_decomposition() {
    // The direct test stops at the budget (unknown), and the root-by-root sharing searches take
    // the smaller of their own 20000 triples and the user's budget, as the note says.
    let out = verify()
        .args(["models/paper17.toml", "--only", "decomposable"])
        .args(["--max-states", "3000", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "the expected holds is not met");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let corrected: Vec<&serde_json::Value> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["design"] == "corrected")
        .collect();
    assert_eq!(corrected.len(), 2, "one row per formation");
    for r in corrected {
        assert_eq!(r["verdict"]["verdict"], "unknown", "{r}");
        assert!(
            r["verdict"]["reason"]
                .as_str()
                .unwrap()
                .contains("more than 3000 triples"),
            "{r}"
        );
        let note = r["note"].as_str().unwrap();
        assert!(note.contains("at most 3000 triples each"), "{note}");
    }
}

/// The paper design's obligations 4 and 5 build the abstract closed loop in full (`des::compose`),
/// which for four followers outgrows any small budget: both rows end `unknown` with the memory
/// budget's reason, and the run ends normally, where it used to grow until the kernel killed it.
#[test]
fn the_memory_budget_ends_the_paper_designs_explicit_products_with_unknown() {
    let four = std::fs::read_to_string(root().join("models/four.toml")).unwrap();
    // The paper design, expecting nothing: its rows here are for the budget to decide.
    let text = four
        .split("[expect.corrected]")
        .next()
        .unwrap()
        .replace("designs = [\"corrected\"]", "designs = [\"paper\"]");
    let dir = temp_dir("budget");
    let path = dir.join("four_paper.toml");
    std::fs::write(&path, text).unwrap();
    let out = verify()
        .arg(&path)
        .args([
            "--only",
            "nonconflicting,bisimilar",
            "--memory",
            "300M",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{v}");
    for r in rows {
        assert_eq!(r["verdict"]["verdict"], "unknown", "{r}");
        let reason = r["verdict"]["reason"].as_str().unwrap();
        assert!(
            reason.contains("memory budget of 314572800 bytes exceeded after")
                && reason.contains("product states"),
            "{reason}"
        );
    }
    std::fs::remove_dir_all(dir).ok();
}

/// `--check-certificates` is `certify`'s checker (`crates/certify/tests/committed.rs` checks
/// every committed certificate; here the three of `models/four.toml`: obligations 3, 5, 6).
#[test]
fn check_certificates_runs_the_independent_checker() {
    let dir = temp_dir("certificates");
    for kind in ["", "-bisimilar", "-decomposable"] {
        let name = format!("four-corrected-square{kind}.cert");
        std::fs::copy(
            root().join("proofs/certificates").join(&name),
            dir.join(&name),
        )
        .unwrap();
    }
    let o = verify()
        .arg("--check-certificates")
        .arg(&dir)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(out.lines().count(), 3, "{out}");
    assert!(out.lines().all(|l| l.starts_with("valid ")), "{out}");
    assert!(out.contains("decomposable (8944 triples)"), "{out}");
    assert!(out.contains("bisimilar (34832 state pairs)"), "{out}");
    let o = verify()
        .args(["--check-certificates", "no-such-directory"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// The models too large for every CI run (`models/large/`, run by hand with their own budget)
/// are outside the `models/*.toml` glob and still valid scenarios: a row that needs no
/// exploration runs on each.
#[test]
fn the_large_models_are_valid_and_outside_the_ci_glob() {
    let large: Vec<PathBuf> = std::fs::read_dir(root().join("models/large"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    assert!(
        large.iter().any(|p| p.ends_with("paper3.toml")),
        "{large:?}"
    );
    assert!(
        models()
            .iter()
            .all(|m| !m.starts_with(root().join("models/large")))
    );
    // The synthesized three-follower run is models/three.toml's geometry, under another design.
    let table = |path: &str| -> toml::Table {
        toml::from_str(&std::fs::read_to_string(root().join(path)).unwrap()).unwrap()
    };
    let (three, synthesized) = (
        table("models/three.toml"),
        table("models/large/three_synthesized.toml"),
    );
    for key in ["partition", "safety", "formation"] {
        assert_eq!(three[key], synthesized[key], "{key}");
    }
    for m in large {
        let out = verify()
            .args(["--only", "vertex-conditions"])
            .arg(&m)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(0), "{}: {text}", m.display());
        assert!(
            text.contains("vertex-conditions") && text.contains("holds"),
            "{text}"
        );
    }
}
