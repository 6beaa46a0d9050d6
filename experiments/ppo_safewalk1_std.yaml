# Lever: a narrower initial action noise. SB3's PPO starts with std 1 on actions in [-1, 1], so early
# footsteps are mostly clipped to the box's corners and the robot barely heads anywhere; log_std_init -1
# starts at std 0.37.
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
hyperparameters: {policy_kwargs: {log_std_init: -1.0}}
out: runs/ppo_safewalk1_std
