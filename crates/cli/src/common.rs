//! Options shared by the subcommands: the config file, the model variant, name parsing and
//! atomic output files.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use stinv::config::SystemKind;
use stinv::plants::robot::Variant;
use stinv::Config;

/// A clap parser of the names of one of the core's enums (`T::NAMES`, its single list of names),
/// giving the enum.
pub fn names<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: std::str::FromStr + Clone + Send + Sync + 'static,
{
    PossibleValuesParser::new(names).map(|s: String| {
        // The parser only passes the listed names, which all parse.
        s.parse::<T>()
            .unwrap_or_else(|_| unreachable!("{s} is one of the enum's names"))
    })
}

/// The config file and the variant override.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// TOML configuration file (see the README); defaults are the paper's case.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The robot's model variant; overrides the config file's.
    #[arg(long, value_parser = names::<Variant>(Variant::NAMES))]
    pub variant: Option<Variant>,
}

impl ModelArgs {
    /// Load the configuration and apply the overrides.
    pub fn load(&self) -> anyhow::Result<Config> {
        let mut cfg = match &self.config {
            Some(path) => {
                Config::from_file(path).with_context(|| format!("loading {}", path.display()))?
            }
            None => Config::default(),
        };
        if let Some(v) = self.variant {
            if cfg.system.kind != SystemKind::Robot {
                anyhow::bail!(
                    "--variant applies to the robot only, not to kind '{}'",
                    cfg.system.kind
                );
            }
            cfg.variant = None;
            cfg.system.variant = Some(v);
        }
        cfg.validate()?;
        Ok(cfg)
    }
}

/// Print a JSON value, pretty.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    outln!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Write a file atomically: `write` fills a temporary file beside `path`, which replaces `path`
/// only once everything is written and flushed; on any failure the temporary file is removed
/// and the error names `path`.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = match dir {
        Some(d) => d.join(&tmp_name),
        None => PathBuf::from(&tmp_name),
    };
    let result = (|| -> anyhow::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}
