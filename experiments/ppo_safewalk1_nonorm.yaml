# Ablation: the shipped PPO on SafeWalk1 without VecNormalize (the settings that reached 90% / 82% before).
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
normalize: false
out: runs/ppo_safewalk1_nonorm
