"""`herringbone study paper` end to end: every figure and table reaches the report."""

from __future__ import annotations

import json
import re

import pytest
from typer.testing import CliRunner

from herringbone.cli import app


@pytest.mark.parametrize("fidelity", ["tiny", pytest.param("quick", marks=pytest.mark.slow)])
def test_study_paper_writes_the_report_with_every_figure(tmp_path, fidelity, monkeypatch):
    import herringbone.studies.paper as paper

    seen = []
    original = paper._Progress.__init__

    def recording(self, callback, total):  # record every value the study reports to the command's bar
        original(self, lambda done, tot: (seen.append((done, tot)), callback and callback(done, tot)), total)

    monkeypatch.setattr(paper._Progress, "__init__", recording)
    out = tmp_path / "paper"
    r = CliRunner().invoke(app, ["study", "paper", "-o", str(out), "--fidelity", fidelity])
    assert r.exit_code == 0, r.output
    # the bar rises monotonically to its total, and the primary-resonance part (its last RESONANCE_SHARE)
    # reports each of its five parts instead of sitting at 70 % until the end
    done = [d for d, _ in seen]
    total = seen[-1][1]
    assert done == sorted(done) and done[-1] == total
    tail = sorted({d for d in done if d > (1.0 - paper.RESONANCE_SHARE) * total * 1.0001})
    assert len(tail) >= 5
    # the point-period parts end where the resonance part begins (their weights sum to the tracked total)
    assert max(d for d in done if d < tail[0]) <= (1.0 - paper.RESONANCE_SHARE) * total * 1.0001
    html = (out / "report.html").read_text()
    summary = json.loads((out / "summary.json").read_text())
    figures = [f["file"] for s in summary["sections"] for f in s["figures"]]
    # the stiffness wave (Fig. 3) and the bearing loads; every figure of Figs. 9-24: parameter studies, responses and wavelets of both lines, bifurcation,
    # waterfall and spatial views of both lines for both configurations, Lyapunov exponents; the
    # multiple-scales Figs. 22-24 (a) and (b), the cross-validation, the 24-DOF harmonic-balance branch and
    # the two loci (reduced model, train)
    assert len(figures) == 2 + 5 * 2 + 2 * 3 * 2 + 2 * (2 * 3 + 1) + 3 * 2 + 2 + 2  # + Fig. 3, bearing loads, 2 loci
    for f in figures:
        assert (out / f).is_file() and (out / f).with_suffix(".svg").is_file()
        assert f in html
    for fig in ("Fig. 9", "Fig. 10", "Fig. 11", "Fig. 12", "Fig. 13", "Fig. 16a", "Fig. 17", "Fig. 20a", "Fig. 21",
                "Figs. 14, 15", "Figs. 18, 19", "Fig. 22a", "Fig. 23b", "Fig. 24a", "harmonic balance"):
        assert fig in html
    assert "Comparison with the paper" in html and "end of chaos" in html
    assert len(re.findall(r"<tr>", html)) > 100  # parameter table and regime tables
    assert (out / "data" / "frequency_bifurcation_reproduction.nc").is_file()


def test_study_rejects_unknown_fidelity(tmp_path):
    r = CliRunner().invoke(app, ["study", "paper", "-o", str(tmp_path), "--fidelity", "huge"])
    assert r.exit_code == 2 and "fidelity = 'huge' must be one of full, quick, tiny" in r.output


def test_progress_of_parts_side_by_side_never_goes_back():
    """The study's bar with two parts (weights 4 and 6 of 10) reporting in turns, as the two frequency diagrams
    do side by side; the values follow by hand from the rule in ``_Progress``: a part handed out before the
    latest part that reported counts whole until it reports itself (a cached part never does)."""
    from herringbone.studies.paper import _Progress

    shown = []
    tr = _Progress(lambda done, total: shown.append((done, total)), 10)
    a, b = tr.part(4), tr.part(6)
    a(2, 4)  # only the first has reported: 2 of 4
    b(3, 6)  # the first still at 2, the second at 3: 5
    a(4, 4)  # 4 + 3
    b(6, 6)  # 4 + 6
    assert shown == [(2, 10), (5, 10), (7, 10), (10, 10)]
    shown.clear()
    tr = _Progress(lambda done, total: shown.append((done, total)), 10)
    cached, c = tr.part(4), tr.part(6)  # the first part's result came from the cache: it never reports
    c(3, 6)
    c(1, 6)  # a part may report less than before (a new sub-run): the bar holds
    assert shown == [(7, 10), (7, 10)]
