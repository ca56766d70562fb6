#!/usr/bin/env bash
# The paper's section VI on the real benchmark: every labelled object in ../shared/data.
#
#   benchmarks/run_experiment.sh [DATA_ROOT] [OUT_DIR]
#
# For the honest split (mOSD learn/test, UW turntable by camera elevation, desk sweep by frame
# blocks) and the paper's random split, each with the project's default signature and the
# paper-faithful one (--paper-features: no cleaning, millimetres, hue in degrees):
#   manifest -> train (the paper's classifier, --preset paper, coefficient 2.1) -> evaluate --json
#   -> sweep (Fig. 10, Table IV, baselines).
# Signatures are cached (RGBD_RBF_CACHE, default OUT_DIR/cache): the first run reads every
# file (about half a minute), later runs take seconds.
# benchmarks/experiment.py runs this script and keeps the small part of its output (the
# record docs/results.md is rendered from) in benchmarks/experiment.json.
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
DATA="${1:-$HERE/../shared/data}"
OUT="${2:-$HERE/benchmark-output}"
RGBD="${RGBD_RBF:-$HERE/.venv/bin/rgbd-rbf}"
export RGBD_RBF_CACHE="${RGBD_RBF_CACHE:-$OUT/cache}"
mkdir -p "$OUT"

for split in default random; do
  manifest="$OUT/manifest-$split.csv"
  "$RGBD" manifest "$DATA" --layout all --split-rule "$split" -o "$manifest"
  for features in default paper; do
    flag=(); [ "$features" = paper ] && flag=(--paper-features)
    run="$OUT/$split-split-$features-features"
    mkdir -p "$run"
    "$RGBD" train "$manifest" -o "$run/model.npz" --preset paper --sigma-coef 2.1 "${flag[@]}" -q
    "$RGBD" evaluate "$run/model.npz" "$manifest" --json "${flag[@]}" -q > "$run/evaluate.json"
    "$RGBD" sweep "$manifest" -o "$run" "${flag[@]}" -q | tee "$run/summary.txt"
  done
done
echo "results in $OUT"
