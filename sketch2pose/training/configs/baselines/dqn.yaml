# DQN on Discrete(12) actions (thesis baseline), from scratch.
name: dqn
algo: dqn
seed: 0
total_timesteps: 3000
n_envs: 2
vec_env: subproc
env:
  sources: [procedural, seen]
  image_size: 64
  action_type: discrete
  start_translation_frac: [0.0, 0.35]
  start_rotation_deg: [0.0, 35.0]
  max_steps: 60
  depth_action: false
policy:
  features_width: 32
  features_dim: 256
  net_arch: [256]
hyperparams:
  learning_rate: 1.0e-4
  gamma: 0.975
  batch_size: 100
  buffer_size: 20000
  learning_starts: 500
  train_freq: 4
  target_update_interval: 1000
  exploration_fraction: 0.3
checkpoint_every: 1500
eval_every: 1500
eval_episodes: 10
eval_env:
  sources: [seen]
  start_translation_frac: [0.3, 0.3]
  start_rotation_deg: [30.0, 30.0]
