"""posture.analyze on the bundled BDS trials against the data set authors' published values."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np
import pytest

import posture

REPO_ROOT = Path(__file__).resolve().parents[3]


def _bds_dir() -> Path:
    """The bundled BDS subset (``$POSTURE_BDS_DIR``, else the repository's ``data/bds``), as
    ``posture_io::data`` finds it; the tests that read it fail without it, never skip."""
    env = os.environ.get("POSTURE_BDS_DIR")
    return Path(env) if env else REPO_ROOT / "data" / "bds"


BDS = _bds_dir()


def test_analyze_reproduces_published_values():
    with open(BDS / "BDSinfoCOP-subset.tsv", newline="") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    # The ten young adults of data/bds, 4 conditions x 3 trials.
    assert len(rows) == 120
    assert len({row["Subject"] for row in rows}) == 10
    for row in rows:
        a = posture.analyze(str(BDS / f"{row['Trial']}.txt"))
        assert a["n"] == 6000
        assert a["rate_hz"] == pytest.approx(100.0)
        assert a["cop"]["area_cm2"] == pytest.approx(float(row["COParea"]), rel=1e-6)
        assert a["cop"]["mean_speed_cm_s"] == pytest.approx(float(row["COPvelo"]), rel=1e-6)
        assert a["cop"]["mean_freq_hz"] == pytest.approx(float(row["COPmfreq"]), rel=1e-6)
        assert set(a["ap"]) == {"rms_mm", "range_mm", "mean_speed_mm_s", "mean_freq_hz"}
        if row["Trial"] in NO_SDF_CORNER:
            # The two fixed-region lines meet at a negative lag: no critical point, as the
            # Rust BDS tests assert for the same trial.
            assert a["sdf_ap"] is None, row["Trial"]
            continue
        assert set(a["sdf_ap"]) == {
            "critical_time_s",
            "critical_msd_mm2",
            "d_short_mm2_s",
            "d_long_mm2_s",
        }


# Trials of data/bds whose fixed-region SDF fit has no critical point (the lines meet at
# -0.48 s).
NO_SDF_CORNER = {"BDS00051"}


def test_analyze_arrays_equal_the_file():
    path = BDS / "BDS00001.txt"
    data = np.loadtxt(path, skiprows=1)
    from_file = posture.analyze(path)
    from_arrays = posture.analyze(data[:, 7] / 100.0, ml=data[:, 8] / 100.0, rate=100.0)
    assert from_arrays["cop"] == pytest.approx(from_file["cop"], rel=1e-12)
    assert from_arrays["ap"] == pytest.approx(from_file["ap"], rel=1e-12)


def test_analyze_bad_input(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,ap,ml\n0,1,2\n0.01,x,2\n0.02,1,2\n")
    with pytest.raises(ValueError, match=r"bad\.csv.*line 3.*field ap"):
        posture.analyze(bad, cop_ap="ap", cop_ml="ml")
    with pytest.raises(ValueError, match="rate"):
        posture.analyze([0.0, 0.1, 0.2], ml=[0.0, 0.0, 0.1])
    with pytest.raises(ValueError):
        posture.analyze([0.0], ml=[0.0], rate=100.0)


C3D_FIXTURES = REPO_ROOT / "crates/posture-io/tests/fixtures/c3d"


def test_analyze_c3d_force_platforms(tmp_path):
    # Written from BDS trials by scripts/make_c3d_fixtures.py (type 2; type 2 + type 4).
    one = posture.analyze(C3D_FIXTURES / "bds00001_type2.c3d")
    assert one["n"] == 6000 and one["rate_hz"] == pytest.approx(100.0)
    bds = posture.analyze(BDS / "BDS00001.txt")
    # posture-io's C3D_VS_BDS_REL_TOL: float32 channels and 6 printed decimals.
    assert one["cop"] == pytest.approx(bds["cop"], rel=1e-5)
    assert one["ap"] == pytest.approx(bds["ap"], rel=1e-5)
    assert one["sdf_ap"] == pytest.approx(bds["sdf_ap"], rel=1e-5)
    two = C3D_FIXTURES / "bds_two_plates_type4.c3d"
    p1 = posture.analyze(str(two), plate=1)
    p2 = posture.analyze(two, plate=2, format="c3d")
    assert p1["n"] == p2["n"] == 3000
    assert p1["ap"]["rms_mm"] != pytest.approx(p2["ap"]["rms_mm"], rel=1e-3)
    with pytest.raises(ValueError, match=r"bds_two_plates_type4\.c3d: plate: .*FORCE_PLATFORM:USED = 2"):
        posture.analyze(two, plate=3)
    with pytest.raises(ValueError, match="plate"):
        posture.analyze(two, plate=0)
    cut = tmp_path / "cut.c3d"
    cut.write_bytes((C3D_FIXTURES / "bds00001_type2.c3d").read_bytes()[:40000])
    with pytest.raises(ValueError, match=r"cut\.c3d: data: truncated"):
        posture.analyze(cut)
