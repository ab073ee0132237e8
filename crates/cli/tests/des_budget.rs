//! The limits of the `des` commands whose constructions can outgrow their inputs (`docs/des.md`,
//! "Contract"): `--max-states N` and `--memory SIZE` on `sync`, `product`, `supcon`,
//! `determinize`, `project` (the subset constructions, products and closed loops) end a
//! construction with exit code 3, one line `des: WHAT: unknown: REASON` on standard error (one
//! JSON object on standard output with `--json`) and no output file; on the boolean commands
//! they make the answer `unknown` with exit code 0; a bad size is bad input (exit 2, one line).
//!
//! The inputs are generated here: counters `c_i` of ten states on private events, whose
//! composition has `10^n` states, and an automaton whose determinization has `2^3` states.

mod common;

use std::path::{Path, PathBuf};

use common::{data, des};

use serde_json::Value;

/// A fresh directory in the temporary directory, unique to this process and test.
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("des-budget-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A counter of `size` states `q0 ... q{size-1}` on event `event`, `q0` initial and marked,
/// written to `dir/name` (libFAUDES `.gen`).
fn counter(dir: &Path, name: &str, event: &str, size: usize) -> String {
    let states: Vec<String> = (0..size).map(|j| format!("q{j}")).collect();
    let moves: Vec<String> = (0..size)
        .map(|j| format!("q{j} {event} q{}", (j + 1) % size))
        .collect();
    let gen_text = format!(
        "<Generator name=\"{name}\">\n<Alphabet> {event} </Alphabet>\n<States> {} </States>\n\
         <TransRel>\n{}\n</TransRel>\n<InitStates> q0 </InitStates>\n\
         <MarkedStates> q0 </MarkedStates>\n</Generator>\n",
        states.join(" "),
        moves.join("\n")
    );
    let path = dir.join(format!("{name}.gen"));
    std::fs::write(&path, gen_text).unwrap();
    s(&path).to_string()
}

/// `n` counters of ten states on the private events `c1 ... cn`: their composition has
/// `10^n` states.
fn counters(dir: &Path, n: usize) -> Vec<String> {
    (1..=n)
        .map(|i| counter(dir, &format!("c{i}"), &format!("c{i}"), 10))
        .collect()
}

/// A command a limit stops: exit 3, exactly `line` on standard error (`des: ` and a newline
/// added), nothing on standard output, and `out` not created.
fn stopped(args: &[&str], line: &str, out: &Path) {
    let o = des(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "des {args:?}: {err}");
    assert_eq!(err, format!("des: {line}\n"), "des {args:?}");
    assert!(
        o.stdout.is_empty(),
        "nothing on stdout: {}",
        text(&o.stdout)
    );
    assert!(!out.exists(), "{} was written", out.display());
}

/// The same command with `--json`: exit 3, one object `{"verdict": "unknown", "reason":
/// REASON, "output": null, ...}` on standard output, nothing on standard error.
fn stopped_json(args: &[&str], reason: &str, out: &Path) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let o = des(&all);
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(3), "des {all:?}: {}", text(&o.stderr));
    assert!(
        o.stderr.is_empty(),
        "nothing on stderr: {}",
        text(&o.stderr)
    );
    assert_eq!(stdout.lines().count(), 1, "one JSON object: {stdout}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["verdict"], "unknown");
    assert_eq!(v["reason"], reason);
    assert_eq!(v["output"], Value::Null);
    assert!(!out.exists(), "{} was written", out.display());
    v
}

/// A command that must succeed: its standard output.
fn ok(args: &[&str]) -> String {
    let o = des(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "des {args:?}: {}",
        text(&o.stderr)
    );
    text(&o.stdout)
}

#[test]
fn sync_stops_beyond_max_states_and_leaves_out_alone() {
    let d = dir("sync");
    let c = counters(&d, 3);
    let out = d.join("c123.gen");
    let mut args: Vec<&str> = vec!["sync"];
    args.extend(c.iter().map(String::as_str));
    args.extend(["-o", s(&out), "--max-states", "999"]);
    let what = format!("the composition of {}, {}, {}", c[0], c[1], c[2]);
    let reason = "sync states: 1000 exceeds the limit of 999";
    stopped(&args, &format!("{what}: unknown: {reason}"), &out);
    let v = stopped_json(&args, reason, &out);
    assert_eq!(v["construction"], what);
    // A file already at OUT is left as it was, byte for byte.
    std::fs::write(&out, b"an earlier result\n").unwrap();
    let o = des(&args);
    assert_eq!(o.status.code(), Some(3));
    assert_eq!(std::fs::read(&out).unwrap(), b"an earlier result\n");
    std::fs::remove_file(&out).unwrap();
    // At the product's size exactly, the command runs.
    *args.last_mut().unwrap() = "1000";
    assert_eq!(
        ok(&args),
        format!(
            "wrote {}: 1000 states, 3 events, 3000 transitions\n",
            out.display()
        )
    );
}

