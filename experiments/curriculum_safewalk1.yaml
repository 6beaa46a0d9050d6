# A curriculum, stage 2: PPO on SafeWalk1 from stage 1's model and VecNormalize statistics (init_from, the
# same seed), 150k env steps: 200k in all, the shipped ppo_safewalk1's budget. The init_from path is where
# `agents.results --out results_curriculum` (the command in curriculum_safewalk0.yaml) puts stage 1.
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
total_timesteps: 150000
init_from: results_curriculum/runs/curriculum_safewalk0/seed{seed}
out: runs/curriculum_safewalk1
