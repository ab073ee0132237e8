//! End-to-end tests of the distributed runs (`docs/distributed.md`, issue 12) on loopback: `des
//! check` and `verify` print the same JSON under `--local-processes` (1 process x 2 workers,
//! 2 processes x 1 worker) as on two threads of shared memory, times and the engine's memory
//! figures aside; a process killed mid-run makes the other exit nonzero with one line, within
//! a bounded time; a process that never comes makes the other give up at its deadline.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use checker::families::{philosophers, transfer_line};
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Writes the automata to fresh `.gen` files and returns their paths.
fn files(tag: &str, automata: &[des::Automaton]) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("des-dist-{}-{tag}", std::process::id()));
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

fn run(bin: &str, args: &[String]) -> Output {
    Command::new(bin)
        .current_dir(root())
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The JSON without what depends on the run: times and the engine's own memory figures (a
/// distributed run keeps a slice of the bitmap or a hash set per worker, the shared engine one
/// bitmap and its copy, or one hash set).
fn redact(v: &Value) -> Value {
    const VARYING: [&str; 4] = [
        "seconds",
        "states_per_second",
        "bytes_per_state",
        "peak_bytes",
    ];
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !VARYING.contains(&k.as_str()))
                .map(|(k, x)| (k.clone(), redact(x)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(redact).collect()),
        x => x.clone(),
    }
}

