#!/usr/bin/env bash
# The live view's cost to the loop: the same wall-clock HIL run (emulated card, paper
# scenario) without the live view, with it and no page, and with headless Chromium showing
# the page, ROUNDS times in turn (this machine's host steals time in spells: compare within a
# round, and rounds with little steal time); prints each run's wake-up latency p50/p99/max,
# missed deadlines and the host's steal time from its metrics.json.
# Usage: scripts/live-latency.sh [STOP_S] [ROUNDS] (default 20 s, 3 rounds). Needs a release
# build (cargo build --release -p hil-runner), dist/*.fmu and chromium (scripts/bootstrap.sh).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
stop="${1:-20}"
rounds="${2:-3}"
bin=target/release/hil-runner
out=$(mktemp -d)
trap 'kill "${browser:-0}" 2>/dev/null || true; rm -rf "$out"' EXIT
figures() {
  python3 -c 'import json,sys
m = json.load(open(sys.argv[1]))
t, rt = m["timing"], m["hil"]["realtime"]
print("round %s  %-26s p50 %6.1f us  p99 %7.1f us  max %8.1f us  missed %5d  host steal %6.0f ms"
      % (sys.argv[3], sys.argv[2], t["latency_p50_us"], t["latency_p99_us"], t["latency_max_us"],
         t["missed_deadlines"], rt["host_steal_ms"] or 0))' "$1" "$2" "$3"
}
run() { "$bin" hil --device emulated --clock wall --stop "$stop" --no-plot --quiet "$@"; }
for r in $(seq "$rounds"); do
  run --out "$out/none" >/dev/null 2>&1
  figures "$out/none/metrics.json" "no live view" "$r"
  run --live 127.0.0.1:0 --out "$out/server" >/dev/null 2>&1
  figures "$out/server/metrics.json" "live view, no page" "$r"
  run --live 127.0.0.1:0 --out "$out/page" >/dev/null 2>"$out/page.log" &
  loop=$!
  for _ in $(seq 100); do grep -q "live view: http" "$out/page.log" 2>/dev/null && break; sleep 0.1; done
  url=$(grep -o 'http://[0-9.:]*/?token=[0-9a-f]*' "$out/page.log" | head -1)
  chromium --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run \
    --user-data-dir="$out/profile" --remote-debugging-port=0 "$url" >/dev/null 2>&1 &
  browser=$!
  wait "$loop"
  kill "$browser" 2>/dev/null || true
  wait "$browser" 2>/dev/null || true
  figures "$out/page/metrics.json" "live view, Chromium on it" "$r"
done
