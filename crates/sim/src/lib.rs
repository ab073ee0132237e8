//! Continuous leader-follower simulator with multi-affine region controllers, vertex-condition checks and trace checking.
