//! Certificates the engine would not write, in the format of `docs/certificates.md`
//! (`formation::certificate::encode` and `encode_entries`; obligation 3's table of sets as
//! `formation::certificate::write_decomposable` writes it).

use std::path::{Path, PathBuf};

use certify::{Certificate, Outcome, check_bytes};

/// `tests/data/small.toml`, the model of the corruption tests.
#[allow(dead_code)] // Not every test file uses every helper.
pub fn scenario_path() -> PathBuf {
    data("small.toml")
}

/// `tests/data/<name>`.
#[allow(dead_code)]
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// Its bytes.
#[allow(dead_code)]
pub fn scenario_bytes() -> Vec<u8> {
    std::fs::read(scenario_path()).unwrap()
}

/// The outcome of checking the certificate `bytes`, the scenario read from the path it names.
#[allow(dead_code)]
pub fn outcome(bytes: &[u8]) -> Result<Outcome, String> {
    check_bytes(bytes, |p| std::fs::read(p).map_err(|e| e.to_string()))
}

/// The certificate `c` written again, its header's counts and flags taken from its lists (its
/// state pairs for a certificate of obligation 5, its states otherwise).
pub fn encode(c: &Certificate) -> Vec<u8> {
    if c.header.obligations == ["decomposable"] {
        let words: Vec<u64> = c
            .triples
            .iter()
            .flat_map(|&(i, q, a, b)| [i, q, a, b])
            .collect();
        let mut tail = Vec::new();
        let mut first = 0u64;
        for set in c.sets.iter() {
            tail.push(set.len() as u64);
            for (j, &x) in set.iter().enumerate() {
                let x = u64::from(x);
                tail.push(if j == 0 {
                    x.wrapping_sub(first)
                } else {
                    x - u64::from(set[j - 1])
                });
                if j == 0 {
                    first = x;
                }
            }
        }
        let mut header = c.header.clone();
        header.sets = c.sets.len() as u64;
        return formation::certificate::encode_entries(header, 4, &words, None, None, &tail);
    }
    if c.header.obligations == ["bisimilar"] {
        return formation::certificate::encode_entries(
            c.header.clone(),
            c.header.width as usize,
            &c.pairs,
            None,
            None,
            &[],
        );
    }
    // A closed loop's states, with the synthesized design's supervisor and excluded states
    // after the ranks.
    let mut header = c.header.clone();
    let width = header.width as usize;
    header.supervisor = c.supervisor.is_some();
    header.excluded = (c.excluded.len() / width) as u64;
    let tail: Vec<u64> = c
        .supervisor
        .iter()
        .flatten()
        .map(|&r| u64::from(r))
        .chain(c.excluded.iter().copied())
        .collect();
    formation::certificate::encode_entries(
        header,
        width,
        &c.states,
        c.distance.as_deref(),
        c.rank.as_deref(),
        &tail,
    )
}
