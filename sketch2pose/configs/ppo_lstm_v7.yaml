# The shipped agent: PPO-LSTM (sb3-contrib RecurrentPPO) over the shared-weight CNN of both
# drawings, warm-started by behaviour cloning + DAgger on procedural and seen parts.
# v2: the same budget, but 60 % of the episodes from a pool of 20000 procedural pairs (v1 drew
# one episode in 11 from a pool of 2000 and did 40 % on its pool against 5 % on a new one).
# v7 (session 6): v2's recipe with 128 px drawings (4x the pixels on the moved part's lines),
# 2 x 20k states, 4 epochs, no RL. Probe (a feed-forward copy of the network cloned on 20k
# independent 128 px states of the seen pairs, the procedure of scripts/bc_probe.py): on the seen pairs 75 %
# success in 12.5 steps, median rotation 4.2 deg, plane 1.2 % (v2 at 64 px: 65 %, 44 steps,
# 7.7 deg, 2.9 %).
# Result (57 min wall, the first 10 min sharing the CPU): action MSE 0.050 (v2 0.039 after 60k
# states x 6 epochs); training-time evaluation 27 % success (the 128 px stop test is stricter),
# pose ok 30 %, median rotation 7.5 deg; on v2's episodes (`sketch2pose evaluate --model
# runs/ppo_lstm_v7/model.zip --episodes 20 --only sec45 fig8 step_error --out results/eval_v7`)
# seen assembled pose ok 30 % (v2 35 %), 8.2 deg (7.7), new goals pose ok 10 % (10 %), unseen
# 0 % (0 %), step error at 3 deg 1.93 (1.78). Not better: not shipped. The probe's gain on the
# seen pairs comes from its recipe (the 10 pairs alone, independent states, no LSTM), not from
# the resolution (the 64 px probe does as well); which of the three is untested.
# Thesis starting point: gamma 0.975, clip 0.2, Adam, lr 1e-4, batch 100 (see README "Training").
name: ppo_lstm_v7
algo: recurrent_ppo
seed: 0
total_timesteps: 0
n_envs: 2
vec_env: subproc
env:
  sources: [procedural, seen]
  procedural_pool: 20000
  procedural_weight: 0.6
  image_size: 128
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
  # Try 1 (3 rounds x 20k, 3 epochs, value_coef 0.5): action MSE 0.25, 7 % success: the value
  # loss (MSE ~2.5) drowned the action loss in the shared CNN. Try 2 (value_coef 0.02, 2 x 30k,
  # 6 epochs): MSE 0.10, 10 % success, the part drifting along view_dir (median 350 mm): the
  # depth action is not observable. Now depth_action: false (the solver settles depth by contact).
  steps_per_round: 20000
  rounds: 2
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
