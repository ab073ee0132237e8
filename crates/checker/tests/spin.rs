//! SPIN explores the Promela export of small compositions and must store exactly as many states
//! as the checker finds, plus one for the start of the process when there are several initial
//! tuples (see `checker::promela`; the verifier is generated with `spin -a -o2`). Skips with a
//! printed reason only where `spin` or a C compiler is missing.

use std::path::Path;
use std::process::Command;

use checker::families::{philosophers, transfer_line};
use checker::{Composition, promela};
use des::arbitrary::{Params, automaton};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn tools() -> bool {
    for tool in ["spin", "cc"] {
        if Command::new(tool).arg("-V").output().is_err()
            && Command::new(tool).arg("--version").output().is_err()
        {
            eprintln!("spin tests skipped: `{tool}` is not installed (apt-get install spin gcc)");
            return false;
        }
    }
    true
}

/// Runs SPIN's breadth-first search on `model`; returns the states stored.
fn spin_states(dir: &Path, model: &str) -> u64 {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("model.pml"), model).unwrap();
    let run = |cmd: &mut Command| {
        let o = cmd.current_dir(dir).output().expect("runs");
        assert!(
            o.status.success(),
            "{cmd:?}: {}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    run(Command::new("spin").args(["-a", "-o2", "model.pml"]));
    run(Command::new("cc").args(["-O1", "-DBFS", "-DNOREDUCE", "-o", "pan", "pan.c"]));
    let out = run(Command::new("./pan").args(["-m1000000"]));
    let line = out
        .lines()
        .find(|l| l.contains("states, stored"))
        .unwrap_or_else(|| panic!("no state count in SPIN's output:\n{out}"));
    line.split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("cannot read {line}"))
}

fn compare(dir: &Path, automata: &[des::Automaton]) {
    let model = Composition::of(&automata.iter().collect::<Vec<_>>()).unwrap();
    let ours = model.checker().threads(1).run().unwrap().stats.states;
    let extra = (model.initial_states().len() > 1) as u64;
    let pml = promela::export(&model).unwrap();
    assert_eq!(spin_states(dir, &pml), ours + extra, "model:\n{pml}");
}

#[test]
fn spin_stores_the_same_states_as_the_checker() {
    if !tools() {
        return;
    }
    let base = std::env::temp_dir().join(format!("aviary-spin-{}", std::process::id()));
    compare(&base.join("line"), &transfer_line(4));
    compare(&base.join("phil"), &philosophers(4));
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]),
    );
    for i in 0..12 {
        let p = if i % 2 == 0 {
            Params::deterministic(4, 5)
        } else {
            Params::nondeterministic(4, 5)
        };
        let automata: Vec<des::Automaton> = (0..2 + i % 3)
            .map(|_| {
                automaton(p.clone())
                    .new_tree(&mut runner)
                    .unwrap()
                    .current()
            })
            .collect();
        compare(&base.join(format!("random{i}")), &automata);
    }
    let _ = std::fs::remove_dir_all(&base);
}
