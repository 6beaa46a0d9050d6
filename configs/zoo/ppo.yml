# PPO on the SafeWalk envs, keyed by env id as rl-zoo3 reads it (wpg-gym train reads it too: `zoo: zoo/ppo.yml`).
# python -m rl_zoo3.train --algo ppo --env wpg_gym/SafeWalk1-v0 --gym-packages wpg_gym --vec-env subproc \
#   --conf-file "$(wpg-gym configs zoo/ppo)"
# Observations (goal ±20 m, CoM acceleration ±30, flags 0/1) and returns (progress ~0.1 per step, +10 at the goal)
# are normalised by VecNormalize; otherwise the settings that reached 90% / 82% (seeds 0 / 1) on SafeWalk1 at 200k.
wpg_gym/SafeWalk1-v0: &ppo
  n_envs: 2
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.005
wpg_gym/SafeWalk2-v0:
  <<: *ppo
  n_timesteps: !!float 3e5
wpg_gym/SafeWalk0-v0:
  <<: *ppo
  n_timesteps: !!float 5e4
# the crowd levels: the same settings; a policy that sees the crowd as a set is the config's (ppo_safewalk4_sets)
wpg_gym/SafeWalk3-v0:
  <<: *ppo
  n_timesteps: !!float 3e5
wpg_gym/SafeWalk4-v0:
  <<: *ppo
  n_timesteps: !!float 3e5
