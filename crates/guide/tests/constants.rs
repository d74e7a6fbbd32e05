//! Every constant shared by Rust and WGSL, read from the compiled shaders through naga
//! (`gpu::layout::constant_mismatches`: the evaluated value, bit for bit, not a line of text).
//! The guide crate sees every crate below it, so the whole list lives here; a constant that is
//! added to one side must be added to this list (ARCHITECTURE.md § 5).
//!
//! Not plain scalar constants, so checked another way: `TRI_BOX_NORMAL_EPS` (its type is the
//! `tb_real` alias, swapped between f32 and f64 as a line by `guide::voxelize`, checked by
//! `f64_variant_differs_in_the_precision_line` in voxelize_precision.rs); the struct layouts
//! (`assert_wgsl_layout!` in each crate's layout tests). WGSL-only tuning constants without a
//! Rust twin (voxelize.wgsl's `QUAD_MARGIN`, `FOOT_MARGIN`, `PLANE_KAPPA`, `DEPTH_SLACK*`) are
//! not listed.

use gpu::layout::{WgslConst, constant_mismatches};
use guide::inject::Counter;
use record::Curve;

/// `(shader, WGSL name, Rust value)` for every shared constant.
fn twins() -> Vec<(&'static str, &'static str, WgslConst)> {
    use record::bins as b;
    let mut t: Vec<(&'static str, &'static str, WgslConst)> = vec![
        // Voxel tag bits (voxel::tags) and the voxelizer's triangle flag.
        ("voxelize", "TAG_OCCUPIED", voxel::OCCUPIED.into()),
        ("voxelize", "TAG_EMITTER", voxel::EMITTER.into()),
        ("inject", "TAG_LIT", voxel::LIT.into()),
        ("inject", "TAG_CAUSTIC", voxel::CAUSTIC.into()),
        ("voxelize", "VOX_TRI_EMISSIVE", guide::voxelize::VOX_TRI_EMISSIVE.into()),
        // The injection counters (indices into the counter buffer).
        ("inject", "COUNT_LIT_TEXELS", (Counter::LitTexels as u32).into()),
        ("inject", "COUNT_DIELECTRIC_TEXELS", (Counter::DielectricTexels as u32).into()),
        ("inject", "COUNT_CAUSTIC_DEPOSITS", (Counter::CausticDeposits as u32).into()),
        ("inject", "COUNT_CAUSTIC_LOST", (Counter::CausticLost as u32).into()),
        // RSM texel encoding.
        ("rsm_common", "RSM_VALID", guide::rsm::RSM_VALID.into()),
        ("rsm_common", "RSM_DIELECTRIC", guide::rsm::RSM_DIELECTRIC.into()),
        ("rsm_common", "RSM_NORMAL_MASK", guide::rsm::RSM_NORMAL_MASK.into()),
        // Frame flags of the path tracer.
        ("pathtrace", "FLAG_NO_JITTER", tracer::render::FLAG_NO_JITTER.into()),
        ("pathtrace", "FLAG_INDEPENDENT_PIXELS", tracer::render::FLAG_INDEPENDENT_PIXELS.into()),
        // The stratified pixel sampler (rng.wgsl, gpu::sampling).
        ("rng", "PIXEL_SEED_BLOCK", gpu::sampling::PIXEL_SEED_BLOCK.into()),
        ("pathtrace", "FLAG_TRAIN_COSINE", tracer::render::FLAG_TRAIN_COSINE.into()),
        ("pathtrace", "FLAG_COSINE_PRODUCT", tracer::render::FLAG_COSINE_PRODUCT.into()),
        // The learning guide's training sums (tracer::training) and the learner's state.
        ("training", "TRAIN_STRIDE", tracer::training::STRIDE.into()),
        ("training", "TRAIN_BINS", tracer::training::BINS.into()),
        ("training", "TRAIN_WEIGHTS", tracer::training::WEIGHTS.into()),
        ("training", "TRAIN_COUNT", tracer::training::COUNT.into()),
        ("training", "TRAIN_MOMENTS", tracer::training::MOMENTS.into()),
        ("training", "TRAIN_EXPONENTS", tracer::training::EXPONENTS.into()),
        ("training", "TRAIN_ALPHAS", tracer::training::ALPHAS.into()),
        ("training", "TRAIN_MAX_ALPHA", tracer::training::MAX_ALPHA.into()),
        ("training", "TRAIN_VERTICES", tracer::training::VERTICES.into()),
        ("training", "TRAIN_MOMENT_STRIDE", tracer::training::MOMENT_STRIDE.into()),
        ("training", "TRAIN_GROUP_STRIDE", tracer::training::GROUP_STRIDE.into()),
        ("training", "TRAIN_TARGET_BITS", tracer::training::TARGET_BITS.into()),
        ("learn", "LEARN_STATE_STRIDE", guide::learn::STATE_STRIDE.into()),
        ("learn", "LEARN_STATE_WEIGHTS", guide::learn::STATE_WEIGHTS.into()),
        ("learn", "LEARN_STATE_COUNT", guide::learn::STATE_COUNT.into()),
        ("learn", "LEARN_STATE_MOMENTS", guide::learn::STATE_MOMENTS.into()),
        ("learn", "LEARN_STATE_WRITTEN", guide::learn::STATE_WRITTEN.into()),
        // The record-totals buffer's layout (tracer::render; pathtrace, record_totals, learn).
        ("totals", "TOTALS_PER_VOXEL", (tracer::render::TOTALS_PER_VOXEL as u32).into()),
        ("totals", "TOTALS_ALPHA", (tracer::render::TOTALS_ALPHA as u32).into()),
        ("totals", "TOTALS_IRRADIANCE", (tracer::render::TOTALS_IRRADIANCE as u32).into()),
        ("totals", "TOTALS_NO_IRRADIANCE", tracer::render::TOTALS_NO_IRRADIANCE.into()),
        ("totals", "TOTALS_GROUP_SUMS", (tracer::render::GROUP_SUMS_PER_VOXEL as u32).into()),
        ("learn", "LEARN_MAX_EXPONENT", guide::learn::MAX_EXPONENT.into()),
        // The record: counts, curves and the f32 constants of its geometry.
        ("record", "RECORD_AZIMUTH_BINS", b::AZIMUTH_BINS.into()),
        ("record", "RECORD_POLAR_BINS", b::POLAR_BINS.into()),
        ("record", "RECORD_BIN_COUNT", b::BIN_COUNT.into()),
        ("record", "RECORD_GROUP_BINS", (record::GROUP_BINS as u32).into()),
        ("record", "RECORD_GROUPS", (record::GROUPS as u32).into()),
        ("record", "RECORD_MAX_LEVEL", u32::from(record::MAX_LEVEL).into()),
        ("record", "RECORD_CURVE_LINEAR", Curve::Linear.id().into()),
        ("record", "RECORD_CURVE_LINEAR_FLOOR", Curve::LinearFloor.id().into()),
        ("record", "RECORD_CURVE_LOG", Curve::Log.id().into()),
        ("record", "RECORD_CURVE_DEFAULT", Curve::DEFAULT.id().into()),
        ("record", "RECORD_BIN_SOLID_ANGLE", b::BIN_SOLID_ANGLE.into()),
        ("record", "RECORD_INV_BIN_SOLID_ANGLE", b::INV_BIN_SOLID_ANGLE.into()),
        ("record", "RECORD_ROW_COS_WIDTH", b::ROW_COS_WIDTH.into()),
        ("record", "RECORD_SECTOR_WIDTH", b::SECTOR_WIDTH.into()),
        ("record", "RECORD_SAMPLE_MARGIN", b::SAMPLE_MARGIN.into()),
        ("record", "RECORD_TAN_PI_8", b::TAN_PI_8.into()),
        ("record", "RECORD_COS_PI_8", b::COS_PI_8.into()),
        ("record", "RECORD_SIN_PI_8", b::SIN_PI_8.into()),
        ("record", "RECORD_SQRT_HALF", b::SQRT_HALF.into()),
        ("record", "RECORD_COS_PI_16", b::COS_PI_16.into()),
        ("record", "RECORD_SIN_PI_16", b::SIN_PI_16.into()),
        ("record", "RECORD_COS_3PI_16", b::COS_3PI_16.into()),
        ("record", "RECORD_SIN_3PI_16", b::SIN_3PI_16.into()),
        ("record", "RECORD_EDGE_SIN_1", b::EDGE_SIN_1.into()),
        ("record", "RECORD_EDGE_SIN_2", b::EDGE_SIN_2.into()),
        ("record", "RECORD_EDGE_SIN_3", b::EDGE_SIN_3.into()),
        ("record", "RECORD_MID_SIN_0", b::MID_SIN_0.into()),
        ("record", "RECORD_MID_SIN_1", b::MID_SIN_1.into()),
        ("record", "RECORD_MID_SIN_2", b::MID_SIN_2.into()),
        ("record", "RECORD_MID_SIN_3", b::MID_SIN_3.into()),
        ("record", "RECORD_INV_15", record::quantize::INV_15.into()),
        ("record", "RECORD_INV_30", record::quantize::INV_30.into()),
        ("record", "RECORD_LOOKUP_WIDTH", record::lookup::LOOKUP_WIDTH.into()),
        // The radiance volume's mip chain and the cone pass's level table.
        ("volume_cell", "VOLUME_MAX_LEVELS", (guide::volume::MAX_LEVELS as u32).into()),
        ("volume_cell", "CELL_VEC4S", guide::volume::CELL_VEC4S.into()),
        ("volume_cell", "CELL_LP", guide::volume::CELL_LP.into()),
        ("volume_cell", "CELL_LN", guide::volume::CELL_LN.into()),
        ("volume_cell", "CELL_AP", guide::volume::CELL_AP.into()),
        ("volume_cell", "CELL_AN", guide::volume::CELL_AN.into()),
        // The BVH and the scene (also in tracer/tests/layout.rs, which cannot see the guide).
        ("bvh", "BVH_STACK_SIZE", (tracer::bvh::STACK_SIZE as u32).into()),
        ("bvh", "DIR_EPS", tracer::bvh::DIR_EPS.into()),
        ("bvh", "SLAB_EXIT_SCALE", tracer::bvh::SLAB_EXIT_SCALE.into()),
        ("bvh", "NO_HIT", tracer::bvh::NO_HIT.into()),
        ("bvh", "LEAF_BIT", tracer::bvh::packed::LEAF_BIT.into()),
        ("bvh", "LEAF_COUNT_SHIFT", tracer::bvh::packed::LEAF_COUNT_SHIFT.into()),
        ("bvh", "LEAF_FIRST_MASK", tracer::bvh::packed::LEAF_FIRST_MASK.into()),
        ("bvh", "LEAF_MAX_COUNT", tracer::bvh::packed::MAX_LEAF_SIZE.into()),
        ("bvh", "F32_MAX", f32::MAX.into()),
        ("scene", "MAT_DIFFUSE", tracer::gpu_scene::MAT_DIFFUSE.into()),
        ("scene", "MAT_DIELECTRIC", tracer::gpu_scene::MAT_DIELECTRIC.into()),
    ];
    // constants.wgsl (gpu::sampling).
    for (name, v) in gpu::sampling::WGSL_CONSTANTS {
        t.push(("constants", name, v.into()));
    }
    t
}

