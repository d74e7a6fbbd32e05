//! Struct layouts of WGSL, reflected by naga, and their comparison with the
//! `#[repr(C)]` + `Pod` Rust twins that are copied byte for byte into GPU
//! buffers. Every struct shared with WGSL gets a test:
//!
//! ```ignore
//! gpu::assert_wgsl_layout!(gpu::layout::shader_struct_layout("camera", "Camera"),
//!     CameraUniform { origin, fov_y, right, up });
//! ```
//!
//! WGSL's alignment rules (a `vec3f` aligns to 16 bytes, a struct's size is
//! rounded up to its alignment) differ from Rust's, so a twin that "looks
//! right" can silently be shifted; this catches it.

use std::fmt;

use crate::shader::{self, ShaderError};

/// Size and member offsets of a WGSL struct, as naga lays it out for
/// storage / uniform buffers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StructLayout {
    pub name: String,
    /// Size including trailing padding: the array stride of `array<Name>`.
    pub size: u32,
    pub align: u32,
    pub members: Vec<MemberLayout>,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemberLayout {
    pub name: String,
    pub offset: u32,
    /// Size of the member's type (without padding after it).
    pub size: u32,
}

impl StructLayout {
    /// `(size, [(member name, offset)])`.
    pub fn offsets(&self) -> (u32, Vec<(String, u32)>) {
        (self.size, self.members.iter().map(|m| (m.name.clone(), m.offset)).collect())
    }
}

/// The layout of struct `struct_name` declared in WGSL `source` (which must
/// parse; it need not have entry points).
pub fn wgsl_struct_layout(source: &str, struct_name: &str) -> Result<StructLayout, ShaderError> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| ShaderError::Parse {
        shader: "<layout source>".into(),
        summary: e.message().to_owned(),
        details: e.emit_to_string(source),
    })?;
    layout_in_module(&module, struct_name, "<layout source>")
}

/// The layout of struct `struct_name` in the embedded shader `shader`
/// (composed with its imports).
pub fn shader_struct_layout(shader: &str, struct_name: &str) -> Result<StructLayout, ShaderError> {
    let composed = shader::compose_from(shader::sources(), shader)?;
    let validated = shader::validate_composed(&composed, shader::default_capabilities())?;
    layout_in_module(&validated.module, struct_name, &composed.name)
}

/// A module-scope WGSL `const` as naga evaluated it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WgslConst {
    U32(u32),
    I32(i32),
    F32(f32),
}

impl WgslConst {
    /// Equal to a Rust twin bit for bit (so `0.1` in WGSL and Rust, or `-0.0`, compare exactly).
    pub fn same_bits(self, rust: WgslConst) -> bool {
        match (self, rust) {
            (WgslConst::U32(a), WgslConst::U32(b)) => a == b,
            (WgslConst::I32(a), WgslConst::I32(b)) => a == b,
            (WgslConst::F32(a), WgslConst::F32(b)) => a.to_bits() == b.to_bits(),
            _ => false,
        }
    }
}

impl From<u32> for WgslConst {
    fn from(v: u32) -> Self {
        WgslConst::U32(v)
    }
}
impl From<i32> for WgslConst {
    fn from(v: i32) -> Self {
        WgslConst::I32(v)
    }
}
impl From<f32> for WgslConst {
    fn from(v: f32) -> Self {
        WgslConst::F32(v)
    }
}

/// The value of `const name` in the embedded shader `shader` (composed with its imports), as
/// naga's constant evaluation gives it: the one way to read a constant shared with Rust, so a
/// twin is checked against what the GPU compiles, not against a line of text.
pub fn shader_constant(shader: &str, name: &str) -> Result<WgslConst, ShaderError> {
    let composed = shader::compose_from(shader::sources(), shader)?;
    let validated = shader::validate_composed(&composed, shader::default_capabilities())?;
    let m = &validated.module;
    let fail = |message: String| ShaderError::Reflection { shader: composed.name.clone(), message };
    let (_, c) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .ok_or_else(|| fail(format!("no const {name}")))?;
    match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(x)) => Ok(WgslConst::U32(x)),
        naga::Expression::Literal(naga::Literal::I32(x)) => Ok(WgslConst::I32(x)),
        naga::Expression::Literal(naga::Literal::F32(x)) => Ok(WgslConst::F32(x)),
        ref e => Err(fail(format!("const {name} is not a u32, i32 or f32 scalar: {e:?}"))),
    }
}

/// Every `(shader, name, Rust value)` of `twins` against the compiled WGSL; the mismatches, one
/// line each (empty when all agree).
pub fn constant_mismatches(twins: &[(&str, &str, WgslConst)]) -> Vec<String> {
    twins
        .iter()
        .filter_map(|&(shader, name, rust)| match shader_constant(shader, name) {
            Ok(w) if w.same_bits(rust) => None,
            Ok(w) => Some(format!("{shader}.wgsl {name} = {w:?}, Rust {rust:?}")),
            Err(e) => Some(e.to_string()),
        })
        .collect()
}

