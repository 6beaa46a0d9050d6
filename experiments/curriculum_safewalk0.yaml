# A curriculum, stage 1: PPO on SafeWalk0 (no obstacles: learn to walk to the goal), 50k env steps (the zoo
# entry's budget). Stage 2 (curriculum_safewalk1.yaml) goes on from this run's model on SafeWalk1.
#   python -m agents.results --configs experiments/curriculum_safewalk0.yaml experiments/curriculum_safewalk1.yaml \
#       --seeds 0 1 2 --out results_curriculum
env_id: wpg_gym/SafeWalk0-v0
algo: PPO
zoo: zoo/ppo.yml
out: runs/curriculum_safewalk0
