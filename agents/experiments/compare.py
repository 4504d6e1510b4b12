"""Training variants side by side, judged by their evaluations.

A controlled comparison trains each variant with several seeds and
evaluates every run with ``python -m agents.evaluate``; this tool reads those
``evaluation.json`` files and prints, per variant, each seed's success rate
on every row and metric asked for and the mean over seeds (a markdown table),
and draws one panel per row: every seed's rate as a dot and the variant's
mean as a bar, so the seed-to-seed spread stays in view.

    python -m agents.experiments.compare \\
        --variant "contact first" outputs/cf_s0/eval_arm outputs/cf_s1/eval_arm \\
        --variant "point counting" outputs/points_s0/eval_arm outputs/points_s1/eval_arm \\
        --rows static dynamic_regrasp --png docs/images/comparison.png

A variant's folders may be evaluation folders or ``evaluation.json`` files;
all of them must hold the rows asked for, evaluated with the same number of
trials per row (else the means would weigh seeds unequally).

The evaluation folders are large and not kept with the code; a comparison's
per-run rates are. ``--write-csv FILE`` appends the variants' rates to a
results table (one line per variant, run and row: ``variant, run, row,
trials, lift, shake_12, shake_15``; a rate not recorded is left empty), and
``--csv FILE`` draws the comparison from such a table instead of folders
(its variants in the order they first appear, or those named by
``--labels``):

    python -m agents.experiments.compare --csv docs/comparisons_arm.csv --png docs/images/comparisons_arm.png
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import pathlib
import statistics
import textwrap
import typing

from agents.cli import reports_bad_input

METRICS = ("lift", "shake_12", "shake_15")


class Variant(typing.NamedTuple):
  """One variant: its label and, per evaluated run, the summary rows."""
  label: str
  runs: tuple  # of (source path, {row: summary dict})


def read_evaluation(path):
  """``{row: summary}`` of one evaluation folder or ``evaluation.json``."""
  path = pathlib.Path(path)
  if path.is_dir():
    path = path / "evaluation.json"
  try:
    summary = json.loads(path.read_text())["summary"]
    return dict(summary["rows"])
  except FileNotFoundError:
    raise FileNotFoundError(f"no evaluation at {str(path)!r} (run python -m agents.evaluate "
                            "--output FOLDER first)") from None
  except (json.JSONDecodeError, KeyError, TypeError) as error:
    raise ValueError(f"{str(path)!r} is not an agents.evaluate result ({error})") from None


def load_variant(label, paths, rows):
  """A :class:`Variant` of the evaluations at ``paths``, checked to hold ``rows``."""
  if not paths:
    raise ValueError(f"variant {label!r} names no evaluation")
  runs = []
  for path in paths:
    runs.append((str(path), read_evaluation(path)))
  return _checked(Variant(label, tuple(runs)), rows)


CSV_FIELDS = ("variant", "run", "row", "trials") + METRICS


def write_csv(variants, rows, path):
  """Appends every variant's per-run rates on ``rows`` to the table at ``path``."""
  path = pathlib.Path(path)
  new = not path.exists() or path.stat().st_size == 0
  with path.open("a", newline="") as handle:
    writer = csv.writer(handle)
    if new:
      writer.writerow(CSV_FIELDS)
    for variant in variants:
      for source, evaluated in variant.runs:
        for row in rows:
          summary = evaluated[row]
          writer.writerow([variant.label, source, row, summary["trials"]]
                          + [_rate_text(summary.get(m)) for m in METRICS])
  return path


def _rate_text(value):
  return "" if value is None else f"{float(value):.4g}"


def read_csv(path, rows, labels=None):
  """The :class:`Variant` s of a results table (see the module docstring)."""
  path = pathlib.Path(path)
  try:
    with path.open(newline="") as handle:
      reader = csv.DictReader(handle)
      missing = [f for f in CSV_FIELDS if f not in (reader.fieldnames or ())]
      if missing:
        raise ValueError(f"{str(path)!r} is not a comparison table: no column "
                         f"{', '.join(missing)}")
      table = list(reader)
  except FileNotFoundError:
    raise FileNotFoundError(f"no comparison table at {str(path)!r}") from None
  runs = {}  # label: {run: {row: summary}}, in the table's order
  for number, line in enumerate(table, start=2):
    try:
      summary = {"trials": int(line["trials"])}
      summary.update({m: float(line[m]) if line[m] not in ("", None) else math.nan
                      for m in METRICS})
    except ValueError as error:
      raise ValueError(f"{str(path)!r} line {number}: {error}") from None
    runs.setdefault(line["variant"], {}).setdefault(line["run"], {})[line["row"]] = summary
  labels = list(runs) if labels is None else list(labels)
  unknown = [label for label in labels if label not in runs]
  if unknown:
    raise ValueError(f"{str(path)!r} has no variant {', '.join(map(repr, unknown))} (it has "
                     f"{', '.join(map(repr, runs))})")
  return [_checked(Variant(label, tuple(runs[label].items())), rows) for label in labels]


def _checked(variant, rows):
  """``variant``, once every run holds ``rows``, each evaluated with one trial count."""
  for source, evaluated in variant.runs:
    missing = [row for row in rows if row not in evaluated]
    if missing:
      raise ValueError(f"variant {variant.label!r}: {source!r} has no row "
                       f"{', '.join(missing)} (it has {', '.join(evaluated) or 'none'})")
  for row in rows:
    trials = {run[1][row]["trials"] for run in variant.runs}
    if len(trials) > 1:
      raise ValueError(f"variant {variant.label!r}: row {row} was evaluated with different "
                       f"trial counts {sorted(trials)}")
  return variant


