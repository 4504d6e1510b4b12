"""The physical numbers quoted in docs/physics.md, measured and printed.

* a 5 N and an 8 N push for 0.3 s on the free cube: slide distance and peak
  speed against the impulse-and-friction estimate;
* a closed hand holding the cube for 10 s after a 0.2 m lift: how far the cube
  moves relative to the palm, on both mounts.

    python benchmarks/physics_checks.py
"""

from __future__ import annotations

import numpy as np
from dm_control import composer

from graspsuite.entities import props
from graspsuite.tasks.grasp_world import GraspWorld

CLOSE = np.array([0, 0, 0, 2.0, 2.0, 2.0])


def world(mount):
  task = GraspWorld(mount=mount)
  env = composer.Environment(task, random_state=0)
  env.reset()
  return env, task


def push(force):
  env, task = world("floating")
  physics = env.physics
  task.place_hand(physics, (0.2, -0.5), 0.0)
  task.place_prop(physics, (0.5, 0.0), 0.0)
  physics.forward()
  body = physics.bind(task.prop.root_body)
  start, peak = body.xpos.copy(), 0.0
  for i in range(100):
    body.xfrc_applied[:3] = (force, 0.0, 0.0) if i < 15 else 0.0
    env.step(np.zeros(6))
    peak = max(peak, physics.bind(task.prop.velocity_sensor).sensordata[0])
  estimate, speed = props.push_slide_estimate(force, 0.3, props.CUBE.mass)
  return np.linalg.norm(body.xpos - start), peak, estimate, speed


def hold(mount):
  env, task = world(mount)
  physics = env.physics
  task.place_prop(physics, (0.6, 0.0), 0.0)
  task.place_hand(physics, (0.6 - 0.035 - 0.004, 0.0), 0.0)
  physics.forward()
  for _ in range(50):
    env.step(CLOSE)
  task.lift_velocity = 0.2
  for _ in range(50):
    env.step(CLOSE)
  task.lift_velocity = 0.0
  cube, palm = physics.bind(task.prop.root_body), physics.bind(task.hand.palm_site)
  relative, height = cube.xpos - palm.xpos, cube.xpos[2]
  for _ in range(500):
    env.step(CLOSE)
  return np.linalg.norm(cube.xpos - palm.xpos - relative), height, cube.xpos[2]


def main():
  for force in (5.0, 8.0):
    moved, peak, estimate, speed = push(force)
    print(f"push {force:.0f} N x 0.3 s: slid {moved:.4f} m (estimate {estimate:.4f} m), "
          f"peak {peak:.2f} m/s (estimate {speed:.2f} m/s)")
  for mount in ("floating", "arm"):
    drift, before, after = hold(mount)
    print(f"hold 10 s after a 0.2 m lift, {mount}: cube moved {1000 * drift:.1f} mm relative to "
          f"the palm; height {before:.3f} -> {after:.3f} m")


if __name__ == "__main__":
  main()
