# PPO on SafeWalk1 (static obstacles) through the MPC safety filter.
# python -m agents.train --config configs/train/ppo_safewalk1.yaml
env_id: wpg_gym/SafeWalk1-v0
safety_filter: mpc
algo: PPO
total_timesteps: 200000
n_envs: 2
vec_env: subproc
seed: 0
max_episode_steps: 120
eval_episodes: 20
out: runs/ppo_safewalk1
hyperparameters:
  n_steps: 512
  batch_size: 128
  learning_rate: 0.0003
  gamma: 0.99
  ent_coef: 0.005
