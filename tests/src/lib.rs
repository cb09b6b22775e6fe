//! Cross-crate tests live in `tests/tests/`; C, C++ and JS test sources beside them
//! (`tests/c`, `tests/cpp`, `tests/cmake`), the shared golden vectors in
//! `tests/golden`, and the bare-metal no-panic proof in `tests/no-panic`.
