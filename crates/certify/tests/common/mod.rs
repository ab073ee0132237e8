//! The certificate format written by the tests' own encoder (`docs/certificates.md`), to
//! write certificates the engine would not.

use std::io::Write as _;

use certify::Certificate;

/// The certificate `c` written again (the format of `docs/certificates.md`, by the test's own
/// encoder).
pub fn encode(c: &Certificate) -> Vec<u8> {
    fn leb(out: &mut Vec<u8>, mut x: u64) {
        loop {
            let b = (x & 0x7f) as u8;
            x >>= 7;
            if x == 0 {
                out.push(b);
                return;
            }
            out.push(b | 0x80);
        }
    }
    let h = &c.header;
    let header = serde_json::json!({
        "scenario": h.scenario, "scenario_sha256": h.scenario_sha256, "design": h.design,
        "formation": h.formation, "obligations": h.obligations, "states": c.states.len(),
        "distance": c.distance.is_some(), "rank": c.rank.is_some(),
    });
    let mut body = Vec::new();
    let mut last = 0;
    for &s in &c.states {
        leb(&mut body, s.wrapping_sub(last));
        last = s;
    }
    for list in [&c.distance, &c.rank].into_iter().flatten() {
        for &x in list {
            leb(&mut body, x);
        }
    }
    let mut out = format!("{}\n{header}\n", certify::MAGIC).into_bytes();
    let mut z = flate2::write::ZlibEncoder::new(&mut out, flate2::Compression::fast());
    z.write_all(&body).unwrap();
    z.finish().unwrap();
    out
}
