#!/usr/bin/env bash
# Side-by-side speed of mtk's VRNN and the PyTorch reference (../shared/bench/pytorch_vrnn)
# on this machine: the same points (training at batch 1600 and 64 on 1 and 2 threads,
# generating 128 frames for 1 and 36 sequences), interleaved run by run so both see the
# same machine, medians over the runs. Prints a Markdown table; raw JSON lines go to
# build/bench/vrnn_vs_pytorch.jsonl.
#   bench/vrnn_vs_pytorch.sh [RUNS]      (default 3; about 4 minutes per run)
# Other layer sizes, batches, threads and window length through the environment, e.g. the
# bundled cmu model's: SIZES=128,64,16,128,64 BATCHES=1600,32 THREADS=1 STEPS=64 (both sides
# then read the paper's 58 features: the PyTorch reference has no other input).
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-3}"
sizes="${SIZES:-48,32,8,32,32}"
batches="${BATCHES:-1600,64}"
thread_counts="${THREADS:-1,2}"
steps="${STEPS:-128}"
# The bundled model of the same sizes generates on mtk's side.
generator=paper
[ "$sizes" = 128,64,16,128,64 ] && generator=cmu
reference="${MTK_PYTORCH_VRNN:-../shared/bench/pytorch_vrnn}"
[ -f "$reference/bench.py" ] || { echo "no PyTorch reference at $reference (set MTK_PYTORCH_VRNN)" >&2; exit 1; }

MTK_DEPS_EXTRA="python3-torch python3-numpy libopenblas0-openmp" scripts/install-deps.sh
scripts/build.sh >/dev/null
mtk=build/bin/mtk
mkdir -p build/bench
out=build/bench/vrnn_vs_pytorch.jsonl
: >"$out"
for run in $(seq 1 "$runs"); do
  echo "run $run/$runs: PyTorch" >&2
  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 "$reference/bench.py" --blas openblas --threads "$thread_counts" --batches "$batches" \
    --sizes "$sizes" --seq-len "$steps" --repeats 3 --block-time 1.5 --no-gen 2>/dev/null | sed 's/^/{"run":'"$run"',"who":"pytorch","result":/; s/$/}/' >>"$out"
  # Generation separately: the reference generates --seq-len frames, and that row is of 128
  # whatever the training window.
  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 "$reference/bench.py" --blas openblas --threads 1 --sizes "$sizes" \
    --seq-len 128 --no-train --gen-batches 1,36 --gen-repeats 15 2>/dev/null | sed 's/^/{"run":'"$run"',"who":"pytorch","result":/; s/$/}/' >>"$out"
  echo "run $run/$runs: mtk" >&2
  for threads in ${thread_counts//,/ }; do
    for batch in ${batches//,/ }; do
      "$mtk" bench vrnn-train --batch "$batch" --threads "$threads" --sizes "$sizes" --steps "$steps" --seconds 6 | sed 's/^/{"run":'"$run"',"who":"mtk","result":/; s/$/}/' >>"$out"
    done
  done
  for count in 1 36; do
    "$mtk" bench vrnn-generate --model "$generator" --count "$count" --frames 128 --threads 1 | sed 's/^/{"run":'"$run"',"who":"mtk","result":/; s/$/}/' >>"$out"
  done
done

python3 - "$out" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
torch_train, torch_gen, mtk_train, mtk_gen = {}, {}, {}, {}
for r in rows:
    res = r["result"]
    if r["who"] == "pytorch":
        best = {}
        for t in res.get("train", []):
            key = (t["threads"], t["batch"])
            best[key] = max(best.get(key, 0), t["frame_steps_per_s"])  # the faster of hoisted and naive
        for k, v in best.items(): torch_train.setdefault(k, []).append(v)
        for g in res.get("generate", []):
            if g["threads"] == 1: torch_gen.setdefault(g["n"], []).append(g["ms_median"])
    elif res["benchmark"] == "vrnn-train":
        mtk_train.setdefault((res["threads"], res["batch"]), []).append(res["frame_steps_per_s"])
    else:
        mtk_gen.setdefault(res["count"], []).append(res["ms"])
med = statistics.median
print("| training | PyTorch frame-steps/s | mtk frame-steps/s | mtk / PyTorch |")
print("| --- | --- | --- | --- |")
for key in sorted(mtk_train):
    t, m = med(torch_train[key]), med(mtk_train[key])
    print(f"| batch {key[1]}, {key[0]} thread{'s' if key[0] > 1 else ''} | {t:,.0f} | {m:,.0f} | {m / t:.2f}x |")
print()
print("| generating 128 frames | PyTorch ms | mtk ms | PyTorch / mtk |")
print("| --- | --- | --- | --- |")
for n in sorted(mtk_gen):
    t, m = med(torch_gen[n]), med(mtk_gen[n])
    print(f"| {n} sequence{'s' if n > 1 else ''} | {t:.2f} | {m:.3f} | {t / m:.0f}x |")
print(f"\nmedians over {len({r['run'] for r in rows})} interleaved runs; raw: {sys.argv[1]}")
PY
