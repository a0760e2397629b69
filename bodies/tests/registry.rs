//! The registry is the folder: it names exactly the `.body` files of `bodies/` (each file's
//! stem), each followed by the mode-count variants its file declares, in that order, then its
//! reference (`reference: modes = N;`, the full model only), each module directly followed by
//! its geometrically stiffened twin (`_stiff`) when the file declares `stiffening: geometric;`,
//! and each entry is what the file declares.

use quasiflex_bodies::REGISTRY;
use quasiflex_codegen::pipeline::{Source, module_name};
use quasiflex_codegen::spec::Declared;
use std::path::Path;

#[test]
fn registry_names_exactly_the_body_files_and_their_variants() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "body"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    let mut want = Vec::new();
    for f in &files {
        let source = Source::read(f).unwrap();
        let stem = module_name(f);
        if let Declared::Spatial(spec) = source.parse_declared().unwrap() {
            let n: usize = spec
                .appendages
                .iter()
                .flat_map(|a| &a.fields)
                .map(|fl| fl.family.modes())
                .sum();
            want.push((stem.clone(), n, spec.name.clone(), false));
            for k in spec
                .mode_variants
                .iter()
                .copied()
                .chain(spec.reference.map(|r| r.modes))
            {
                let n: usize = spec.appendages.iter().map(|a| a.fields.len() * k).sum();
                want.push((format!("{stem}_n{k}"), n, spec.name.clone(), false));
            }
            continue;
        }
        let parsed = source.parse().unwrap();
        let own = parsed.spec.fields[0].family.modes();
        let stiff = parsed.spec.stiffening.is_some();
        let mut push = |module: String, k: usize| {
            want.push((module.clone(), k, parsed.spec.name.clone(), false));
            if stiff {
                want.push((format!("{module}_stiff"), k, parsed.spec.name.clone(), true));
            }
        };
        push(stem.clone(), own);
        for &k in &parsed.spec.mode_variants {
            push(format!("{stem}_n{k}"), k);
        }
        if let Some(r) = parsed.spec.reference {
            push(format!("{stem}_n{}", r.modes), r.modes);
        }
    }
    let got: Vec<(String, usize, String, bool)> = REGISTRY
        .bodies()
        .iter()
        .map(|b| {
            let i = b.info();
            (
                i.name.to_string(),
                i.n_modes,
                i.declared.to_string(),
                i.stiffening,
            )
        })
        .collect();
    assert_eq!(got, want);
    for b in REGISTRY.bodies() {
        let i = b.info();
        assert_eq!(i.base, module_name(Path::new(i.source)), "{}", i.name);
        assert_eq!(i.coordinates.len(), i.rigid_coordinates + i.n_modes);
        assert_eq!(i.velocities.len(), i.rigid_velocities + i.n_modes);
        assert_eq!(i.mode_shapes.len(), i.stations.len() * i.n_modes);
    }
}

/// A reference module has the full model alone; every other module of the registry has every
/// model (no shipped body declares `orders:`).
#[test]
fn references_are_full_only() {
    use quasiflex_runtime::ModelKind;
    let references = [
        "planar_beam_n32",
        "spin_arm_n16",
        "spin_arm_n16_stiff",
        "spacecraft_n4",
    ];
    for b in REGISTRY.bodies() {
        let name = b.info().name;
        let reference = references.contains(&name);
        assert!(b.generated(ModelKind::Full), "{name}");
        for m in [ModelKind::Rigid, ModelKind::Perturbation] {
            assert_eq!(b.generated(m), !reference, "{name}: {m:?}");
        }
    }
}

/// `Registry::variants_of` keeps a body's stiffening: the stiffened spin arm's family is the
/// stiffened modules of every count, the unstiffened one's the others (the registry holds both
/// at each count, the unstiffened first).
#[test]
fn variants_of_keep_the_stiffening() {
    for (name, stiff) in [("spin_arm", false), ("spin_arm_stiff", true)] {
        let body = REGISTRY.get(name).unwrap();
        let family = REGISTRY.variants_of(body);
        let got: Vec<(usize, bool)> = family
            .iter()
            .map(|b| (b.info().n_modes, b.info().stiffening))
            .collect();
        assert_eq!(
            got,
            [(2, stiff), (4, stiff), (8, stiff), (16, stiff)],
            "{name}"
        );
    }
    let plain: Vec<&str> = REGISTRY
        .variants("spin_arm")
        .iter()
        .map(|b| b.info().name)
        .collect();
    assert_eq!(
        plain,
        ["spin_arm_n2", "spin_arm", "spin_arm_n8", "spin_arm_n16"]
    );
}
