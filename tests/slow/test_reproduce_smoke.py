"""`coordland reproduce --budget smoke` end to end (must stay within 15 minutes on this
2-core machine; measured in docs/reproduction.md).

The acceptance check of issue 10: the report exists, every figure it links to exists as a
non-empty PNG, the claims table has a verdict for each of (a)-(e), the Table 2 table has a row
per constraint, the network's in- and out-of-distribution errors and the shipping verdict are
stated; then `--resume` on the finished directory redoes nothing and a second run without it is
refused (exit 2, nothing overwritten).
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coordland.reproduce.measures import table2_rows

PNG = b"\x89PNG\r\n\x1a\n"


def reproduce(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "coordland.cli", "reproduce", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=3600)


@pytest.mark.slow
def test_smoke_reproduction_writes_a_complete_report(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    done = reproduce("--out", str(out), "--budget", "smoke", "--workers", "2")
    assert done.returncode == 0, done.stderr[-3000:]
    report = out / "report.md"
    text = report.read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert {"fig1_gamma_membership.png", "fig4_training_error.png", "fig5_training_fit.png",
            "fig6_rmnc.png", "fig7_smc.png", "fig9_load_factor_j2.png", "pareto_fuzzy.png",
            "pareto_smc.png", "mc_comparison.png"} <= set(links)  # fmt: skip
    for link in links:
        data = (out / link).read_bytes()
        assert data.startswith(PNG) and len(data) > 10_000, link
    for letter in "abcde":
        row = [ln for ln in text.splitlines() if ln.startswith(f"| ({letter}) |")]
        assert len(row) == 1 and re.search(r"\*\*(reproduced|refuted|inconclusive)\*\*", row[0])
    for name, _, _ in table2_rows():
        assert re.search(rf"^\| {name} \| ", text, re.M), name
    assert "not drawn" not in text
    assert "In distribution (vehicle a2's whole flights" in text and "Out of distribution" in text
    assert "**Shipped?**" in text
    for name in ("calm", "turbulence", "elevator_stuck"):  # one campaign directory per condition
        assert (out / "campaign" / name / "mc_summary.json").is_file(), name

    stamp = report.stat().st_mtime_ns
    t0 = time.monotonic()
    again = reproduce("--out", str(out), "--budget", "smoke", "--resume")
    assert again.returncode == 0, again.stderr[-2000:]
    assert time.monotonic() - t0 < 120 and "skipped" in again.stderr
    assert report.stat().st_mtime_ns == stamp

    refused = reproduce("--out", str(out), "--budget", "smoke")
    assert refused.returncode == 2 and "already holds a reproduction" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1
    assert report.stat().st_mtime_ns == stamp
