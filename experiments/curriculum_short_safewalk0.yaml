# A shorter curriculum, stage 1: PPO on SafeWalk0 for 20k env steps (every seed of the 50k stage reached
# 100% validation success by 10k). Stage 2 (curriculum_short_safewalk1.yaml): 80k on SafeWalk1, 100k in all.
#   python -m agents.results --configs experiments/curriculum_short_safewalk0.yaml \
#       experiments/curriculum_short_safewalk1.yaml --seeds 0 1 2 --out results_curriculum_short
env_id: wpg_gym/SafeWalk0-v0
algo: PPO
zoo: zoo/ppo.yml
total_timesteps: 20000
out: runs/curriculum_short_safewalk0
