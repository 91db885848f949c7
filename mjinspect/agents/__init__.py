"""Reference agents: discretized tabular Q-learning/SARSA and DDPG, in numpy."""