/// The layout of struct `struct_name` in a parsed naga module.
pub fn layout_in_module(
    module: &naga::Module,
    struct_name: &str,
    shader_name: &str,
) -> Result<StructLayout, ShaderError> {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).map_err(|e| ShaderError::Reflection {
        shader: shader_name.to_owned(),
        message: format!("layout failed: {e}"),
    })?;
    let mut structs = Vec::new();
    for (handle, ty) in module.types.iter() {
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            continue;
        };
        let name = ty.name.as_deref().unwrap_or("");
        if name != struct_name {
            structs.push(name.to_owned());
            continue;
        }
        let align = layouter[handle].alignment * 1;
        return Ok(StructLayout {
            name: name.to_owned(),
            size: *span,
            align,
            members: members
                .iter()
                .map(|m| MemberLayout {
                    name: m.name.clone().unwrap_or_default(),
                    offset: m.offset,
                    size: layouter[m.ty].size,
                })
                .collect(),
        });
    }
    Err(ShaderError::Reflection {
        shader: shader_name.to_owned(),
        message: format!("no struct {struct_name:?}; structs declared: {}", structs.join(", ")),
    })
}

/// Layout of a Rust struct, built by [`rust_layout!`](crate::rust_layout).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RustLayout {
    pub name: &'static str,
    pub size: usize,
    /// (WGSL member name, offset, size) per listed field.
    pub members: Vec<(&'static str, usize, usize)>,
}

/// The size of the field that `f` projects to (used by `rust_layout!`).
pub fn field_size<T, F>(_f: impl Fn(&T) -> &F) -> usize {
    std::mem::size_of::<F>()
}

/// Every difference between a WGSL struct and its Rust twin.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LayoutMismatch {
    pub wgsl: String,
    pub rust: &'static str,
    pub problems: Vec<String>,
}

impl fmt::Display for LayoutMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "layout of Rust {} differs from WGSL {}: {}",
            self.rust,
            self.wgsl,
            self.problems.join("; ")
        )
    }
}

impl std::error::Error for LayoutMismatch {}

/// Checks that `rust` has the WGSL struct's size and, member by member in
/// declaration order, the same names, offsets and sizes. The Rust side must
/// list every WGSL member (padding members included).
pub fn compare(wgsl: &StructLayout, rust: &RustLayout) -> Result<(), LayoutMismatch> {
    let mut problems = Vec::new();
    if wgsl.size as usize != rust.size {
        problems.push(format!("size: WGSL {} bytes, Rust {} bytes", wgsl.size, rust.size));
    }
    for (i, w) in wgsl.members.iter().enumerate() {
        match rust.members.get(i) {
            None => problems
                .push(format!("WGSL member {} (offset {}) is not listed on the Rust side", w.name, w.offset)),
            Some(&(name, offset, size)) => {
                if name != w.name {
                    problems.push(format!(
                        "member {i}: WGSL {}, Rust {name} (list the fields in WGSL order)",
                        w.name
                    ));
                }
                if offset != w.offset as usize {
                    problems.push(format!("{}: offset WGSL {}, Rust {offset}", w.name, w.offset));
                }
                if size != w.size as usize {
                    problems.push(format!("{}: size WGSL {}, Rust {size}", w.name, w.size));
                }
            }
        }
    }
    for &(name, offset, _) in rust.members.iter().skip(wgsl.members.len()) {
        problems.push(format!("Rust field {name} (offset {offset}) has no WGSL member"));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(LayoutMismatch { wgsl: wgsl.name.clone(), rust: rust.name, problems })
    }
}

/// The layout of a Rust struct: `rust_layout!(Type { a, b, c })`, fields in
/// WGSL order; `field as "wgsl_name"` when the names differ.
#[macro_export]
macro_rules! rust_layout {
    ($ty:ty { $($field:ident $(as $wgsl:literal)?),* $(,)? }) => {
        $crate::layout::RustLayout {
            name: stringify!($ty),
            size: ::core::mem::size_of::<$ty>(),
            members: vec![$((
                $crate::rust_layout!(@name $field $($wgsl)?),
                ::core::mem::offset_of!($ty, $field),
                $crate::layout::field_size(|s: &$ty| &s.$field),
            )),*],
        }
    };
    (@name $field:ident) => { stringify!($field) };
    (@name $field:ident $wgsl:literal) => { $wgsl };
}

/// Panics with every difference unless the Rust struct matches the WGSL one:
/// `assert_wgsl_layout!(layout_result, Type { a, b, c })` where
/// `layout_result` is a `Result<StructLayout, ShaderError>` (e.g. from
/// [`shader_struct_layout`] or [`wgsl_struct_layout`]).
#[macro_export]
macro_rules! assert_wgsl_layout {
    ($wgsl:expr, $ty:ty { $($rest:tt)* }) => {{
        let wgsl: $crate::layout::StructLayout = match $wgsl {
            Ok(l) => l,
            Err(e) => panic!("{e}"),
        };
        let rust = $crate::rust_layout!($ty { $($rest)* });
        if let Err(e) = $crate::layout::compare(&wgsl, &rust) {
            panic!("{e}");
        }
    }};
}
