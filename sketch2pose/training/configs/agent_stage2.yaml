# The shipped coarse agent, stage 2 of 2 (assets/models/ppo_lstm): stage 1's network
# (init_from: train agent_stage1 first) fine-tuned by six DAgger rounds of 20k steps of its own
# rollouts, labelled by the expert, on a wider procedural mix (shafts in holes, parts on top,
# in slots and under), 3 epochs per round, lr 1e-4, no PPO steps. About 64 min on 2 CPU cores.
# sketch2pose train agent_stage2 --ship assets/models/ppo_lstm copies the best model here.
# Why these values: docs/experiments.md (v13-v15).
name: agent_stage2
algo: recurrent_ppo
seed: 0
total_timesteps: 0
n_envs: 2
vec_env: subproc
env:
  sources:
  - procedural
  - seen
  procedural_pool: 20000
  procedural_weight: 0.5
  procedural_mates: [hole, top, slot, under]
  goal_mode: sampled
  task_repeats: 4
  image_size: 64
  action_type: continuous
  start_translation_frac:
  - 0.0
  - 0.35
  start_rotation_deg:
  - 0.0
  - 35.0
  max_steps: 60
  depth_action: false
policy:
  features_width: 32
  fuse_after: 2
  features_dim: 256
  net_arch:
  - 256
  lstm_hidden_size: 128
hyperparams:
  learning_rate: 1.0e-05
  gamma: 0.975
  clip_range: 0.1
  batch_size: 100
  n_steps: 200
  n_epochs: 4
  ent_coef: 0.0
  target_kl: 0.02
warm_start:
  steps_per_round: 20000
  rounds: 6
  independent_rounds: 0
  shards: 2  # fixes the data (each shard seeded apart); workers only say how many run at once
  workers: 2
  epochs: 3
  batch_size: 128
  chunk: 8
  lr: 0.0001
  noise: 0.3
  max_episode_steps: 8
  value_coef: 0.02
  expert_first: false
checkpoint_every: 5000
eval_every: 10000
eval_episodes: 20
init_from: runs/agent_stage1/best_model.zip
eval_env:
  sources:
  - seen
  start_translation_frac:
  - 0.3
  - 0.3
  start_rotation_deg:
  - 30.0
  - 30.0
