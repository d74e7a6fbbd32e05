//! The layout helper on an example camera uniform: a correct Rust twin
//! passes, and twins that ignore WGSL's vec3 alignment are caught.

use bytemuck::{Pod, Zeroable};
use gpu::layout::{self, wgsl_struct_layout};

const CAMERA_WGSL: &str = "
struct CameraUniform {
    origin: vec3f,      // offset 0, align 16
    fov_y: f32,         // fits in origin's padding: offset 12
    right: vec3f,       // offset 16
    aspect: f32,        // 28
    up: vec3f,          // 32
    frame: u32,         // 44
    forward: vec3f,     // 48; struct size rounds up to 64
}
";

/// Correct twin: every vec3 is followed by a scalar filling its padding,
/// and the trailing vec3 gets explicit padding.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct CameraUniform {
    origin: [f32; 3],
    fov_y: f32,
    right: [f32; 3],
    aspect: f32,
    up: [f32; 3],
    frame: u32,
    forward: [f32; 3],
    _pad: f32,
}

/// Wrong twin: vec3s packed like Rust arrays (no 16-byte alignment).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct PackedVec3s {
    a: [f32; 3],
    b: [f32; 3],
}

#[test]
fn reflects_offsets_and_size() {
    let l = wgsl_struct_layout(CAMERA_WGSL, "CameraUniform").unwrap();
    let (size, offsets) = l.offsets();
    assert_eq!(size, 64);
    let expect = [
        ("origin", 0),
        ("fov_y", 12),
        ("right", 16),
        ("aspect", 28),
        ("up", 32),
        ("frame", 44),
        ("forward", 48),
    ];
    let got: Vec<(&str, u32)> = offsets.iter().map(|(n, o)| (n.as_str(), *o)).collect();
    assert_eq!(got, expect);
    assert_eq!(l.align, 16);
}

#[test]
fn correct_twin_matches() {
    // The trailing WGSL padding is not a member: compare the members that
    // exist and the total size.
    let rust = gpu::rust_layout!(CameraUniform { origin, fov_y, right, aspect, up, frame, forward });
    let wgsl = wgsl_struct_layout(CAMERA_WGSL, "CameraUniform").unwrap();
    layout::compare(&wgsl, &rust).unwrap();
    gpu::assert_wgsl_layout!(
        wgsl_struct_layout(CAMERA_WGSL, "CameraUniform"),
        CameraUniform { origin, fov_y, right, aspect, up, frame, forward }
    );
}

#[test]
fn vec3_padding_mismatch_is_detected() {
    let wgsl = wgsl_struct_layout("struct PackedVec3s { a: vec3f, b: vec3f }", "PackedVec3s").unwrap();
    assert_eq!(wgsl.offsets(), (32, vec![("a".into(), 0), ("b".into(), 16)]));
    let rust = gpu::rust_layout!(PackedVec3s { a, b });
    let err = layout::compare(&wgsl, &rust).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("size: WGSL 32 bytes, Rust 24 bytes"), "{msg}");
    assert!(msg.contains("b: offset WGSL 16, Rust 12"), "{msg}");
}

#[test]
#[should_panic(expected = "offset WGSL 16, Rust 12")]
fn assert_macro_panics_on_mismatch() {
    gpu::assert_wgsl_layout!(
        wgsl_struct_layout("struct PackedVec3s { a: vec3f, b: vec3f }", "PackedVec3s"),
        PackedVec3s { a, b }
    );
}

#[test]
fn renamed_missing_and_extra_members() {
    #[repr(C)]
    #[derive(Clone, Copy, Pod, Zeroable)]
    struct Two {
        first: u32,
        second: u32,
    }
    let wgsl = wgsl_struct_layout("struct T { first: u32, other: u32 }", "T").unwrap();
    layout::compare(&wgsl, &gpu::rust_layout!(Two { first, second as "other" })).unwrap();
    let e = layout::compare(&wgsl, &gpu::rust_layout!(Two { first })).unwrap_err();
    assert!(e.to_string().contains("other (offset 4) is not listed"), "{e}");
    let one = wgsl_struct_layout("struct T { first: u32, _p: u32 }", "T").unwrap();
    let e = layout::compare(&one, &gpu::rust_layout!(Two { first, second })).unwrap_err();
    assert!(e.to_string().contains("member 1: WGSL _p, Rust second"), "{e}");
}

#[test]
fn missing_struct_lists_declared_ones() {
    let e = wgsl_struct_layout(CAMERA_WGSL, "Nope").unwrap_err();
    assert!(e.to_string().contains("CameraUniform"), "{e}");
}

#[test]
fn embedded_shader_struct() {
    // Struct from an embedded shader, composed with its imports.
    let l = layout::shader_struct_layout("test_sampling", "TestParams").unwrap();
    assert_eq!(l.offsets().0, 16);
}

/// Constants shared by Rust and WGSL, read back through naga: the platform's own twins
/// (`gpu::sampling` of `constants.wgsl`) agree bit for bit, and a wrong or missing one is
/// reported by name.
#[test]
fn shared_constants_are_read_through_naga() {
    use gpu::layout::{WgslConst, constant_mismatches, shader_constant};
    let twins: Vec<(&str, &str, WgslConst)> =
        gpu::sampling::WGSL_CONSTANTS.into_iter().map(|(name, v)| ("constants", name, v.into())).collect();
    assert_eq!(constant_mismatches(&twins), Vec::<String>::new());
    let wrong =
        constant_mismatches(&[("constants", "PI", 3.0f32.into()), ("constants", "NOPE", 1u32.into())]);
    assert_eq!(wrong.len(), 2, "{wrong:?}");
    assert!(wrong[0].contains("PI") && wrong[1].contains("NOPE"), "{wrong:?}");
    assert_eq!(shader_constant("constants", "PI").unwrap(), WgslConst::F32(std::f32::consts::PI));
}
