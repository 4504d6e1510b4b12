"""Scripted demo: reach the cube, close the hand, lift it 0.2 m, hold it.

Writes ``<output>/demo.mp4`` and ``<output>/results.json`` and prints one
line of results. Run ``python -m agents.demo --help`` for the options.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
from dm_control import composer  # noqa: E402

from agents.scripted import ScriptedGrasper  # noqa: E402
from agents.video import VideoRecorder  # noqa: E402
from graspsuite.tasks.grasp_world import GraspWorld  # noqa: E402

CONTROL_HZ = 50


def run_demo(output, mount="arm", seed=0, camera="side", width=480, height=352, fps=25,
             grasp_seconds=4.0, lift_height=0.2, hold_seconds=3.0, video=True):
  """Runs one scripted reach-grasp-lift; returns the results dictionary."""
  task = GraspWorld(mount=mount, privileged_observables=True)
  env = composer.Environment(task, random_state=seed, strip_singleton_obs_buffer_dim=True)
  rng = np.random.default_rng(seed)
  timestep = env.reset()
  physics = env.physics
  # A random cube in front of the hand, and the hand at its home pose.
  task.place_prop(physics, (rng.uniform(0.58, 0.68), rng.uniform(-0.15, 0.15)),
                  rng.uniform(-np.pi / 4, np.pi / 4))
  physics.forward()
  timestep = env.step(np.zeros(6))
  policy = ScriptedGrasper()
  recorder = VideoRecorder(camera=camera, width=width, height=height, fps=fps) if video else None
  start = time.perf_counter()
  steps = 0

  def advance(action):
    nonlocal timestep, steps
    timestep = env.step(action)
    steps += 1
    if recorder is not None:
      recorder.observe(physics)

  grasp_time = None
  for i in range(int(grasp_seconds * CONTROL_HZ)):
    advance(policy(timestep.observation))
    if policy.phase == "close" and grasp_time is None:
      grasp_time = (i + 1) / CONTROL_HZ
  cube = physics.bind(task.prop.root_body)
  height_before = float(cube.xpos[2])
  task.lift_velocity = 0.2
  for _ in range(int(lift_height / 0.2 * CONTROL_HZ)):
    advance(policy(timestep.observation))
  task.lift_velocity = 0.0
  lifted = float(cube.xpos[2]) - height_before
  for _ in range(int(hold_seconds * CONTROL_HZ)):
    advance(policy(timestep.observation))
  held = float(cube.xpos[2]) - height_before
  wall = time.perf_counter() - start
  output = pathlib.Path(output)
  output.mkdir(parents=True, exist_ok=True)
  results = {
      "mount": mount, "seed": seed, "closed_at_s": grasp_time,
      "lift_m": round(lifted, 4), "height_after_hold_m": round(held, 4),
      # Held: after the hold the cube is still lifted by at least half the lift.
      "success": bool(held > 0.5 * lift_height), "control_steps": steps,
      "sim_seconds": steps / CONTROL_HZ, "wall_seconds": round(wall, 2),
  }
  if recorder is not None:
    results["video"] = str(recorder.save(output / "demo.mp4"))
  (output / "results.json").write_text(json.dumps(results, indent=2) + "\n")
  return results


def main(argv=None):
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--output", default="outputs/demo", help="folder for demo.mp4 and results.json")
  parser.add_argument("--mount", choices=("arm", "floating"), default="arm")
  parser.add_argument("--seed", type=int, default=0)
  parser.add_argument("--camera", choices=("front", "side", "top"), default="side")
  parser.add_argument("--width", type=int, default=480)
  parser.add_argument("--height", type=int, default=352)
  parser.add_argument("--fps", type=int, default=25, help="video frame rate (divides 50)")
  parser.add_argument("--no-video", action="store_true", help="skip rendering")
  args = parser.parse_args(argv)
  results = run_demo(args.output, mount=args.mount, seed=args.seed, camera=args.camera,
                     width=args.width, height=args.height, fps=args.fps, video=not args.no_video)
  print(" ".join(f"{k}={v}" for k, v in results.items()))
  return 0 if results["success"] else 1


if __name__ == "__main__":
  raise SystemExit(main())
