// Cone tracing into irradiance records (ARCHITECTURE.md § 3.8). Rust side:
// crates/guide/src/cone.rs (the cone table, the choices and their reasons).
//
// One workgroup per voxel, one invocation per direction bin (128). A voxel with any tag traces
// the cones of each bin from its centre through the radiance volume (volume.wgsl) and averages
// them: the bin's incoming radiance. The 128 values are then quantised relative to the
// voxel's brightest bin with the record crate's curve (`record_quantize`) and packed, 8
// nibbles per word (record.wgsl's layout). Voxels without tags get the empty record.
//
// A cone with direction d (unit, world) and half-angle theta marches from t0 (just outside the
// voxel), skips the voxels of its own surface (cone_own_surface), with steps of half its diameter (at least half a voxel along d's dominant axis); its
// diameter 2 t tan(theta) picks the mip level lod = log2(diameter / s_ref). Below lod 1 the
// sample is the nearest level-0 voxel blended towards level 1, above it a blend of two levels,
// each sampled trilinearly with the opacity raised to that of the cell holding the sample
// (cone_level). A sample is what a viewer looking along d sees: per axis,
// the radiance leaving the cell towards -d and the opacity from that side, weighted d_axis^2.
// Front to back: radiance += (1 - A) L', A += (1 - A) a', with the opacity corrected for the
// step length (a' = 1 - (1 - a)^(step / cell size), L' = L a' / a); the march stops at
// A >= 0.999 or outside the grid (nothing is outside: black background).

#import constants
#import record
#import volume_cell

struct ConeParams {
    grid_min: vec3f,
    voxel_count: u32,
    voxel_size: vec3f,
    // Level-0 cell size for the mip choice: geometric mean of the voxel's sides.
    s_ref: f32,
    inv_voxel_size: vec3f,
    max_lod: f32,
    dims: vec3u,
    curve: u32,
    level_count: u32,
    max_steps: u32,
    _pad0: u32,
    _pad1: u32,
}

struct LevelInfo {
    dims: vec3u,
    offset: u32,
}

@group(0) @binding(0) var<uniform> cp: ConeParams;
@group(0) @binding(1) var<uniform> levels: array<LevelInfo, VOLUME_MAX_LEVELS>;
// The volume's `Cell`s as vec4s (CELL_VEC4S per cell), so a fetch loads the six components a
// cone's direction picks, not all sixteen.
@group(0) @binding(2) var<storage, read> cells: array<vec4f>;
@group(0) @binding(3) var<storage, read> tags_in: array<u32>;
// xyz: unit cone direction, w: tan of its half-angle; sorted by bin.
@group(0) @binding(4) var<storage, read> cone_dirs: array<vec4f>;
// Per bin: (first cone, cone count).
@group(0) @binding(5) var<storage, read> bin_cones: array<vec2u>;
@group(0) @binding(6) var<storage, read_write> records: array<IrradianceRecord>;
// Per voxel, 128 bin radiances: cone_trace writes them, pack_bins quantises them into records.
@group(0) @binding(7) var<storage, read_write> bin_radiance: array<f32>;

var<workgroup> wg_bins: array<f32, RECORD_BIN_COUNT>;
var<workgroup> wg_max: array<f32, RECORD_BIN_COUNT>;
var<workgroup> wg_levels: array<u32, RECORD_BIN_COUNT>;

// The first vec4 of level `level`'s cell c in `cells`, or -1 outside the level.
fn cone_cell(level: u32, c: vec3i) -> i32 {
    let info = levels[level];
    if (any(c < vec3i(0)) || any(vec3u(c) >= info.dims)) {
        return -1;
    }
    let u = vec3u(c);
    return i32(CELL_VEC4S * (info.offset + u.x + info.dims.x * (u.y + info.dims.y * u.z)));
}

// (radiance, opacity) of level `level`'s cell c for a viewer looking along d (outside the
// level: nothing): per axis, the radiance leaving towards -d and the opacity from the side d
// comes from, weighted d_axis^2.
fn cone_fetch(level: u32, c: vec3i, d: vec3f) -> vec2f {
    let cell = cone_cell(level, c);
    if (cell < 0) {
        return vec2f(0.0);
    }
    let i = u32(cell);
    let minus = vec3u(d > vec3f(0.0));
    let l = vec3f(
        cells[i + CELL_LP + minus.x * (CELL_LN - CELL_LP)].x,
        cells[i + CELL_LP + minus.y * (CELL_LN - CELL_LP)].y,
        cells[i + CELL_LP + minus.z * (CELL_LN - CELL_LP)].z,
    );
    let a = vec3f(
        cells[i + CELL_AP + minus.x * (CELL_AN - CELL_AP)].x,
        cells[i + CELL_AP + minus.y * (CELL_AN - CELL_AP)].y,
        cells[i + CELL_AP + minus.z * (CELL_AN - CELL_AP)].z,
    );
    let w = d * d;
    return vec2f(dot(w, l), dot(w, a));
}

