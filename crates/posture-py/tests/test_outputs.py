"""Output paths from Python (issue 32, class 6): the rules of posture-io that the CLI uses too.
``plot`` refuses a directory whose figures would replace its MCAP input; ``write_mcap`` refuses
a name that says another format (``x.csv``) and standard output, as ``posture-cli simulate
--out`` does."""

import pytest

import posture


def test_plot_refuses_to_overwrite_its_mcap_input(tmp_path):
    r = posture.simulate(duration=0.3)
    d = tmp_path / "d"
    d.mkdir()
    mcap = d / "sdf.svg"  # an MCAP file stored under the name of a figure
    posture.write_mcap(r, tmp_path / "run.mcap")
    mcap.write_bytes((tmp_path / "run.mcap").read_bytes())
    before = mcap.read_bytes()
    with pytest.raises(ValueError) as e:
        posture.plot(str(mcap), str(d))
    msg = str(e.value)
    assert "dir" in msg and "sdf.svg" in msg and "result_or_path" in msg, msg
    assert mcap.read_bytes() == before, "the input was overwritten"
    assert sorted(p.name for p in d.iterdir()) == ["sdf.svg"], "nothing written"
    # The same file drawn into another directory works.
    assert len(posture.plot(str(mcap), tmp_path / "figs")) == 4


@pytest.mark.parametrize("name", ["x.csv", "run.json", "x.svg"])
def test_write_mcap_refuses_a_name_of_another_format(tmp_path, name):
    r = posture.simulate(duration=0.1)
    with pytest.raises(ValueError) as e:
        posture.write_mcap(r, tmp_path / name)
    msg = str(e.value)
    assert "path" in msg and name in msg and ".mcap" in msg, msg
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["run.mcap", "RUN.MCAP", "run"])
def test_write_mcap_accepts_mcap_names_and_no_extension(tmp_path, name):
    r = posture.simulate(duration=0.1)
    posture.write_mcap(r, tmp_path / name)
    assert posture.read_mcap(tmp_path / name)["t"].shape == (10,)


@pytest.mark.parametrize("name", ["/dev/stdout", "-", "/proc/self/fd/1"])
def test_write_mcap_refuses_standard_output(tmp_path, name, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = posture.simulate(duration=0.1)
    with pytest.raises(ValueError) as e:
        posture.write_mcap(r, name)
    assert "regular file" in str(e.value) and "path" in str(e.value), str(e.value)
    assert list(tmp_path.iterdir()) == []
