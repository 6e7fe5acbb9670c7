# Supersampling probe (reduced scale): the shipped agent (v2) fine-tuned with 2 rounds of 8k
# states (expert, then DAgger; 3 epochs, lr 1e-4, no RL) with supersample 1; the pair
# (supersample_probe_1 / _4) says whether drawings averaged down from 4x (grey levels: where a
# line lies within a pixel) let the agent step more precisely near the goal
# (`sketch2pose evaluate --only step_error`). Result (README, results/eval_ss4): 50 % vs 70 %
# success at training time, but on v2's evaluation episodes no gain in the true error (pose ok,
# step error near the goal) from this short fine-tune.
# (fuse_after: 2 since v10, the shipped agent, fuses after two convolutions; run now, this fine-tunes v10.)
name: supersample_probe_1
algo: recurrent_ppo
seed: 0
total_timesteps: 0
n_envs: 2
vec_env: subproc
env:
  sources: [procedural, seen]
  procedural_pool: 20000
  procedural_weight: 0.6
  image_size: 64
  supersample: 1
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
  steps_per_round: 8000
  rounds: 2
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
