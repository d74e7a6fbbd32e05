//! CPU-only tests of the WGSL infrastructure: every embedded shader (the test kernels
//! of `shaders/tests` included) composes and validates, and the `#import` preprocessor's rules.

use gpu::shader::{self, ShaderError};

#[test]
fn every_shader_composes_and_validates() {
    let names: Vec<&str> = shader::sources().iter().map(|(n, _)| *n).collect();
    for required in ["constants", "rng", "sampling", "test_sampling"] {
        assert!(names.contains(&required), "{required}.wgsl is not embedded: {names:?}");
    }
    // These tests run with the `testing` feature, so every test kernel in shaders/tests is
    // embedded, and so composed and validated below.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders/tests");
    let mut kernels = 0;
    for entry in std::fs::read_dir(&dir).unwrap().flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let stem = path.file_stem().unwrap().to_str().unwrap();
            assert!(names.contains(&stem), "{} is not embedded: {names:?}", path.display());
            kernels += 1;
        }
    }
    assert!(kernels >= 5, "{kernels} test kernels in {}", dir.display());
    let mut failures = Vec::new();
    for name in &names {
        match shader::validate_shader(name) {
            Ok((composed, v)) => {
                assert!(!composed.source.contains("#import"), "{name}: import left over");
                assert_eq!(composed.source.lines().count(), composed.origins.len());
                // Modules without entry points (libraries) are fine.
                let _ = v.module.entry_points.len();
            }
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    assert!(failures.is_empty(), "shaders failed:\n{}", failures.join("\n\n"));
}

#[test]
fn test_kernel_has_its_entry_points() {
    let (_, v) = shader::validate_shader("test_sampling.wgsl").unwrap();
    let eps: Vec<&str> = v.module.entry_points.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(eps, ["twins", "chi_samples"]);
}

#[test]
fn compose_dedupes_diamond_imports() {
    let table = [
        ("main", "#import a\n#import b\nfn main_fn() -> f32 { return a() + b(); }\n"),
        ("a", "#import base\nfn a() -> f32 { return base(); }\n"),
        ("b", "#import base // a comment\n#import a\nfn b() -> f32 { return base(); }\n"),
        ("base", "fn base() -> f32 { return 1.0; }\n"),
    ];
    let c = shader::compose_from(&table, "main").unwrap();
    assert_eq!(c.source.matches("fn base()").count(), 1, "{}", c.source);
    assert_eq!(c.source.matches("fn a()").count(), 1, "{}", c.source);
    // Depth-first: base, a, b, then main's own code.
    let pos = |s: &str| c.source.find(s).unwrap();
    assert!(pos("fn base()") < pos("fn a()"));
    assert!(pos("fn a()") < pos("fn b()"));
    assert!(pos("fn b()") < pos("fn main_fn()"));
    shader::validate(&c.source).expect("composed diamond validates");
    // Line origins point back at the files.
    let line = c.source.lines().position(|l| l.starts_with("fn b()")).unwrap() + 1;
    let o = c.origin(line).unwrap();
    assert_eq!((o.file.as_str(), o.line), ("b", 3));
}

#[test]
fn compose_accepts_wgsl_suffix() {
    let table = [("x", "#import y.wgsl\n"), ("y", "const Y: u32 = 1u;\n")];
    let c = shader::compose_from(&table, "x.wgsl").unwrap();
    assert!(c.source.contains("const Y"));
}

#[test]
fn unknown_import_names_file_and_line() {
    let table = [("main", "// hi\n#import nope\n")];
    let e = shader::compose_from(&table, "main").unwrap_err();
    assert!(
        matches!(&e, ShaderError::UnknownImport { file, line: 2, name } if file == "main" && name == "nope"),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.contains("main.wgsl:2") && msg.contains("shaders/nope.wgsl"), "{msg}");
}

#[test]
fn unknown_shader_lists_available() {
    let e = shader::compose("no_such_shader").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("no_such_shader") && msg.contains("rng"), "{msg}");
}

#[test]
fn import_cycle_is_an_error() {
    let table =
        [("a", "#import b\nfn a() {}\n"), ("b", "#import c\nfn b() {}\n"), ("c", "#import a\nfn c() {}\n")];
    let e = shader::compose_from(&table, "a").unwrap_err();
    match &e {
        ShaderError::ImportCycle { chain } => assert_eq!(chain, "a -> b -> c -> a"),
        other => panic!("expected a cycle, got {other:?}"),
    }
    let self_import = [("s", "#import s\n")];
    assert!(matches!(shader::compose_from(&self_import, "s"), Err(ShaderError::ImportCycle { .. })));
}

#[test]
fn import_must_be_top_level_and_well_formed() {
    let nested = [("m", "fn f() {\n#import x\n}\n"), ("x", "")];
    let e = shader::compose_from(&nested, "m").unwrap_err();
    assert!(matches!(e, ShaderError::BadDirective { line: 2, .. }), "{e:?}");

    let bad = [("m", "#include x\n")];
    assert!(matches!(shader::compose_from(&bad, "m"), Err(ShaderError::BadDirective { .. })));
    let two = [("m", "#import x y\n")];
    assert!(matches!(shader::compose_from(&two, "m"), Err(ShaderError::BadDirective { .. })));
    // Inside a block comment, `#import` is just text; braces in comments
    // do not count.
    let commented = [("m", "/* {\n#import nope\n*/\n// {\n#import x\n"), ("x", "const X: i32 = 1;\n")];
    let c = shader::compose_from(&commented, "m").unwrap();
    assert!(c.source.contains("const X"));
}

#[test]
fn errors_point_at_the_original_file() {
    let table = [
        ("main", "#import lib\nfn main_fn() -> f32 { return lib_fn(); }\n"),
        ("lib", "// line 1\n// line 2\nfn lib_fn() -> f32 { return undefined_thing; }\n"),
    ];
    let c = shader::compose_from(&table, "main").unwrap();
    let e = shader::validate_composed(&c, shader::default_capabilities()).unwrap_err();
    let msg = e.to_string();
    eprintln!("{msg}");
    let first = msg.lines().next().unwrap();
    assert!(first.contains("lib.wgsl:3:"), "{msg}");
    assert!(msg.contains("undefined_thing"), "{msg}");

    // A validation (not parse) error: wrong return type.
    let table = [("v", "fn f() -> u32 { return 1.0; }\n")];
    let c = shader::compose_from(&table, "v").unwrap();
    let e = shader::validate_composed(&c, shader::default_capabilities()).unwrap_err();
    assert!(e.to_string().lines().next().unwrap().contains("v.wgsl:1"), "{e}");
}
