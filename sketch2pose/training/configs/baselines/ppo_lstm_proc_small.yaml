# Ablation (reduced scale): a warm start on procedural parts + the 10 seen pairs, against
# ppo_lstm_seen, the same warm start on the seen pairs only (1 round of 15k samples, 4 epochs, no RL).
name: ppo_lstm_proc_small
algo: recurrent_ppo
seed: 0
total_timesteps: 0
n_envs: 2
vec_env: subproc
env:
  sources: [procedural, seen]
  image_size: 64
  action_type: continuous
  start_translation_frac: [0.0, 0.35]
  start_rotation_deg: [0.0, 35.0]
  max_steps: 60
  depth_action: false
policy:
  features_width: 32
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
  steps_per_round: 15000
  rounds: 1
  epochs: 4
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
