//! Determinization by subset construction (Cassandras & Lafortune, section 2.3.4).
