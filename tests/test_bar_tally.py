"""Every recipe run against the bar, tallied by variant and by cell, on constructed runs."""

import csv
import json

from agents.experiments import bar_tally

PAPER_LIFTS = {"static": 0.97, "dynamic_5n": 0.98, "dynamic_8n": 0.78,
               "close_finger_regrasp": 1.0, "shallow_regrasp": 1.0, "dynamic_regrasp": 0.83}


def _run(root, name, lifts, wood, seconds=3000.0):
  """A run folder as agents.experiments.recipe leaves it: the reporting
  evaluation of its best.pt and its wall time."""
  folder = root / name
  (folder / "evaluation").mkdir(parents=True)
  rows = {row: {"lift": lift, "shake_12": lift, "shake_15": lift,
                "recovery_time": 0.4 if row.endswith("regrasp") else None}
          for row, lift in lifts.items()}
  props = {"wood_block": {"lift": wood, "shake_12": wood, "shake_15": wood,
                          "recovery_time": None}}
  (folder / "evaluation" / "evaluation.json").write_text(
      json.dumps({"summary": {"rows": rows, "props": props}}))
  (folder / "recipe.json").write_text(json.dumps({"train_seconds": seconds}))
  return folder


def _selection(folder, snapshots):
  """selection.csv with one row a snapshot: {cell: lift} each."""
  columns = [f"lift_{cell}" for cell in snapshots[0]]
  lines = ["iteration," + ",".join(columns) + ",mean_lift"]
  for k, lifts in enumerate(snapshots):
    lines.append(f"{100 * (k + 1)}," + ",".join(f"{v:.4f}" for v in lifts.values()) + ",0.9")
  (folder / "selection.csv").write_text("\n".join(lines) + "\n")


def test_runs_are_held_to_the_bar_and_counted_by_variant_and_cell(tmp_path):
  runs = tmp_path / "runs"
  passing = _run(runs, "recipe_s0", PAPER_LIFTS, wood=0.90)             # meets every criterion
  _selection(passing, [PAPER_LIFTS | {"wood_block": 0.85},                    # at the bar
                       PAPER_LIFTS | {"wood_block": 0.80},                    # the block short
                       PAPER_LIFTS | {"dynamic_8n": 0.70, "wood_block": 0.9}])  # 8 N short
  _run(runs, "recipe_s1", PAPER_LIFTS | {"dynamic_8n": 0.72}, wood=0.90)  # 72 %: one below 73
  _run(runs, "recipe_wood_s1", PAPER_LIFTS, wood=0.84)  # the block one below 85
  _run(runs, "recipe_wood_s2", PAPER_LIFTS, wood=0.85, seconds=3700.0)  # over 60 min
  (runs / "recipe_wood_s3").mkdir()          # not evaluated yet: left out
  _run(runs, "ppo_other", PAPER_LIFTS, wood=0.1)  # not a recipe run: left out
  found = bar_tally.evaluated_runs(runs)
  assert [(variant, seed) for variant, seed, _ in found] == [
      ("recipe", 0), ("recipe", 1), ("wood", 1), ("wood", 2)]
  records = bar_tally.tally(found)
  assert [r["whole"] for r in records] == [True, False, False, False]
  assert [r["short"] for r in records] == [[], ["dynamic_8n"], ["wood_block"], []]
  assert [r["selection"] for r in records] == [(3, 1), (0, 0), (0, 0), (0, 0)]
  variants = bar_tally.by_variant(records)
  assert variants["recipe"]["seeds"] == [0, 1] and variants["recipe"]["whole"] == 1
  assert variants["recipe"]["lift within 5 points of the paper"] == 1
  assert variants["wood"]["objects at 85 %"] == 1
  assert variants["wood"]["wall time under 60 min"] == 1
  cells = {row[0]: row for row in bar_tally.by_cell(records)}
  assert cells["dynamic_8n"][1:] == (4, 1, 0.78, 0.72, 0.78)  # runs, below, median, least, most
  assert cells["wood_block"][1:3] == (4, 1)
  # Every other cell clears the bar in all four: 3/4 (8 N) times 3/4 (the block).
  assert bar_tally.independent_share(bar_tally.by_cell(records)) == 0.5625

  output = bar_tally.write_outputs(records, tmp_path / "tally")
  text = (output / "tally.md").read_text()
  assert "4 recipe runs with a reporting evaluation, 1 of them meeting the whole bar" in text
  assert "| recipe | 0 1 | 1 of 2 | 1 of 2 | 2 of 2 | 2 of 2 | 2 of 2 |" in text
  assert "| dynamic_8n | 73 % | 1 of 4 | 78 % | 72 %–78 % |" in text
  assert "2 of 4 runs clear every lift cell" in text and ", 56 % would." in text
  assert "Selection read 3 snapshots of 1 runs on its seeds: 1 of them, in 1 runs" in text
  with (output / "tally.csv").open(newline="") as handle:
    rows = list(csv.DictReader(handle))
  assert [row["run"] for row in rows] == ["recipe_s0", "recipe_s1", "recipe_wood_s1",
                                          "recipe_wood_s2"]
  assert rows[3]["wall time under 60 min"] == "0" and rows[2]["short"] == "wood_block"
  assert (rows[0]["selected_snapshots"], rows[0]["snapshots_at_bar"]) == ("3", "1")
  assert (output / "tally.png").stat().st_size > 5_000


