"""synbench_rsl_rl: PPO from rsl-rl-lib over a VecEnv adapter of any synbench agent (first-party plugin)."""
