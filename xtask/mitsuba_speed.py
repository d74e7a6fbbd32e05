"""Mitsuba 3's side of `cargo xtask speed --mitsuba`: renders scene.xml (written by the xtask)
at SPP samples per pixel and prints one JSON line with its paths and times.

Usage: python3 mitsuba_speed.py SCENE.xml SPP [VARIANT [OUT.exr]]   (VARIANT: llvm_ad_rgb)

The render is timed twice: the first includes Dr.Jit's kernel compilation, the second (another
seed, same kernel, cached) is what `render_s` reports; `process_s` runs from the interpreter's
start, with the import and the scene load.
"""

import json
import sys
import time

T_START = time.perf_counter()

import drjit as dr  # noqa: E402
import mitsuba as mi  # noqa: E402


def main():
    xml, spp = sys.argv[1], int(sys.argv[2])
    variant = sys.argv[3] if len(sys.argv) > 3 else "llvm_ad_rgb"
    mi.set_variant(variant)
    scene = mi.load_file(xml)
    t0 = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=0)
    dr.eval(img)
    dr.sync_thread()
    t1 = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=1)
    dr.eval(img)
    dr.sync_thread()
    t2 = time.perf_counter()
    if len(sys.argv) > 4:
        mi.util.write_bitmap(sys.argv[4], img)
    film = scene.sensors()[0].film().size()
    print(json.dumps({
        "version": mi.__version__,
        "variant": variant,
        "paths": float(film[0] * film[1] * spp),
        "first_render_s": t1 - t0,
        "render_s": t2 - t1,
        "process_s": t1 - T_START,
        "mean": dr.mean(img.array)[0],
    }))


if __name__ == "__main__":
    main()
