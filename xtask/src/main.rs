//! voxguide's command line. Every command that reads a scene ends with exit code 2 and one
//! line naming the file and the problem when the input is bad, never with a panic.

mod cli;
mod guide;
mod info;
mod reference;
mod render;
mod reproduce;
mod scenes;
mod test;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .format_timestamp(None)
        .init();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            // Bad input (unreadable or invalid scene, bad arguments) is 2; anything else 1.
            if e.chain()
                .any(|c| c.is::<scene::LoadError>() || c.is::<cli::BadArgument>() || is_setup_error(c))
            {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// Errors the user fixes by installing or choosing something (no adapter, a scene too large
/// for the adapter, bad settings): exit code 2 like bad input.
fn is_setup_error(e: &(dyn std::error::Error + 'static)) -> bool {
    use gpu::GpuError::*;
    let gpu =
        |g: &gpu::GpuError| matches!(g, NoAdapter { .. } | NoMatchingAdapter { .. } | BufferTooLarge { .. });
    match (e.downcast_ref::<gpu::GpuError>(), e.downcast_ref::<tracer::TracerError>()) {
        (Some(g), _) => gpu(g),
        (_, Some(tracer::TracerError::Gpu(g))) => gpu(g),
        (_, Some(tracer::TracerError::Settings(_))) => true,
        _ => false,
    }
}

/// The renderer's revision: the git commit, with `-dirty` when the work tree has changes.
pub fn revision() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(rev) => {
            let dirty =
                git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            if dirty { format!("{rev}-dirty") } else { rev }
        }
        None => "unknown".into(),
    }
}

/// A progress bar on stderr that stays quiet when stderr is not a terminal.
pub fn progress(len: u64, unit: &str) -> indicatif::ProgressBar {
    indicatif::ProgressBar::new(len).with_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {unit}  {{elapsed}} < {{eta}}  {{msg}}"
        ))
        .expect("progress template"),
    )
}
