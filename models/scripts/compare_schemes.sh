#!/usr/bin/env bash
# Same-budget comparison of the training-time intervention schemes (models/README.md): one
# variant (partial_cnn_object), the same data, epochs, seed and batch for every scheme, run
# one after another; each run is then evaluated on the validation and the TEST split (the
# causal contrast included; val is the run's own final evaluation). Scheme choice is made on
# val; the numbers to report are test.
# Usage: models/scripts/compare_schemes.sh DATA OUT [extra train flags, e.g. --epochs 2 --limit-clips 250]
# Schemes: $SCHEMES (default "paper matched counterfactual balanced"). PYTHON, and PYTHONPATH to pin a
# snapshot of the sources while editing them, are honoured.
set -euo pipefail
data=${1:?dataset directory}; out=${2:?output directory}; shift 2
py=${PYTHON:-models/.venv/bin/python}
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$out"
for s in ${SCHEMES:-paper matched counterfactual balanced}; do
  if [ ! -f "$out/$s/metrics.json" ]; then
    rm -rf "${out:?}/$s"
    /usr/bin/time -v -o "$out/$s.time" nice -n 19 "$py" -m causeway_train train --data "$data" --out "$out/$s" \
        --variant partial_cnn_object --scheme "$s" --threads 2 "$@" >"$out/$s.train.log" 2>&1
  fi
  # val: the run's own final evaluation (the same code as `evaluate --split val`), not recomputed
  "$py" -c "import json; m=json.load(open('$out/$s/metrics.json')); json.dump(dict(m['val'], split='val'), open('$out/$s.val.eval.json','w'), indent=2)"
  [ -f "$out/$s.test.eval.json" ] || nice -n 19 "$py" -m causeway_train evaluate --run "$out/$s" --data "$data" \
      --split test --json "$out/$s.test.eval.json" >"$out/$s.test.log" 2>&1
done
