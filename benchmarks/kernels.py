"""Compiled per-step kernels against plain NumPy/SciPy versions of the same math.

    python benchmarks/kernels.py [--repeats 20000]

Inputs come from a real grasping state: grasp/static driven by the scripted
grasper until cube key points lie inside the hand's convex hull. Each row times the plain version and the compiled one in
this run and prints their ratio; each pair is checked to agree first.
"""

from __future__ import annotations

import argparse
import timeit

import mujoco
import numpy as np
from scipy.spatial import ConvexHull

from agents.evaluation.scripted import ScriptedGrasper
from graspsuite import geometry, suite
from graspsuite.control import inverse_kinematics
from graspsuite.tasks import contacts, perception, rewards

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def numpy_reward_terms(points, normals, hull, key_points, centre, inner, outer, velocity):
  distances = np.linalg.norm(points[:, None, :] - key_points[None], axis=-1)
  towards = centre - points
  towards /= np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-9)
  return np.array([np.exp(-distances.min(axis=1).sum()),
                   np.mean(np.sum(towards * normals, axis=1)), float(inner),
                   numpy_points_in_hull(key_points, hull).mean(), float(outer),
                   np.linalg.norm(velocity)])


def numpy_points_in_hull(points, vertices, tolerance=1e-9):
  hull = ConvexHull(vertices)
  return np.all(points @ hull.equations[:, :3].T + hull.equations[:, 3] <= tolerance, axis=1)


def numpy_visible_indices(key_points, viewpoint, num_visible):
  centre = key_points.mean(axis=0)
  direction = (centre - viewpoint) / np.linalg.norm(centre - viewpoint)
  return np.sort(np.argsort((key_points - centre) @ direction, kind="stable")[:num_visible])


def numpy_centre_in_hand_frame(points, palm, yaw):
  dx, dy, dz = points.mean(axis=0) - palm
  c, s = np.cos(yaw), np.sin(yaw)
  return np.array([c * dx + s * dy, -s * dx + c * dy, dz])


def numpy_key_points(position, xmat, offset, half):
  rotation = xmat.reshape(3, 3)
  return position + rotation @ offset + (geometry.KEY_POINT_GRID * half) @ rotation.T


def numpy_count(geom1, geom2, mask_a, mask_b):
  return int(np.count_nonzero((mask_a[geom1] & mask_b[geom2]) | (mask_a[geom2] & mask_b[geom1])))


def numpy_rotation_error(current, target):
  relative = np.empty(9)
  np.copyto(relative, (target @ current.T).reshape(-1))
  quaternion = np.empty(4)
  mujoco.mju_mat2Quat(quaternion, relative)
  if quaternion[0] < 0:
    quaternion = -quaternion
  sin_half = np.linalg.norm(quaternion[1:])
  return quaternion[1:] * (2.0 * np.arctan2(sin_half, quaternion[0]) / sin_half)


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--repeats", type=int, default=20000)
  args = parser.parse_args()
  env = suite.load("grasp", "static", seed=0, task_kwargs={"privileged_observables": True})
  grasper = ScriptedGrasper()
  timestep = env.reset()
  for _ in range(400):
    timestep = env.step(grasper(timestep.observation))
    if env.task.reward_terms["topology"] > 0:
      break
  task, physics = env.task, env.physics
  index = task._indices(physics)  # pylint: disable=protected-access
  data = physics.data
  points = data.site_xpos[index["grasp_sites"]]
  normals = np.ascontiguousarray(data.site_xmat[index["grasp_sites"]].reshape(-1, 3, 3)[:, :, 2])
  hull = data.site_xpos[index["hull_sites"]]
  body = index["prop_body"]
  position, xmat = data.xpos[body].copy(), data.xmat[body].copy()
  offset, half = task.prop.bbox_offset, task.prop.half_extents
  key_points = task.prop.key_points_at(position, xmat)
  centre = data.site_xpos[index["centre_site"]]
  velocity = data.sensordata[index["velocity"]]
  palm = data.site_xpos[index["palm_site"]]
  masks = task._geom_masks(physics)  # pylint: disable=protected-access
  contact = data.ptr.contact
  rotation = inverse_kinematics.palm_rotation(0.3)
  current = data.site_xmat[index["palm_site"]].reshape(3, 3).copy()
  hull_test = rewards.ConvexHullTest()
  terms = (points, normals, hull, key_points, centre, 3, 1, velocity)
  inside = numpy_points_in_hull(key_points, hull)
  print(f"state: {int(inside.sum())} of 27 key points inside the hand's hull, "
        f"{len(contact.geom1)} contacts")
  pairs = [
      ("reward terms (six)", lambda: numpy_reward_terms(*terms),
       lambda: rewards.reward_terms(*terms, hull_test=hull_test)),
      ("point-in-hull test", lambda: numpy_points_in_hull(key_points, hull),
       lambda: hull_test.contains(key_points, hull)),
      ("hull faces anew", lambda: numpy_points_in_hull(key_points, hull),
       lambda: rewards.ConvexHullTest().contains(key_points, hull)),
      ("visible key points", lambda: numpy_visible_indices(key_points, palm, 13),
       lambda: perception.visible_indices(key_points, palm, 13)),
      ("centre in hand frame", lambda: numpy_centre_in_hand_frame(key_points[:13], palm, 0.3),
       lambda: perception.centre_in_hand_frame(key_points[:13], palm, 0.3)),
      ("27 key points", lambda: numpy_key_points(position, xmat, offset, half),
       lambda: task.prop.key_points_at(position, xmat)),
      ("contact count", lambda: numpy_count(contact.geom1, contact.geom2, masks[0], masks[1]),
       lambda: contacts.count_contacts(physics, masks[0], masks[1])),
      ("IK rotation error", lambda: numpy_rotation_error(current, rotation),
       lambda: inverse_kinematics._rotation_error(current, rotation)),  # pylint: disable=protected-access
  ]
  print(f"{'kernel':22s} {'numpy us':>9s} {'compiled us':>12s} {'ratio':>6s}")
  for name, plain, compiled in pairs:
    np.testing.assert_allclose(np.asarray(plain(), dtype=float),
                               np.asarray(compiled(), dtype=float), atol=1e-9)
    plain_us = timeit.timeit(plain, number=args.repeats) / args.repeats * 1e6
    compiled_us = timeit.timeit(compiled, number=args.repeats) / args.repeats * 1e6
    print(f"{name:22s} {plain_us:9.2f} {compiled_us:12.2f} {plain_us / compiled_us:6.1f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
