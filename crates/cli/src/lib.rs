//! Shared code of the binaries: file loading by extension, error reporting with exit codes, JSON output.
