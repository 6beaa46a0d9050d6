# Lever on the residual policy: ppo_safewalk1_gap with a narrower initial action noise (log_std_init −1:
# std 0.37, so ±0.18 around the gap heuristic's action at prior_scale 0.5), so that training explores
# near the prior instead of around it.
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
total_timesteps: 100000
prior: gap
prior_scale: 0.5
hyperparameters: {policy_kwargs: {log_std_init: -1.0}}
out: runs/ppo_safewalk1_gap_std
