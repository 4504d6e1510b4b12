"""Render a rollout of any task with any policy offscreen to mp4.

    python -m agents.render --task dynamic_regrasp --policy trained --test lift \
        --camera side --width 480 --height 352 --fps 25 --output outputs/videos/dynamic_regrasp.mp4

``--strip PNG`` also writes ``--strip-frames`` frames side by side, evenly
spaced over the first ``--strip-seconds`` of the episode.

Set ``MUJOCO_GL`` (default egl) for the offscreen backend.
"""

from __future__ import annotations

import argparse
import os
import pathlib

os.environ.setdefault("MUJOCO_GL", "egl")

from agents.cli import reports_bad_input, writable_folder  # noqa: E402
from agents.evaluation.policies import POLICY_KINDS, make_policy  # noqa: E402
from agents.evaluation.video import VideoRecorder  # noqa: E402
from graspsuite import suite  # noqa: E402
from graspsuite.tasks.scenarios import TESTS  # noqa: E402


def render(task="static", policy="trained", checkpoint=None, test="none", seed=0, mount="arm",
           prop="cube", camera="side", width=480, height=352, fps=25, output="outputs/video.mp4",
           ycb_root=None, strip=None, strip_frames=6, strip_seconds=None):
  """Runs one episode and writes its video; returns (path, frames, episode metrics).
  With ``ycb_root`` the YCB props are the real meshes from that folder; with
  ``strip`` (a PNG path) also ``strip_frames`` frames side by side, evenly
  spaced over the first ``strip_seconds`` of the episode (default: all of it)."""
  writable_folder(pathlib.Path(output).parent)
  if strip is not None:
    writable_folder(pathlib.Path(strip).parent)
    if strip_frames < 1:
      raise ValueError(f"--strip-frames must be at least 1, got {strip_frames}")
  actor = make_policy(policy, checkpoint, seed)
  task_kwargs = {"test": test, "mount": mount, "prop": prop, "privileged_observables": True}
  if ycb_root:
    task_kwargs["ycb_root"] = str(ycb_root)
  env = suite.load("grasp", task, seed=seed, task_kwargs=task_kwargs)
  recorder = VideoRecorder(camera=camera, width=width, height=height, fps=fps)
  actor.reset()
  timestep = env.reset()
  recorder.observe(env.physics)
  while not timestep.last():
    timestep = env.step(actor(timestep.observation))
    recorder.observe(env.physics)
  if strip is not None:
    recorder.save_strip(strip, strip_frames, strip_seconds)
  return recorder.save(output), len(recorder.frames), env.task.episode_metrics


@reports_bad_input("python -m agents.render")
def main(argv=None):
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--task", default="static", choices=[t for _, t in suite.ALL_TASKS])
  parser.add_argument("--policy", default="trained", choices=POLICY_KINDS)
  parser.add_argument("--checkpoint", default=None, help="default: the shipped checkpoint")
  parser.add_argument("--test", default="none", choices=TESTS)
  parser.add_argument("--seed", type=int, default=0)
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--prop", default="cube")
  parser.add_argument("--ycb-root", default=None, help="use the real YCB meshes from this folder")
  parser.add_argument("--camera", default="side", choices=("front", "side", "top"))
  parser.add_argument("--width", type=int, default=480)
  parser.add_argument("--height", type=int, default=352)
  parser.add_argument("--fps", type=int, default=25, help="frames per second (divides 50)")
  parser.add_argument("--output", default="outputs/video.mp4")
  parser.add_argument("--strip", default=None, help="also write a strip of frames to this PNG")
  parser.add_argument("--strip-frames", type=int, default=6)
  parser.add_argument("--strip-seconds", type=float, default=None,
                      help="the strip spans the episode's first this many seconds (default: all)")
  args = parser.parse_args(argv)
  path, frames, metrics = render(args.task, args.policy, args.checkpoint, args.test, args.seed,
                                 args.mount, args.prop, args.camera, args.width, args.height,
                                 args.fps, args.output, args.ycb_root, args.strip,
                                 args.strip_frames, args.strip_seconds)
  print(f"wrote {path} ({frames} frames){f' and {args.strip}' if args.strip else ''}; "
        f"episode: {metrics}")
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
