# A shorter curriculum, stage 2: PPO on SafeWalk1 for 80k env steps from stage 1's model (20k on
# SafeWalk0; the command is in curriculum_short_safewalk0.yaml): 100k env steps in all.
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
total_timesteps: 80000
init_from: results_curriculum_short/runs/curriculum_short_safewalk0/seed{seed}
out: runs/curriculum_short_safewalk1
