//! Embeds the revision of the source this binary is built from as `VOXGUIDE_REVISION`: the
//! commit (12 hex digits), and for a tree with uncommitted changes `-dirty-` and a fingerprint
//! of those changes, so that two different dirty builds do not claim to be the same code. A
//! reference records it, and a resume by another revision is refused, so it must describe the
//! binary that runs, not whatever the work tree holds when it runs. Outside git: `unknown`.
//!
//! `results/` and Markdown files do not count as changes: the program writes the former, and
//! neither is compiled.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Pathspec of what counts as the program's source.
const SOURCE: &[&str] = &[".", ":(exclude)results", ":(exclude)*.md"];

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest.join("..").canonicalize().unwrap_or_else(|_| manifest.join(".."));
    let revision = match git(&root, &["rev-parse", "--short=12", "HEAD"]) {
        Some(commit) => {
            rerun_on_git_changes(&root);
            match dirty_fingerprint(&root) {
                Some(f) => format!("{}-dirty-{f:08x}", String::from_utf8_lossy(&commit).trim()),
                None => String::from_utf8_lossy(&commit).trim().to_string(),
            }
        }
        None => "unknown".to_string(),
    };
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-env=VOXGUIDE_REVISION={revision}");
}

/// Stdout of a successful `git -C root ARGS`; `--no-optional-locks` so that asking never
/// rewrites the index (which would make the next build rerun this script).
fn git(root: &Path, args: &[&str]) -> Option<Vec<u8>> {
    let out = Command::new("git").arg("--no-optional-locks").arg("-C").arg(root).args(args).output().ok()?;
    out.status.success().then_some(out.stdout)
}

/// Reruns the script when the commit, the index or any tracked source changes: HEAD, the ref
/// it names (loose or packed), the index, and every top-level tracked entry but `results/`.
fn rerun_on_git_changes(root: &Path) {
    let text = |args: &[&str]| git(root, args).map(|o| String::from_utf8_lossy(&o).trim().to_string());
    let mut watch: Vec<PathBuf> = Vec::new();
    let head_ref = text(&["rev-parse", "--symbolic-full-name", "HEAD"]).filter(|r| r.starts_with("refs/"));
    for p in ["HEAD", "index", "packed-refs"].into_iter().map(str::to_string).chain(head_ref) {
        if let Some(path) = text(&["rev-parse", "--git-path", &p]) {
            watch.push(root.join(path));
        }
    }
    let top = text(&["ls-tree", "--name-only", "HEAD"]).unwrap_or_default();
    watch.extend(top.lines().filter(|e| *e != "results" && !e.ends_with(".md")).map(|e| root.join(e)));
    // A watched path that does not exist would rerun the script on every build.
    for p in watch.iter().filter(|p| p.exists()) {
        println!("cargo:rerun-if-changed={}", p.display());
    }
}

/// FNV-1a of the uncommitted changes to the source (the diff against HEAD, then each
/// untracked, not ignored file's name and bytes); `None` when there are none.
fn dirty_fingerprint(root: &Path) -> Option<u32> {
    let args =
        |pre: &[&'static str]| pre.iter().chain(["--"].iter()).chain(SOURCE).copied().collect::<Vec<_>>();
    let diff = git(root, &args(&["diff", "HEAD", "--binary", "--no-ext-diff", "--no-color"]))?;
    let untracked = git(root, &args(&["ls-files", "--others", "--exclude-standard", "-z"]))?;
    if diff.is_empty() && untracked.is_empty() {
        return None;
    }
    let mut hash = Fnv::default();
    hash.add(&diff);
    for name in untracked.split(|&b| b == 0).filter(|n| !n.is_empty()) {
        hash.add(name);
        hash.add(&std::fs::read(root.join(String::from_utf8_lossy(name).as_ref())).unwrap_or_default());
    }
    Some(hash.0 as u32 ^ (hash.0 >> 32) as u32)
}

/// 64-bit FNV-1a: stable across Rust versions, unlike `std`'s hasher.
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn add(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}
