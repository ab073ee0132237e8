//! Controllability (with a witness string and event) and `supcon`, the supremal controllable nonblocking sublanguage (the paper's Lemma 1).
