//! Language inclusion and equality with shortest distinguishing strings.
