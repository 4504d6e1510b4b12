"""Watch a policy drive a task in dm_control's interactive viewer.

    python -m agents.view --task dynamic_regrasp --policy trained|scripted|random [--test lift]

Needs a display (the viewer opens a window through GLFW); without one it
says so in one line and exits 2. Offscreen videos: ``python -m agents.render``.
"""

from __future__ import annotations

import argparse
import os

from agents.cli import reports_bad_input

VIEWER_GL = "glfw"  # the viewer's window needs GLFW, not an offscreen backend


def has_display(environ=os.environ):
  return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def viewer_policy(policy):
  """``policy(observation)`` as the viewer calls it: ``fn(time_step)``, reset per episode."""
  def act(time_step):
    if time_step.first():
      policy.reset()
    return policy(time_step.observation)
  return act


@reports_bad_input("python -m agents.view")
def main(argv=None):
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--task", default="static")
  parser.add_argument("--policy", default="trained", choices=("trained", "scripted", "random"))
  parser.add_argument("--checkpoint", default=None, help="default: the shipped checkpoint")
  parser.add_argument("--test", default="none")
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--prop", default="cube")
  parser.add_argument("--seed", type=int, default=0)
  args = parser.parse_args(argv)
  if not has_display():
    raise ValueError("no display for the interactive viewer (DISPLAY is not set); render "
                     "offscreen instead: python -m agents.render --task TASK --output video.mp4")
  os.environ.setdefault("MUJOCO_GL", VIEWER_GL)
  from dm_control import viewer  # pylint: disable=import-outside-toplevel
  from agents.evaluation.policies import make_policy  # pylint: disable=import-outside-toplevel
  from graspsuite import suite  # pylint: disable=import-outside-toplevel
  policy = make_policy(args.policy, args.checkpoint, args.seed)
  env = suite.load("grasp", args.task, seed=args.seed, task_kwargs={
      "test": args.test, "mount": args.mount, "prop": args.prop, "privileged_observables": True})
  viewer.launch(env, policy=viewer_policy(policy))
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
