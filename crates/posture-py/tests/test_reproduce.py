"""posture.reproduce: the results.json dict against the schema, the written report (HTML that
parses and embeds its figures), bad input as ValueError, Ctrl-C as KeyboardInterrupt with
nothing written, and every claim of issue 15 present in the full selection."""

from __future__ import annotations

import json
import os
import threading
import time
import warnings
from html.parser import HTMLParser
from pathlib import Path

import jsonschema
import pytest

import posture

from test_analyze import BDS, REPO_ROOT
from test_hostile import _interrupted

SCHEMA_PATH = REPO_ROOT / "schemas" / "reproduce.schema.json"

VERDICTS = {"reproduced", "partly", "not_reproduced", "not_testable"}

# Every claim id issue 15 asks for.
ISSUE_CLAIM_IDS = [
    "li2012.table_magnitudes",
    "li2012.ankle_exceeds_hip_small_noise",
    "li2012.nqr_hip_exceeds_ankle_large_noise",
    "li2012.lqr_ankle_exceeds_hip_always",
    "li2012.nqr_less_energy",
    "li2012.stands_with_delays",
    "li2012.sdf_two_regions",
    "li2012.sdf_delay_effect",
    "li2012.fig9_fit",
    "li2012.size_dependent_strategy",
    "mihelj2003.ankle_then_hip_strategy",
    "mihelj2003.open_loop_poles",
    "mihelj2003.only_pendulum_poles_move",
    "mihelj2003.command_leads_torque_100ms",
    "realdata.default_scenario",
]

# The smallest study: the second paper's claims, quick, two seeds.
SMALL = dict(paper="mihelj2003", quick=True, seeds=2)


def _schema() -> dict:
    with open(SCHEMA_PATH) as f:
        return json.load(f)


def _results(r: dict) -> dict:
    """The results.json part of a reproduce() dict (without ``files``)."""
    return {k: v for k, v in r.items() if k != "files"}


