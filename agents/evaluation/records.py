"""What an evaluation trial records, whichever way its worlds are stepped.

:func:`agents.evaluation.protocol.run_trial` (one composer environment) and
:class:`agents.evaluation.batched_trials.BatchedTrials` (many worlds stepped
together) build their environments with :func:`evaluation_kwargs`, read
:data:`BEHAVIOUR_INPUTS` each grasp-phase step and end each trial with
:func:`trial_record`, so a trial's record is the same either way.
"""

from __future__ import annotations

import numpy as np

from agents.evaluation.behaviour import grasp_phase_measures
from graspsuite.tasks.episode_state import stable_runs

# The privileged observables a trial records each grasp-phase step, in the
# order grasp_phase_measures takes them.
BEHAVIOUR_INPUTS = ("palm_position", "object_position", "object_velocity", "finger_angles",
                    "contact_counts", "reward_terms")


def evaluation_kwargs(task_kwargs, prop=None):
  """The task kwargs of an evaluation environment: the lift-and-shake test
  unless ``task_kwargs`` name another, the privileged observables on, and
  ``prop`` (if given) as the object."""
  kwargs = dict({"test": "lift_and_shake"}, **(task_kwargs or {}), privileged_observables=True)
  if prop is not None:
    kwargs["prop"] = prop
  return kwargs


def trial_record(row, prop, seed, task, actions, stable_tests, states):
  """The record of a trial that just ended on ``task``: its episode metrics,
  the grasp phase's stable-grasp tests (``stable_tests``, one a step), the
  peaks of its first ``GRASP_STEPS`` ``actions`` and the behaviour measures of
  its grasp-phase ``states`` (one list of :data:`BEHAVIOUR_INPUTS` values a step)."""
  metrics = task.episode_metrics
  actions = np.array(actions)
  peaks = np.abs(actions).max(axis=0)
  return {"row": row, "prop": prop, "seed": seed,
          "lift": bool(metrics["lift"]), "shake_12": bool(metrics["shake_12"]),
          "shake_15": bool(metrics["shake_15"]), "recovery_time": metrics["recovery_time"],
          "terminated_by": metrics["terminated_by"], "initial_state": metrics["initial_state"],
          "steps": metrics["steps"], "ended_in": task.phase,
          "failure_event_time": metrics["failure_event_time"],
          "stable_runs": stable_runs(stable_tests),
          "peak_torques": peaks[3:].tolist(), "peak_velocities": peaks[:3].tolist(),
          "behaviour": grasp_phase_measures(
              *(np.array([state[k] for state in states]) for k in range(len(BEHAVIOUR_INPUTS))),
              actions[:len(states)], stable_tests)}
