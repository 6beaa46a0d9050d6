# TD3 on SafeWalk2 (static obstacles and people) through the MPC safety filter (zoo/td3.yml, 300k env steps).
env_id: wpg_gym/SafeWalk2-v0
algo: TD3
zoo: zoo/td3.yml
out: runs/td3_safewalk2
