"""The physical numbers quoted in docs/physics.md, measured and printed.

* a 5 N and an 8 N push for 0.3 s on the free cube: slide distance and peak
  speed against the impulse-and-friction estimate;
* a closed hand holding the cube for 10 s after a 0.2 m lift: how far the cube
  moves relative to the palm, on both mounts.

    python benchmarks/physics_checks.py
"""

from __future__ import annotations

from dm_control import composer

from graspsuite.entities import props
from graspsuite.tasks import physics_probes
from graspsuite.tasks.grasp_world import GraspWorld

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def world(mount):
  task = GraspWorld(mount=mount)
  env = composer.Environment(task, random_state=0)
  env.reset()
  return env, task


def main():
  for force in (5.0, 8.0):
    result = physics_probes.push_cube(*world("floating"), force)
    estimate, speed = props.push_slide_estimate(force, 0.3, props.CUBE.mass)
    print(f"push {force:.0f} N x 0.3 s: slid {result.slid:.4f} m (estimate {estimate:.4f} m), "
          f"peak {result.peak_speed:.2f} m/s (estimate {speed:.2f} m/s)")
  for mount in ("floating", "arm"):
    result = physics_probes.lift_and_hold(*world(mount))
    print(f"hold 10 s after a 0.2 m lift, {mount}: cube moved {1000 * result.drift:.1f} mm "
          f"relative to the palm; height {result.lifted_height:.3f} -> {result.final_height:.3f} m")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
