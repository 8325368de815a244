"""Issue 18, defect 8: the scheduler's address (defect 10, Dask's scratch space, is checked in
tests/test_montecarlo.py, on the LocalCluster run it makes anyway).

* A Dask scheduler address with a port outside 1..65535, or a host that cannot name a machine,
  is refused before execution (exit status 2, one line naming ``scheduler`` and the value), not
  after Dask's connection timeout.

The command runs as ``sys.executable -m balloonlqr`` (or ``balloonlqr.cli.main.main``) with the
repository derived from this file's location as its working directory.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from balloonlqr.studies.montecarlo import check_scheduler

REPO = Path(__file__).resolve().parents[1]
#: A guard against a hung subprocess, never a verdict (issue 17, Sec. 6).
HANG_GUARD_S = 3600
#: The smallest Monte Carlo run of the chapter: two chunks, no hold, no stress test, no Sobol design.
TINY_MONTE_CARLO = ("-p", "n_samples", "40", "-p", "chunk_size", "20", "-p", "hold_samples", "0",
                    "-p", "stress_samples", "0", "-p", "sobol_base_samples", "0")


def run_cli(*args, env=None):
    environment = {**os.environ, "PYTHONPATH": str(REPO), **(env or {})}
    return subprocess.run([sys.executable, "-m", "balloonlqr", *args], capture_output=True, text=True,
                          cwd=REPO, env=environment, timeout=HANG_GUARD_S)


# ----------------------------------------------------------------------------
# Defect 8: a scheduler address that cannot be reached is refused before the run


def test_a_scheduler_port_above_65535_is_refused_before_the_kernel_starts(tmp_path):
    out = tmp_path / "out"
    r = run_cli("run", "monte_carlo", "-p", "scheduler", "tcp://127.0.0.1:99999", *TINY_MONTE_CARLO,
                "--no-progress", "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert r.stderr == ("balloonlqr: error: 07_monte_carlo.ipynb: scheduler = 'tcp://127.0.0.1:99999': "
                        "the port 99999 is outside 1..65535\n")
    assert not out.exists()


@pytest.mark.parametrize("address, why", [
    ("tcp://10.0.0.5:0", "the port 0 is outside 1..65535"),
    ("tcp://10.0.0.5:65536", "the port 65536 is outside 1..65535"),
    ("tls://10.0.0.5:123456789", "the port 123456789 is outside 1..65535"),
    ("tcp://:8786", "the address names no host"),
    ("tcp://300.1.2.3:8786", "the host '300.1.2.3' is not an IPv4 address"),
    ("tcp://10.0.0:8786", "the host '10.0.0' is not an IPv4 address"),
    ("tcp://[fe80::zz]:8786", "the host '[fe80::zz]' is not an IPv6 address in brackets"),
    ("tcp://-node-:8786", "the host '-node-' is not a host name"),
    ("tcp://a..b:8786", "the host 'a..b' is not a host name"),
    ("tcp://" + "x" * 64 + ":8786", "is not a host name"),
])
def test_unreachable_scheduler_addresses_are_refused_through_the_command(tmp_path, capsys, address, why):
    from balloonlqr.cli import main as cli

    out = tmp_path / "out"
    rc = cli.main(["run", "monte_carlo", "-p", "scheduler", address, *TINY_MONTE_CARLO, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith(f"balloonlqr: error: 07_monte_carlo.ipynb: scheduler = {address!r}: ") and \
        err.count("\n") == 1, err
    assert why in err
    assert not out.exists()


@pytest.mark.parametrize("address", ["tcp://10.0.0.5:8786", "tls://10.0.0.5:1", "tcp://127.0.0.1:65535",
                                     "tcp://[::1]:8786", "tcp://scheduler:8786", "tcp://dask_scheduler_1:8786",
                                     "tcp://node-3.cluster.example.org:8786", "tcp://localhost.:8786"])
def test_reachable_scheduler_addresses_are_accepted(address):
    assert check_scheduler("scheduler", address) == address


