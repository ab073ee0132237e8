//! Certificates of the closed-loop rows of obligation 6 (issue 15; the format is
//! `docs/certificates.md`): what `verify --certificates` writes for a design and formation whose
//! rows hold, so that crate `certify` can establish them again without the engine's searches.
//!
//! A certificate is one header line naming the format, then one JSON line ([`Header`]: the
//! scenario file and its SHA-256, the design, the formation, the rows it certifies and the
//! counts), then a zlib stream: the reachable states of the closed loop in increasing order as
//! LEB128 deltas, then, when `nonblocking` is certified, each state's distance to the formation,
//! then, when `convergence` is, each state's convergence rank, both as LEB128 numbers in the
//! states' order. The states and ranks come from [`checker::evidence`].

use std::io::Write as _;

use checker::evidence::evidence;
use serde::{Deserialize, Serialize};
use sha2::Digest as _;

use crate::closedloop::ClosedLoop;
use crate::error::FormationError;
use crate::obligation::Obligation;

/// The first line of every certificate (the format and its version).
pub const MAGIC: &str = "aviary-certificate 1";

/// The certificate's header (its second line, JSON).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// The scenario file, as `verify` was given it.
    pub scenario: String,
    /// The SHA-256 of the scenario file's bytes, lowercase hex.
    pub scenario_sha256: String,
    /// The design.
    pub design: String,
    /// The formation.
    pub formation: String,
    /// The rows certified, by obligation name (those of [`Obligation::CLOSED_LOOP`] that hold).
    pub obligations: Vec<String>,
    /// The number of states.
    pub states: u64,
    /// Whether the distances to the formation follow the states (`nonblocking`).
    pub distance: bool,
    /// Whether the convergence ranks follow (`convergence`).
    pub rank: bool,
}

/// The SHA-256 of `bytes`, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Appends `x` as LEB128.
fn leb128(out: &mut Vec<u8>, mut x: u64) {
    loop {
        let byte = (x & 0x7f) as u8;
        x >>= 7;
        if x == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// The certificate of the rows `holds` (closed-loop obligations that hold) of `cl`, the closed
/// loop of `design` on `formation` of the scenario file `scenario` (its path as given and its
/// bytes). The evidence is found again by the engine under `config` (its thread count and
/// budgets; the rows' verdicts do not depend on them). An error when the evidence does not
/// bear out a row the engine reported as holding.
pub fn write(
    cl: &ClosedLoop,
    (scenario, bytes): (&str, &[u8]),
    design: &str,
    formation: &str,
    holds: &[Obligation],
    config: &checker::Config,
) -> Result<Vec<u8>, FormationError> {
    let certified: Vec<Obligation> = Obligation::CLOSED_LOOP
        .into_iter()
        .filter(|o| holds.contains(o))
        .collect();
    let distance = certified.contains(&Obligation::Nonblocking);
    let rank = certified.contains(&Obligation::Convergence);
    let e = evidence(cl, &cl.hover_labels(), distance || rank, config)?;
    let missing = |what: &str| {
        FormationError::Parameter(format!("no certificate for {design} / {formation}: {what}"))
    };
    if let Some(why) = &e.incomplete {
        return Err(missing(why));
    }
    if distance && e.distance.is_none() {
        return Err(missing(
            "nonblocking holds but a state has no path to the formation",
        ));
    }
    if rank && e.rank.is_none() {
        return Err(missing(
            "convergence holds but a cycle stays outside the formation",
        ));
    }
    let header = Header {
        scenario: scenario.to_string(),
        scenario_sha256: sha256_hex(bytes),
        design: design.to_string(),
        formation: formation.to_string(),
        obligations: certified.iter().map(|o| o.name().to_string()).collect(),
        states: 0,
        distance: false,
        rank: false,
    };
    let wide = |on: bool, r: &Option<Vec<u32>>| -> Option<Vec<u64>> {
        on.then(|| r.iter().flatten().map(|&x| u64::from(x)).collect())
    };
    let (distance, rank) = (wide(distance, &e.distance), wide(rank, &e.rank));
    Ok(encode(
        header,
        &e.states,
        distance.as_deref(),
        rank.as_deref(),
    ))
}

/// The certificate of `states` (which should be strictly increasing) with the given lists,
/// under `header`, whose counts and flags are set from them: the format of the module
/// documentation. A decreasing step is written as its wrapping delta, which a reader rejects
/// (the tests write such certificates on purpose).
pub fn encode(
    mut header: Header,
    states: &[u64],
    distance: Option<&[u64]>,
    rank: Option<&[u64]>,
) -> Vec<u8> {
    header.states = states.len() as u64;
    header.distance = distance.is_some();
    header.rank = rank.is_some();
    let mut body = Vec::with_capacity(states.len() * 3);
    let mut last = 0u64;
    for &s in states {
        leb128(&mut body, s.wrapping_sub(last));
        last = s;
    }
    for list in [distance, rank].into_iter().flatten() {
        for &x in list {
            leb128(&mut body, x);
        }
    }
    let mut out = format!(
        "{MAGIC}\n{}\n",
        serde_json::to_string(&header).expect("a header serializes")
    )
    .into_bytes();
    let mut z = flate2::write::ZlibEncoder::new(&mut out, flate2::Compression::best());
    z.write_all(&body)
        .and_then(|()| z.finish().map(|_| ()))
        .expect("compressing into memory does not fail");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leb128_is_little_endian_base_128() {
        let mut v = Vec::new();
        for x in [0u64, 1, 127, 128, 300, u64::MAX] {
            leb128(&mut v, x);
        }
        assert_eq!(
            v,
            [
                0, 1, 127, 0x80, 1, 0xac, 2, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
                1
            ]
        );
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
