//! voxguide's command line. Every command that reads a scene ends with exit code 2 and one
//! line naming the file and the problem when the input is bad, never with a panic.

mod alpha_map;
mod blocks;
mod cli;
mod compare;
mod emitter_pixels;
mod guide;
mod info;
mod mitsuba;
mod progress;
mod reference;
mod render;
mod reproduce;
mod scenes;
mod speed;
mod test;
mod validate;
mod view;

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
    if let Some(g) = e.downcast_ref::<::guide::GuideError>() {
        return is_setup_error(g.inner());
    }
    let gpu =
        |g: &gpu::GpuError| matches!(g, NoAdapter { .. } | NoMatchingAdapter { .. } | BufferTooLarge { .. });
    match (e.downcast_ref::<gpu::GpuError>(), e.downcast_ref::<tracer::TracerError>()) {
        (Some(g), _) => gpu(g),
        (_, Some(tracer::TracerError::Gpu(g))) => gpu(g),
        (_, Some(tracer::TracerError::Settings(_))) => true,
        _ => false,
    }
}

/// The renderer's revision: the commit this binary was built from, with `-dirty-` and a
/// fingerprint of the uncommitted changes it was built with (see `build.rs`). Fixed at build
/// time because what it labels is the code that runs, not the work tree as it is now.
pub fn revision() -> String {
    env!("VOXGUIDE_REVISION").to_string()
}

/// Progress on stderr: a bar on a terminal, a plain line every few seconds in a log.
pub fn progress(len: u64, unit: &str) -> progress::Progress {
    progress::Progress::new(len, unit)
}
