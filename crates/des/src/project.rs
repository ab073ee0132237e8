//! Natural projection `P_E'(A)` in both forms of DESIGN.md section 3: the paper's epsilon-merge quotient and the observer (subset construction).
