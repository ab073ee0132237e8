//! SPIN explores the Promela export of small compositions and must store exactly as many states
//! as the checker finds, plus one for the start of the process when there are several initial
//! tuples (see `checker::promela`; the verifier is generated with `spin -a -o2`). Skips with a
//! printed reason only where `spin` or a C compiler is missing.

use std::path::Path;

use checker::families::{philosophers, transfer_line};
use checker::{Composition, promela};
use des::arbitrary::{Params, automaton};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Runs SPIN's breadth-first search on `model`; returns the states stored.
fn spin_states(dir: &Path, model: &str) -> u64 {
    oracle::spin::states_stored(dir, model).unwrap_or_else(|e| panic!("{e}"))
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
    if !oracle::spin::for_tests() {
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
