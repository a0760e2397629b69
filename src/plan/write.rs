//! The chosen scene as TOML: the user's file with the planned keys set and its comments kept.

use super::{Chosen, PlanArgs};
use anyhow::Context;
use quasiflex_runtime::ModelKind;
use toml_edit::{DocumentMut, Item, value};

/// `text` (the scene at `path`) with `body`, `stiffening`, `model` and `[integrator]` set to
/// the choice, and a header saying how it was planned.
pub(crate) fn chosen_scene(
    text: &str,
    path: &str,
    chosen: &Chosen<'_>,
    args: &PlanArgs,
) -> anyhow::Result<String> {
    let mut doc: DocumentMut = text.parse().with_context(|| format!("parsing {path}"))?;
    doc["body"] = value(chosen.body);
    if chosen.stiffening || doc.contains_key("stiffening") {
        doc["stiffening"] = value(chosen.stiffening);
    }
    doc["model"] = value(match chosen.model {
        ModelKind::Rigid => "rigid",
        ModelKind::Perturbation => "perturbation",
        ModelKind::Full => "full",
    });
    // The integrator table as the scene format writes it (its serde names), replacing the old
    // one with its comments: they described the old choice.
    let spec = toml::to_string(&chosen.spec).context("writing the integrator")?;
    let table: DocumentMut = spec.parse().context("re-reading the integrator")?;
    let mut integrator = toml_edit::Table::new();
    for (k, v) in table.iter() {
        integrator.insert(k, v.clone());
    }
    integrator.decor_mut().set_prefix(format!(
        "\n# Planned: {}.\n",
        chosen.summary.replace('\n', " ")
    ));
    if let Some(old) = doc.get("integrator").and_then(Item::as_table) {
        integrator.set_position(old.position());
    }
    doc["integrator"] = Item::Table(integrator);
    let header = format!(
        "# Written by `quasiflex plan {path} --tol {:e} --on {}`: {}\n",
        args.tol,
        match args.on {
            super::Target::Tip => "tip",
            super::Target::Attitude => "attitude",
            super::Target::Both => "both",
        },
        chosen.summary
    );
    Ok(format!("{header}{doc}"))
}
