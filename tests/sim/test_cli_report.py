"""What `run` and `metrics` print: clean JSON, Table 2 failures, the verdict, `--check WHAT`.

Stories:
- `metrics --json --out` and `run --json --plot` printed "wrote ..." lines on stdout after the
  JSON document, so their output did not parse. With --json stdout is exactly one document.
- `run --controller smc --params controllers/data/smc_thin_layer.json --check` passed while the
  run violated Table 2's X_theta and X_q: --check looked at the touchdown criteria only. Now
  `--check table2` fails it, `--check touchdown` passes it, and bare `--check` means `all`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from coordland.cli import main
from coordland.paths import REPO_ROOT

pytestmark = pytest.mark.sim

THIN = REPO_ROOT / "controllers" / "data" / "smc_thin_layer.json"


@pytest.fixture(scope="module")
def thin_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One full smc run with the thin boundary layer (it lands, and it chatters)."""
    out = tmp_path_factory.mktemp("thin")
    args = ["run", "--controller", "smc", "--params", str(THIN), "--out", str(out), "--quiet"]
    assert main(args) in (0, 1)
    return out / "three_ship_smc_s2.mcap"


def _one_json_document(text: str) -> dict[str, object]:
    doc = json.loads(text)  # raises on anything after the document
    assert isinstance(doc, dict)
    return doc


def test_run_json_with_plot_is_one_document(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code = main(["run", "--out", str(tmp_path), "--duration", "5", "--json", "--plot", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0
    doc = _one_json_document(out)
    assert {"vehicles", "team", "constraints", "table2_failures", "verdict"} <= set(doc)
    assert f"wrote {tmp_path / 'three_ship_baseline_s2.png'}" in err


def test_run_json_stays_one_document_with_progress_and_the_live_view(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Progress lines and the live view's "connect here" line go to stderr, never stdout."""
    code = main(["run", "--out", str(tmp_path), "--duration", "3", "--json", "--live",
                 "--live-port", "0", "--realtime-factor", "50"])  # fmt: skip
    out, err = capsys.readouterr()
    assert code == 0
    _one_json_document(out)
    assert "live view: ws://127.0.0.1:" in err and "100 % (3/3 s)" in err


def test_metrics_json_with_out_is_one_document(
    capsys: pytest.CaptureFixture[str], thin_log: Path, tmp_path: Path
) -> None:
    code = main(["metrics", str(thin_log), "--json", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0
    doc = _one_json_document(out)
    assert doc["verdict"]["passed"] is False  # type: ignore[index]
    assert "wrote" not in out and err.count("wrote ") == 2


@pytest.mark.parametrize(
    ("check", "status"), [("touchdown", 0), ("table2", 1), ("all", 1), (None, 1)]
)
def test_check_modes_on_the_thin_layer_run(
    capsys: pytest.CaptureFixture[str], thin_log: Path, check: str | None, status: int
) -> None:
    from coordland.log.reader import read_run
    from coordland.metrics import compute_metrics
    from coordland.summary import table2_failures

    failures = table2_failures(compute_metrics(read_run(thin_log)))
    assert failures, "the thin-layer run is expected to chatter through a Table 2 band"
    argv = ["metrics", str(thin_log), "--check"] + ([check] if check else [])
    assert main(argv) == status
    lines = capsys.readouterr().out.splitlines()
    # every violated constraint is named, with each failing vehicle's value and the limit
    for f in failures:
        assert f.value > f.limit or not math.isfinite(f.value)
        row = next(ln for ln in lines if ln.strip().startswith(f.name + " "))
        assert f"{f.vehicle} {f.value:.3g}" in row and f"(limit {f.limit:.3g} {f.unit})" in row
    verdict = lines[-1]
    assert verdict.startswith(f"verdict ({check or 'all'}): {'PASS' if status == 0 else 'FAIL'}")
    if check != "touchdown":
        assert all(f.name in verdict for f in failures)


def test_without_check_the_status_is_0_and_the_verdict_still_printed(
    capsys: pytest.CaptureFixture[str], thin_log: Path
) -> None:
    assert main(["metrics", str(thin_log)]) == 0
    assert capsys.readouterr().out.splitlines()[-1].startswith("verdict (all): FAIL")


def test_run_summary_names_both_load_factor_peaks(
    capsys: pytest.CaptureFixture[str], thin_log: Path
) -> None:
    """`run` said 1.9 g (gear contact), `compare` 0.134 (|nz - 1| airborne): both under one
    name. The summary now shows the airborne and the touchdown peak in named columns."""
    from coordland.log.reader import read_run
    from coordland.metrics import compute_metrics
    from coordland.summary import run_summary

    m = compute_metrics(read_run(thin_log))
    text = run_summary(m)
    head = text.splitlines()[0].split()
    assert "nz_air_g" in head and "nz_td_g" in head
    for name, v in m.vehicles.items():
        row = next(ln for ln in text.splitlines() if ln.startswith(name)).split()
        air, td = float(row[head.index("nz_air_g")]), float(row[head.index("nz_td_g")])
        assert air == pytest.approx(v.nz_peak_airborne_g, abs=0.006)
        assert td == pytest.approx(v.nz_peak_touchdown_g, abs=0.006)
        assert max(air, td) == pytest.approx(v.nz_peak_run_g, abs=0.006)


def test_in_trail_summary_prints_numbers_not_dashes(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """The in-trail summary printed "time to consensus - s": altitude consensus is not what an
    in-trail approach seeks. It now reports each touchdown against its slot, in numbers."""
    assert main(["run", "three_ship_in_trail", "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert " - " not in out and "- s" not in out
    trail = next(ln for ln in out.splitlines() if ln.startswith("in trail:"))
    assert "a2 +10." in trail and "(slot +10 s)" in trail and "(slot +20 s)" in trail
    assert "largest slot error" in trail