def rates(variant, row, metric):
  """Each run's success rate of ``metric`` on ``row``, in the variant's order."""
  return [run[1][row][metric] for run in variant.runs]


def markdown_table(variants, rows, metrics=METRICS):
  """Per variant and row, every seed's rates and their mean, as markdown."""
  header = ["variant", "row", "trials", "per run (" + " / ".join(metrics) + ")",
            "mean " + " / ".join(metrics)]
  lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
  for variant in variants:
    for row in rows:
      per_run = ", ".join(
          " / ".join(_percent(run[1][row][m], "") for m in metrics) for run in variant.runs)
      means = " / ".join(_percent(statistics.fmean(rates(variant, row, m)), " %")
                         for m in metrics)
      trials = variant.runs[0][1][row]["trials"]
      lines.append(f"| {variant.label} | {row} | {trials} x {len(variant.runs)} | {per_run} | "
                   f"{means} |")
  return "\n".join(lines)


def _percent(rate, unit):
  return "–" if math.isnan(rate) else f"{rate * 100:.0f}{unit}"


def plot(variants, rows, png_path, metric="lift"):
  """One panel per row: each run's rate as a dot over its variant's mean bar."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  width = 1.2 + 1.05 * len(variants)  # of one panel
  stacked = len(variants) > 4  # many variants: one panel under the other
  shape = (len(rows), 1) if stacked else (1, len(rows))
  size = (width, 3.4 * len(rows)) if stacked else (width * len(rows), 3.6)
  figure, axes = plt.subplots(*shape, figsize=size, dpi=120, sharey=True, squeeze=False)
  axes = axes.reshape(-1)
  positions = range(len(variants))
  for axis, row in zip(axes, rows):
    means = [statistics.fmean(rates(v, row, metric)) * 100 for v in variants]
    axis.bar(positions, means, color="tab:blue", alpha=0.35, width=0.6)
    for k, variant in enumerate(variants):
      values = [r * 100 for r in rates(variant, row, metric)]
      offsets = [(j - (len(values) - 1) / 2) * 0.08 for j in range(len(values))]
      axis.scatter([k + o for o in offsets], values, color="tab:blue", s=18, zorder=3)
    # Labels wrapped to about a bar's width, so that neighbours do not overlap.
    axis.set_xticks(list(positions), [f"{textwrap.fill(v.label, 16)}\n{m:.0f} %"
                                      for v, m in zip(variants, means)], fontsize=8)
    trials = variants[0].runs[0][1][row]["trials"]
    axis.set_title(f"{row} ({trials} trials a run)", fontsize=9)
    axis.set_ylim(0, 105)
    axis.grid(axis="y", alpha=0.3)
  for axis in axes[:len(rows) if stacked else 1]:
    axis.set_ylabel(f"{metric} [%]: runs (dots), mean (bar)")
  figure.tight_layout()
  figure.savefig(png_path)
  plt.close(figure)
  return png_path


def _parse_variants(argv):
  """Splits ``--variant LABEL PATH...`` groups off the other arguments."""
  groups, rest, current = [], [], None
  for token in argv:
    if token == "--variant":
      current = []
      groups.append(current)
    elif current is not None and not token.startswith("--"):
      current.append(token)
    else:
      current = None
      rest.append(token)
  return groups, rest


@reports_bad_input("python -m agents.experiments.compare")
def main(argv=None):
  """Prints the comparison table of training variants and draws its plot."""
  import sys  # pylint: disable=import-outside-toplevel
  argv = sys.argv[1:] if argv is None else list(argv)
  groups, rest = _parse_variants(argv)
  parser = argparse.ArgumentParser(
      prog="python -m agents.experiments.compare", description=__doc__.splitlines()[0],
      epilog="--variant LABEL EVALUATION [EVALUATION ...] (two or more times): a variant's "
             "label and its runs' evaluation folders")
  parser.add_argument("--rows", nargs="+", default=["static", "dynamic_regrasp"])
  parser.add_argument("--metric", default="lift", choices=METRICS, help="the plotted metric")
  parser.add_argument("--png", default=None, help="where to draw the plot (default: no plot)")
  parser.add_argument("--csv", default=None,
                      help="draw from this results table instead of evaluation folders")
  parser.add_argument("--labels", nargs="+", default=None,
                      help="with --csv: the variants to draw, in this order (default: all)")
  parser.add_argument("--write-csv", default=None,
                      help="append the variants' per-run rates to this results table")
  args = parser.parse_args(rest)
  if args.csv and groups:
    parser.error("give either --csv or --variant groups, not both")
  if not groups and not args.csv:
    parser.error("name at least one --variant LABEL EVALUATION [EVALUATION ...] or a --csv table")
  for group in groups:
    if len(group) < 2:
      parser.error("--variant needs a label and at least one evaluation folder")
  if args.csv:
    variants = read_csv(args.csv, args.rows, args.labels)
  else:
    variants = [load_variant(group[0], group[1:], args.rows) for group in groups]
  print(markdown_table(variants, args.rows))
  if args.write_csv:
    print(write_csv(variants, args.rows, args.write_csv))
  if args.png:
    pathlib.Path(args.png).parent.mkdir(parents=True, exist_ok=True)
    print(plot(variants, args.rows, args.png, args.metric))
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
