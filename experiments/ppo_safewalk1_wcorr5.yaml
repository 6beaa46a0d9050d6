# Filter-aware reward: the filter's correction costs 5 per metre instead of 1, so that the policy learns
# proposals the filter need not move (expected: higher success with the filter off, fewer interventions).
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
env_config: {w_correction: 5.0}
out: runs/ppo_safewalk1_wcorr5
