#!/usr/bin/env bash
# The Table 2 reproduction: every variant trained with one budget, then evaluated on the
# validation split with its removal operator (the partial-CNN runs with both operators, as
# the paper's rgb/conv rows of one training setting share a model: section IV-C).
# Usage: models/scripts/ablation.sh DATA OUT [extra train flags, e.g. --epochs 2 --limit-clips 250]
set -euo pipefail
data=${1:?dataset directory}; out=${2:?output directory}; shift 2
py=${PYTHON:-models/.venv/bin/python}
mkdir -p "$out"
for v in vanilla_cnn partial_cnn_conv partial_cnn_conv_twi partial_cnn_object_no_twi partial_cnn_object \
         partial_cnn_object_attention; do
  if [ ! -f "$out/$v/metrics.json" ]; then
    rm -rf "${out:?}/$v"
    "$py" -m causeway_train train --data "$data" --out "$out/$v" --variant "$v" "$@" >"$out/$v.train.log" 2>&1
  fi
  "$py" -c "import json,sys; m=json.load(open('$out/$v/metrics.json')); json.dump(dict(m['val'], split='val'), open('$out/$v.eval.json','w'), indent=2)"
done
for v in partial_cnn_conv partial_cnn_conv_twi; do
  [ -f "$out/$v.rgb.eval.json" ] || "$py" -m causeway_train evaluate --run "$out/$v" --data "$data" --mask-mode rgb \
      --json "$out/$v.rgb.eval.json" >"$out/$v.rgb.log" 2>&1
done
"$py" -m causeway_train.report \
  "Vanilla CNN / RGB / no TwI=$out/vanilla_cnn.eval.json" \
  "Partial CNN / RGB / no TwI=$out/partial_cnn_conv.rgb.eval.json" \
  "Partial CNN / RGB / TwI=$out/partial_cnn_conv_twi.rgb.eval.json" \
  "Partial CNN / Conv / no TwI=$out/partial_cnn_conv.eval.json" \
  "Partial CNN / Conv / TwI=$out/partial_cnn_conv_twi.eval.json" \
  "Partial CNN + Object / Conv / no TwI=$out/partial_cnn_object_no_twi.eval.json" \
  "Partial CNN + Object / Conv / TwI=$out/partial_cnn_object.eval.json" \
  "Object-level attention (TwI)=$out/partial_cnn_object_attention.eval.json" | tee "$out/table.md"
