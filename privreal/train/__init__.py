"""Training: the rsl-rl VecEnv adapter, PPO configuration, the training loop, checkpoints."""
