# Table 1 baseline (thesis section 4.1): PPO-LSTM, the shipped agent's network, from scratch.
# Every Table 1 agent gets the same budget: 10k environment steps (the RL steps of the shipped
# agent's stage 1), the same training environment as agent_stage1 and no warm start, so that the
# rows differ only in the algorithm; the shipped agent's row adds its warm start (its budget is
# printed beside it). The thesis's hyperparameters: gamma 0.975, lr 1e-4, batch 100.
name: ppo_lstm_scratch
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
  learning_rate: 1.0e-4
  gamma: 0.975
  clip_range: 0.2
  batch_size: 100
  n_steps: 200
  n_epochs: 4
  ent_coef: 0.0
  target_kl: 0.02
checkpoint_every: 2500
eval_every: 5000
eval_episodes: 10
eval_env:
  sources: [seen]
  start_translation_frac: [0.3, 0.3]
  start_rotation_deg: [30.0, 30.0]
