#!/usr/bin/env bash
# Instructions that llvmpipe's JIT code (the shaders) executed during one xtask command, counted
# by valgrind's callgrind: unlike a timing on a shared VM, the count repeats to within 0.01 %
# for the same binary, shaders and input. The JIT code has no symbols, so it is the sum of the
# functions callgrind names `???` without an object; the largest are listed too (one per
# kernel and, for the path tracer, one per frame).
#
#   xtask/jit_instructions.sh speed --modes off --spp 1 --size 64
#
# Needs valgrind (apt-get install -y valgrind) and a release build (cargo build --release -p
# xtask; XTASK_BIN picks another binary, VOXGUIDE_SHADER_DIR other shaders). About 1-5 min.
set -euo pipefail
bin=${XTASK_BIN:-target/release/xtask}
out=$(mktemp -d)
valgrind --tool=callgrind --smc-check=all --callgrind-out-file="$out/callgrind.out" "$bin" "$@" \
  >"$out/log" 2>&1 || { tail -20 "$out/log"; exit 1; }
callgrind_annotate --threshold=100 "$out/callgrind.out" >"$out/annotate" 2>/dev/null
echo "largest JIT functions (instructions):"
awk '/\[\?\?\?\]$/ && n++ < 8' "$out/annotate"
awk '/\[\?\?\?\]$/ { gsub(",", "", $1); s += $1 } END { printf "JIT instructions: %.0f\n", s }' "$out/annotate"
echo "(callgrind output in $out)"
