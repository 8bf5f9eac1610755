#!/usr/bin/env bash
# The shipped design examples (examples/, seed Figs. 1, 6–10): the generator reproduces every
# committed job byte for byte, every job runs with `subflow run` without diverging, and each
# reaches the kind of design it stands for (numbers as in examples/README.md, with margins).
# Usage (from CTest): examples_test.sh SUBFLOW_BINARY SOURCE_DIR BINARY_DIR
set -euo pipefail
subflow=$1 src=$2 bin=$3
out="$bin/test-output/examples"
rm -rf "$out" && mkdir -p "$out/generated"
fail() { echo "FAIL: $*" >&2; exit 1; }

python3 "$src/examples/make_examples.py" "$out/generated" >/dev/null
for j in "$src"/examples/*.json; do
  cmp -s "$j" "$out/generated/$(basename "$j")" || fail "examples/make_examples.py does not reproduce $(basename "$j")"
done

for j in "$src"/examples/*.json; do
  n=$(basename "$j" .json)
  "$subflow" run "$j" -o "$out/$n.glb" --metrics "$out/$n.csv" >"$out/$n.log" 2>&1 || fail "$n: $(tail -2 "$out/$n.log")"
  ! grep -qi "diverged" "$out/$n.log" || fail "$n diverged: $(tail -2 "$out/$n.log")"
done

# first/last value of a CSV column (the last row is the result at quadrature level k+1)
first() { awk -F, -v c="$2" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == c) k = i } NR == 2 { print $k }' "$out/$1.csv"; }
last() { awk -F, -v c="$2" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == c) k = i } { v = $k } END { print v }' "$out/$1.csv"; }
check() { awk "BEGIN { exit !($1) }" || fail "$2"; }

for n in pavilion roof tri-pipe-zero mechanical-part; do grep -q converged "$out/$n.log" || fail "$n did not converge"; done
check "$(last pavilion area) < 0.7 * $(first pavilion area)" "pavilion: minimal surfaces lose > 30% of the initial area"
check "$(last roof area) < $(first roof area)" "roof: area must fall"
a=$(last tri-pipe-zero area)
check "$a > 2.8687 - 2e-3 && $a < 2.8687 + 2e-3" "tri-pipe-zero (Navier) must reach the MCF junction's area 2.8687, got $a"
wz=$(last tri-pipe-zero willmore_energy) wt=$(last tri-pipe-tangent willmore_energy) wi=$(last tri-pipe-tilted willmore_energy)
check "$wz < $wt && $wt < $wi" "tri-pipe: co-normal control must order the bending energies zero < tangent < tilted ($wz, $wt, $wi)"
check "$(last mechanical-part willmore_energy) < 0.4 * $(first mechanical-part willmore_energy)" "mechanical part: W must fall below 40%"
# 145 vertices: W is 5.5% below the cap's (the error falls under refinement: willmore_flow_test).
w=$(last spherical-cap willmore_energy)
check "$w > 0.841787 * 0.93 && $w < 0.841787 * 1.02" "spherical cap: W = 2π(1 − cos 30°) = 0.841787 within −7%/+2%, got $w"
node "$src/scripts/validate-gltf.mjs" "$out/tri-pipe-tilted.glb" "$out/mechanical-part.glb" || fail "glTF-Validator found errors"
echo "examples: all $(ls "$src"/examples/*.json | wc -l) jobs run; tri-pipe W zero $wz < tangent $wt < tilted $wi"
