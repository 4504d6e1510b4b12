"""Evaluate a policy on the paper's Table I and Table III.

    python -m agents.evaluate [--checkpoint PATH | --policy scripted] [--trials 100]

Each trial runs a row's scenario with the full lift-and-shake protocol (grasp
phase, lift and 10 s hold, 10 s of 12 N shaking, 10 s of 15 N shaking, one
after the other): Lift, Shake12 and Shake15 are the shares of trials that
pass up to that stage; Recover is the mean recovery time of the re-grasp rows'
trials that pass all three (a second table adds their median and 90th
percentile: a few slow trials can double the mean; a third reads the same
trials' recoveries had the stable-grasp test allowed 0, 1, 2 or 5 failed steps
in a row, rescored from the grasp-phase tests each trial records as
``stable_runs``). Table III is the mean over trials of each trial's
peak |finger torque| and |hand velocity| commands of the grasp phase.
Trial ``k`` of every row uses seed ``seed + k``, whatever the worker count.
Writes ``evaluation.json`` and ``evaluation.md`` to ``--output``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
from concurrent.futures.process import BrokenProcessPool
import json
import os
import pathlib
import sys
import time

import numpy as np
from tqdm import tqdm

from agents.cli import ignore_stop_signals, reports_bad_input, stop_on_signals, writable_folder
from agents.evaluation.behaviour import mean_measures
from agents.evaluation.records import BEHAVIOUR_INPUTS, evaluation_kwargs, trial_record
from graspsuite.tasks.episode_state import FAILURE_NAMES, stable_grasp_start
from graspsuite.tasks.grasp import GRASP_STEPS, STABLE_BREAK_STEPS, STABLE_SPEED_FRAMES
from graspsuite.tasks.grasp_world import CONTROL_TIMESTEP
from graspsuite.tasks.scenarios import PUSH_TIMES, TABLE_I_ROWS, TEST_LIFT, TEST_LIFT_AND_SHAKE

UNSEEN_PROPS = ("cylinder", "can", "mustard_bottle", "wood_block")
# The paper's Table I (Lift, Shake12, Shake15 in %, recovery in s) and Table III.
PAPER_TABLE_I = {
    "static": (97, 90, 69, None), "dynamic_5n": (98, 88, 74, None),
    "dynamic_8n": (78, 78, 60, None), "close_finger_regrasp": (100, 92, 56, 0.92),
    "shallow_regrasp": (100, 100, 91, 0.69), "dynamic_regrasp": (83, 79, 56, 1.48),
}
PAPER_TABLE_III = {
    "static": (1.81, 1.01, 1.52, 0.86, 0.81, 0.72),
    "dynamic_5n": (1.59, 0.77, 1.08, 0.75, 1.0, 0.95),
    "dynamic_8n": (1.69, 0.78, 0.96, 0.78, 0.96, 0.81),
    "close_finger_regrasp": (1.49, 1.91, 1.71, 0.75, 1.0, 0.91),
    "shallow_regrasp": (1.12, 0.91, 0.99, 0.81, 0.62, 0.54),
}
# The rows that time a recovery (from the failure event to the stable grasp that passed).
REGRASP_ROWS = ("close_finger_regrasp", "shallow_regrasp", "dynamic_regrasp")
ROW_TITLES = {
    "static": "Static Target Grasp", "dynamic_5n": "Dynamic Grasp (5N, 0.3s)",
    "dynamic_8n": "Dynamic Grasp (8N, 0.3s)", "close_finger_regrasp": "Close Fingers Re-grasp",
    "shallow_regrasp": "Shallow Grasp Re-grasp", "dynamic_regrasp": "Dynamic Re-grasp",
}
# The failure table's column of each early termination (graspsuite.tasks.episode_state).
FAILURE_TITLES = {"joint_limit": "arm joint limit", "self_collision": "self-collision",
                  "object_left_workspace": "object left the workspace", "dropped": "dropped",
                  "physics": "unstable physics", "None": "ran to the end"}

_WORKER = {}


def _worker_init(policy_kind, checkpoint, task_kwargs):
  ignore_stop_signals()
  os.environ.setdefault("MUJOCO_GL", "egl")
  import torch  # pylint: disable=import-outside-toplevel
  torch.set_num_threads(1)
  from agents.evaluation.policies import make_policy  # pylint: disable=import-outside-toplevel
  _WORKER.update(policy=make_policy(policy_kind, checkpoint), task_kwargs=task_kwargs, envs={},
                 batches={}, physics_threads=1)


def _env_for(row, prop):
  from graspsuite import suite  # pylint: disable=import-outside-toplevel
  key = (row, prop)
  if key not in _WORKER["envs"]:
    _WORKER["envs"][key] = suite.load("grasp", row, seed=0,
                                      task_kwargs=evaluation_kwargs(_WORKER["task_kwargs"], prop))
  return _WORKER["envs"][key]


def run_trial(row, seed, prop=None, record_actions=False):
  """One trial of ``row`` (lift and shake unless the evaluation's task kwargs
  name another test) on one composer environment; returns its record."""
  env = _env_for(row, prop)
  policy = _WORKER["policy"]
  env.random_state.seed(seed)
  policy.reset()
  timestep = env.reset()
  actions, stable_tests, states = [], [], []
  while not timestep.last():
    action = np.asarray(policy(timestep.observation), dtype=float)
    if len(actions) < GRASP_STEPS:
      actions.append(action)
    in_grasp = env.task.phase == "grasp"
    timestep = env.step(action)
    if in_grasp:  # the test this step's bookkeeping read (measured once per step)
      stable_tests.append(env.task.stable_grasp_measured(env.physics))
      states.append([np.array(timestep.observation[f"privileged/{key}"], dtype=float)
                     for key in BEHAVIOUR_INPUTS])
  record = trial_record(row, prop, seed, env.task, actions, stable_tests, states)
  if record_actions:
    record["actions"] = np.array(actions).tolist()
  return record


def run_trials_batched(row, seeds, prop=None):
  """The trials ``seeds`` of ``row`` on worlds stepped together
  (:class:`~agents.evaluation.batched_trials.BatchedTrials`); their records,
  each the one :func:`run_trial` gives for its seed."""
  from agents.evaluation.batched_trials import BatchedTrials, worlds_for  # pylint: disable=import-outside-toplevel
  key = (row, prop, worlds_for(len(seeds)))
  if key not in _WORKER["batches"]:
    _WORKER["batches"][key] = BatchedTrials(_WORKER["policy"], row, key[2], prop,
                                            _WORKER["task_kwargs"], _WORKER["physics_threads"])
  return _WORKER["batches"][key].run(seeds)


# The stable-grasp tolerances every summary also reads the recovery time
# under (from each trial's recorded tests): 0, the strict test, to 5 steps.
BREAK_TOLERANCES = (0, 1, 2, 5)


def recovery_time_with_breaks(record, stable_breaks):
  """A trial's recovery time had the stable-grasp test allowed
  ``stable_breaks`` failed steps in a row: from its recorded grasp-phase tests
  (``stable_runs``), as the task would have scored it (None: not recovered).
  Lift and shake do not depend on the tolerance, so one run gives them all."""
  event = record.get("failure_event_time")
  runs = record.get("stable_runs")
  if event is None or runs is None or not (record["lift"] and record["shake_12"]
                                           and record["shake_15"]):
    return None
  if sum(steps for _, steps in runs) < GRASP_STEPS:
    return None  # the episode ended in the grasp phase
  start = stable_grasp_start(runs, stable_breaks, CONTROL_TIMESTEP, reset_time=event)
  return None if start is None else max(0.0, start - event)


# How evaluate() steps its trials' worlds: batched (many worlds of a row
# stepped together, graspsuite.batched; trained and scripted policies) or composer (one
# environment a trial; any policy). Each trial's record is the same either way.
BACKENDS = ("batched", "composer")
# The policies the batched backend runs (the random one draws in trial order).
BATCHED_POLICIES = ("trained", "scripted")


def _run(job):
  """The records of a job: (row, seeds, prop, record_actions, batched)."""
  row, seeds, prop, record_actions, batched = job
  if batched:
    return run_trials_batched(row, seeds, prop)
  return [run_trial(row, seed, prop, record_actions) for seed in seeds]


def _jobs(groups, trials, seed, batched, workers):
  """Jobs for ``trials`` trials from ``seed`` of each (row, prop) of
  ``groups``: one trial a job on the composer backend; on the batched one a
  job a group (split so that every worker has one where groups are fewer
  than workers)."""
  seeds = tuple(range(seed, seed + trials))
  if not batched:
    return [(row, (s,), prop, False, False) for row, prop in groups for s in seeds]
  pieces = min(trials, -(-workers // max(1, len(groups))))
  size = -(-trials // pieces)
  return [(row, seeds[k:k + size], prop, False, True)
          for row, prop in groups for k in range(0, trials, size)]


class EvaluationError(RuntimeError):
  """Trials that did not finish (a worker died): no table is written."""


def _run_in_workers(jobs, workers, init, progress):
  """Records of ``jobs`` in their order, run in ``workers`` processes forked
  from the collectors' fork server (:mod:`agents.training.worker_processes`:
  torch, the suite and a worker's compiled step already loaded, so that the
  selections of a training run start their pools in about a second:
  benchmarks/worker_startup.py).

  A worker that dies (killed, out of memory) breaks the pool: the trials that
  did not finish are named in an :class:`EvaluationError` instead of being
  left out of the tables. On SIGINT/SIGTERM the workers are ended too.
  """
  from agents.training.worker_processes import worker_context  # pylint: disable=import-outside-toplevel
  executor = concurrent.futures.ProcessPoolExecutor(
      workers, mp_context=worker_context(), initializer=_worker_init, initargs=init)
  records = [None] * len(jobs)
  try:
    futures = {executor.submit(_run, job): k for k, job in enumerate(jobs)}
    lost = []
    with tqdm(total=sum(len(job[1]) for job in jobs), disable=not progress, desc="trials",
              dynamic_ncols=True) as bar:
      for future in concurrent.futures.as_completed(futures):
        k = futures[future]
        try:
          records[k] = future.result()
        except BrokenProcessPool:
          lost.append(k)
        bar.update(len(jobs[k][1]))
    if lost:
      total = sum(len(job[1]) for job in jobs)
      first = ", ".join(f"{jobs[k][0]} seed {jobs[k][1][0]}" + (f" ({jobs[k][2]})" if jobs[k][2] else "")
                        for k in sorted(lost)[:workers])
      raise EvaluationError(f"an evaluation worker died: {sum(len(jobs[k][1]) for k in lost)} of "
                            f"{total} trials did not finish (first: {first}); no table written")
  finally:
    # Ends the workers at once on an error or a stop signal (they would finish their trials).
    for process in list(getattr(executor, "_processes", {}).values()):
      if process.is_alive() and any(r is None for r in records):
        process.terminate()
    executor.shutdown(wait=True, cancel_futures=True)
  return [record for job_records in records for record in job_records]


def summarize(records):
  """Rates and means of a list of trial records (one row)."""
  rates = {k: float(np.mean([r[k] for r in records])) for k in ("lift", "shake_12", "shake_15")}
  recovered = [r["recovery_time"] for r in records if r["recovery_time"] is not None]
  by_breaks = {}
  for breaks in BREAK_TOLERANCES:
    times = [recovery_time_with_breaks(r, breaks) for r in records]
    times = [t for t in times if t is not None]
    by_breaks[str(breaks)] = {"mean": float(np.mean(times)) if times else None,
                              "recovered_trials": len(times),
                              "beyond_3s": sum(t > 3.0 for t in times)}
  return {"trials": len(records), **rates,
          "recovery_time": float(np.mean(recovered)) if recovered else None,
          "recovery_time_median": float(np.median(recovered)) if recovered else None,
          "recovery_time_p90": float(np.percentile(recovered, 90)) if recovered else None,
          "recovered_trials": len(recovered),
          "recovery_time_by_breaks": by_breaks,
          "peak_torques": np.mean([r["peak_torques"] for r in records], axis=0).tolist(),
          "peak_velocities": np.mean([r["peak_velocities"] for r in records], axis=0).tolist(),
          "terminations": {k: sum(str(r["terminated_by"]) == k for r in records)
                           for k in sorted({str(r["terminated_by"]) for r in records})},
          # How the trials without a lift ended: an early termination's name, or None.
          "failures": {str(k): sum(not r["lift"] and r["terminated_by"] == k for r in records)
                       for k in FAILURE_NAMES},
          "behaviour": mean_measures([r.get("behaviour") for r in records])}


def _percent(x):
  return f"{100 * x:.0f}%"


def markdown_tables(summary, label):
  # A lift test's trials run no shakes: their cells read "-", not 0 %.
  lift_only = (summary.get("task_kwargs") or {}).get("test") == TEST_LIFT

  def shakes(result):
    if lift_only:
      return "- | -"
    return f"{_percent(result['shake_12'])} | {_percent(result['shake_15'])}"

  lines = [f"### Table I: {label}", "",
           "| | Lift | Shake12 | Shake15 | Recover [s] | paper Lift | paper Shake12 | paper Shake15 | paper Recover [s] |",
           "|---|---|---|---|---|---|---|---|---|"]
  for row, result in summary["rows"].items():
    paper = PAPER_TABLE_I.get(row, (None,) * 4)
    recover = "∅" if result["recovery_time"] is None else f"{result['recovery_time']:.2f}"
    if row not in REGRASP_ROWS:
      recover = "∅"
    paper_recover = "∅" if paper[3] is None else f"{paper[3]:.2f}"
    lines.append(f"| {ROW_TITLES.get(row, row)} | {_percent(result['lift'])} | "
                 f"{shakes(result)} | {recover} | "
                 f"{paper[0]}% | {paper[1]}% | {paper[2]}% | {paper_recover} |")
  spread = [(row, result) for row, result in summary["rows"].items()
            if row in REGRASP_ROWS and result.get("recovery_time_median") is not None]
  if spread:  # the paper gives the mean alone; a few slow trials can double it
    lines += ["", f"Recovery times [s] of the recovered trials: {label}", "",
              "| | recovered trials | mean | median | 90th percentile |", "|---|---|---|---|---|"]
    for row, result in spread:
      lines.append(f"| {ROW_TITLES.get(row, row)} | {result['recovered_trials']} | "
                   f"{result['recovery_time']:.2f} | {result['recovery_time_median']:.2f} | "
                   f"{result['recovery_time_p90']:.2f} |")
  tolerant = [(row, result) for row, result in spread if result.get("recovery_time_by_breaks")]
  if tolerant:  # the same trials' recoveries had the stable-grasp test allowed k failed steps
    lines += ["", "Mean recovery time [s] had the stable-grasp test allowed k failed steps in a "
              "row (trials beyond 3 s in brackets; the same trials, rescored)", "",
              "| | " + " | ".join(f"k = {k}" for k in BREAK_TOLERANCES) + " |",
              "|---|" + "---|" * len(BREAK_TOLERANCES)]
    for row, result in tolerant:
      cells = []
      for k in BREAK_TOLERANCES:
        entry = result["recovery_time_by_breaks"][str(k)]
        cells.append("∅" if entry["mean"] is None else f"{entry['mean']:.2f} ({entry['beyond_3s']})")
      lines.append(f"| {ROW_TITLES.get(row, row)} | " + " | ".join(cells) + " |")
  lines += ["", f"### Table III: {label} (mean of per-trial peaks of the grasp phase)", "",
            "| | F1 base [N·m] | F2 base [N·m] | F3 base [N·m] | X [m/s] | Y [m/s] | Yaw [rad/s] |",
            "|---|---|---|---|---|---|---|", "| Limit | 2 | 2 | 2 | 1 | 1 | 1 |"]
  for row, result in summary["rows"].items():
    peaks = result["peak_torques"] + result["peak_velocities"]
    ours = " | ".join(f"{p:.2f}" for p in peaks)
    lines.append(f"| {ROW_TITLES.get(row, row)} | {ours} |")
    if row in PAPER_TABLE_III:
      lines.append("| (paper) | " + " | ".join(f"{p:.2f}" for p in PAPER_TABLE_III[row]) + " |")
  if summary.get("props"):
    lines += ["", f"### Unseen objects, static task: {label}", "",
              "| object | Lift | Shake12 | Shake15 |", "|---|---|---|---|"]
    for prop, result in summary["props"].items():
      lines.append(f"| {prop} | {_percent(result['lift'])} | {shakes(result)} |")
  lines += _failure_table(summary, label)
  return "\n".join(lines) + "\n"


def _failure_table(summary, label):
  """How each row's and object's trials without a lift ended: the early
  termination that ended them, or none (the episode ran to its end)."""
  results = [(ROW_TITLES.get(row, row), result) for row, result in summary["rows"].items()]
  results += list(summary.get("props", {}).items())
  results = [(name, result) for name, result in results if "failures" in result]
  # The columns any trial ended by, in FAILURE_NAMES order; None (ran to the end) last.
  names = [str(k) for k in (*FAILURE_NAMES[1:], None)
           if any(result["failures"].get(str(k)) for _, result in results)]
  if not names:
    return []
  titles = [FAILURE_TITLES.get(name, name) for name in names]
  lines = ["", f"### How the trials without a lift ended: {label}", "",
           "| | trials without a lift | " + " | ".join(titles) + " |",
           "|---|---|" + "---|" * len(names)]
  for name, result in results:
    lost = sum(result["failures"].values())
    lines.append(f"| {name} | {lost} | " + " | ".join(str(result["failures"].get(k, 0))
                                                     for k in names) + " |")
  return lines


def plot_actions(actions, path, control_timestep=0.02):
  """The paper's action figure: finger torques and hand velocities of one trial."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  actions = np.asarray(actions)
  time_axis = np.arange(len(actions)) * control_timestep
  figure, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6), dpi=120)
  for k, name in enumerate(("finger 1", "finger 2", "finger 3")):
    left.plot(time_axis, actions[:, 3 + k], label=name)
  left.set(title="Torque command of each finger", xlabel="time [s]", ylabel="torque [N·m]",
           ylim=(-2.1, 2.1))
  for k, name in enumerate(("v_x [m/s]", "v_y [m/s]", "yaw rate [rad/s]")):
    right.plot(time_axis, actions[:, k], label=name)
  right.set(title="Hand velocity commands", xlabel="time [s]", ylim=(-1.05, 1.05))
  for axis in (left, right):
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
  figure.tight_layout()
  figure.savefig(path)
  plt.close(figure)
  return path