#[test]
fn product_stops_beyond_max_states() {
    let d = dir("product");
    // Counters of 10 and 7 states on one shared event: their product is a cycle of 70.
    let a = counter(&d, "ten", "c", 10);
    let b = counter(&d, "seven", "c", 7);
    let out = d.join("prod.json");
    let mut args = vec!["product", &a, &b, "-o", s(&out), "--max-states", "69"];
    let reason = "product states: 70 exceeds the limit of 69";
    stopped(
        &args,
        &format!("the product of {a} and {b}: unknown: {reason}"),
        &out,
    );
    stopped_json(&args, reason, &out);
    *args.last_mut().unwrap() = "70";
    assert_eq!(
        ok(&args),
        format!(
            "wrote {}: 70 states, 1 events, 70 transitions\n",
            out.display()
        )
    );
}

#[test]
fn supcon_stops_beyond_max_states_on_its_closed_loop_and_its_compositions() {
    let d = dir("supcon");
    let plant = d.join("plant.gen");
    ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&plant)]);
    let buffer = data("buffer.gen");
    let out = d.join("sup.gen");
    // The closed loop of the factory has 8 states, the supervisor 6.
    let mut args = vec![
        "supcon",
        s(&plant),
        &buffer,
        "-o",
        s(&out),
        "--max-states",
        "7",
    ];
    let reason = "closed-loop states: 8 exceeds the limit of 7";
    stopped(
        &args,
        &format!(
            "the supervisor of {} and {buffer}: unknown: {reason}",
            plant.display()
        ),
        &out,
    );
    stopped_json(&args, reason, &out);
    *args.last_mut().unwrap() = "8";
    assert_eq!(
        ok(&args),
        format!(
            "wrote {}: 6 states, 4 events, 8 transitions\nsupervisor_exists: true\n",
            out.display()
        )
    );
    // A module's plants are composed first (4 states), under the same bound.
    std::fs::remove_file(&out).unwrap();
    let module = data("factory.wmod");
    stopped(
        &["supcon", &module, "-o", s(&out), "--max-states", "3"],
        &format!(
            "the composition of the plants of {module}: unknown: sync states: 4 exceeds the \
             limit of 3"
        ),
        &out,
    );
}

#[test]
fn subset_constructions_stop_beyond_max_states() {
    let d = dir("subsets");
    // (a|b)* a (a|b) (a|b): four states, and a determinization of 2^3 = 8 (it remembers the
    // last three events).
    let nfa = d.join("third_last.gen");
    std::fs::write(
        &nfa,
        "<Generator name=\"third_last\">\n<Alphabet> a b </Alphabet>\n<States> 0 1 2 3 </States>\n\
         <TransRel>\n0 a 0\n0 b 0\n0 a 1\n1 a 2\n1 b 2\n2 a 3\n2 b 3\n</TransRel>\n\
         <InitStates> 0 </InitStates>\n<MarkedStates> 3 </MarkedStates>\n</Generator>\n",
    )
    .unwrap();
    let out = d.join("det.gen");
    let mut args = vec!["determinize", s(&nfa), "-o", s(&out), "--max-states", "7"];
    let reason = "determinized states: 8 exceeds the limit of 7";
    stopped(
        &args,
        &format!(
            "the determinization of {}: unknown: {reason}",
            nfa.display()
        ),
        &out,
    );
    stopped_json(&args, reason, &out);
    *args.last_mut().unwrap() = "8";
    assert_eq!(
        ok(&args),
        format!(
            "wrote {}: 8 states, 2 events, 16 transitions\n",
            out.display()
        )
    );
    // The observer projection is a subset construction too: of the factory onto machine 1's
    // events, 2 states.
    let plant = d.join("plant.gen");
    ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&plant)]);
    let p1 = d.join("p1.gen");
    let mut args = vec![
        "project",
        s(&plant),
        "--events",
        "s1,f1",
        "-o",
        s(&p1),
        "--max-states",
        "1",
    ];
    stopped(
        &args,
        &format!(
            "the observer projection of {}: unknown: observer projection states: 2 exceeds \
             the limit of 1",
            plant.display()
        ),
        &p1,
    );
    *args.last_mut().unwrap() = "2";
    let report = ok(&args);
    assert!(
        report.starts_with(&format!(
            "wrote {}: 2 states, 2 events, 2 transitions\n",
            p1.display()
        )),
        "{report}"
    );
}

