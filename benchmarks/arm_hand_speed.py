"""How fast the Panda can move the hand at the task height, by direction.

Commands 1 m/s (and 1 rad/s) from several start poses and reports the mean
palm speed over 0.2 s and whether the joint speed limits slowed it.

    python benchmarks/arm_hand_speed.py
"""

from __future__ import annotations

import numpy as np
from dm_control import composer

from graspsuite.tasks.grasp_world import GraspWorld

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def main():
  task = GraspWorld(mount="arm")
  env = composer.Environment(task, random_state=0)
  env.reset()
  physics = env.physics
  task.place_prop(physics, (0.0, 0.8), 0.0)
  palm = physics.bind(task.hand.palm_site)
  print("start (x, y)   command          mean speed over 0.2 s   speed-limited steps")
  for start in ((0.35, 0.0), (0.5, 0.0), (0.6, 0.0), (0.5, -0.2)):
    for name, action in (("vx +1 m/s", (1, 0, 0)), ("vx -1 m/s", (-1, 0, 0)),
                         ("vy +1 m/s", (0, 1, 0)), ("yaw +1 rad/s", (0, 0, 1))):
      task.place_hand(physics, start, 0.0)
      physics.forward()
      origin = palm.xpos.copy()
      heading0 = np.arctan2(palm.xmat[5], palm.xmat[2])
      limited = 0
      for _ in range(10):
        env.step(np.concatenate([action, np.zeros(3)]))
        limited += task.controller.status.speed_limited
      if name.startswith("yaw"):
        speed = np.angle(np.exp(1j * (np.arctan2(palm.xmat[5], palm.xmat[2]) - heading0))) / 0.2
        unit = "rad/s"
      else:
        speed = np.linalg.norm(palm.xpos[:2] - origin[:2]) / 0.2
        unit = "m/s"
      print(f"{str(start):14s} {name:16s} {speed:6.2f} {unit:5s}              {limited:2d}/10")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
