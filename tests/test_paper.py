"""The main job: `cosserat paper` writes its report, figures and tables."""
import csv

from cosserat_strings.framework.meta.cli import main


def test_paper_reproduction(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), "--quiet"]) == 0
    report = (tmp_path / "report.md").read_text()
    for name in ("fig3_f_h.png", "fig4_gamma10.png", "fig5_along.png", "ring_stretch.png",
                 "ring_convergence.png", "straight_convergence.png"):
        assert (tmp_path / name).stat().st_size > 10_000 and name in report
    with open(tmp_path / "table1.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12
    assert max(float(r["closed_form_45cd_deviation"]) for r in rows) < 1e-11
    with open(tmp_path / "ring_errors.csv") as fh:
        ring = list(csv.DictReader(fh))
    assert all(float(r["max_rel_err_vs_35a"]) < 1e-4 for r in ring)
