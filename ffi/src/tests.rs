//! Calls the exports the way C does, NULLs and all.
