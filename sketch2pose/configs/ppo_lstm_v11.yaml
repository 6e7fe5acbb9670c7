# The shipped agent: v10 (`sketch2pose train ppo_lstm_v10`, 59 min) fine-tuned by one more DAgger
# round: 20k steps of its own rollouts (expert_first: false, episodes cut after 8 steps, noise
# 0.3), 3 epochs at lr 1e-4, no RL (5 min). Train v10 first: init_from names its run folder.
# Found by the dagger_episode_8 / _30 pair (results/eval_dagger_episode_*): both fine-tunes read
# new goals better than v10 (80 % / 85 % vs 65 % of 20 episodes); the longer rollouts did not help
# beyond the round itself, so v11 keeps v10's 8 steps. v11 itself (results/eval_v11): new goals
# 65 % (as v10) but closer poses, 7.9 vs 10.3 deg median rotation; the same config as
# dagger_episode_8 gave 65 % instead of 80 %: runs are not bit-identical and 20 episodes vary.
name: ppo_lstm_v11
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
  rounds: 1
  independent_rounds: 0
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
init_from: runs/ppo_lstm_v10/best_model.zip
eval_env:
  sources:
  - seen
  start_translation_frac:
  - 0.3
  - 0.3
  start_rotation_deg:
  - 30.0
  - 30.0
