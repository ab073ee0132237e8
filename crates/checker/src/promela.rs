//! Promela export (to be written).
