//! What the differential tests share: the case count and seeded proptest draws, so every run
//! draws the same automata.

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// The number of cases: `AVIARY_ORACLE_CASES`, else 500.
pub fn cases() -> usize {
    std::env::var("AVIARY_ORACLE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500)
}

/// A runner with a fixed seed per tag (an operation's name), so every run draws the same
/// automata.
pub fn runner(tag: &str) -> TestRunner {
    let mut seed = [0u8; 32];
    for (i, b) in tag.bytes().enumerate() {
        seed[i % 32] ^= b;
    }
    TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &seed),
    )
}

/// One value of `s`.
pub fn draw<S: Strategy>(runner: &mut TestRunner, s: S) -> S::Value {
    s.new_tree(runner)
        .expect("automaton strategies always generate")
        .current()
}
