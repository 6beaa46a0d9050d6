# PPO on SafeWalk1 (static obstacles) through the MPC safety filter: wpg-gym train ppo_safewalk1
# The hyperparameters, the budget (200k env steps) and VecNormalize are the rl-zoo3 entry's (zoo/ppo.yml),
# with its rollout of 1024 env steps collected as 16 robots x 64 steps instead of 2 x 512, in one
# native vector env sharded over a worker process per core: the same samples per update and the same
# updates, with one policy call per 16 env steps instead of per 2 (docs/training.md has the timing and
# the results against the zoo's 2 x 512).
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
seed: 0
out: runs/ppo_safewalk1
n_envs: 16
vec_env: native
hyperparameters: {n_steps: 64}
measure_infeasible: false   # the training envs skip the phase-1 measure of infeasible cycles: reported, never acted on