def test_the_command_says_what_is_wrong_with_its_folder(tmp_path, capsys):
  assert bar_tally.main(["--runs", str(tmp_path / "missing")]) == 2
  assert "is not a folder" in capsys.readouterr().err
  (tmp_path / "runs" / "recipe_s0").mkdir(parents=True)
  assert bar_tally.main(["--runs", str(tmp_path / "runs"), "--output", str(tmp_path / "out")]) == 2
  assert "no recipe run" in capsys.readouterr().err


def _push_trials(folder, lifted_seeds, seeds):
  """Adds the 8 N row's trials to a run's evaluation.json: lifted where the
  trial seed is in ``lifted_seeds``."""
  path = folder / "evaluation" / "evaluation.json"
  record = json.loads(path.read_text())
  record["trials"] = [{"row": "dynamic_8n", "prop": None, "seed": seed,
                       "lift": seed in lifted_seeds} for seed in seeds]
  record["trials"].append({"row": "static", "prop": None, "seed": 5000, "lift": False})
  path.write_text(json.dumps(record))


def test_the_8n_trials_split_by_where_the_push_leaves_the_cube(tmp_path):
  # Ten trial seeds: 1 leaves the workspace, 3 stop out of reach, 6 within it.
  classes = {1000: "left", **{s: "out_of_reach" for s in (1001, 1002, 1003)},
             **{s: "in_reach" for s in range(1004, 1010)}}
  push_csv = tmp_path / "push_reach.csv"
  push_csv.write_text("seed,class\n" + "".join(f"{s},{c}\n" for s, c in classes.items()))
  runs = tmp_path / "runs"
  seeds = list(classes)
  at_bar = _run(runs, "recipe_s0", PAPER_LIFTS, wood=0.9)
  _push_trials(at_bar, {1001, 1002, *range(1004, 1010)}, seeds)     # 2 caught, 6 in reach
  below = _run(runs, "recipe_s1", PAPER_LIFTS | {"dynamic_8n": 0.5}, wood=0.9)
  _push_trials(below, {1001, 1004, 1005, 1006}, seeds)              # 1 caught, 3 in reach
  below2 = _run(runs, "recipe_s2", PAPER_LIFTS | {"dynamic_8n": 0.6}, wood=0.9)
  _push_trials(below2, {1000, 1001, 1002, 1004, 1005, 1006, 1007, 1008}, seeds)
  other_seeds = _run(runs, "recipe_s3", PAPER_LIFTS, wood=0.9)
  _push_trials(other_seeds, set(), range(2000, 2010))  # seeds push_reach did not classify: left out
  records = bar_tally.tally(bar_tally.evaluated_runs(runs))
  split, sizes = bar_tally.push_split(records, bar_tally.read_push_classes(push_csv))
  assert sizes == {"left": 1, "out_of_reach": 3, "in_reach": 6}
  assert split == [(True, {"left": 0, "out_of_reach": 2, "in_reach": 6}),
                   (False, {"left": 0, "out_of_reach": 1, "in_reach": 3}),
                   (False, {"left": 1, "out_of_reach": 2, "in_reach": 5})]
  output = bar_tally.write_outputs(records, tmp_path / "tally", push_classes=push_csv)
  text = (output / "tally.md").read_text()
  assert "| out of reach | 3 | 2 (2–2) | 1.5 (1–2) |" in text
  assert "| in reach | 6 | 6 (6–6) | 4 (3–5) |" in text
  assert "1 runs at the bar, 2 below it." in text
  assert bar_tally.main(["--runs", str(runs), "--output", str(tmp_path / "t2"),
                         "--push-classes", str(tmp_path / "missing.csv")]) == 2
