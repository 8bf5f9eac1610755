#!/usr/bin/env bash
# End-to-end check of `subflow run` (API.md "Offline use"): every output format from a shipped
# example, glTF files through the Khronos validator, and bad input refused with the problem.
# Usage (from CTest): run_test.sh SUBFLOW_BINARY SOURCE_DIR BINARY_DIR
set -euo pipefail
subflow=$1 src=$2 bin=$3
out="$bin/test-output/cli"
mkdir -p "$out"
fail() { echo "FAIL: $*" >&2; exit 1; }

job="$src/examples/hybrid-saddle.json"
"$subflow" run "$job" -o "$out/saddle.glb" | grep -q "wrote $out/saddle.glb" || fail "glb not written"
"$subflow" run "$job" -o "$out/saddle.gltf" --level 2 >/dev/null
"$subflow" run "$job" -o "$out/control.glb" --surface control >/dev/null
"$subflow" run "$job" -o "$out/saddle.obj" --level 1 >/dev/null
node "$src/scripts/validate-gltf.mjs" "$out/saddle.glb" "$out/saddle.gltf" "$out/control.glb" || fail "glTF-Validator found errors"

# Level 1 of the example: 32 quads -> 128 quads, 64 triangles -> 256 triangles, kept as such.
quads=$(grep -c '^f [^ ]* [^ ]* [^ ]* [^ ]*$' "$out/saddle.obj" || true)
tris=$(grep -c '^f [^ ]* [^ ]* [^ ]*$' "$out/saddle.obj" || true)
[ "$quads" = 128 ] || fail "expected 128 quads in the OBJ, got $quads"
[ "$tris" = 256 ] || fail "expected 256 triangles in the OBJ, got $tris"

# --threads changes the work split, not the surface: the same OBJ on one and on two threads.
"$subflow" run "$job" -o "$out/saddle-1thread.obj" --level 1 --threads 1 >/dev/null
"$subflow" run "$job" -o "$out/saddle-2threads.obj" --level 1 --threads 2 >/dev/null
cmp -s "$out/saddle-1thread.obj" "$out/saddle-2threads.obj" || fail "--threads 2 changed the result"

# Mean curvature flow on the shipped catenoid example: converges, writes the metrics CSV whose
# last row (the result at quadrature level k+1) has the catenoid's area 4.883797 within 1e-4.
"$subflow" run "$src/examples/catenoid.json" -o "$out/catenoid.glb" --metrics "$out/catenoid.csv" >"$out/catenoid.log"
grep -q "converged" "$out/catenoid.log" || fail "catenoid did not converge: $(tail -3 "$out/catenoid.log")"
head -1 "$out/catenoid.csv" | grep -q '^step,time,time_step,area,willmore_energy,max_abs_mean_curvature,volume,max_displacement,solver.iterations,solver.residual,seconds.assemble,seconds.solve,seconds.regularize,seconds.step,quadrature_level$' || fail "metrics CSV header"
awk -F, 'NR == 2 && $1 != 0 { exit 1 }' "$out/catenoid.csv" || fail "metrics CSV must start with step 0"
tail -1 "$out/catenoid.csv" | awk -F, '{ d = $4 - 4.883797; if (d < 0) d = -d; if (d > 1e-4 * 4.883797 || $15 != 2) exit 1 }' || fail "catenoid area: $(tail -1 "$out/catenoid.csv")"
node "$src/scripts/validate-gltf.mjs" "$out/catenoid.glb" >/dev/null || fail "catenoid glTF invalid"

# Bad input: the problem names the field, the exit code says "refused".
bad="$out/bad-index.json"
printf '{"mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0]],"faces":[[0,1,7]]}}' >"$bad"
set +e
"$subflow" run "$bad" -o "$out/bad.glb" 2>"$out/err.txt"; code=$?
set -e
[ $code = 3 ] || fail "bad job: exit $code, expected 3"
grep -q '/mesh/faces/0' "$out/err.txt" || fail "bad job: problem does not name /mesh/faces/0: $(cat "$out/err.txt")"
[ ! -e "$out/bad.glb" ] || fail "bad job wrote a file"

printf '{"mesh":{"vertices":[[0,0,0]],"faces":[]},"colour":"red"}' >"$bad"
set +e
"$subflow" run "$bad" 2>"$out/err.txt"; code=$?
set -e
[ $code = 3 ] || fail "unknown field: exit $code, expected 3"
grep -q 'colour' "$out/err.txt" || fail "unknown field not named: $(cat "$out/err.txt")"

set +e
"$subflow" run "$out/does-not-exist.json" 2>/dev/null; c1=$?
"$subflow" run "$job" -o "$out/x.stl" 2>/dev/null; c2=$?
"$subflow" run "$job" --level 9 2>/dev/null; c3=$?
"$subflow" run "$job" --threads 0 2>/dev/null; c4=$?
set -e
[ $c1 = 2 ] && [ $c2 = 2 ] && [ $c3 = 2 ] && [ $c4 = 2 ] || fail "usage errors: exits $c1 $c2 $c3 $c4, expected 2 2 2 2"
echo "cli run: all checks passed"
