#!/usr/bin/env bash
# Fig. 8's sweep over the number of trained goals (reduced scale: short fine-tunes of the shipped agent, ~6 min per run on 2 CPU cores):
# the same fine-tune on the 10 seen pairs with 1, 4, 16 fixed goals per pair or a new goal every
# episode. Each run resumes when run again. Then: sketch2pose evaluate --only fig8_sweep
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-osmesa}"
for k in 1 4 16 all; do
  .venv/bin/sketch2pose train "fig8_goals_$k" --run "runs/fig8_goals_$k" --resume
done
