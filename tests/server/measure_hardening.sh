#!/usr/bin/env bash
# Manual measurement for issue 14 (not run by ctest): latency of GET /v1/info while two level-6
# renders run, and the server's RSS after fetching one job's level-6 result in three formats.
#   tests/server/measure_hardening.sh path/to/subflow [port]
set -euo pipefail
bin=$1
port=${2:-18600}
src=$(cd "$(dirname "$0")/../.." && pwd)
log=$(mktemp)
"$bin" serve --port "$port" --log-level warn >"$log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null; rm -f "$log"' EXIT
sleep 0.5
base=http://127.0.0.1:$port
rss() { awk '/^VmRSS/ {print int($2/1024) " MB"}' /proc/$pid/status; }
hwm() { awk '/^VmHWM/ {print int($2/1024) " MB"}' /proc/$pid/status; }
submit() { curl -s -H 'Content-Type: application/json' --data @"$src/examples/catenoid.json" $base/v1/jobs | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])'; }
wait_done() { until curl -s $base/v1/jobs/$1 | grep -q '"state":"succeeded"'; do sleep 0.2; done; }
a=$(submit); b=$(submit)
wait_done "$a"; wait_done "$b"
echo "RSS with two finished jobs: $(rss)"

# Two concurrent level-6 renders (different jobs) while /v1/info is polled.
curl -s -o /dev/null "$base/v1/jobs/$a/result?format=glb&level=6" &
r1=$!
curl -s -o /dev/null "$base/v1/jobs/$b/result?format=glb&level=6" &
r2=$!
times=$(mktemp)
while kill -0 $r1 2>/dev/null || kill -0 $r2 2>/dev/null; do
  curl -s -o /dev/null -w '%{time_total}\n' $base/v1/info >>"$times"
  sleep 0.02
done
wait $r1 $r2 || true
sort -n "$times" | awk '{v[NR]=$1} END {i=int(NR*0.99); if (i<NR*0.99) i++; if (i<1) i=1; printf "GET /v1/info during two level-6 renders: n=%d p50=%.1f ms p99=%.1f ms max=%.1f ms\n", NR, v[int(NR/2)+1]*1000, v[i]*1000, v[NR]*1000}'
rm -f "$times"

# One job's level-6 result in three formats.
for f in glb gltf obj; do
  curl -s -o /dev/null -w "$f level 6: %{http_code} %{size_download} bytes in %{time_total} s\n" "$base/v1/jobs/$a/result?format=$f&level=6"
done
echo "RSS after level-6 glb, gltf and obj of one job (and glb of another): $(rss), peak $(hwm)"
