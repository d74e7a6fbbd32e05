//! WGSL shaders: the embedded `shaders/*.wgsl` table, a tiny `#import`
//! preprocessor, and naga validation whose errors point at the original file.
//!
//! A line `#import name` at top level (outside any `{ }`) inlines
//! `shaders/name.wgsl` in its place, recursively, each file at most once per
//! composed shader (so diamonds are fine). Importing a file that is still
//! being composed is a cycle error; an unknown name is an error naming the
//! importing file and line. No other `#` directives exist.
//!
//! The sources are compiled in (see `build.rs`), so binaries do not depend on
//! the working directory; editing a shader rebuilds this crate.

use std::collections::HashSet;
use std::fmt::Write as _;

use crate::context::{GpuContext, OPTIONAL_FEATURES};
use crate::error::GpuError;

mod table {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// Every embedded shader file: (name without `.wgsl`, source), sorted.
pub fn sources() -> &'static [(&'static str, &'static str)] {
    table::SHADERS
}

/// The embedded source of `shaders/{name}.wgsl`, if any.
pub fn source(name: &str) -> Option<&'static str> {
    let name = normalize(name);
    table::SHADERS.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    #[error("unknown shader {name:?}: there is no shaders/{name}.wgsl; available: {available}")]
    UnknownShader { name: String, available: String },

    #[error("{file}.wgsl:{line}: #import {name}: there is no shaders/{name}.wgsl")]
    UnknownImport { file: String, line: usize, name: String },

    #[error("import cycle: {chain}")]
    ImportCycle { chain: String },

    #[error("{file}.wgsl:{line}: {message}")]
    BadDirective { file: String, line: usize, message: String },

    /// `summary` is one line (`file.wgsl:line:col: message`); `details` is
    /// naga's excerpt of the composed source.
    #[error("WGSL parse error in shader {shader}: {summary}\n{details}")]
    Parse { shader: String, summary: String, details: String },

    #[error("WGSL validation error in shader {shader}: {summary}\n{details}")]
    Validation { shader: String, summary: String, details: String },

    #[error("shader {shader}: {message}")]
    Reflection { shader: String, message: String },
}

/// Where a line of composed source came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LineOrigin {
    /// File stem (`rng` for `shaders/rng.wgsl`).
    pub file: String,
    /// 1-based line in that file.
    pub line: usize,
}

/// A shader with its imports inlined, and for each of its lines the file and
/// line it came from.
#[derive(Clone, Debug)]
pub struct Composed {
    pub name: String,
    pub source: String,
    pub origins: Vec<LineOrigin>,
}

impl Composed {
    /// Maps a 1-based line of the composed source to `file.wgsl:line`.
    pub fn origin(&self, composed_line: usize) -> Option<&LineOrigin> {
        composed_line.checked_sub(1).and_then(|i| self.origins.get(i))
    }

    fn locate(&self, loc: Option<naga::SourceLocation>) -> String {
        match loc {
            Some(loc) => match self.origin(loc.line_number as usize) {
                Some(o) => format!("{}.wgsl:{}:{}", o.file, o.line, loc.line_position),
                None => format!("{}:{}:{}", self.name, loc.line_number, loc.line_position),
            },
            None => format!("{}.wgsl", self.name),
        }
    }
}

/// A validated naga module with its analysis.
#[derive(Debug)]
pub struct Validated {
    pub module: naga::Module,
    pub info: naga::valid::ModuleInfo,
}

fn normalize(name: &str) -> &str {
    let name = name.strip_prefix("shaders/").unwrap_or(name);
    name.strip_suffix(".wgsl").unwrap_or(name)
}

/// Composes the embedded shader `name` (`"sampling"` or
/// `"sampling.wgsl"`) into one WGSL source.
pub fn compose(name: &str) -> Result<String, ShaderError> {
    compose_from(table::SHADERS, name).map(|c| c.source)
}

/// Composes `name` from an explicit table of (name, source): the
/// preprocessor without the embedded files, for tests and tools.
pub fn compose_from(table: &[(&str, &str)], name: &str) -> Result<Composed, ShaderError> {
    let name = normalize(name);
    let mut c = Composer {
        table,
        done: HashSet::new(),
        stack: Vec::new(),
        out: Composed { name: name.to_owned(), source: String::new(), origins: Vec::new() },
    };
    c.visit(name, None)?;
    Ok(c.out)
}

struct Composer<'t> {
    table: &'t [(&'t str, &'t str)],
    done: HashSet<String>,
    stack: Vec<String>,
    out: Composed,
}

