#!/usr/bin/env bash
# The positions importer's speed, solve included: 100,000 frames of SMPL's 22 joints (a real
# run, CMU 09_06, on an SMPL-shaped skeleton by NumPy FK, repeated), clean and with 1 cm
# of noise (then the noise estimate and the smoother run too), through `mtk bench import`
# (median of --repeat runs, one thread: the importer does not split its work).
#   bench/positions_import.sh [REPEAT]
set -euo pipefail
cd "$(dirname "$0")/.."
repeat="${1:-7}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
PYTHONPATH=tests/python /usr/bin/python3 - "$work" <<'PY'
import pathlib, sys
import numpy as np
import test_positions
work = pathlib.Path(sys.argv[1])
run = test_positions.smpl22_positions(lambda name: pathlib.Path("examples/data") / name, work)
frames = np.concatenate([run] * (100000 // len(run) + 1))[:100000]
np.save(work / "clean.npy", frames)
np.save(work / "noisy.npy", frames + np.random.default_rng(0).normal(0, 0.01, frames.shape))
PY
for input in clean noisy; do
  build/bin/mtk bench import "$work/$input.npy" --no-baseline --repeat "$repeat" --opt fps=120
done
