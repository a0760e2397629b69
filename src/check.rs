//! `quasiflex check [BODY]`.
use std::path::Path;

pub fn run(body: Option<&Path>, states: usize) -> anyhow::Result<()> {
    let _ = (body, states);
    anyhow::bail!("`check` is not implemented yet")
}
