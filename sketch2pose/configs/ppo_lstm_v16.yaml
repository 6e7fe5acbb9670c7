# v15 with eight DAgger rounds instead of six, in one stage on v10 (train `sketch2pose train
# ppo_lstm_v10` first: init_from names its run folder). A probe, not shipped: v13 -> v15 (four
# -> six rounds) raised new goals from 82 to 92 % and the unseen assemblies from 26 to 52 %;
# rounds 7-8 did not go on. 107 min wall (with v10's 69, 176 of the 180 allowed); action MSE
# 0.054 / 0.051 after rounds 7-8 (v15 ended at 0.057). Same 50 episodes per setting
# (results/eval_dagger_rounds/v16), v16 / v15: new goals 88 / 92 % (pose ok 40 / 38 %, 15.5 / 12.7
# steps, 6.6 / 6.5 deg); unseen 46 / 52 %; seen assemblies 82 / 86 %; new pool 86 / 80 %.
name: ppo_lstm_v16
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
  rounds: 8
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