fn json_of(o: &Output) -> Value {
    assert!(
        o.status.code() == Some(0) || o.status.code() == Some(1),
        "{:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&String::from_utf8_lossy(&o.stdout)).expect("one JSON object")
}

/// Runs `bin args` on two shared-memory threads, then on 1 x 2 and 2 x 1 loopback clusters:
/// the same redacted JSON (and exit code) every time. Returns the shared run's JSON.
fn agree(bin: &str, args: &[String]) -> Value {
    let with = |extra: &[&str]| {
        let mut a = args.to_vec();
        a.extend(extra.iter().map(|s| s.to_string()));
        run(bin, &a)
    };
    let shared = with(&["--threads", "2"]);
    let reference = redact(&json_of(&shared));
    for extra in [
        ["--threads", "2", "--local-processes", "1"],
        ["--threads", "1", "--local-processes", "2"],
    ] {
        let o = with(&extra);
        assert_eq!(o.status.code(), shared.status.code(), "{extra:?}");
        assert_eq!(redact(&json_of(&o)), reference, "{extra:?}");
    }
    json_of(&shared)
}

fn check_args(inputs: &[String], extra: &[&str]) -> Vec<String> {
    let mut a = vec!["check".to_string()];
    a.extend_from_slice(inputs);
    a.extend(extra.iter().map(|s| s.to_string()));
    a.push("--json".into());
    a
}

#[test]
fn des_check_of_the_transfer_line_and_the_philosophers_is_the_same_on_loopback() {
    let des = env!("CARGO_BIN_EXE_des");
    let line = files("line", &transfer_line(7));
    let v = agree(des, &check_args(&line, &[]));
    assert_eq!(v["states"], 8192);
    assert_eq!(v["nonblocking"]["verdict"], "holds");
    let phil = files("phil", &philosophers(5));
    let v = agree(des, &check_args(&phil, &[]));
    assert_eq!(
        (v["states"].as_u64(), v["transitions"].as_u64()),
        (Some(82), Some(265))
    );
    assert_eq!(v["deadlock"]["verdict"], "violated");
    assert_eq!(
        v["deadlock"]["witness"]["events"].as_array().map(Vec::len),
        Some(5)
    );
    let v = agree(des, &check_args(&line, &["--max-states", "3000"]));
    assert_eq!(v["complete"], false);
}

#[test]
fn des_check_text_is_the_same_on_loopback_but_for_the_timing_line() {
    let des = env!("CARGO_BIN_EXE_des");
    let phil = files("phil-text", &philosophers(4));
    let text = |extra: &[&str]| {
        let mut a = vec!["check".to_string()];
        a.extend(phil.iter().cloned());
        a.extend(extra.iter().map(|s| s.to_string()));
        let o = run(des, &a);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let out = String::from_utf8(o.stdout).unwrap();
        out.lines()
            .filter(|l| !l.starts_with("explored in"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let shared = text(&["--threads", "2"]);
    assert!(shared.contains("deadlock: violated"), "{shared}");
    assert_eq!(text(&["--threads", "1", "--local-processes", "2"]), shared);
}

#[test]
fn verify_paper_closed_loop_and_four_followers_are_the_same_on_loopback() {
    let verify = env!("CARGO_BIN_EXE_verify");
    let paper: Vec<String> = [
        "models/paper.toml",
        "--json",
        "--only",
        "collision-free,deadlock-free,nonblocking,convergence,closed-loop-controllable",
    ]
    .map(String::from)
    .to_vec();
    let v = agree(verify, &paper);
    assert_eq!(v["result"], true);
    let text = v.to_string();
    assert!(text.contains("510592"), "the paper's phase-1 closed loop");
    let four: Vec<String> = ["models/four.toml", "--json"].map(String::from).to_vec();
    let v = agree(verify, &four);
    assert!(
        v.to_string().contains("34832"),
        "the four followers' closed loop"
    );
}

/// A big enough composition for a kill mid-run: the transfer line of 12 machines (8,388,608
/// states, several seconds on a cluster).
fn long_run(tag: &str) -> Vec<String> {
    files(tag, &transfer_line(12))
}

#[test]
fn a_process_killed_mid_run_makes_the_other_fail_with_one_line_in_bounded_time() {
    let des = env!("CARGO_BIN_EXE_des");
    let inputs = long_run("kill");
    let ports: Vec<String> = (0..2)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0").unwrap())
        .collect::<Vec<_>>()
        .iter()
        .map(|l| l.local_addr().unwrap().to_string())
        .collect();
    let hostfile = std::env::temp_dir().join(format!("des-dist-hosts-{}", std::process::id()));
    std::fs::write(&hostfile, ports.join("\n")).unwrap();
    let start = |i: usize| {
        let mut a = check_args(&inputs, &["--threads", "1", "--processes", "2"]);
        a.extend(["--process".into(), i.to_string(), "--hostfile".into()]);
        a.push(hostfile.display().to_string());
        Command::new(des)
            .args(&a)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut zero = start(0);
    let mut one = start(1);
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        one.try_wait().unwrap().is_none(),
        "still running when killed"
    );
    one.kill().unwrap();
    one.wait().unwrap();
    let t = Instant::now();
    while zero.try_wait().unwrap().is_none() {
        if t.elapsed() > Duration::from_secs(20) {
            zero.kill().unwrap();
            panic!("process 0 still runs 20 s after losing process 1");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let o = zero.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(o.stdout.is_empty(), "no verdict");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.starts_with("des: distributed run aborted: lost contact"),
        "{err}"
    );
    std::fs::remove_file(&hostfile).unwrap();
}

#[test]
fn a_process_that_never_comes_ends_the_run_at_the_deadline() {
    let des = env!("CARGO_BIN_EXE_des");
    let inputs = files("absent", &transfer_line(3));
    let ports: Vec<String> = (0..2)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0").unwrap())
        .collect::<Vec<_>>()
        .iter()
        .map(|l| l.local_addr().unwrap().to_string())
        .collect();
    let hostfile = std::env::temp_dir().join(format!("des-dist-absent-{}", std::process::id()));
    std::fs::write(&hostfile, ports.join("\n")).unwrap();
    for i in [0, 1] {
        let mut a = check_args(&inputs, &["--processes", "2", "--connect-timeout", "2"]);
        a.extend(["--process".into(), i.to_string(), "--hostfile".into()]);
        a.push(hostfile.display().to_string());
        let t = Instant::now();
        let o = run(des, &a);
        assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
        assert_eq!(o.status.code(), Some(2));
        assert!(o.stdout.is_empty());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains("within 2 s"), "{err}");
    }
    std::fs::remove_file(&hostfile).unwrap();
}

#[test]
fn cluster_flags_go_together() {
    let des = env!("CARGO_BIN_EXE_des");
    let inputs = files("flags", &transfer_line(2));
    let o = run(des, &check_args(&inputs, &["--processes", "2"]));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("go together"), "{err}");
}

/// The memory budget is each process's, held against its resident set: below what the binary
/// holds, every process of the cluster stops before the first state, as the shared engine does.
#[test]
fn a_memory_budget_below_the_resident_set_stops_the_cluster_before_the_first_state() {
    let inputs = files("memory", &transfer_line(6));
    for cluster in [
        ["--threads", "2", "--local-processes", "1"],
        ["--threads", "1", "--local-processes", "2"],
    ] {
        let o = run(
            env!("CARGO_BIN_EXE_des"),
            &check_args(&inputs, &[&["--memory", "1M"][..], &cluster[..]].concat()),
        );
        let v = json_of(&o);
        assert_eq!(v["complete"], false, "{cluster:?}");
        assert_eq!(v["states"], 0, "{cluster:?}");
        let reason = v["deadlock"]["reason"].as_str().unwrap();
        assert!(
            reason.contains("memory budget of 1048576 bytes exceeded after 0 states")
                && reason.contains("MiB resident"),
            "{cluster:?}: {reason}"
        );
    }
}
