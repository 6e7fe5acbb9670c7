#!/usr/bin/env bash
# Train the thesis's baselines and the PPO-LSTM ablations one after another (each resumes from its
# last checkpoint when run again). The shipped agent is trained by
#   sketch2pose train agent_stage1 && sketch2pose train agent_stage2 --ship assets/models/ppo_lstm
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-osmesa}"
for cfg in "${@:-ppo_lstm_seen ppo_lstm_proc_small dqn ppo ppo_discrete ppo_lstm_scratch}"; do
  for c in $cfg; do
    .venv/bin/sketch2pose train "$c" --run "runs/$c" --resume
  done
done