// Level `level` at g: trilinear radiance, and the larger of the trilinear opacity and the
// opacity of the cell holding g, so a cone whose axis crosses a cell that a wall makes opaque
// is stopped there (trilinear filtering alone lets a third to a half of the light through a
// one-voxel wall at level 1). The cell holding g is always one of the 8 taps (floor(x - 0.5)
// and floor(x) differ by at most 1, and its weight is at least 1/8), so its opacity is read
// from the taps instead of a ninth fetch.
//
// `taps`: 8 for that sample; 1 for the nearest cell alone, with weight 1 (the level-0 sample
// below lod 1); 0 for nothing. cone_sample asks for a sample it does not need as a loop of no
// taps, not as a branch around the 8-tap loop: measured on lavapipe (`cargo bench -p guide
// --bench guide`), the branch made the whole pass twice as slow (cornell-wall 366-379 ms
// against 186-191 ms), although a branch that no lane takes costs nothing there.
fn cone_level(level: u32, g: vec3f, d: vec3f, taps: u32) -> vec2f {
    let gs = g / f32(1u << level);
    let cell = vec3i(floor(gs));
    let gl = gs - vec3f(0.5);
    var base = floor(gl);
    var f = gl - base;
    if (taps == 1u) {
        base = vec3f(cell);
        f = vec3f(0.0);
    }
    let b = vec3i(base);
    let own = cell - b;
    var acc = vec2f(0.0);
    var held = 0.0;
    for (var k = 0u; k < taps; k++) {
        let o = vec3u(k & 1u, (k >> 1u) & 1u, (k >> 2u) & 1u);
        let wv = select(vec3f(1.0) - f, f, o == vec3u(1u));
        let w = wv.x * wv.y * wv.z;
        if (w > 0.0) {
            let s = cone_fetch(level, b + vec3i(o), d);
            acc += w * s;
            if (all(vec3i(o) == own)) {
                held = s.y;
            }
        }
    }
    return vec2f(acc.x, max(acc.y, held));
}

// g: position in level-0 voxel units (voxel c spans [c, c + 1)). Level l = floor(lod) blended
// towards l + 1 by the fraction; level 0 is the nearest voxel (crisp occlusion by single
// voxels), every level >= 1 trilinear. One code path for every lod, at most 16 fetches a step
// and 1 where lod is 0 (the whole march through a small grid).
fn cone_sample(g: vec3f, lod: f32, d: vec3f) -> vec2f {
    let l = min(u32(lod), cp.level_count - 1u);
    let f = lod - f32(l);
    let a = cone_level(l, g, d, select(8u, 1u, l == 0u));
    let blend = f > 0.0 && l + 1u < cp.level_count;
    let b = cone_level(min(l + 1u, cp.level_count - 1u), g, d, select(0u, 8u, blend));
    return select(a, mix(a, b, f), blend);
}

// Whether level-0 voxel c holds geometry (outside the grid: no): its opacity seen from -x
// (volume_init makes a level-0 cell opaque from every side or from none), one load instead of
// cone_fetch's six: the own-surface skip asks it up to four times a step.
fn cone_occupied(c: vec3i) -> bool {
    let cell = cone_cell(0u, c);
    return cell >= 0 && cells[u32(cell) + CELL_AN].x > 0.0;
}

// Whether the occupied voxel v, met by a cone from voxel `origin` going along d before it has
// crossed any empty voxel, belongs to the origin's own surface: v is the origin itself, or v
// lies in the origin's layer across some axis k (v_k == origin_k) and its neighbour on the side
// the cone moves to along k is empty, i.e. v is a piece of a surface facing where the cone is
// going, in the origin's layer: the origin's neighbours along a wall or a floor. A cone from a
// surface voxel thus leaves its own wall instead of being blocked by it, while a voxel where
// another surface meets this one (its neighbour on that side is occupied) still blocks, so a
// cone cannot slip through a wall junction into the next room.
fn cone_own_surface(v: vec3i, origin: vec3i, d: vec3f) -> bool {
    if (all(v == origin)) {
        return true;
    }
    for (var k = 0u; k < 3u; k++) {
        if (d[k] != 0.0 && v[k] == origin[k]) {
            var n = v;
            n[k] += select(-1, 1, d[k] > 0.0);
            if (!cone_occupied(n)) {
                return true;
            }
        }
    }
    return false;
}

