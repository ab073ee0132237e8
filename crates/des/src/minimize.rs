//! State minimization by Hopcroft's partition refinement.
