//! Nonblocking and nonconflict (the paper's Lemma 2, Wonham & Ramadge 1988).
