"""Where the dynamic rows' pushes leave the cube when no hand is in the way.

For each evaluation trial of ``dynamic_5n`` and ``dynamic_8n`` (the seeds of
``python -m agents.evaluate``, trial k on seed ``--seed + k``) the hand stays
at home with its fingers relaxed while the push acts; after 1.5 s the script
records whether the cube is still inside the task's workspace box (leaving it
ends the trial) and inside the palm's reachable workspace, widened by the
palm-to-object grasp distance. The share still in the box is roughly what
any policy can win on the row: a hand at 1 m/s rarely intercepts a cube that
was pushed at t = 0 from the home pose.

``--frictions`` repeats the count with the object-ground friction set to
other values (both geoms: MuJoCo uses the larger of the two), to show what a
different floor would do to the row; the suite's own value comes first.
``--masses`` does the same for the cube's mass (at the suite's friction), the
constant the two dynamic rows pinned down (docs/physics.md).
``--evaluation`` reads an ``evaluation.json`` of ``python -m agents.evaluate``
on the same seeds and counts, at the suite's friction, how many of the cubes
that stay in the box, and of those that would leave it, the policy lifted.

    python benchmarks/push_reach.py [--trials 100] [--seed 1000] [--frictions 0.6,0.7]
                                    [--masses 0.8,1.0]
                                    [--evaluation outputs/eval_shipped/evaluation.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from graspsuite import suite
from graspsuite.entities.props import CUBE, PROP_FRICTION, PrimitiveProp
from graspsuite.tasks.grasp import OBJECT_BOUNDS_X, OBJECT_BOUNDS_Y
from graspsuite.tasks.grasp_world import PALM_WORKSPACE_X, PALM_WORKSPACE_Y

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

SETTLE_STEPS = 75  # 1.5 s: the push lasts 0.3 s; an 8 N slide stops within about 1 s
# In a grasp the palm stands 4.1 cm behind the object's centre (docs/tasks.md),
# so a cube up to this far outside the palm workspace can still be grasped.
GRASP_REACH = 0.041  # m


def push_outcomes(row, seeds, friction, mass=CUBE.mass):
  """(in_box, reachable) booleans per seed, and the slide distances [m]."""
  cube = PrimitiveProp(spec=dataclasses.replace(CUBE, mass=mass), name="cube")
  env = suite.load("grasp", row, seed=0, task_kwargs={"mount": "arm", "prop": cube})
  in_box, reachable, slides = [], [], []
  relaxed = np.zeros(env.action_spec().shape)
  for seed in seeds:
    env.random_state.seed(seed)
    env.reset()
    physics = env.physics
    surfaces = [env.task.prop.geoms[0], env.task.arena.ground]
    physics.bind(surfaces).friction[:, 0] = friction
    centre = physics.bind(env.task.prop.centre_site)
    start = centre.xpos.copy()
    ended = False
    for _ in range(SETTLE_STEPS):
      if env.step(relaxed).last():
        ended = True
        break
    x, y, _ = centre.xpos
    inside = not ended and OBJECT_BOUNDS_X[0] <= x <= OBJECT_BOUNDS_X[1] \
        and OBJECT_BOUNDS_Y[0] <= y <= OBJECT_BOUNDS_Y[1]
    in_box.append(inside)
    reachable.append(inside and PALM_WORKSPACE_X[0] - GRASP_REACH <= x <= PALM_WORKSPACE_X[1] + GRASP_REACH
                     and abs(y) <= PALM_WORKSPACE_Y[1] + GRASP_REACH)
    slides.append(float(np.linalg.norm((centre.xpos - start)[:2])))
  return np.array(in_box), np.array(reachable), np.array(slides)


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--trials", type=int, default=100)
  parser.add_argument("--seed", type=int, default=1000)
  parser.add_argument("--frictions", default="", help="further object-ground frictions, comma separated")
  parser.add_argument("--masses", default="", help="further cube masses [kg], comma separated")
  parser.add_argument("--evaluation", default=None,
                      help="an evaluation.json on the same seeds: lifts among cubes in and out of the box")
  args = parser.parse_args()
  lifted = {}
  if args.evaluation:
    with open(args.evaluation, encoding="utf-8") as file:
      lifted = {(t["row"], t["seed"]): t["lift"] for t in json.load(file)["trials"]
                if t["prop"] is None}
  floors = [(PROP_FRICTION[0], CUBE.mass)] + [(float(f), CUBE.mass) for f in args.frictions.split(",") if f] \
      + [(PROP_FRICTION[0], float(m)) for m in args.masses.split(",") if m]
  seeds = range(args.seed, args.seed + args.trials)
  print(f"{args.trials} trials per row, seeds {args.seed}-{args.seed + args.trials - 1}, "
        "hand held at home")
  # A cube that left the box ends its trial: its slide is counted until then.
  print("row          friction  mass [kg]  in box  reachable  slide median / max [m]")
  for k, (friction, mass) in enumerate(floors):
    for row in ("dynamic_5n", "dynamic_8n"):
      in_box, reachable, slides = push_outcomes(row, seeds, friction, mass)
      print(f"{row:12s} {friction:8.2f}  {mass:9.3f}  {in_box.mean():6.0%}  {reachable.mean():9.0%}  "
            f"{np.median(slides):.3f} / {slides.max():.3f}", flush=True)
      if lifted and k == 0:
        if any((row, seed) not in lifted for seed in seeds):
          raise SystemExit(f"{args.evaluation} lacks {row} trials on seeds {seeds.start}-"
                           f"{seeds.stop - 1}")
        stay = [lifted[row, seed] for seed, inside in zip(seeds, in_box) if inside]
        leave = [lifted[row, seed] for seed, inside in zip(seeds, in_box) if not inside]
        print(f"  the evaluated policy lifted {sum(stay)} of the {len(stay)} cubes that stay in "
              f"the box and {sum(leave)} of the {len(leave)} that would leave it", flush=True)


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
