# The shipped coarse agent, stage 1 of 2: PPO-LSTM (sb3-contrib RecurrentPPO) over the
# shared-weight CNN of both 64 px drawings (maps fused after two convolutions, LSTM 128),
# warm-started by behaviour cloning of the simulator's expert: one round of 50k independent
# states (fresh resets; half procedural pairs from a pool of 20000, half the 10 seen pairs,
# goals sampled near the assembled pose), then one DAgger round of 50k on its own rollouts,
# then 10k PPO-LSTM steps. Depth is not an action (the solver settles it by contact);
# value_coef is small so that the value loss does not drown the action loss in the shared CNN.
# About 60-70 min on 2 CPU cores. Then: sketch2pose train agent_stage2 (init_from names this run).
# Why these values: docs/experiments.md (v2-v10).
name: agent_stage1
algo: recurrent_ppo
seed: 0
total_timesteps: 10000
n_envs: 2
vec_env: subproc
env:
  sources: [procedural, seen]
  procedural_pool: 20000
  procedural_weight: 0.5
  goal_mode: sampled
  task_repeats: 4
  image_size: 64
  action_type: continuous
  start_translation_frac: [0.0, 0.35]
  start_rotation_deg: [0.0, 35.0]
  max_steps: 60
  depth_action: false
policy:
  features_width: 32
  fuse_after: 2
  features_dim: 256
  net_arch: [256]
  lstm_hidden_size: 128
hyperparams:
  learning_rate: 1.0e-5
  gamma: 0.975
  clip_range: 0.1
  batch_size: 100
  n_steps: 200
  n_epochs: 4
  ent_coef: 0.0
  target_kl: 0.02
warm_start:
  steps_per_round: 50000
  rounds: 2
  independent_rounds: 1
  shards: 2  # fixes the data (each shard seeded apart); workers only say how many run at once
  workers: 2
  epochs: 8
  batch_size: 128
  chunk: 8
  lr: 5.0e-4
  noise: 0.3
  max_episode_steps: 8
  value_coef: 0.02
checkpoint_every: 5000
eval_every: 10000
eval_episodes: 30
eval_env:
  sources: [seen]
  start_translation_frac: [0.3, 0.3]
  start_rotation_deg: [30.0, 30.0]
