# Shipped in session 9, replaced by v15 (six rounds): v12 (four DAgger rounds on v10; train `sketch2pose train ppo_lstm_v10` first,
# 59 min: init_from names its run folder) on a wider procedural mix: besides shafts in holes and
# parts on top, sliders in a rail's slot (mostly hidden inside it) and pins up through a hole from
# below (`partgen.MATES`), the kinds of mate the two unseen assemblies have and no training pair
# had. 31 min wall. On the same 50 episodes per setting (results/eval_dagger_rounds/): new goals
# 82 % (v12 80 %, v11 70 %), 6.7 deg; slot and under pairs 54 % with 9.3 deg (v12 50 %, 26.6 deg);
# the unseen assemblies 26 % (v12 36 %, v11 24 %): the wider mix did not make those read.
name: ppo_lstm_v13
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
  rounds: 4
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
