//! The committed certificates of `proofs/certificates/` are valid, checked by the `certify`
//! binary from the repository's root (where the scenario files they name are), and describe
//! the closed loops of `proofs/`: each header's state count is that of its rows there. The
//! binary's exit codes: 1 for an invalid certificate, 2 for bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod common;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn certify(dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_certify"))
        .arg(dir)
        .current_dir(root())
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("aviary-certify-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_committed_certificates_are_valid_and_describe_the_proofs() {
    let dir = root().join("proofs/certificates");
    let o = certify(&dir);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "cert"))
        .collect();
    assert!(files.len() >= 10, "{} certificates", files.len());
    assert_eq!(
        out.lines().filter(|l| l.starts_with("valid")).count(),
        files.len()
    );
    for f in &files {
        let c = certify::read(&std::fs::read(f).unwrap()).unwrap();
        let stem = Path::new(&c.header.scenario)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let proofs: Value = serde_json::from_str(
            &std::fs::read_to_string(root().join(format!("proofs/{stem}.json"))).unwrap(),
        )
        .unwrap();
        // The row of obligation `o` for this design and formation (the paper's obligation 5
        // is one row for every formation).
        let row = |o: &str| {
            proofs["rows"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| {
                    r["design"] == c.header.design.as_str()
                        && (r["formation"] == c.header.formation.as_str()
                            || r["formation"].is_null())
                        && r["obligation"] == o
                })
                .unwrap_or_else(|| panic!("{}: no row {o}", f.display()))
                .clone()
        };
        for o in &c.header.obligations {
            assert_eq!(
                row(o)["verdict"]["verdict"],
                "holds",
                "{}: {o}",
                f.display()
            );
        }
        if c.header.obligations == ["bisimilar"] {
            // Obligation 5's pairs: their centralized states (each pair's first word) are the
            // closed loop's reachable states, those of its obligation-6 rows.
            let width = c.header.width as usize;
            let mut central: Vec<u64> = c.pairs.chunks_exact(width).map(|p| p[0]).collect();
            central.dedup();
            assert_eq!(
                row("deadlock-free")["states"].as_u64(),
                Some(central.len() as u64),
                "{}",
                f.display()
            );
        } else if c.header.obligations == ["decomposable"] && c.header.design != "corrected" {
            // The paper design's row counts the states of every pair's A_C: each is the state
            // of some triple, in each of the two projection forms.
            assert!(c.header.quotient, "{}", f.display());
            let mut states: Vec<(u64, u64)> = c.triples.iter().map(|t| (t.0, t.1)).collect();
            states.dedup();
            assert_eq!(
                row("decomposable")["states"].as_u64().map(|n| 2 * n),
                Some(states.len() as u64),
                "{}",
                f.display()
            );
        } else {
            for o in &c.header.obligations {
                assert_eq!(
                    row(o)["states"].as_u64(),
                    Some(c.header.states),
                    "{}: {o}",
                    f.display()
                );
            }
        }
    }
}

