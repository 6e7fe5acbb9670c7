# Fig. 8 sweep (reduced scale): generalisation to new goals against the number of trained goals.
# This run: the 10 seen pairs, a new goal every episode, goals within 20 % / 30 deg
# of the assembled pose. Reduced scale: 1 round of 10k expert states (3 epochs, lr 1e-4, no RL)
# fine-tuning the shipped agent (`init_from`). From scratch at this scale every run ends at 0 %
# (docs/experiments.md, the Fig. 8 sweep).
# scripts/train_fig8_sweep.sh trains the four runs; `sketch2pose evaluate --only fig8_sweep`
# tests each on its own goals and on new ones.
name: fig8_goals_all
algo: recurrent_ppo
seed: 0
total_timesteps: 0
n_envs: 2
vec_env: subproc
env:
  sources: [seen]
  image_size: 64
  action_type: continuous
  start_translation_frac: [0.0, 0.35]
  start_rotation_deg: [0.0, 35.0]
  max_steps: 60
  depth_action: false
  goal_mode: sampled
  goal_translation_frac: 0.2
  goal_rotation_deg: 30.0
  goal_pool: null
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
  steps_per_round: 10000
  rounds: 1
  epochs: 3
  batch_size: 128
  chunk: 8
  lr: 1.0e-4
  noise: 0.3
  max_episode_steps: 8
  value_coef: 0.02
checkpoint_every: 5000
eval_every: 10000
eval_episodes: 20
init_from: assets/models/ppo_lstm/model.zip
eval_env:
  sources: [seen]
  start_translation_frac: [0.3, 0.3]
  start_rotation_deg: [30.0, 30.0]
