"""agents.experiments.compare: variants' evaluations read, averaged per seed and drawn."""

import json

import pytest

pytest.importorskip("matplotlib")

from agents.experiments import compare  # pylint: disable=wrong-import-position


def _evaluation(folder, rates, trials=20):
  """An agents.evaluate result whose rows have the given lift / shake rates."""
  folder.mkdir(parents=True)
  rows = {row: {"trials": trials, "lift": lift, "shake_12": shake_12, "shake_15": shake_15,
                "recovery_time": None}
          for row, (lift, shake_12, shake_15) in rates.items()}
  (folder / "evaluation.json").write_text(json.dumps({"summary": {"rows": rows}, "trials": []}))
  return folder


def _two_variants(tmp_path):
  base = [_evaluation(tmp_path / f"base{k}", {"static": (lift, lift, 0.5),
                                              "dynamic_regrasp": (0.7, 0.6, 0.6)})
          for k, lift in enumerate((0.55, 0.95, 0.8, 0.45))]
  other = [_evaluation(tmp_path / f"other{k}", {"static": (lift, lift, lift),
                                                "dynamic_regrasp": (0.1, 0.1, 0.1)})
           for k, lift in enumerate((0.0, 0.4))]
  return base, other


def test_the_table_gives_every_seed_and_the_mean_over_seeds(tmp_path):
  base, other = _two_variants(tmp_path)
  variants = [compare.load_variant("base", base, ["static", "dynamic_regrasp"]),
              compare.load_variant("other", other, ["static"])]
  assert compare.rates(variants[0], "static", "lift") == [0.55, 0.95, 0.8, 0.45]
  table = compare.markdown_table(variants[:1], ["static"]).splitlines()
  assert table[2] == ("| base | static | 20 x 4 | 55 / 55 / 50, 95 / 95 / 50, 80 / 80 / 50, "
                      "45 / 45 / 50 | 69 % / 69 % / 50 % |")
  other_row = compare.markdown_table(variants[1:], ["static"]).splitlines()[2]
  assert other_row.endswith("| 0 / 0 / 0, 40 / 40 / 40 | 20 % / 20 % / 20 % |")


def test_the_plot_is_written(tmp_path):
  base, other = _two_variants(tmp_path)
  rows = ["static", "dynamic_regrasp"]
  variants = [compare.load_variant("base", base, rows), compare.load_variant("other", other, rows)]
  png = compare.plot(variants, rows, tmp_path / "comparison.png")
  assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_bad_evaluations_are_refused_with_the_reason(tmp_path):
  base, _ = _two_variants(tmp_path)
  with pytest.raises(ValueError, match="no row shallow_regrasp"):
    compare.load_variant("base", base, ["shallow_regrasp"])
  uneven = base[:1] + [_evaluation(tmp_path / "ten", {"static": (1.0, 1.0, 1.0)}, trials=10)]
  with pytest.raises(ValueError, match="different trial counts"):
    compare.load_variant("uneven", uneven, ["static"])
  (tmp_path / "broken").mkdir()
  (tmp_path / "broken" / "evaluation.json").write_text("{}")
  with pytest.raises(ValueError, match="not an agents.evaluate result"):
    compare.read_evaluation(tmp_path / "broken")
  with pytest.raises(FileNotFoundError, match="no evaluation"):
    compare.read_evaluation(tmp_path / "missing")


def test_the_command_line(tmp_path, capsys):
  base, other = _two_variants(tmp_path)
  png = tmp_path / "plots" / "c.png"
  status = compare.main(["--variant", "base", *map(str, base), "--variant", "other",
                         *map(str, other), "--rows", "static", "--png", str(png)])
  out = capsys.readouterr().out
  assert status == 0 and png.is_file()
  assert "| base | static | 20 x 4 |" in out and "| other | static | 20 x 2 |" in out
  assert compare.main(["--variant", "base", str(tmp_path / "missing")]) == 2
  assert "no evaluation at" in capsys.readouterr().err
  with pytest.raises(SystemExit):
    compare.main(["--variant", "lonely"])


def test_a_results_table_round_trips_and_draws(tmp_path, capsys):
  base, other = _two_variants(tmp_path)
  rows = ["static"]
  variants = [compare.load_variant("base", base, rows), compare.load_variant("other", other, rows)]
  table = compare.write_csv(variants, rows, tmp_path / "results.csv")
  compare.write_csv(variants[:1], rows, table)  # appended, one header
  lines = table.read_text().splitlines()
  assert lines[0] == "variant,run,row,trials,lift,shake_12,shake_15" and len(lines) == 1 + 6 + 4
  (tmp_path / "dup.csv").write_text("\n".join(lines[:7]) + "\n")
  read = compare.read_csv(tmp_path / "dup.csv", rows)
  assert [v.label for v in read] == ["base", "other"]
  assert compare.markdown_table(read, rows) == compare.markdown_table(variants, rows)
  only = compare.read_csv(tmp_path / "dup.csv", rows, labels=["other"])
  assert compare.rates(only[0], "static", "lift") == [0.0, 0.4]
  # A rate left empty (an older record with the lift alone) shows as a dash.
  (tmp_path / "lift.csv").write_text("variant,run,row,trials,lift,shake_12,shake_15\n"
                                     "old,seed 0,static,20,0.55,,\nold,seed 1,static,20,0.95,,\n")
  old = compare.read_csv(tmp_path / "lift.csv", rows)
  assert compare.markdown_table(old, rows).splitlines()[2] == (
      "| old | static | 20 x 2 | 55 / – / –, 95 / – / – | 75 % / – / – |")
  png = tmp_path / "from_table.png"
  assert compare.main(["--csv", str(tmp_path / "lift.csv"), "--rows", "static",
                       "--png", str(png)]) == 0
  assert png.is_file() and "| old | static | 20 x 2 |" in capsys.readouterr().out


def test_bad_results_tables_are_refused(tmp_path):
  (tmp_path / "bad.csv").write_text("variant,row,lift\nx,static,0.5\n")
  with pytest.raises(ValueError, match="not a comparison table: no column run, trials"):
    compare.read_csv(tmp_path / "bad.csv", ["static"])
  (tmp_path / "ok.csv").write_text("variant,run,row,trials,lift,shake_12,shake_15\n"
                                   "a,s0,static,20,0.5,,\n")
  with pytest.raises(ValueError, match="has no row dynamic_regrasp"):
    compare.read_csv(tmp_path / "ok.csv", ["static", "dynamic_regrasp"])
  with pytest.raises(ValueError, match="has no variant 'b'"):
    compare.read_csv(tmp_path / "ok.csv", ["static"], labels=["b"])
  with pytest.raises(FileNotFoundError, match="no comparison table"):
    compare.read_csv(tmp_path / "missing.csv", ["static"])
  with pytest.raises(SystemExit):
    compare.main(["--csv", str(tmp_path / "ok.csv"), "--variant", "a", "x"])


def test_many_variants_are_drawn_one_row_under_the_other(tmp_path):
  base, other = _two_variants(tmp_path)
  rows = ["static", "dynamic_regrasp"]
  variants = [compare.load_variant(f"v{k}", base if k % 2 else other, rows) for k in range(6)]
  png = compare.plot(variants, rows, tmp_path / "many.png")
  import matplotlib.image  # pylint: disable=import-outside-toplevel
  height, width = matplotlib.image.imread(png).shape[:2]
  assert height > 700 and width < 1.5 * 120 * (1.2 + 1.05 * 6)  # two panels high, one wide
