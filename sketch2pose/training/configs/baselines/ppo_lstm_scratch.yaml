# Ablation: PPO-LSTM without the warm start (same network and RL budget as ppo_lstm).
name: ppo_lstm_scratch
algo: recurrent_ppo
seed: 0
total_timesteps: 5000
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
  learning_rate: 1.0e-4
  gamma: 0.975
  clip_range: 0.2
  batch_size: 100
  n_steps: 200
  n_epochs: 4
  ent_coef: 0.0
  target_kl: 0.02
checkpoint_every: 5000
eval_every: 10000
eval_episodes: 10
eval_env:
  sources: [seen]
  start_translation_frac: [0.3, 0.3]
  start_rotation_deg: [30.0, 30.0]
