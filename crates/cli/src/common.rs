//! Options shared by the subcommands: the config file, the model variant, name parsing and
//! atomic output files.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use stinv::config::SystemSpec;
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
    /// TOML configuration file (every key: docs/reference/toml.md); defaults are the paper's case.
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
            let SystemSpec::Robot(robot) = &mut cfg.system else {
                anyhow::bail!(
                    "--variant applies to the robot only, not to kind '{}'",
                    cfg.system.kind()
                );
            };
            robot.variant = Some(v);
            cfg.variant = None;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// [`ModelArgs::load`] for a command that takes single-input plants only: a plant with
    /// several inputs and outputs is refused naming `command`.
    pub fn load_single_input(&self, command: &str) -> anyhow::Result<Config> {
        let cfg = self.load()?;
        if let Some(m) = cfg.system.mimo_outputs() {
            anyhow::bail!(
                "stinv {command} takes single-input plants; this configuration's [system] (kind '{}') has {m} inputs and outputs: `stinv invert`, `stinv eig` and `stinv simulate` take it",
                cfg.system.kind()
            );
        }
        Ok(cfg)
    }
}

/// Print a JSON value, pretty.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    outln!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Whether `path` is `-`: standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Whether standard output carries a `--out -` file: the summary then goes to standard error.
static STDOUT_TAKEN: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Send the summary lines ([`outln!`]) to standard error from now on (`--out -`).
pub fn take_stdout() {
    STDOUT_TAKEN.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Whether [`take_stdout`] was called.
pub fn stdout_taken() -> bool {
    STDOUT_TAKEN.load(std::sync::atomic::Ordering::SeqCst)
}

/// Write an output file the way Unix tools do:
///
/// * `-`: standard output;
/// * a regular file, or a path that does not exist: atomically, `write` fills a temporary file
///   beside `path`, which replaces `path` only once everything is written and flushed; on any
///   failure, and on SIGINT, SIGTERM or SIGHUP, the temporary file is removed;
/// * anything else (a symlink, written through; a named pipe; a device such as `/dev/stdout`):
///   in place, opened for writing and truncated, never replaced.
///
/// Errors name `path`.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    if is_stdout(path) {
        let stdout = std::io::stdout();
        let mut out = std::io::BufWriter::new(stdout.lock());
        let result = write(&mut out).and_then(|()| Ok(out.flush()?));
        if let Err(e) = &result {
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
            {
                std::process::exit(0);
            }
        }
        return result.context("writing standard output");
    }
    let in_place = std::fs::symlink_metadata(path).is_ok_and(|m| !m.file_type().is_file());
    if in_place {
        let result = (|| -> anyhow::Result<()> {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .create(true)
                .truncate(true)
                .open(path)?;
            let mut out = std::io::BufWriter::new(file);
            write(&mut out)?;
            out.flush()?;
            Ok(())
        })();
        return result.with_context(|| format!("writing {}", path.display()));
    }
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
    let guard = signals::RemoveOnSignal::new(&tmp);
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
    drop(guard);
    result.with_context(|| format!("writing {}", path.display()))
}

/// Removing a temporary file when the process is ended by a signal.
#[cfg(unix)]
mod signals {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;
    use std::sync::atomic::{AtomicPtr, Ordering};

    /// The temporary file's path (a leaked `CString`), or null.
    static PATH: AtomicPtr<libc::c_char> = AtomicPtr::new(std::ptr::null_mut());

    const SIGNALS: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

    extern "C" fn remove_and_reraise(signal: libc::c_int) {
        let path = PATH.swap(std::ptr::null_mut(), Ordering::SeqCst);
        // SAFETY: unlink, signal and raise are async-signal-safe; `path` is a NUL-terminated
        // string that stays allocated (it is only freed after being swapped out of PATH).
        unsafe {
            if !path.is_null() {
                libc::unlink(path);
            }
            libc::signal(signal, libc::SIG_DFL);
            libc::raise(signal);
        }
    }

    /// While alive, SIGINT, SIGTERM and SIGHUP remove the file, then end the process as the
    /// signal would have.
    pub struct RemoveOnSignal {
        previous: Vec<(libc::c_int, libc::sighandler_t)>,
    }

    impl RemoveOnSignal {
        /// Guard `path`.
        pub fn new(path: &Path) -> Self {
            let Ok(c) = CString::new(path.as_os_str().as_bytes()) else {
                return Self {
                    previous: Vec::new(),
                };
            };
            PATH.store(c.into_raw(), Ordering::SeqCst);
            let handler = remove_and_reraise as extern "C" fn(libc::c_int) as libc::sighandler_t;
            let previous = SIGNALS
                .iter()
                .map(|&s| {
                    // SAFETY: installing a handler that only calls async-signal-safe functions;
                    // a signal the caller ignores (`nohup`) stays ignored.
                    let before = unsafe { libc::signal(s, handler) };
                    if before == libc::SIG_IGN {
                        unsafe { libc::signal(s, libc::SIG_IGN) };
                    }
                    (s, before)
                })
                .collect();
            Self { previous }
        }
    }

    impl Drop for RemoveOnSignal {
        fn drop(&mut self) {
            for &(s, h) in &self.previous {
                // SAFETY: restoring the disposition there was before.
                unsafe {
                    libc::signal(s, h);
                }
            }
            let path = PATH.swap(std::ptr::null_mut(), Ordering::SeqCst);
            if !path.is_null() {
                // SAFETY: the pointer came from CString::into_raw in `new`.
                drop(unsafe { CString::from_raw(path) });
            }
        }
    }
}

/// Signals cannot be caught portably elsewhere: nothing is removed on them.
#[cfg(not(unix))]
mod signals {
    /// A no-op guard.
    pub struct RemoveOnSignal;

    impl RemoveOnSignal {
        /// Guard nothing.
        pub fn new(_path: &std::path::Path) -> Self {
            Self
        }
    }
}
