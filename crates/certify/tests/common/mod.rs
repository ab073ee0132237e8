//! Certificates the engine would not write, in the format of `docs/certificates.md`
//! (`formation::certificate::encode` and `encode_entries`).

use certify::Certificate;

/// The certificate `c` written again, its header's counts and flags taken from its lists (its
/// state pairs for a certificate of obligation 5, its states otherwise).
pub fn encode(c: &Certificate) -> Vec<u8> {
    if c.header.width == 3 {
        let words: Vec<u64> = c
            .pairs
            .iter()
            .flat_map(|&(x, (y0, y1))| [x, y0, y1])
            .collect();
        return formation::certificate::encode_entries(c.header.clone(), 3, &words, None, None);
    }
    formation::certificate::encode(
        c.header.clone(),
        &c.states,
        c.distance.as_deref(),
        c.rank.as_deref(),
    )
}
