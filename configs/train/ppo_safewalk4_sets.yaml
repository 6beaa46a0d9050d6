# PPO on SafeWalk4 (a walled room, 0.2 people per m²) through the MPC filter, the policy reading the sensed
# people and obstacles as a set (attention over the observation's slots, agents.sets): wpg-gym train ppo_safewalk4_sets
# The other hyperparameters and the budget (300k env steps) are the rl-zoo3 entry's (zoo/ppo.yml); the envs run
# in the native vector env, one worker process per core. No trained result is shipped yet (docs/training.md).
env_id: wpg_gym/SafeWalk4-v0
algo: PPO
zoo: zoo/ppo.yml
max_episode_steps: 200
vec_env: native
hyperparameters:
  policy_kwargs:
    features_extractor_class: sets
    features_extractor_kwargs: {pooling: attention, hidden: 64, features_dim: 128}
seed: 0
out: runs/ppo_safewalk4_sets
