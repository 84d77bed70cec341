//! Python bindings of the toolkit (`import adhesion`): the `adhesion` library's calls on
//! NumPy arrays, nothing re-implemented here. Built by maturin with the `python` feature
//! (`crates/adhesion-py/pyproject.toml`); without it (a plain `cargo test --workspace`)
//! the crate is empty, so the workspace neither compiles PyO3 nor links libpython.

#[cfg(feature = "python")]
mod bindings;
