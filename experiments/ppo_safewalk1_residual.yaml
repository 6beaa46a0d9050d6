# Lever: a residual policy on the sidestep heuristic (agents.residual). The action corrects sidestep's,
# a = clip(sidestep(obs) + 0.5·a_π): the untrained policy (a_π ≈ 0, its mean) walks as sidestep does
# (93% with the filter on SafeWalk1's test layouts), and PPO learns what to change.
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
prior: sidestep
prior_scale: 0.5
out: runs/ppo_safewalk1_residual