impl<'t> Composer<'t> {
    fn lookup(&self, name: &str) -> Option<&'t str> {
        let table: &'t [(&'t str, &'t str)] = self.table;
        table.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
    }

    fn push_line(&mut self, text: &str, file: &str, line: usize) {
        self.out.source.push_str(text);
        self.out.source.push('\n');
        self.out.origins.push(LineOrigin { file: file.to_owned(), line });
    }

    fn visit(&mut self, name: &str, importer: Option<(&str, usize)>) -> Result<(), ShaderError> {
        if let Some(pos) = self.stack.iter().position(|n| n == name) {
            let mut chain: Vec<&str> = self.stack[pos..].iter().map(String::as_str).collect();
            chain.push(name);
            return Err(ShaderError::ImportCycle { chain: chain.join(" -> ") });
        }
        if self.done.contains(name) {
            return Ok(());
        }
        let Some(source) = self.lookup(name) else {
            return Err(match importer {
                Some((file, line)) => {
                    ShaderError::UnknownImport { file: file.to_owned(), line, name: name.to_owned() }
                }
                None => ShaderError::UnknownShader {
                    name: name.to_owned(),
                    available: self.table.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
                },
            });
        };
        self.stack.push(name.to_owned());
        let mut scan = Scanner::default();
        for (i, text) in source.lines().enumerate() {
            let line = i + 1;
            let trimmed = text.trim_start();
            if scan.block_comments == 0 && trimmed.starts_with('#') {
                let import = parse_import(trimmed).map_err(|message| ShaderError::BadDirective {
                    file: name.to_owned(),
                    line,
                    message,
                })?;
                if scan.depth != 0 {
                    return Err(ShaderError::BadDirective {
                        file: name.to_owned(),
                        line,
                        message: format!("#import {import} must be at top level, not inside {{ }}"),
                    });
                }
                let import = normalize(import).to_owned();
                if self.stack.contains(&import) || !self.done.contains(&import) {
                    self.push_line(&format!("// ---- begin {import}.wgsl ----"), name, line);
                    self.visit(&import, Some((name, line)))?;
                    self.push_line(&format!("// ---- end {import}.wgsl ----"), name, line);
                }
                continue;
            }
            scan.feed(text);
            self.push_line(text, name, line);
        }
        self.stack.pop();
        self.done.insert(name.to_owned());
        Ok(())
    }
}

/// `#import name` (optionally followed by a `//` comment) -> `name`.
fn parse_import(line: &str) -> Result<&str, String> {
    let Some(rest) = line.strip_prefix("#import") else {
        return Err(format!(
            "unknown directive {:?}; only `#import name` exists",
            line.split_whitespace().next().unwrap_or(line)
        ));
    };
    let rest = rest.split("//").next().unwrap_or("");
    if !rest.starts_with(char::is_whitespace) {
        return Err("expected `#import name`".into());
    }
    let mut words = rest.split_whitespace();
    match (words.next(), words.next()) {
        (Some(name), None) if name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.') => {
            Ok(name)
        }
        _ => Err(format!("expected `#import name`, found {:?}", line.trim())),
    }
}

/// Brace depth and block-comment nesting across lines (WGSL has no string
/// literals, and its block comments nest).
#[derive(Default)]
struct Scanner {
    depth: i64,
    block_comments: u32,
}

impl Scanner {
    fn feed(&mut self, line: &str) {
        let b = line.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let two = (b[i], b.get(i + 1).copied().unwrap_or(0));
            if self.block_comments > 0 {
                match two {
                    (b'*', b'/') => {
                        self.block_comments -= 1;
                        i += 2;
                    }
                    (b'/', b'*') => {
                        self.block_comments += 1;
                        i += 2;
                    }
                    _ => i += 1,
                }
                continue;
            }
            match two {
                (b'/', b'/') => return,
                (b'/', b'*') => {
                    self.block_comments += 1;
                    i += 2;
                    continue;
                }
                (b'{', _) => self.depth += 1,
                (b'}', _) => self.depth -= 1,
                _ => {}
            }
            i += 1;
        }
    }
}

/// Naga capabilities for validating without a device: those of every
/// optional feature the context requests (all granted on lavapipe and on
/// current desktop GPUs). [`module`] validates against the real device.
pub fn default_capabilities() -> naga::valid::Capabilities {
    wgpu_naga_bridge::features_to_naga_capabilities(OPTIONAL_FEATURES, wgpu::DownlevelFlags::all())
}

/// Parses and validates WGSL `source` with [`default_capabilities`]. Error
/// locations refer to `source` itself; prefer [`validate_shader`] for
/// embedded shaders, whose errors point at the original file.
pub fn validate(source: &str) -> Result<Validated, ShaderError> {
    let composed = Composed { name: "<source>".into(), source: source.to_owned(), origins: Vec::new() };
    validate_composed(&composed, default_capabilities())
}

/// Composes and validates the embedded shader `name` with
/// [`default_capabilities`].
pub fn validate_shader(name: &str) -> Result<(Composed, Validated), ShaderError> {
    let composed = compose_from(table::SHADERS, name)?;
    let validated = validate_composed(&composed, default_capabilities())?;
    Ok((composed, validated))
}

