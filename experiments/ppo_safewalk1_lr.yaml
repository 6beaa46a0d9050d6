# Lever: larger PPO steps (learning rate 1e-3 instead of 3e-4, 20 epochs per rollout instead of 10).
env_id: wpg_gym/SafeWalk1-v0
algo: PPO
zoo: zoo/ppo.yml
hyperparameters: {learning_rate: !!float 1e-3, n_epochs: 20}
out: runs/ppo_safewalk1_lr
