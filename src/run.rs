//! `quasiflex run SCENE.toml`: integrate a scene and write its CSV.
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Where to write the CSV (default: the scene's name with `.csv` beside it).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "`run` is not implemented yet (scene {})",
        args.scene.display()
    )
}