#[test]
fn shared_constants_match_wgsl() {
    assert_eq!(constant_mismatches(&twins()), Vec::<String>::new());
}

/// Every curve has its WGSL id constant, and the ids are the ones listed above.
#[test]
fn every_curve_is_listed() {
    let listed: Vec<u32> = twins()
        .iter()
        .filter(|(s, n, _)| *s == "record" && n.starts_with("RECORD_CURVE_") && *n != "RECORD_CURVE_DEFAULT")
        .map(|&(_, _, v)| match v {
            WgslConst::U32(x) => x,
            v => panic!("{v:?}"),
        })
        .collect();
    assert_eq!(listed, Curve::ALL.map(Curve::id));
}

/// No shared constant is left out: every line `const NAME` of a (non-test) shader is either
/// in [`twins`] or named here as WGSL-only. (The text only finds the names; the values are
/// compared through naga above. tri_box.wgsl's `TRI_BOX_NORMAL_EPS` follows an `alias` on
/// its line and is not a line of its own: see the module docs.)
#[test]
fn no_shared_shader_const_is_left_out() {
    let wgsl_only = [
        ("bvh", "GAMMA_2"), // checked in tracer::bvh::traverse's unit tests
        ("bvh", "GAMMA_3"),
        ("bvh", "GAMMA_5"),
        ("voxelize", "QUAD_MARGIN"),
        ("voxelize", "FOOT_MARGIN"),
        ("voxelize", "PLANE_KAPPA"),
        ("voxelize", "DEPTH_SLACK"),
        ("voxelize", "DEPTH_SLACK_REL"),
    ];
    let twins = twins();
    let mut missing = Vec::new();
    for (file, source) in gpu::shader::sources() {
        if file.starts_with("test_") {
            continue;
        }
        for line in source.lines() {
            let Some(rest) = line.trim_start().strip_prefix("const ") else {
                continue;
            };
            let name = rest.split(':').next().unwrap().trim();
            let known = twins.iter().any(|&(s, n, _)| s == *file && n == name)
                || wgsl_only.iter().any(|&(s, n)| s == *file && n == name);
            if !known {
                missing.push(format!("{file}.wgsl {name}"));
            }
        }
    }
    assert_eq!(missing, Vec::<String>::new(), "add them to twins() or to wgsl_only");
}
