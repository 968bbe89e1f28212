#!/usr/bin/env bash
# Draws again the README's figures that come from runs, with the commands of the README's
# worked examples: docs/figures/sweep_steady_state.png and sweep_boxes.png (the Table II ±30 %
# sweep, examples/sweep-table2.toml with samples = 100) and docs/figures/identify_fit.png (an
# identification of four plant parameters from a 20 s simulate run). Needs dist/*.fmu
# (`cargo xtask fmus`) and a built hil-runner (HIL_RUNNER, default the release build).
# docs/figures/live.png is the live view's screenshot: the browser test takes it.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${HIL_RUNNER:-${CARGO_TARGET_DIR:-target}/release/hil-runner}
[ -x "$bin" ] || { echo "no hil-runner at $bin: cargo build --release -p hil-runner, or set HIL_RUNNER" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

sed 's/^samples = .*/samples = 100/' examples/sweep-table2.toml >"$work/sweep.toml"
"$bin" sweep "$work/sweep.toml" --out "$work/sweep"
cp "$work/sweep/sweep_steady_state.png" "$work/sweep/sweep_boxes.png" docs/figures/

"$bin" simulate --stop 20 --out "$work/sim" --no-plot \
    --set plant.a_psi=0.0065 --set plant.tau_g=0.06 --set plant.a_phi=0.0024 --set plant.B_phi=0.005
"$bin" identify --data "$work/sim/results.csv" --restarts 3 --out "$work/identify" \
    --param plant.a_psi=0.003:0.009 --param plant.tau_g=0.04:0.1 \
    --param plant.a_phi=0.001:0.004 --param plant.B_phi=0.002:0.01
cp "$work/identify/fit.png" docs/figures/identify_fit.png
echo "wrote docs/figures/sweep_steady_state.png, sweep_boxes.png, identify_fit.png"
