# A candidate for the shipped agent: PPO-LSTM (sb3-contrib RecurrentPPO) over the shared-weight CNN of both
# drawings, warm-started by behaviour cloning + DAgger on procedural and seen parts.
# v2: the same budget, but 60 % of the episodes from a pool of 20000 procedural pairs (v1 drew
# one episode in 11 from a pool of 2000 and did 40 % on its pool against 5 % on a new one).
# v9: v8's recipe (independent states of the sampled-goal mix, then DAgger) after the fix of
# session 7: until then the warm start fed the policy images divided by 255 twice (SB3 scales
# them itself), so v1-v8 were cloned on drawings 255 x fainter than those they act on. 8 epochs
# per round instead of 10 (time).
# v10: v9 with the two drawings' maps fused after two shared convolutions (16 x 16 maps at 64 px,
# cells of 4 px) instead of three (8 x 8): the feed-forward probe on 30k seen states with new goals
# (scripts/bc_probe.py --fuse-after 2, results/bc_probe_seen_sampled_goals_64_fuse2.json) read new
# goals in 60 % of 20 episodes against 45 % (action MSE 0.073 vs 0.080 after 10 epochs); and 50k
# states per round instead of 40k, as twice the states helped the probe more than anything else.
# Thesis starting point: gamma 0.975, clip 0.2, Adam, lr 1e-4, batch 100 (see README "Training").
name: ppo_lstm_v10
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
  steps_per_round: 50000
  rounds: 2
  independent_rounds: 1
  workers: 2
  epochs: 8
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
