//! The paper's formation models: polar partition geometry, plants, supervisors, geometry monitor, scenarios.
