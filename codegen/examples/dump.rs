// Temporary: dumps the generated code of every shipped body (for byte comparisons).
fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap());
    std::fs::create_dir_all(&out).unwrap();
    let mut files: Vec<_> = ["bodies", "bodies/variants"]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "body"))
        .collect();
    files.sort();
    for p in files {
        let src = std::fs::read_to_string(&p).unwrap();
        let stem = p.file_stem().unwrap().to_string_lossy().to_string();
        for m in [None, Some(2), Some(16), Some(64)] {
            if m == Some(64) && stem != "planar_beam" {
                continue;
            }
            if m == Some(16) && stem.starts_with("space") {
                continue;
            }
            let Ok((code, _)) = quasiflex_codegen::generate_with_modes(&p, &src, m) else {
                continue;
            };
            std::fs::write(out.join(format!("{stem}_{m:?}.rs")), code).unwrap();
        }
    }
}
