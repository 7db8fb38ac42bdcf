#!/usr/bin/env bash
# Files one finished training run into a results directory the way compare_schemes.sh does, for
# runs trained by hand (other flags than a scheme comparison's): DIR/NAME/{config,log,metrics},
# DIR/NAME.val.eval.json (the run's own final validation evaluation), DIR/NAME.test.eval.json
# (evaluated here, on the TEST split), DIR/NAME.time (GNU time -v of the training, if given).
# Usage: models/scripts/collect_run.sh RUN DATA DIR NAME [TIME_FILE]
set -euo pipefail
run=${1:?run directory}; data=${2:?dataset directory}; dir=${3:?results directory}; name=${4:?row name}
py=${PYTHON:-models/.venv/bin/python}
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$dir/$name"
cp "$run/config.json" "$run/log.jsonl" "$run/metrics.json" "$dir/$name/"
if [ -n "${5:-}" ]; then
  # GNU time writes its report after the training exits, a moment after metrics.json appears:
  # wait for it rather than file an empty one.
  for _ in $(seq 120); do [ -s "$5" ] && break; sleep 1; done
  [ -s "$5" ] || { echo "collect_run.sh: $5 is still empty after 120 s" >&2; exit 1; }
  cp "$5" "$dir/$name.time"
fi
"$py" -c "import json; m=json.load(open('$run/metrics.json')); json.dump(dict(m['val'], split='val'), open('$dir/$name.val.eval.json','w'), indent=2)"
[ -f "$dir/$name.test.eval.json" ] || nice -n 19 "$py" -m causeway_train evaluate --run "$run" --data "$data" \
    --split test --json "$dir/$name.test.eval.json" >"${TMPDIR:-/tmp}/$name.test.log" 2>&1
