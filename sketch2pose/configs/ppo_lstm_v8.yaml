# A candidate for the shipped agent: PPO-LSTM (sb3-contrib RecurrentPPO) over the shared-weight CNN of both
# drawings, warm-started by behaviour cloning + DAgger on procedural and seen parts.
# v2: the same budget, but 60 % of the episodes from a pool of 20000 procedural pairs (v1 drew
# one episode in 11 from a pool of 2000 and did 40 % on its pool against 5 % on a new one).
# v8: the probe's recipe (scripts/bc_probe.py: independent states, sampled goals) in the agent:
# round 0 clones 40k independent states (fresh resets, goals sampled around the assembled pose,
# half of them procedural, 4 resets per procedural scene), round 1 is DAgger on 40k rollout steps
# (the LSTM sees its own hidden states), 10 epochs each; then v2's short RL fine-tune.
# Result (51 min wall, the warm start 47 of them; action MSE 0.101 after round 0, 0.061 after round 1): worse than v2 on
# every setting of `sketch2pose evaluate --model runs/ppo_lstm_v8/best_model.zip --episodes 20
# --only sec45 fig8 step_error fig9 --out results/eval_v8`: seen assemblies 20 % (v2 65 %), new
# goals 20 % (25 %), unseen 0 % (25 %). Not shipped. Trained before the fix of the warm start's
# image scaling (see ppo_lstm_v9.yaml).
# Thesis starting point: gamma 0.975, clip 0.2, Adam, lr 1e-4, batch 100 (see README "Training").
name: ppo_lstm_v8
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
  steps_per_round: 40000
  rounds: 2
  independent_rounds: 1
  workers: 2
  epochs: 10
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
