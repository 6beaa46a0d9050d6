# PPO on SafeWalk3 (CrowdNav's circle crossing: 5 ORCA people at 0.5–1.5 m/s, the robot invisible to them)
# through the MPC filter, the policy reading the sensed people and obstacles as a set (agents.sets):
# wpg-gym train ppo_safewalk3_sets. The other hyperparameters and the budget are the rl-zoo3 entry's
# (zoo/ppo.yml); the envs run in the native vector env, one worker process per core.
env_id: wpg_gym/SafeWalk3-v0
algo: PPO
zoo: zoo/ppo.yml
max_episode_steps: 200
vec_env: native
hyperparameters:
  policy_kwargs:
    features_extractor_class: sets
    features_extractor_kwargs: {pooling: attention, hidden: 64, features_dim: 128}
seed: 0
out: runs/ppo_safewalk3_sets
