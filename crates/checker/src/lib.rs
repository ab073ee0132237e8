//! On-the-fly parallel explicit-state exploration of compositions of automata: invariants, deadlock, nonblocking, convergence, closed-loop controllability.
