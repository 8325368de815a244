"""How long ``balloonlqr run`` takes to refuse a bad value, and what it imports meanwhile.

For each refusal below, runs ``python -m balloonlqr run ...`` REPEAT times (wall clock, median
and best), and once more through ``balloonlqr.cli.main.main`` in a ``python -c`` that then prints
which of python-control, SciPy's signal package, Matplotlib, numba and Dask are in
``sys.modules``.  The target is at most 3 s on 2 cores for a refusal of a name, a type or a
range.  Every refusal imports the chapter's module, and with it numpy, SciPy's linear algebra and
integrators, and numba (the compiled engines' decorators run at import); python-control,
Matplotlib, pandas and SALib are bound lazily (:mod:`balloonlqr.lazy`) and load only when a
computation or a figure reads them; papermill and Jupyter are imported only once the values have
passed.  The load
average is printed beside the times, since they depend on what else the machine runs.

    .venv/bin/python benchmarks/bench_refusal.py [REPEAT]
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: The numerics a name or type refusal should not import.
HEAVY = ("control", "scipy.signal", "matplotlib", "pandas", "SALib", "numba", "dask")
#: (kind, arguments of ``balloonlqr run``)
REFUSALS = [
    ("type", ["time_responses", "-p", "mimo_duration_s", "fast"]),
    ("name", ["time_responses", "-p", "nosuch", "1"]),
    ("type", ["monte_carlo", "-p", "n_samples", "1.5"]),
    ("type", ["pointing_accuracy", "-p", "plant", "[1, 2]"]),
    ("range", ["time_responses", "-p", "mimo_duration_s", "-1"]),
    ("range", ["monte_carlo", "-p", "scheduler", "tcp://127.0.0.1:99999"]),
]


#: ``balloonlqr run ARGS`` through the entry point, then the packages of HEAVY executed, as JSON (a module
#: that :mod:`balloonlqr.lazy` bound but nothing has read yet does not count).
PROBE = """
import json, sys
from balloonlqr.cli import main
rc = main.main(["run", *sys.argv[1:]])
loaded = lambda m: m is not None and type(m).__name__ != "_LazyModule"   # bound by balloonlqr.lazy, not executed
print(json.dumps({"rc": rc, "heavy": [h for h in %r if loaded(sys.modules.get(h))]}))
""" % (HEAVY,)


def refuse(cmd):
    """Run a refusal; its wall time and stdout (it must exit with status 2)."""
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    seconds = time.perf_counter() - t
    if r.returncode != 2 and "-c" not in cmd:
        raise SystemExit(f"expected a refusal (exit status 2) from {' '.join(cmd)}, got {r.returncode}:\n{r.stderr}")
    return seconds, r.stdout


def imported(args, out) -> list[str]:
    """The packages of :data:`HEAVY` loaded after ``balloonlqr run ARGS`` refused (:data:`PROBE`)."""
    probe = json.loads(refuse([sys.executable, "-c", PROBE, *args, "--out", str(out)])[1].splitlines()[-1])
    if probe["rc"] != 2:
        raise SystemExit(f"expected a refusal (exit status 2) from {' '.join(args)}, got {probe['rc']}")
    return probe["heavy"]


def main(repeat: int = 3):
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"balloonlqr run refusals: wall time of {repeat} runs each, {os.cpu_count()} cores, "
          f"load average {load} (1, 5, 15 min)")
    print(f"  {'kind':<6} {'median':>7} {'best':>7}  imported   command")
    with tempfile.TemporaryDirectory(prefix="bench-refusal-") as tmp:
        out = Path(tmp) / "out"
        for kind, args in REFUSALS:
            cmd = [sys.executable, "-m", "balloonlqr", "run", *args, "--out", str(out)]
            times = [refuse(cmd)[0] for _ in range(repeat)]
            heavy = imported(args, out)
            print(f"  {kind:<6} {statistics.median(times):6.2f}s {min(times):6.2f}s  "
                  f"{', '.join(heavy) or 'none':<10} balloonlqr run {' '.join(args)}")
            assert not out.exists()


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
