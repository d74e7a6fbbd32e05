//! `cargo xtask test`: the one test command, for people and CI alike.

use anyhow::{Context, Result};
use std::process::{Command, ExitCode};

pub fn run(rest: &[String]) -> Result<ExitCode> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(&cargo)
        .args(["test", "--workspace", "--locked"])
        .args(rest)
        .status()
        .context("running cargo test")?;
    let check = Command::new(&cargo)
        .args(["run", "--quiet", "--locked", "--package", "xtask", "--", "scenes", "--check"])
        .status()
        .context("checking the generated scenes")?;
    Ok(if status.success() && check.success() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
