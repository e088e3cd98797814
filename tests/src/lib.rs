//! Helpers for the system tests: locate the built binaries, make scratch run directories.
