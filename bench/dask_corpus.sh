#!/usr/bin/env bash
# Overhead of running a corpus conversion on Dask: examples/python/corpus_job.py on a
# LocalCluster of 2 worker processes against `mtk convert DIR OUT -j 2`, same folder, same
# run, interleaved, repeated; medians of files/s. Cluster start-up is part of the job's time.
#   bench/dask_corpus.sh [FOLDER] [REPEATS] [--to FORMAT]
set -euo pipefail
cd "$(dirname "$0")/.."
folder="${1:-../shared/data/cmu-bvh/cgspeed-daz}"
repeats="${2:-3}"
to="${3:-bvh}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
files=$(PYTHONPATH=build/python /usr/bin/python3 -c "import mtk,sys; print(len(mtk.motion_files(sys.argv[1])))" "$folder")
megabytes=$(du -sm "$folder" | cut -f1)
cli=() dask=()
for k in $(seq "$repeats"); do
  rm -rf "$work/cli" "$work/dask"
  start=$(date +%s.%N); build/bin/mtk -q convert "$folder" "$work/cli" --to "$to" -j 2 >/dev/null 2>&1 || true; end=$(date +%s.%N)
  cli+=("$(awk -v n="$files" -v a="$start" -v b="$end" 'BEGIN {print n / (b - a)}')")
  start=$(date +%s.%N)
  PYTHONPATH=build/python /usr/bin/python3 examples/python/corpus_job.py "$folder" "$work/dask" --to "$to" --workers 2 --quiet >/dev/null 2>&1 || true
  end=$(date +%s.%N)
  dask+=("$(awk -v n="$files" -v a="$start" -v b="$end" 'BEGIN {print n / (b - a)}')")
  diff -rq "$work/cli" "$work/dask" >/dev/null || { echo "outputs differ" >&2; exit 1; }
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
c=$(median "${cli[@]}"); d=$(median "${dask[@]}")
printf '{"benchmark":"dask-corpus","folder":"%s","files":%d,"megabytes":%d,"to":"%s","repeats":%d,"cli_j2_files_per_s":%.1f,"dask_2_workers_files_per_s":%.1f,"dask_over_cli":%.2f}\n' \
  "$folder" "$files" "$megabytes" "$to" "$repeats" "$c" "$d" "$(awk -v d="$d" -v c="$c" 'BEGIN {print d / c}')"
