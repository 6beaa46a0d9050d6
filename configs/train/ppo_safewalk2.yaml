# PPO on SafeWalk2 (static obstacles and people crossing) through the MPC safety filter: wpg-gym train ppo_safewalk2
# The hyperparameters, the budget (300k env steps) and VecNormalize are the rl-zoo3 entry's (zoo/ppo.yml), its
# 1024-step rollouts collected as 16 robots x 64 steps in the native vector env (as ppo_safewalk1).
env_id: wpg_gym/SafeWalk2-v0
algo: PPO
zoo: zoo/ppo.yml
seed: 0
out: runs/ppo_safewalk2
n_envs: 16
vec_env: native
hyperparameters: {n_steps: 64}
measure_infeasible: false   # the training envs skip the phase-1 measure of infeasible cycles: reported, never acted on
