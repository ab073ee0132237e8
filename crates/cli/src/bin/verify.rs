//! `verify`: the proof obligations of DESIGN.md section 5 as a table of verdicts.
fn main() {
    println!("verify will prove, for the paper's two-follower model and a corrected design:");
    for o in [
        "1. K_Fk controllable w.r.t. L(A_k) and L(G_k)",
        "2. K_C controllable w.r.t. L(A_1 || A_2)",
        "3. A_C satisfies DC1-DC4 and A_C ≅ P_1(A_C) || P_2(A_C)",
        "4. A_F1, A_F2, A_C nonconflicting with the plants",
        "5. decentralized closed loop bisimilar to the centralized one",
        "6. no collision, no deadlock, nonblocking, convergence from every initial pair",
        "7. region controllers satisfy their vertex conditions",
    ] {
        println!("  {o}");
    }
    println!("(the models are not built yet: nothing is proved by this build)");
}
