//! The underwater scene with another sun side, same power:
//! `cargo run -p scene --example underwater_sun -- 0.6 /tmp/underwater-0.6.glb`.
//! The shipped scene's sun is 1.5 m (`builtin::underwater`'s docs say why); this writes the
//! smaller suns whose sharper caustics issue 12 asks to measure.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [side, out] = args.as_slice() else {
        eprintln!("usage: underwater_sun SIDE_METRES OUT.glb");
        return ExitCode::FAILURE;
    };
    let side: f32 = match side.parse() {
        Ok(s) if s > 0.0 && f32::is_finite(s) => s,
        _ => {
            eprintln!("the sun's side must be a positive number of metres, not {side:?}");
            return ExitCode::FAILURE;
        }
    };
    let bytes = scene::builtin::underwater_with_sun(side).to_glb();
    if let Err(e) = std::fs::write(out, &bytes) {
        eprintln!("writing {out}: {e}");
        return ExitCode::FAILURE;
    }
    println!("{out}: underwater with a {side} m sun, {} bytes", bytes.len());
    ExitCode::SUCCESS
}
