"""Runnable examples: ``python -m endonav.examples.sb3_ppo`` (Stable-Baselines3 PPO with
the paper's settings on FreeCylinder)."""
