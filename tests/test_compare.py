"""agents.compare: variants' evaluations read, averaged per seed and drawn."""

import json

import pytest

pytest.importorskip("matplotlib")

from agents import compare  # pylint: disable=wrong-import-position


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
