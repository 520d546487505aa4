"""The learned global policy (paper III.D): gymnasium env, reward, networks, PPO training."""
