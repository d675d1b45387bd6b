//! Safety supervisor (placeholder; see crate description).
