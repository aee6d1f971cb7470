"""benchmarks/identified_pendubot.py (issue 21): the identified robot its table runs is the one
``dipc identify`` writes for the same shipped logs, prior and torque, as docs/real-data.md says."""

import importlib.util
from pathlib import Path

import pytest
import tomllib

from _cli import run
from dipc.data import DFKI

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "identified_pendubot.py"


@pytest.mark.slow   # two identifications of the C.1 logs (about 10 s)
def test_the_tables_robot_is_what_dipc_identify_writes(tmp_path):
    spec = importlib.util.spec_from_file_location("identified_pendubot", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "c1.toml"
    res = run("identify", *(str(DFKI / name) for name in mod.LOGS), "--plant", "double_pendulum",
              "--prior", mod.PRIOR, "--torque", "measured", "--out", str(out))
    assert res.exit_code == 0, res.output
    written = tomllib.loads(out.read_text(encoding="utf-8"))
    ident = mod.identified().as_dict()
    assert set(ident) <= set(written)
    for k, v in ident.items():
        assert v == pytest.approx(written[k], rel=1e-12, abs=1e-15), k
    # the fit moved the friction and the rotor away from the prior (not the prior written back)
    assert ident["cf2"] != pytest.approx(0.12) and ident["Ir1"] != pytest.approx(6.2872e-05)
