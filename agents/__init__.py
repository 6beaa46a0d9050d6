"""Training, evaluation and baseline policies for the SafeWalk environments."""
