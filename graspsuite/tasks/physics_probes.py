"""Physical probes on a GraspWorld: the experiments behind docs/physics.md.

Each probe takes a reset composer environment around a
:class:`~graspsuite.tasks.grasp_world.GraspWorld`, runs one experiment through
the environment's own control steps and returns what it measured; the tests
assert on these numbers and ``benchmarks/physics_checks.py`` prints them.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from graspsuite.entities import barrett_constants

# The paper's push lasts 0.3 s: 15 control steps of 20 ms.
PUSH_STEPS = 15
# Finger torques that close the hand as hard as the actuators allow.
CLOSE_ACTION = np.array([0.0, 0.0, 0.0] + [barrett_constants.MAX_FINGER_TORQUE] * 3)


@dataclasses.dataclass(frozen=True)
class PushResult:
  slid: float          # m, displacement of the cube once it has stopped
  peak_speed: float    # m/s, largest speed along the push
  final_speed: float   # m/s, at the end of the run


@dataclasses.dataclass(frozen=True)
class HoldResult:
  lifted_height: float  # m, cube centre height when the lift stops
  final_height: float   # m, after the hold
  drift: float          # m, how far the cube moved relative to the palm during the hold
  palm_force: float     # N, palm touch sensor reading at the end


def push_cube(env, task, force, steps=100):
  """A horizontal ``force`` (N) on the free-standing prop for 0.3 s, hand out of the way;
  ``steps`` control steps in all (2 s by default: the prop is at rest well before)."""
  physics = env.physics
  task.place_hand(physics, (0.2, -0.5), 0.0)
  task.place_prop(physics, (0.5, 0.0), 0.0)
  physics.forward()
  body = physics.bind(task.prop.root_body)
  velocity = physics.bind(task.prop.velocity_sensor)
  start, peak = body.xpos.copy(), 0.0
  for i in range(steps):
    body.xfrc_applied[:3] = (force, 0.0, 0.0) if i < PUSH_STEPS else 0.0
    env.step(np.zeros(6))
    peak = max(peak, float(velocity.sensordata[0]))
  return PushResult(float(np.linalg.norm(body.xpos - start)), peak,
                    float(np.linalg.norm(velocity.sensordata)))


def lift_and_hold(env, task, close_steps=50, lift_steps=50, hold_steps=500):
  """Closes the hand on the prop (1 s), lifts it 0.2 m (1 s at 0.2 m/s) and holds it
  (10 s by default) with the fingers pressing as hard as they can."""
  physics = env.physics
  task.place_prop(physics, (0.6, 0.0), 0.0)
  # Palm just short of the cube's near face (half of the 70 mm side plus 4 mm).
  task.place_hand(physics, (0.6 - 0.035 - 0.004, 0.0), 0.0)
  physics.forward()
  for _ in range(close_steps):
    env.step(CLOSE_ACTION)
  task.lift_velocity = 0.2
  for _ in range(lift_steps):
    env.step(CLOSE_ACTION)
  task.lift_velocity = 0.0
  cube, palm = physics.bind(task.prop.root_body), physics.bind(task.hand.palm_site)
  relative, lifted = cube.xpos - palm.xpos, float(cube.xpos[2])
  for _ in range(hold_steps):
    env.step(CLOSE_ACTION)
  return HoldResult(lifted, float(cube.xpos[2]),
                    float(np.linalg.norm(cube.xpos - palm.xpos - relative)),
                    float(physics.bind(task.hand.inner_touch_sensors).sensordata[0]))