#[test]
fn exit_codes_name_what_is_wrong() {
    let small = root().join("proofs/certificates/four-corrected-square.cert");
    let bytes = std::fs::read(&small).unwrap();
    // A state removed: exit 1, one line naming the certificate, the row and the condition.
    let dir = scratch("invalid");
    let mut c = certify::read(&bytes).unwrap();
    c.states.remove(c.states.len() / 2);
    for list in [&mut c.distance, &mut c.rank].into_iter().flatten() {
        list.remove(list.len() / 2);
    }
    std::fs::write(dir.join("broken.cert"), common::encode(&c)).unwrap();
    let o = certify(&dir);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.starts_with("INVALID"), "{out}");
    assert!(out.contains("corrected / square"), "{out}");
    assert!(
        out.contains("closed_under_successors fails at state UAV1"),
        "{out}"
    );
    // A flipped byte: bad input, exit 2, nothing on standard output.
    let dir = scratch("flipped");
    let mut flipped = bytes.clone();
    let at = flipped.len() / 2;
    flipped[at] ^= 0x01;
    std::fs::write(dir.join("flipped.cert"), flipped).unwrap();
    let o = certify(&dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("flipped.cert"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // No certificate at all.
    let o = certify(&scratch("empty"));
    assert_eq!(o.status.code(), Some(2));
    // A path that does not exist: bad input naming it.
    let missing = scratch("missing").join("nothing.cert");
    let o = certify(&missing);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing.cert"));
}

#[test]
fn a_certificate_file_is_checked_by_itself_and_beside_a_directory() {
    let small = root().join("proofs/certificates/four-corrected-square.cert");
    let o = certify(&small);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(
        out.starts_with("valid") && out.contains("four-corrected-square.cert"),
        "{out}"
    );
    // A file and a directory in one call: the file's line first, then the directory's.
    let dir = scratch("beside");
    std::fs::copy(&small, dir.join("copy.cert")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_certify"))
        .arg(&small)
        .arg(&dir)
        .current_dir(root())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2, "{out}");
    assert!(lines[0].contains("four-corrected-square.cert"), "{out}");
    assert!(lines[1].contains("copy.cert"), "{out}");
}

#[test]
fn the_cost_table_of_the_docs_is_the_committed_files() {
    let doc = std::fs::read_to_string(root().join("docs/certificates.md")).unwrap();
    let mut rows = 0;
    for line in doc.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let [_, name, states, bytes, ..] = cells[..] else {
            continue;
        };
        let file = root().join(format!("proofs/certificates/{name}.cert"));
        if !file.is_file() {
            continue;
        }
        let data = std::fs::read(&file).unwrap();
        let number = |s: &str| s.replace(',', "").parse::<u64>().unwrap();
        assert_eq!(number(bytes), data.len() as u64, "{name}: bytes");
        let c = certify::read(&data).unwrap();
        assert_eq!(number(states), c.header.states, "{name}: states");
        rows += 1;
    }
    let files: Vec<PathBuf> = std::fs::read_dir(root().join("proofs/certificates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(rows, files.len(), "one row per committed certificate");
    // The total the docs give, in kB with a thousands separator.
    let bytes: u64 = files.iter().map(|f| f.metadata().unwrap().len()).sum();
    let kb = (bytes + 500) / 1000;
    let total = format!("{} files, {},{:03} KB", files.len(), kb / 1000, kb % 1000);
    assert!(doc.contains(&total), "the docs do not say '{total}'");
}

/// Obligation 5 with a decentralized closed loop wider than 64 bits (the paper design's on
/// `three`: its observer projections `P_k(A_C)` have 14 states): the committed certificate's
/// pairs are four words (the centralized state, the decentralized one's two, and 0 for its
/// local supervisors, which are components of its closed loop); without its middle pair it
/// is invalid.
#[test]
fn a_wide_decentralized_closed_loops_certificate_without_a_pair_is_invalid() {
    let path = root().join("proofs/certificates/three-paper-triangle-bisimilar.cert");
    let mut c = certify::read(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(c.header.width, 4);
    assert!(c.pairs.chunks_exact(4).all(|p| p[3] == 0));
    let i = c.header.states as usize / 2;
    c.pairs.drain(4 * i..4 * i + 4);
    assert_invalid(
        &common::encode(&c),
        &["contains_every_initial_pair", "closed_under_lockstep"],
    );
}

/// A closed loop wider than 64 bits (`four_fine`: two words per state) is certified: its
/// committed certificate has width 2 (its validity, which needs the word-by-word order, is
/// checked with the others above), and without its first state it is invalid.
#[test]
fn a_wide_closed_loops_certificate_without_a_state_is_invalid() {
    let path = root().join("proofs/certificates/four_fine-corrected-square.cert");
    let mut c = certify::read(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(c.header.width, 2);
    assert_eq!(c.states.len() as u64, 2 * c.header.states);
    c.states.drain(..2);
    for list in [&mut c.distance, &mut c.rank].into_iter().flatten() {
        list.remove(0);
    }
    assert_invalid(
        &common::encode(&c),
        &["contains_every_initial_state", "closed_under_successors"],
    );
}

/// The certificate `bytes` (its scenario read from the repository's root) is invalid, for one
/// of `conditions`.
fn assert_invalid(bytes: &[u8], conditions: &[&str]) {
    let outcome = certify::check_bytes(bytes, |s| {
        std::fs::read(root().join(s)).map_err(|e| e.to_string())
    })
    .unwrap();
    match outcome {
        certify::Outcome::Invalid(i) => assert!(conditions.contains(&i.condition), "{i}"),
        certify::Outcome::Valid(_) => panic!("an entry removed, and still valid"),
    }
}
