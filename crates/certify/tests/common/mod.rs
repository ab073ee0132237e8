//! Certificates the engine would not write, in the format of `docs/certificates.md`
//! (`formation::certificate::encode`).

use certify::Certificate;

/// The certificate `c` written again, its header's counts and flags taken from its lists.
pub fn encode(c: &Certificate) -> Vec<u8> {
    formation::certificate::encode(
        c.header.clone(),
        &c.states,
        c.distance.as_deref(),
        c.rank.as_deref(),
    )
}