/// 10^5 states: the memory budget is read every 65,536 states met, and 1 MiB is below what the
/// process holds by then.
#[test]
fn a_memory_budget_stops_a_large_composition() {
    let d = dir("memory");
    let c = counters(&d, 5);
    let out = d.join("big.gen");
    let mut args: Vec<&str> = vec!["sync"];
    args.extend(c.iter().map(String::as_str));
    args.extend(["-o", s(&out), "--memory", "1M"]);
    let o = des(&args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    let head = format!(
        "des: the composition of {}: unknown: memory budget of 1048576 bytes exceeded after \
         65536 product states (",
        c.join(", ")
    );
    assert!(err.starts_with(&head), "{err}");
    assert!(err.ends_with(" MiB resident)\n"), "{err}");
    assert!(o.stdout.is_empty());
    assert!(!out.exists());
    // With room, the same composition is built.
    *args.last_mut().unwrap() = "2G";
    assert!(
        ok(&args).starts_with(&format!("wrote {}: 100000 states", out.display())),
        "the composition fits in 2 GiB"
    );
}

#[test]
fn boolean_commands_answer_unknown_beyond_max_states() {
    let d = dir("boolean");
    let plant = d.join("plant.gen");
    ok(&["sync", &data("m1.gen"), &data("m2.gen"), "-o", s(&plant)]);
    let buffer = data("buffer.gen");
    let (branching, merged) = (data("branching.json"), data("merged.json"));
    let cases: [(Vec<&str>, &str, &str); 4] = [
        (
            vec!["controllable", s(&plant), &buffer],
            "2",
            "closed-loop states: 3 exceeds the limit of 2",
        ),
        (
            vec!["equal", s(&plant), s(&plant)],
            "3",
            "compared pairs of states: 4 exceeds the limit of 3",
        ),
        (
            vec!["bisim", s(&plant), s(&plant)],
            "3",
            "compared pairs of states: 4 exceeds the limit of 3",
        ),
        // A nondeterministic right side is determinized first (4 states), and the bound stops
        // that.
        (
            vec!["equal", &merged, &branching],
            "3",
            "cannot determinize 'branching': determinized states: 4 exceeds the limit of 3",
        ),
    ];
    for (command, max, reason) in cases {
        let mut args = command.clone();
        args.extend(["--max-states", max]);
        assert_eq!(ok(&args), format!("unknown\n{reason}\n"), "des {args:?}");
        args.push("--json");
        let v: Value = serde_json::from_str(&ok(&args)).unwrap();
        assert_eq!(
            v,
            serde_json::json!({"result": null, "verdict": "unknown", "witness": null,
                               "reason": reason}),
            "des {args:?}"
        );
    }
    // With room the answers are decided.
    let decided = ok(&["controllable", s(&plant), &buffer, "--max-states", "8"]);
    assert!(decided.starts_with("false\n"), "{decided}");
    assert_eq!(
        ok(&["equal", s(&plant), s(&plant), "--max-states", "4"]),
        "true\n"
    );
    assert_eq!(
        ok(&["bisim", s(&plant), s(&plant), "--max-states", "4"]),
        "true\n"
    );
}

#[test]
fn a_bad_size_is_bad_input_on_one_line() {
    let d = dir("bad");
    let out = d.join("x.gen");
    for (flag, value, needle) in [
        ("--memory", "12X", "unknown unit 'X' in '12X'"),
        ("--memory", "0", "'0' is not a positive size"),
        (
            "--max-states",
            "many",
            "invalid value 'many' for '--max-states <N>'",
        ),
    ] {
        let o = des(&["sync", &data("m1.gen"), "-o", s(&out), flag, value]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "one line: {err}");
        assert!(err.starts_with("des: ") && err.contains(needle), "{err}");
        assert!(o.stdout.is_empty());
        assert!(!out.exists());
    }
}
