//! End-to-end tests of `des check`: known answers on the transfer line and the dining
//! philosophers written to `.gen` files, the `--json` shape, the state budget, thread-count
//! independence, and the bad-input contract (exit 2, one line naming the file).

use std::path::PathBuf;
use std::process::{Command, Output};

use checker::families::{philosophers, transfer_line};
use serde_json::Value;

/// Writes the automata to fresh `.gen` files and returns their paths.
fn files(tag: &str, automata: &[des::Automaton]) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("des-check-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    automata
        .iter()
        .map(|a| {
            let p: PathBuf = dir.join(format!("{}.gen", a.name()));
            std::fs::write(&p, des::format::faudes::write(a).unwrap()).unwrap();
            p.display().to_string()
        })
        .collect()
}

fn des(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_des"))
        .args(args)
        .output()
        .expect("the des binary runs")
}

fn check_json(inputs: &[String], extra: &[&str]) -> Value {
    let mut args = vec!["check".to_string()];
    args.extend_from_slice(inputs);
    args.extend(extra.iter().map(|s| s.to_string()));
    args.push("--json".into());
    let o = des(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = String::from_utf8(o.stdout).unwrap();
    assert_eq!(out.lines().count(), 1, "one JSON object: {out}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn transfer_line_is_deadlock_free_and_nonblocking() {
    let line = transfer_line(5);
    let inputs = files("line", &line);
    let product = des::compose::sync(&line.iter().collect::<Vec<_>>());
    let v = check_json(&inputs, &[]);
    assert_eq!(v["states"], 512);
    assert_eq!(v["states"], product.num_states() as u64);
    assert_eq!(v["transitions"], product.num_transitions() as u64);
    assert_eq!(v["complete"], true);
    assert_eq!(v["deadlock"]["verdict"], "holds");
    assert_eq!(v["deadlock"]["witness"], Value::Null);
    assert_eq!(v["nonblocking"]["verdict"], "holds");

    let mut args = vec!["check".to_string()];
    args.extend_from_slice(&inputs);
    let o = des(&args);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("states: 512\n"), "{text}");
    assert!(text.contains("deadlock: holds\n"), "{text}");
    assert!(text.contains("nonblocking: holds\n"), "{text}");
}

#[test]
fn philosophers_deadlock_with_a_shortest_witness() {
    let inputs = files("phil", &philosophers(3));
    let one = check_json(&inputs, &["--threads", "1"]);
    let two = check_json(&inputs, &["--threads", "2"]);
    for v in [&one, &two] {
        assert_eq!(v["deadlock"]["verdict"], "violated");
        assert_eq!(
            v["deadlock"]["witness"]["events"],
            serde_json::json!(["l0", "l1", "l2"])
        );
        assert_eq!(
            v["deadlock"]["witness"]["states"].as_array().unwrap().len(),
            4
        );
        assert_eq!(v["nonblocking"]["verdict"], "violated");
    }
    let strip = |v: &Value| {
        let mut v = v.clone();
        v.as_object_mut().unwrap().remove("stats");
        v
    };
    assert_eq!(strip(&one), strip(&two));
    assert_eq!(two["stats"]["threads"], 2);
}

#[test]
fn a_state_budget_gives_unknown_and_partial_counts() {
    let inputs = files("budget", &transfer_line(6));
    let v = check_json(&inputs, &["--max-states", "50"]);
    assert_eq!(v["complete"], false);
    assert_eq!(v["deadlock"]["verdict"], "unknown");
    assert!(v["deadlock"]["reason"].as_str().unwrap().contains("50"));
    assert_eq!(v["nonblocking"]["verdict"], "unknown");
    assert!(v["states"].as_u64().unwrap() <= 50);
}

/// The memory budget holds against the process's resident memory, measured: a budget below
/// what the binary itself holds ends the run before the first state, with unknown verdicts
/// that say so; a budget that is not a size is a usage error.
#[test]
fn a_memory_budget_below_the_resident_set_gives_unknown() {
    let inputs = files("memory", &transfer_line(6));
    let v = check_json(&inputs, &["--memory", "1M"]);
    assert_eq!(v["complete"], false);
    assert_eq!(v["states"], 0);
    let reason = v["deadlock"]["reason"].as_str().unwrap();
    assert!(
        reason.contains("memory budget of 1048576 bytes") && reason.contains("MiB resident"),
        "{reason}"
    );
    let roomy = check_json(&inputs, &["--memory", "2G"]);
    assert_eq!(roomy["complete"], true);
    assert_eq!(roomy["states"], 2048);

    let mut args = vec!["check".to_string()];
    args.extend_from_slice(&inputs);
    args.extend(["--memory".into(), "12X".into()]);
    let o = des(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("unknown unit 'X' in '12X'"), "{err}");
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let inputs = files("bad", &transfer_line(2));
    let missing = "/nonexistent/aviary/none.gen".to_string();
    let o = des(&["check".into(), inputs[0].clone(), missing.clone()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(&missing), "{err}");
    assert!(o.stdout.is_empty());

    let o = des(&["check".into()]);
    assert_eq!(o.status.code(), Some(2));
}
