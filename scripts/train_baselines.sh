#!/usr/bin/env bash
# Table 1's baselines (DQN, PPO discrete, PPO, PPO-LSTM from scratch: one budget, 10k environment
# steps each, no warm start; sketch2pose/training/configs/baselines/) and the warm-start ablations,
# one after another; each resumes from its last checkpoint when run again. Name configs to train
# only those. Then: sketch2pose evaluate --episodes 20 --only table1 ablation fig7 --out results/eval_table1
# The shipped agent is trained by
#   sketch2pose train agent_stage1 && sketch2pose train agent_stage2 --ship assets/models/ppo_lstm
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-osmesa}"
configs=("$@")
[ ${#configs[@]} -gt 0 ] || configs=(dqn ppo_discrete ppo ppo_lstm_scratch ppo_lstm_seen ppo_lstm_proc_small)
for c in "${configs[@]}"; do
  .venv/bin/sketch2pose train "$c" --run "runs/$c" --resume
done
