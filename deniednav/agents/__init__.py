"""Stable-Baselines3 agents: the VecEnv adapter, the paper's CNN, hyper-parameters and model builders."""
