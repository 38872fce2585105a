//! Options shared by the subcommands: the config file and the model variant.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};
use stinv::inversion::Integrator;
use stinv::{Config, Method, Variant};

/// `--variant` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VariantArg {
    /// Equation (4) as printed (the paper's simulations).
    Printed,
    /// The Lagrangian-consistent model (the extra link-equation term dropped).
    Lagrangian,
}

impl From<VariantArg> for Variant {
    fn from(v: VariantArg) -> Self {
        match v {
            VariantArg::Printed => Variant::Printed,
            VariantArg::Lagrangian => Variant::Lagrangian,
        }
    }
}

/// `--method` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The exact stable inverse (boundary conditions at the start and the final output).
    Exact,
    /// The paper's steps 1-6 as printed (an approximation).
    Paper,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Exact => Method::Exact,
            MethodArg::Paper => Method::Paper,
        }
    }
}

/// `--integrator` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorArg {
    /// The method's own: RK45 for the paper's method, DOP853 for the exact one.
    Auto,
    /// Dormand-Prince 5(4), the paper's integrator.
    Rk45,
    /// Dormand-Prince 8(5,3): fewer evaluations at tight tolerances.
    Dop853,
}

impl From<IntegratorArg> for Integrator {
    fn from(m: IntegratorArg) -> Self {
        match m {
            IntegratorArg::Auto => Integrator::Auto,
            IntegratorArg::Rk45 => Integrator::Rk45,
            IntegratorArg::Dop853 => Integrator::Dop853,
        }
    }
}

/// The config file and the variant override.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// TOML configuration file (see the README); defaults are the paper's case.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Model variant; overrides the config file's `variant`.
    #[arg(long, value_enum)]
    pub variant: Option<VariantArg>,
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
            cfg.variant = v.into();
        }
        Ok(cfg)
    }
}

/// Print a JSON value, pretty.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    outln!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}
