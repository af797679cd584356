//! What every command opens: a LeRobot folder, a mixture TOML, or — with no path — the
//! built-in demo, generated once into the user's cache folder.

use std::path::{Path, PathBuf};

use acego_loaders::config::MixtureConfig;
use acego_loaders::mixture::{Mixture, open_path};
use acego_loaders::output::write_tree_atomic;
use anyhow::Context;

/// Where the built-in demo is cached: `$ACEGO_VIEW_CACHE`, else `$XDG_CACHE_HOME/acego-view`,
/// else `~/.cache/acego-view`, else the system temp folder; one folder per tool version.
pub fn demo_dir() -> PathBuf {
    let base = std::env::var_os("ACEGO_VIEW_CACHE")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("XDG_CACHE_HOME").map(|d| PathBuf::from(d).join("acego-view")))
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/acego-view")))
        .unwrap_or_else(|| {
            #[expect(
                clippy::disallowed_methods,
                reason = "the last resort when no home or cache folder is set"
            )]
            std::env::temp_dir().join("acego-view")
        });
    base.join(format!("demo-{}", env!("CARGO_PKG_VERSION")))
}

/// The demo's mixture file, generating the demo first when it is not cached yet.
pub fn demo_mixture() -> anyhow::Result<PathBuf> {
    let dir = demo_dir();
    let toml = dir.join("mixture.toml");
    if !toml.is_file() || !dir.join(acego_loaders::output::MARKER).is_file() {
        let built = acego_loaders::demo::build().map_err(|e| anyhow::anyhow!("building the demo: {e}"))?;
        write_tree_atomic(&dir, &built.files)?;
    }
    Ok(toml)
}

/// What a command opens: PATH, or the demo's mixture file.
pub fn resolve(path: Option<&Path>) -> anyhow::Result<PathBuf> {
    Ok(match path {
        Some(p) => p.to_path_buf(),
        None => demo_mixture()?,
    })
}

/// Open PATH (or the demo), then let `--config FILE` supply the QC, reliability and
/// chunking settings. A source that cannot be opened is bad input for a command (the GUI
/// shows it and goes on).
pub fn open(path: Option<&Path>, config: Option<&Path>) -> anyhow::Result<Mixture> {
    let path = resolve(path)?;
    let mut mixture = open_path(&path)?;
    if let Some(e) = mixture.sources.iter().find_map(|s| s.dataset.as_ref().err()) {
        return Err(e.clone().into());
    }
    if let Some(file) = config {
        let bytes = acego_loaders::bytes_source::read_regular_file(file)
            .with_context(|| format!("{}: cannot read", file.display()))?;
        let text = String::from_utf8(bytes).with_context(|| format!("{}: not UTF-8", file.display()))?;
        let c = MixtureConfig::parse(&file.display().to_string(), &text)?;
        if let Some(name) = c.qc.source.keys().find(|n| mixture.source(n).is_none()) {
            anyhow::bail!("{}: `qc.source.{name}`: names no source of {}", file.display(), path.display());
        }
        mixture.config.qc = c.qc;
        mixture.config.reliability = c.reliability;
        mixture.config.chunking = c.chunking;
        mixture.config.review = c.review;
    }
    Ok(mixture)
}