fn trace_cone(origin: vec3f, d: vec3f, tan_half: f32) -> f32 {
    let dg = d * cp.inv_voxel_size;
    let adg = abs(dg);
    let dg_max = max(adg.x, max(adg.y, adg.z));
    if (!(dg_max > 0.0)) {
        return 0.0;
    }
    let g0 = (origin - cp.grid_min) * cp.inv_voxel_size;
    let dims = vec3f(cp.dims);
    let min_step = 0.5 / dg_max;
    var t = 0.501 / dg_max;
    var radiance = 0.0;
    var alpha = 0.0;
    // The cone starts inside the surface its voxel holds (see cone_own_surface): until it
    // first reaches an empty voxel or another surface, the voxels of its own surface are
    // skipped. A loop of its own before the march: as a branch inside the march, every step of
    // a SIMD group paid for it while any one of its lanes was still on its own surface.
    let origin_voxel = vec3i(floor(g0));
    var i = 0u;
    for (; i < cp.max_steps; i++) {
        let g = g0 + t * dg;
        let v = vec3i(floor(g));
        if (any(g < vec3f(0.0)) || any(g >= dims) || !cone_occupied(v)
            || !cone_own_surface(v, origin_voxel, d)) {
            break;
        }
        t += min_step;
    }
    for (; i < cp.max_steps; i++) {
        let g = g0 + t * dg;
        if (any(g < vec3f(0.0)) || any(g >= dims)) {
            break;
        }
        let diam = 2.0 * t * tan_half;
        let lod = clamp(log2(diam / cp.s_ref) - 1.0, 0.0, cp.max_lod);
        let s = cone_sample(g, lod, d);
        let dt = max(0.5 * diam, min_step);
        let a = clamp(s.y, 0.0, 1.0);
        if (a > 0.0) {
            var a2 = 1.0;
            if (a < 1.0) {
                a2 = 1.0 - pow(1.0 - a, dt / (cp.s_ref * exp2(lod)));
            }
            radiance += (1.0 - alpha) * max(s.x, 0.0) * (a2 / a);
            alpha += (1.0 - alpha) * a2;
            if (alpha >= 0.999) {
                break;
            }
        }
        t += dt;
    }
    return radiance;
}

// Quantises wg_bins (this voxel's 128 bin radiances) against their maximum and writes the
// packed record of voxel v. Called by all 128 invocations (it has barriers).
fn store_record(v: u32, b: u32) {
    let x = wg_bins[b];
    // Negative, NaN and infinite bins count as 0 (as record::quantize_bins).
    let valid = select(0.0, x, x >= 0.0 && x <= F32_MAX);
    wg_max[b] = valid;
    workgroupBarrier();
    for (var s = RECORD_BIN_COUNT / 2u; s > 0u; s >>= 1u) {
        if (b < s) {
            wg_max[b] = max(wg_max[b], wg_max[b + s]);
        }
        workgroupBarrier();
    }
    let mx = wg_max[0];
    wg_levels[b] = record_quantize(valid, mx, cp.curve);
    workgroupBarrier();
    if (b < 16u) {
        var word = 0u;
        for (var j = 0u; j < 8u; j++) {
            word |= (wg_levels[8u * b + j] & 15u) << (4u * j);
        }
        records[v].words[b >> 2u][b & 3u] = word;
    }
}

// One workgroup per voxel, one invocation per bin: the bin's cones, averaged, into
// bin_radiance. No workgroup memory and no barrier: on lavapipe a kernel with a barrier is
// compiled as a coroutine, and this pass, with its quantisation behind barriers, took 4.53 G
// JIT instructions on the 24-triangle box against 3.50 G without it (callgrind; 3.81 G with
// pack_bins, which quantises the bins in a second dispatch).
@compute @workgroup_size(RECORD_BIN_COUNT)
fn cone_trace(
    @builtin(workgroup_id) wid: vec3u,
    @builtin(num_workgroups) nwg: vec3u,
    @builtin(local_invocation_index) b: u32,
) {
    let v = wid.x + wid.y * nwg.x;
    if (v >= cp.voxel_count) {
        return;
    }
    let tag = tags_in[v];
    var radiance = 0.0;
    if (tag != 0u) {
        let c = vec3u(v % cp.dims.x, (v / cp.dims.x) % cp.dims.y, v / (cp.dims.x * cp.dims.y));
        let origin = cp.grid_min + (vec3f(c) + vec3f(0.5)) * cp.voxel_size;
        let range = bin_cones[b];
        var sum = 0.0;
        for (var i = 0u; i < range.y; i++) {
            let cd = cone_dirs[range.x + i];
            sum += trace_cone(origin, cd.xyz, cd.w);
        }
        radiance = sum / f32(max(range.y, 1u));
    }
    bin_radiance[RECORD_BIN_COUNT * v + b] = radiance;
}

// Quantises and packs the bin radiances (bin_radiance) into records: the cone pass's second
// dispatch, and on its own for tests (the GPU twin of record::quantize_bins).
@compute @workgroup_size(RECORD_BIN_COUNT)
fn pack_bins(
    @builtin(workgroup_id) wid: vec3u,
    @builtin(num_workgroups) nwg: vec3u,
    @builtin(local_invocation_index) b: u32,
) {
    let v = wid.x + wid.y * nwg.x;
    if (v >= cp.voxel_count) {
        return;
    }
    wg_bins[b] = bin_radiance[RECORD_BIN_COUNT * v + b];
    store_record(v, b);
}
