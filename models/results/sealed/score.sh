#!/usr/bin/env bash
# The sealed final test (models/README.md, "Which numbers are test numbers"): simulate it, import
# it into a database of its own, infer with every model named below, and write the one table.
# Run once per model, when its recipe is fixed; nothing may be chosen from what it prints.
#   models/results/sealed/score.sh WORK DEV MODEL.onnx...
# WORK: scratch (e.g. /tmp/sealed). DEV: the benchmark-v3 data set the models were trained on
# (`causeway simulate --generator v3 --clips 700 --seed 7`): the rule baselines and the
# ego-motion rule fit their thresholds on its train split (`evaluate --fit-on`), as the learned
# models were fitted on it; the sealed set, all in `test`, has no train split.
# Needs the release binary (cargo build --release -p causeway) and ORT_DYLIB_PATH
# (scripts/setup ort-path). Writes models/results/sealed/sealed-<date>[-TAG].{md,json}, TAG from
# the environment (a later scoring in the same database names what it added).
set -euo pipefail
cd "$(dirname "$0")/../../.."
work="${1:?WORK directory}"
dev="${2:?DEV data set directory}"
shift 2
[ "$#" -gt 0 ] || { echo "score.sh: name the models to score" >&2; exit 1; }
causeway="${CARGO_TARGET_DIR:-target}/release/causeway"
out=models/results/sealed
stamp=$(date -u +%Y-%m-%d)${TAG:+-$TAG}
echo "binary: $(sha256sum "$causeway" | cut -c1-64)"
data="$work/sealed-v3-seed518207"
db="$work/sealed.db"
if [ ! -f "$data/dataset.json" ]; then
  "$causeway" simulate --generator v3 --clips 700 --seed 518207 --test-only --out "$data"
  "$causeway" validate "$data"
  "$causeway" import "$data" --db "$db"
  "$causeway" import "$dev" --db "$db"
fi
name_of() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["name"])' "$1/dataset.json"; }
dev_name=$(name_of "$dev")
sealed_name=$(name_of "$data")
for model in "$@"; do
  echo "model: $model $(sha256sum "$model" | cut -c1-64)"
  "$causeway" infer --db "$db" --model "$model" --split test   # also the dev set's test split, which is imported beside it
done
evaluate=("$causeway" evaluate --db "$db" --dataset "$sealed_name" --fit-on "$dev_name" --split test)
"${evaluate[@]}" --json > "$out/sealed-$stamp.json"
"${evaluate[@]}" --markdown "$out/sealed-$stamp.md"
echo "wrote $out/sealed-$stamp.json and $out/sealed-$stamp.md"