def recovery_curves(records, rows):
  """Per re-grasp row: (times, share of the row's trials recovered within each
  time), steps of the empirical distribution over all its trials (a trial
  that never recovered keeps the curve below 1)."""
  curves = {}
  for row in rows:
    if row not in REGRASP_ROWS:
      continue
    trials = [r for r in records if r["row"] == row and r["prop"] is None]
    times = np.sort([r["recovery_time"] for r in trials if r["recovery_time"] is not None])
    if trials:
      curves[row] = (times, np.arange(1, len(times) + 1) / len(trials))
  return curves


def plot_recovery(records, rows, path, grasp_seconds=GRASP_STEPS * 0.02):
  """The share of each re-grasp row's trials recovered within t, with the
  paper's mean recovery time: the spread that a mean alone hides."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  curves = recovery_curves(records, rows)
  figure, axis = plt.subplots(figsize=(6.4, 3.8), dpi=120)
  for k, (row, (times, shares)) in enumerate(curves.items()):
    colour = f"C{k}"
    axis.step(np.concatenate([[0.0], times, [grasp_seconds]]),
              np.concatenate([[0.0], shares, shares[-1:] if len(shares) else [0.0]]),
              where="post", color=colour, label=ROW_TITLES.get(row, row))
    paper_mean = PAPER_TABLE_I.get(row, (None,) * 4)[3]
    if paper_mean is not None:
      axis.axvline(paper_mean, color=colour, linestyle=":", alpha=0.8)
  axis.set(xlabel="recovery time t [s] (dotted: the paper's mean)",
           ylabel="share of trials recovered within t", xlim=(0, grasp_seconds), ylim=(0, 1.02),
           title="Recovery from the re-grasp rows' failures")
  axis.grid(alpha=0.3)
  axis.legend(fontsize=8, loc="lower right")
  figure.tight_layout()
  figure.savefig(path)
  plt.close(figure)
  return path


def unseen_props(props):
  """The unseen props an evaluation's ``props`` argument names: none for a
  false value, all of :data:`UNSEEN_PROPS` for True, else those it lists
  (names of :data:`UNSEEN_PROPS`, in its order)."""
  if props is True:
    return UNSEEN_PROPS
  if not props:
    return ()
  if isinstance(props, str):
    props = (props,)
  unknown = [prop for prop in props if prop not in UNSEEN_PROPS]
  if unknown:
    raise ValueError(f"unknown unseen prop(s) {', '.join(map(repr, unknown))}; valid: "
                     f"{', '.join(UNSEEN_PROPS)}")
  return tuple(props)


def evaluate(policy="trained", checkpoint=None, trials=100, seed=0, workers=2, rows=TABLE_I_ROWS,
             props=False, task_kwargs=None, output="outputs/evaluation", plot=True, progress=True,
             backend=None):
  """Runs the evaluation; returns the summary dict (also written to ``output``).

  ``props``: also the static task on unseen props (:func:`unseen_props`:
  True for all four, or a list of their names).
  ``backend``: how the trials' worlds are stepped (:data:`BACKENDS`; default
  batched for a trained policy and the scripted baseline, composer otherwise:
  the random policy draws in trial order and the breakaway clutch acts
  between physics substeps)."""
  task_kwargs = dict(task_kwargs or {})
  if backend is None:
    backend = ("batched" if policy in BATCHED_POLICIES and not task_kwargs.get("breakaway")
               else "composer")
  if backend not in BACKENDS:
    raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
  if backend == "batched" and policy not in BATCHED_POLICIES:
    raise ValueError(f"the batched backend runs {' and '.join(BATCHED_POLICIES)} policies; use "
                     f"backend='composer' for the {policy} policy")
  output = writable_folder(output)
  # Load and check the policy (and its checkpoint) once here, before any
  # worker starts: a bad file is one clear error, not a pool of failing workers.
  from agents.evaluation.policies import make_policy  # pylint: disable=import-outside-toplevel
  checked_policy = make_policy(policy, checkpoint)
  props = unseen_props(props)
  groups = [(row, None) for row in rows] + [("static", prop) for prop in props]
  jobs = _jobs(groups, trials, seed, backend == "batched", workers)
  if plot:  # the action figure's trial, recording its actions
    jobs.append(("static", (seed,), None, True, False))
  start = time.perf_counter()
  init = (policy, checkpoint, task_kwargs)
  if workers > 1:
    records = _run_in_workers(jobs, workers, init, progress)
  else:
    # In this process: the policy loaded above, and SIGINT/SIGTERM left to the caller
    # (_worker_init would make this process ignore SIGINT, as a worker does).
    import torch  # pylint: disable=import-outside-toplevel
    torch.set_num_threads(1)
    _WORKER.update(policy=checked_policy, task_kwargs=task_kwargs, envs={}, batches={},
                   physics_threads=None)
    records = []
    with tqdm(total=sum(len(job[1]) for job in jobs), disable=not progress, desc="trials") as bar:
      for job in jobs:
        records += _run(job)
        bar.update(len(job[1]))
  canonical = None
  if plot:
    canonical = records.pop()
    plot_actions(canonical["actions"], output / "actions_static.png")
  if plot and any(row in REGRASP_ROWS for row in rows):
    plot_recovery(records, rows, output / "recovery_times.png")
  label = policy if policy != "trained" else f"trained ({checkpoint or 'shipped checkpoint'})"
  summary = {"policy": label, "trials_per_row": trials, "seed": seed, "task_kwargs": task_kwargs,
             "rows": {row: summarize([r for r in records if r["row"] == row and r["prop"] is None])
                      for row in rows},
             "props": {prop: summarize([r for r in records if r["prop"] == prop])
                       for prop in props},
             "wall_seconds": round(time.perf_counter() - start, 1)}
  (output / "evaluation.json").write_text(json.dumps({"summary": summary, "trials": records},
                                                     indent=1) + "\n")
  (output / "evaluation.md").write_text(markdown_tables(summary, label))
  return summary


@reports_bad_input("python -m agents.evaluate")
def main(argv=None):
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--policy", default="trained", choices=("trained", "scripted", "random"))
  parser.add_argument("--checkpoint", default=None, help="default: the shipped checkpoint")
  parser.add_argument("--trials", type=int, default=100)
  parser.add_argument("--seed", type=int, default=0)
  parser.add_argument("--workers", type=int, default=2)
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--rows", nargs="*", default=list(TABLE_I_ROWS), choices=list(TABLE_I_ROWS))
  parser.add_argument("--prop", "--props", dest="props", action="store_true",
                      help="also the static task on the unseen props")
  parser.add_argument("--ycb-root", default=None, help="use the real YCB meshes from this folder")
  parser.add_argument("--push-time", default="start", choices=PUSH_TIMES,
                      help="when the dynamic rows' push acts: at t = 0, or drawn as in training")
  parser.add_argument("--stable-speed-frame", default="hand", choices=STABLE_SPEED_FRAMES,
                      help="the recovery time's stable-grasp test measures the object's speed "
                           "against the hand's motion, or in the world")
  parser.add_argument("--stable-break-steps", type=int, default=STABLE_BREAK_STEPS,
                      help="control steps in a row that the stable-grasp test may fail without "
                           f"ending the stable grasp (the recovery time; default "
                           f"{STABLE_BREAK_STEPS}; 0: the first failed step ends it)")
  parser.add_argument("--test", default=TEST_LIFT_AND_SHAKE,
                      choices=(TEST_LIFT_AND_SHAKE, TEST_LIFT),
                      help="each trial's test after the grasp phase: the lift and the 12 N and "
                           "15 N shakes (the paper's Table I), or the lift alone (the 1 s lift "
                           "and a 10 s hold: about half the simulated time; no shake cells)")
  parser.add_argument("--backend", default=None, choices=BACKENDS,
                      help="how trials are stepped: batched (many worlds of a row together; "
                           "the default for the trained and scripted policies) or composer "
                           "(one environment a trial; the default otherwise). The records are "
                           "the same")
  parser.add_argument("--no-plot", action="store_true")
  parser.add_argument("--output", default="outputs/evaluation")
  args = parser.parse_args(argv)
  if args.backend == "batched" and args.policy not in BATCHED_POLICIES:
    parser.error(f"--backend batched runs {' and '.join(BATCHED_POLICIES)} policies, "
                 f"not {args.policy}")
  if args.trials < 1:
    parser.error("--trials must be at least 1")
  if args.stable_break_steps < 0:
    parser.error("--stable-break-steps must be at least 0")
  # The stable-grasp frame always, so that the results record what their recovery times measure.
  task_kwargs = {"mount": args.mount, "stable_speed_frame": args.stable_speed_frame,
                 "stable_break_steps": args.stable_break_steps}
  if args.push_time != "start":
    task_kwargs["push_time"] = args.push_time
  if args.test != TEST_LIFT_AND_SHAKE:
    task_kwargs["test"] = args.test
  if args.ycb_root:
    task_kwargs["ycb_root"] = args.ycb_root
  try:
    with stop_on_signals():
      summary = evaluate(args.policy, args.checkpoint, args.trials, args.seed, args.workers,
                         tuple(args.rows), args.props, task_kwargs, args.output, not args.no_plot,
                         backend=args.backend)
  except EvaluationError as error:
    print(f"python -m agents.evaluate: error: {error}", file=sys.stderr)
    return 1
  print((pathlib.Path(args.output) / "evaluation.md").read_text())
  print(f"wrote {args.output}/evaluation.json, evaluation.md ({summary['wall_seconds']} s)")
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
