"""The relation model, pure maths: the cylindrical frame, the distribution and its updates,
learning from demonstrations, the paper's baselines and the planner. Imports only agent.core."""
