"""Many grasp worlds stepped together (the training backend).

    from graspsuite.batched import BatchedGraspEnvironment
    worlds = BatchedGraspEnvironment("train", num_worlds=64, seed=0)
    observation = worlds.reset()                 # (64, 17)
    step = worlds.step(actions)                  # actions (64, 6) -> BatchStep
    observation = worlds.reset(step.last)        # new episodes where they ended
"""

from graspsuite.batched.environment import BatchedGraspEnvironment
from graspsuite.batched.interface import BatchStep, GraspWorlds
from graspsuite.batched.sequential import SequentialWorlds

__all__ = ["BatchStep", "BatchedGraspEnvironment", "GraspWorlds", "SequentialWorlds"]
