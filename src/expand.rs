//! `quasiflex expand BODY`.
use std::path::Path;

pub fn run(body: &Path, equations_only: bool) -> anyhow::Result<()> {
    let _ = (body, equations_only);
    anyhow::bail!("`expand` is not implemented yet")
}
