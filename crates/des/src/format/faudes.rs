//! libFAUDES `.gen` token format, read and write (LIBFAUDES.md).
