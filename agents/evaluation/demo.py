"""Demo: reach the cube, grasp it (again), lift it 0.2 m, hold it 10 s.

Runs a policy (default: the shipped trained checkpoint; ``--policy scripted``
for the privileged scripted baseline) on a task (default:
``grasp/dynamic_regrasp``) with the lift test, writes ``<output>/demo.mp4``
(first trial) and ``<output>/results.json``, and prints one line of results.
``python -m agents.demo --help`` lists the options.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from tqdm import tqdm  # noqa: E402

from agents.cli import reports_bad_input, writable_folder  # noqa: E402
from agents.evaluation.policies import POLICY_KINDS, make_policy  # noqa: E402
from agents.evaluation.video import VideoRecorder  # noqa: E402
from graspsuite import suite  # noqa: E402


DEFAULT_TASK = "dynamic_regrasp"


def run_episode(env, policy, recorder=None):
  """One episode of ``policy``; returns the task's episode metrics."""
  policy.reset()
  timestep = env.reset()
  if recorder is not None:
    recorder.observe(env.physics)
  while not timestep.last():
    timestep = env.step(policy(timestep.observation))
    if recorder is not None:
      recorder.observe(env.physics)
  return env.task.episode_metrics


def run_demo(output, task=DEFAULT_TASK, mount="arm", prop="cube", trials=1, seed=0, camera="side",
             width=480, height=352, fps=25, video=True, progress=False, policy="trained",
             checkpoint=None):
  """Runs ``trials`` lift-test episodes of ``policy``; returns the results dictionary."""
  output = writable_folder(output)
  actor = make_policy(policy, checkpoint, seed)
  env = suite.load("grasp", task, seed=seed, task_kwargs={
      "test": "lift", "mount": mount, "prop": prop, "privileged_observables": True})
  start = time.perf_counter()
  episodes = []
  recorder = None
  for trial in tqdm(range(trials), desc="episodes", disable=not progress):
    recorder = VideoRecorder(camera, width, height, fps) if video and trial == 0 else None
    episodes.append(run_episode(env, actor, recorder))
    if recorder is not None:
      video_path = recorder.save(output / "demo.mp4")
  successes = sum(bool(e["lift"]) for e in episodes)
  grasp_times = [e["stable_grasp_time"] for e in episodes if e["stable_grasp_time"] is not None]
  results = {
      "policy": policy if policy != "trained" else f"trained ({checkpoint or 'shipped'})",
      "task": f"grasp/{task}", "test": "lift", "mount": mount, "prop": prop, "seed": seed,
      "trials": trials, "lift_success": successes,
      "lift_success_rate": round(successes / trials, 3),
      "mean_stable_grasp_time_s": round(sum(grasp_times) / len(grasp_times), 3) if grasp_times else None,
      "control_steps": sum(e["steps"] for e in episodes),
      "wall_seconds": round(time.perf_counter() - start, 2),
  }
  if video:
    results["video"] = str(video_path)
    results["video_frames"] = len(recorder.frames) if recorder is not None else None
  results["episodes"] = episodes
  (output / "results.json").write_text(json.dumps(results, indent=2) + "\n")
  return results


@reports_bad_input("python -m agents.demo")
def main(argv=None):
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--output", default="outputs/demo", help="folder for demo.mp4 and results.json")
  parser.add_argument("--policy", default="trained", choices=POLICY_KINDS,
                      help="trained (the shipped checkpoint), scripted (the baseline) or random")
  parser.add_argument("--checkpoint", default=None, help="default: the shipped checkpoint")
  parser.add_argument("--task", default=DEFAULT_TASK, choices=[t for _, t in suite.ALL_TASKS])
  parser.add_argument("--mount", choices=("arm", "floating"), default="arm")
  parser.add_argument("--prop", default="cube")
  parser.add_argument("--trials", type=int, default=1, help="episodes (video of the first only)")
  parser.add_argument("--seed", type=int, default=0)
  parser.add_argument("--camera", choices=("front", "side", "top"), default="side")
  parser.add_argument("--width", type=int, default=480)
  parser.add_argument("--height", type=int, default=352)
  parser.add_argument("--fps", type=int, default=25, help="video frame rate (divides 50)")
  parser.add_argument("--no-video", action="store_true", help="skip rendering")
  args = parser.parse_args(argv)
  if args.trials < 1:
    parser.error("--trials must be at least 1")
  results = run_demo(args.output, task=args.task, mount=args.mount, prop=args.prop,
                     trials=args.trials, seed=args.seed, camera=args.camera, width=args.width,
                     height=args.height, fps=args.fps, video=not args.no_video,
                     progress=args.trials > 1, policy=args.policy, checkpoint=args.checkpoint)
  print(" ".join(f"{k}={v}" for k, v in results.items() if k != "episodes"))
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
