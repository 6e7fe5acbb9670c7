# The shipped fine stage (assets/models/ppo_lstm_fine): the shipped agent's network cloned (one round of independent states, then
# DAgger) on a zoomed view of the last few degrees. The coarse agent's stop test (0.25 px at
# 64 px over a box of the part plus 0.6 x its size on every side) accepts 5 deg errors in 70 %
# of poses and 8 deg in 20 % (benchmarks/stop_test.py): the drawing it sees hardly shows them.
# Here the box is the part plus 0.15 x its size (1.7 x the scale), drawn at 128 px and averaged
# to 64 (grey levels keep where a line lies within a pixel), and a unit action is 4 deg / 3 % of
# the size, so the same 64 px network reads errors 3-4 x finer. Starts within 8 deg / 4 % per
# axis: where the coarse stage stops. Trains from the shipped model (init_from), no PPO steps.
name: fine_stage
algo: recurrent_ppo
seed: 0
total_timesteps: 0
n_envs: 2
vec_env: subproc
env:
  sources: [procedural, seen]
  procedural_pool: 20000
  procedural_weight: 0.5
  procedural_mates: [hole, top, slot, under]
  goal_mode: sampled
  task_repeats: 4
  image_size: 64
  supersample: 2
  motion_range: 0.15
  view_jitter_frac: 0.05
  action_type: continuous
  max_translation_frac: 0.03
  max_rotation_deg: 4.0
  start_translation_frac: [0.0, 0.04]
  start_rotation_deg: [0.0, 8.0]
  max_steps: 12
  depth_action: false
policy:
  features_width: 32
  fuse_after: 2
  features_dim: 256
  net_arch: [256]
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
  steps_per_round: 15000
  rounds: 4
  independent_rounds: 1
  shards: 2  # fixes the data (each shard seeded apart); workers only say how many run at once
  workers: 2
  epochs: 3
  batch_size: 128
  chunk: 8
  lr: 1.0e-4
  noise: 0.3
  max_episode_steps: 8
  value_coef: 0.02
  expert_first: false
checkpoint_every: 5000
eval_every: 10000
eval_episodes: 20
init_from: assets/models/ppo_lstm/model.zip
eval_env:
  sources: [seen]
  start_translation_frac: [0.04, 0.04]
  start_rotation_deg: [8.0, 8.0]