class _Tags(HTMLParser):
    """The start tags of a document, and the external references it makes."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.external: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for name, value in attrs:
            if name in ("src", "href") and value and not value.startswith("#"):
                self.external.append(f"<{tag} {name}={value}>")


def test_a_small_study_writes_a_report_that_follows_the_schema(tmp_path):
    out = tmp_path / "report"
    r = posture.reproduce(out, **SMALL)
    schema = _schema()
    jsonschema.validate(_results(r), schema)
    files = r["files"]
    assert Path(files["html"]) == out / "report.html"
    assert Path(files["markdown"]) == out / "report.md"
    assert Path(files["json"]) == out / "results.json"
    assert sorted(os.listdir(out)) == ["figures", "report.html", "report.md", "results.json"]
    assert os.listdir(tmp_path) == ["report"], "no temporary directory left"
    with open(files["json"]) as f:
        on_disk = json.load(f)
    jsonschema.validate(on_disk, schema)
    assert on_disk == _results(r)
    assert isinstance(r["runs"], int) and isinstance(r["wall_s"], float)
    for c in r["claims"]:
        assert c["id"].startswith("mihelj2003."), c["id"]
        assert c["verdict"] in VERDICTS, c
        for name in c.get("figures", []):
            assert (out / "figures" / f"{name}.svg").is_file(), name
    for fig in files["figures"]:
        assert Path(fig).parent == out / "figures" and fig.endswith(".svg"), fig
        assert Path(fig).is_file(), fig
    # The HTML parses, embeds every figure as inline SVG, and refers to nothing outside.
    tags = _Tags()
    with open(files["html"], encoding="utf-8") as f:
        tags.feed(f.read())
    tags.close()
    assert "html" in tags.tags
    assert tags.tags.count("svg") >= len(files["figures"]), (tags.tags.count("svg"), files["figures"])
    assert "script" not in tags.tags
    assert tags.external == [], tags.external


def test_without_out_dir_nothing_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = posture.reproduce(**SMALL)
    assert "files" not in r
    jsonschema.validate(r, _schema())
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    "kwargs, named",
    [
        (dict(paper="li2013"), "paper"),
        (dict(seeds=1), "seeds"),
        (dict(seeds=101), "seeds"),
        (dict(seeds=-1), "seeds"),
        (dict(threads=-1), "threads"),
        (dict(threads=100000), "threads"),
        (dict(fit_budget=0), "fit_budget"),
        (dict(thresholds={"nonsense": 1.0}), "magnitude_factor"),
        (dict(thresholds={"magnitude_factor": 0.5}), "thresholds.magnitude_factor"),
        (dict(thresholds={"stand_fraction": float("nan")}), "stand_fraction"),
        (dict(claims=["li2012.no_such_claim"]), "claims"),
    ],
)
def test_bad_input_is_a_value_error_naming_the_parameter(tmp_path, kwargs, named):
    out = tmp_path / "report"
    with pytest.raises(ValueError) as e:
        posture.reproduce(out, **{**SMALL, **kwargs})
    assert named in str(e.value), str(e.value)
    assert os.listdir(tmp_path) == []


def test_an_unusable_out_dir_is_refused_and_a_users_file_kept(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="not a directory"):
        posture.reproduce(f, **SMALL)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="notes.txt"):
        posture.reproduce(mine, **SMALL)
    assert (mine / "notes.txt").read_text() == "mine"
    # An earlier report is replaced.
    out = tmp_path / "report"
    posture.reproduce(out, **SMALL)
    posture.reproduce(out, **SMALL)
    assert sorted(os.listdir(tmp_path)) == ["file", "mine", "report"]


def test_missing_recordings_warn_and_the_report_says_why(tmp_path):
    missing = tmp_path / "no-such-bds"
    with pytest.warns(UserWarning, match="no-such-bds"):
        r = posture.reproduce(
            tmp_path / "report", paper="li2012", claims=["li2012.fig9_fit"], quick=True, seeds=2, recordings=missing
        )
    assert "No recordings were read" in (tmp_path / "report" / "report.md").read_text()
    jsonschema.validate(_results(r), _schema())
    # A selection that uses no recordings reads none: no warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        posture.reproduce(paper="mihelj2003", quick=True, seeds=2, recordings=tmp_path / "no-such-bds")


def test_the_default_recordings_are_the_bundled_data_from_any_directory(tmp_path, monkeypatch):
    # Outside the checkout, no environment variables: recordings=None is the repository's
    # data/bds, found from where the wheel was built; its ten subjects, pooled and each.
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("POSTURE_BDS_DIR", raising=False)
    monkeypatch.delenv("POSTURE_DATA_DIR", raising=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = posture.reproduce(claims=["realdata.default_scenario"], quick=True, seeds=2)
    [c] = r["claims"]
    assert c["verdict"] != "not_testable", c
    labels = [k["label"] for k in c["conditions"]]
    assert len(labels) == 11, labels
    assert "all subjects pooled (30 trials)" in labels[0], labels
    assert os.listdir(tmp_path) == []
    # A data root without bds/: the warning says where it looked and how to point at the data.
    monkeypatch.setenv("POSTURE_DATA_DIR", str(tmp_path / "no-data"))
    with pytest.warns(UserWarning, match=r"no-data.bds.*POSTURE_DATA_DIR.*recordings=DIR"):
        r = posture.reproduce(claims=["realdata.default_scenario"], quick=True, seeds=2)
    assert r["claims"][0]["verdict"] == "not_testable"


def test_bad_recordings_are_a_value_error_naming_the_file(tmp_path):
    broken = tmp_path / "broken"
    broken.mkdir()
    with pytest.raises(ValueError, match="BDSinfoCOP-subset.tsv"):
        posture.reproduce(tmp_path / "report", paper="li2012", quick=True, seeds=2, recordings=broken)
    assert sorted(os.listdir(tmp_path)) == ["broken"]


def test_claims_selects_the_claims_run():
    r = posture.reproduce(**SMALL, claims=["mihelj2003.open_loop_poles"])
    assert [c["id"] for c in r["claims"]] == ["mihelj2003.open_loop_poles"]


def test_the_gil_is_released_while_the_study_runs():
    done: list[dict] = []
    t = threading.Thread(target=lambda: done.append(posture.reproduce(**SMALL)))
    ticks = 0
    t0 = time.monotonic()
    t.start()
    while t.is_alive():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.monotonic() - t0
    assert done and done[0]["claims"]
    # Python code ran beside the call: about one tick per ms of the call (the GIL held would
    # allow at most a few).
    assert ticks > 0.2 * elapsed * 1000, (ticks, elapsed)


def test_thresholds_move_verdicts():
    lenient = dict(
        magnitude_factor=1e9, sdf_match_factor=1e9, realdata_factor=1e9, pole_rel_tol=1e9,
        pole_move_tol=1e9, exceed_ratio=1e-9, lead_min_s=1e-9, stand_fraction=0.0,
        two_region_fraction=0.0, strategy_growth=1.000001,
    )
    strict = dict(
        magnitude_factor=1.000001, sdf_match_factor=1.000001, realdata_factor=1.000001,
        pole_rel_tol=1e-15, pole_move_tol=1e-300, exceed_ratio=1e9, lead_min_s=1e9,
        stand_fraction=0.999999, two_region_fraction=0.999999, strategy_growth=1e9,
    )
    a = posture.reproduce(**SMALL, thresholds=lenient)
    b = posture.reproduce(**SMALL, thresholds=strict)
    va = {c["id"]: c["verdict"] for c in a["claims"]}
    vb = {c["id"]: c["verdict"] for c in b["claims"]}
    assert va.keys() == vb.keys()
    assert va != vb, (va, vb)


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
def test_ctrl_c_is_a_keyboard_interrupt_and_writes_nothing(tmp_path):
    out = tmp_path / "report"
    code = f"""
import os, sys
import posture
print("READY", flush=True)
try:
    r = posture.reproduce({str(out)!r}, paper="all", quick=True, seeds=2, recordings=None)
except KeyboardInterrupt:
    print("CAUGHT", os.listdir({str(tmp_path)!r}), flush=True)
    sys.exit(0)
print("FINISHED", len(r["claims"]), flush=True)
sys.exit(0)
"""
    r = _interrupted(code)
    assert "PanicException" not in r.stderr, r.stderr
    assert r.returncode == 0, r.stdout + r.stderr
    assert "CAUGHT []" in r.stdout, r.stdout + r.stderr
    assert not out.exists()


def test_every_claim_of_the_issue_is_present_with_a_verdict(tmp_path):
    r = posture.reproduce(tmp_path / "report", paper="all", quick=True, seeds=2, recordings=BDS)
    jsonschema.validate(_results(r), _schema())
    ids = [c["id"] for c in r["claims"]]
    missing = [i for i in ISSUE_CLAIM_IDS if i not in ids]
    assert missing == [], f"claims missing: {missing}"
    for c in r["claims"]:
        assert c["verdict"] in VERDICTS, c
        assert c["why"], c["id"]
        assert c["conditions"], c["id"]
