"""Differential IK: graspsuite's damped least squares against mink (QP, daqp).

Both follow the same palm trajectory (a 1 m/s sweep with turning, one solve
per 50 Hz control step, warm-started from the previous solution) on the same
compiled Panda + Barrett model. Prints time per control step, the worst pose
residual, and their ratios, all measured in this one run.

    python benchmarks/ik_solvers.py
"""

from __future__ import annotations

import time

import numpy as np
from dm_control import mjcf

from graspsuite.control.inverse_kinematics import ArmIK, palm_rotation
from graspsuite.entities.barrett_hand import BarrettHand
from graspsuite.entities.panda_arm import PandaArm
from graspsuite.tasks.grasp_world import HAND_HEIGHT, PANDA_HOME_QPOS

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

DT = 0.02


def trajectory(steps=400):
  t = np.arange(steps) * DT
  x = 0.5 + 0.15 * np.sin(2 * np.pi * t / 4.0)
  y = 0.25 * np.sin(2 * np.pi * t / 2.8)
  yaw = 0.8 * np.sin(2 * np.pi * t / 5.0)
  return np.stack([x, y, np.full_like(x, HAND_HEIGHT)], axis=1), yaw


def build():
  arm, hand = PandaArm(), BarrettHand()
  arm.attach(hand, attach_site=arm.attachment_site)
  physics = mjcf.Physics.from_mjcf_model(arm.mjcf_model)
  return arm, hand, physics


def run_dls(arm, hand, physics, positions, yaws):
  ik = ArmIK(physics, arm.joints, hand.palm_site, arm.joint_limits, arm.joint_speed_limits,
             PANDA_HOME_QPOS)
  q = np.array(PANDA_HOME_QPOS)
  for _ in range(20):
    q = ik.solve(q, positions[0], yaws[0]).qpos
  worst = 0.0
  start = time.perf_counter()
  for pos, yaw in zip(positions, yaws):
    result = ik.solve(q, pos, yaw, dt=DT)
    q = result.qpos
    worst = max(worst, result.position_error)
  return (time.perf_counter() - start) / len(positions), worst


def run_mink(arm, hand, physics, positions, yaws, iterations=3):
  import mink  # pylint: disable=import-outside-toplevel
  model = physics.model.ptr
  configuration = mink.Configuration(model)
  site_name = physics.model.id2name(physics.bind(hand.palm_site).element_id, "site")
  frame = mink.FrameTask(frame_name=site_name, frame_type="site", position_cost=1.0,
                         orientation_cost=1.0)
  posture = mink.PostureTask(model, cost=1e-3)
  q0 = model.qpos0.copy()
  q0[physics.bind(arm.joints).qposadr] = PANDA_HOME_QPOS
  configuration.update(q0)
  posture.set_target(q0)
  limits = [mink.ConfigurationLimit(model),
            mink.VelocityLimit(model, {physics.model.id2name(physics.bind(j).element_id, "joint"): v
                                       for j, v in zip(arm.joints, arm.joint_speed_limits)})]

  def target_se3(pos, yaw):
    return mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(palm_rotation(yaw)), pos)

  for _ in range(50):
    frame.set_target(target_se3(positions[0], yaws[0]))
    vel = mink.solve_ik(configuration, [frame, posture], DT, solver="daqp", limits=limits)
    configuration.integrate_inplace(vel, DT)
  site_id = physics.bind(hand.palm_site).element_id
  worst = 0.0
  start = time.perf_counter()
  for pos, yaw in zip(positions, yaws):
    frame.set_target(target_se3(pos, yaw))
    for _ in range(iterations):
      vel = mink.solve_ik(configuration, [frame, posture], DT / iterations, solver="daqp",
                          limits=limits)
      configuration.integrate_inplace(vel, DT / iterations)
    worst = max(worst, np.linalg.norm(configuration.data.site_xpos[site_id] - pos))
  return (time.perf_counter() - start) / len(positions), worst


def main():
  arm, hand, physics = build()
  positions, yaws = trajectory()
  dls_time, dls_err = run_dls(arm, hand, physics, positions, yaws)
  try:
    mink_time, mink_err = run_mink(arm, hand, physics, positions, yaws)
  except ImportError:
    print("mink is not installed: pip install -e '.[ik]'")
    return
  print(f"control steps: {len(positions)} (1 solve per 20 ms step)")
  print(f"damped least squares: {1e6 * dls_time:8.1f} us/step  worst residual {1e3 * dls_err:6.3f} mm")
  print(f"mink (daqp, 3 iters): {1e6 * mink_time:8.1f} us/step  worst residual {1e3 * mink_err:6.3f} mm")
  print(f"time ratio mink / DLS: {mink_time / dls_time:.2f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