/// Validates composed source with the given capabilities; errors carry
/// naga's excerpt and the original `file.wgsl:line:col`.
pub fn validate_composed(
    composed: &Composed,
    capabilities: naga::valid::Capabilities,
) -> Result<Validated, ShaderError> {
    let src = &composed.source;
    let module = naga::front::wgsl::parse_str(src).map_err(|e| ShaderError::Parse {
        shader: composed.name.clone(),
        summary: format!("{}: {}", composed.locate(e.location(src)), e.message()),
        details: with_origin_note(e.emit_to_string_with_path(src, &composed.name), composed, e.location(src)),
    })?;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities)
        .validate(&module)
        .map_err(|e| {
            let mut summary = format!("{}: {}", composed.locate(e.location(src)), e.as_inner());
            // The inner error's source chain often holds the actual reason.
            let mut cause = std::error::Error::source(e.as_inner());
            while let Some(c) = cause {
                let _ = write!(summary, ": {c}");
                cause = c.source();
            }
            ShaderError::Validation {
                shader: composed.name.clone(),
                summary,
                details: with_origin_note(
                    e.emit_to_string_with_path(src, &composed.name),
                    composed,
                    e.location(src),
                ),
            }
        })?;
    Ok(Validated { module, info })
}

fn with_origin_note(pretty: String, composed: &Composed, loc: Option<naga::SourceLocation>) -> String {
    let mut pretty = pretty.trim_end().to_owned();
    if let Some(o) = loc.and_then(|l| composed.origin(l.line_number as usize)) {
        let line = loc.map_or(0, |l| l.line_number);
        let _ = write!(
            pretty,
            "\n  = note: line {line} of the composed {} is shaders/{}.wgsl:{}",
            composed.name, o.file, o.line
        );
    }
    pretty
}

/// Composes the embedded shader `name`, validates it with naga against the
/// device's capabilities (pretty errors with file context), then creates the
/// wgpu module inside an error scope.
///
/// With `VOXGUIDE_SHADER_DIR` set, the shaders are read from that folder instead (each file the
/// table lists; the embedded source where the folder lacks one): shader experiments without a
/// rebuild. The revision a result records then does not describe the shaders that ran, so
/// every use warns.
pub fn module(ctx: &GpuContext, name: &str) -> Result<wgpu::ShaderModule, GpuError> {
    let composed = match std::env::var_os("VOXGUIDE_SHADER_DIR") {
        Some(dir) => {
            log::warn!(
                "shader {name} from {} (VOXGUIDE_SHADER_DIR), not the embedded one",
                dir.to_string_lossy()
            );
            compose_from(&disk_table(std::path::Path::new(&dir)), name)?
        }
        None => compose_from(table::SHADERS, name)?,
    };
    module_from_composed(ctx, &composed)
}

/// The shader table with each file read from `dir` where it exists there. The sources are
/// leaked: a development switch, a few KB per pipeline.
fn disk_table(dir: &std::path::Path) -> Vec<(&'static str, &'static str)> {
    table::SHADERS
        .iter()
        .map(|&(n, embedded)| match std::fs::read_to_string(dir.join(format!("{n}.wgsl"))) {
            Ok(s) => (n, &*Box::leak(s.into_boxed_str())),
            Err(_) => (n, embedded),
        })
        .collect()
}

/// Like [`module`] for an already composed (possibly edited) source.
pub fn module_from_composed(ctx: &GpuContext, composed: &Composed) -> Result<wgpu::ShaderModule, GpuError> {
    validate_composed(composed, ctx.naga_capabilities())?;
    ctx.with_validation(|| {
        let desc = wgpu::ShaderModuleDescriptor {
            label: Some(&composed.name),
            source: wgpu::ShaderSource::Wgsl(composed.source.as_str().into()),
        };
        ctx.device.create_shader_module(desc)
    })
}

/// Compute pipelines for `(module, entry point)` pairs under one explicit pipeline layout of
/// `bind_group_layouts`: for a pass whose pipelines share their bind groups, which derived
/// layouts (`layout: None`) cannot do. Call it inside `ctx.with_validation`.
pub fn compute_pipelines<const N: usize>(
    ctx: &GpuContext,
    label: &str,
    bind_group_layouts: &[&wgpu::BindGroupLayout],
    entries: [(&wgpu::ShaderModule, &str); N],
) -> [wgpu::ComputePipeline; N] {
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = bind_group_layouts.iter().map(|&l| Some(l)).collect();
    let layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    });
    entries.map(|(module, entry)| {
        ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&layout),
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    })
}

/// A compute pipeline for `entry_point` of the embedded shader `name`, with
/// the bind group layouts derived from the shader (`layout: None`); get them
/// with `pipeline.get_bind_group_layout(group)`.
pub fn compute_pipeline(
    ctx: &GpuContext,
    name: &str,
    entry_point: &str,
) -> Result<wgpu::ComputePipeline, GpuError> {
    let module = module(ctx, name)?;
    let label = format!("{}::{entry_point}", normalize(name));
    ctx.with_validation(|| {
        ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&label),
            layout: None,
            module: &module,
            entry_point: Some(entry_point),
            compilation_options: Default::default(),
            cache: None,
        })
    })
}
