//! Decomposability: the paper's Lemma 5 (DC1-DC4) and the direct test `A ≅ P_1(A) || ... || P_n(A)`.
