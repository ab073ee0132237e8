//! Strong bisimulation (the paper's Definition 4) by partition refinement, with distinguishing traces.
