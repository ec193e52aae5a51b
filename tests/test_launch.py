"""The first run of a quick command on a cold cache: kernels run as Python, the same results.

References: numba's own cache (a process that compiled a kernel leaves an index that a later
process loads; :func:`highalpha.compilation.kernel_cached` must agree with it), and the compiled
kernels of this test session (an interpreted run must give the same numbers, bit for bit: it
is the same code, and numba does not reorder floating-point arithmetic without fastmath).
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from highalpha import compilation
from highalpha.cli import app
from highalpha.cli.sim import sim_command
from highalpha.launch import QUICK_COMMANDS, choose

SMALL_KERNEL = "highalpha.dynamics.rotations.quaternion_from_euler"
NOTICE = "highalpha: the compiled kernels are not in the cache yet"


def _run(args: list[str], cwd: Path, **environ: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("HIGHALPHA_JIT", "NUMBA_DISABLE_JIT")}
    env.update(environ)
    if env.get("PYTHONPATH"):  # the child runs elsewhere: keep a relative path meaning the same
        env["PYTHONPATH"] = os.pathsep.join(
            str(Path(p).resolve()) for p in env["PYTHONPATH"].split(os.pathsep) if p
        )
    return subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, check=False
    )


def test_quick_commands_interpret_on_an_empty_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    sim = choose(["sim", "pitch-doublet", "--out", "h.csv"], {})
    assert sim.interpret and sim.warm_up == "sim"
    assert set(sim.missing) == set(compilation.WARM_UP_KERNELS[QUICK_COMMANDS[("sim",)]])
    assert choose(["model", "eval", "alpha=10"], {}).warm_up == "model"
    assert not choose(["model", "eval", "alpha=10"], {"HIGHALPHA_COMPILE_BACKGROUND": "0"}).warm_up
    # heavy commands compile; the environment overrides; help needs no kernel
    assert not choose(["demo"], {}).interpret
    assert not choose(["model", "info"], {}).interpret
    assert not choose(["sim", "pitch-doublet"], {"HIGHALPHA_JIT": "1"}).interpret
    assert choose(["demo"], {"HIGHALPHA_JIT": "0"}).interpret
    assert not choose(["sim", "--help"], {}).interpret
    # a long flight compiles: interpreted it runs at about real time
    assert choose(["sim", "pitch-doublet", "--duration", "120"], {}).interpret
    assert not choose(["sim", "pitch-doublet", "--duration", "600"], {}).interpret
    assert not choose(["sim", "pitch-doublet", "--duration=600"], {}).interpret


def test_kernel_cached_agrees_with_numbas_cache(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    probe = (
        "import numba; from highalpha import compilation as c; "
        f"numba.config.CACHE_DIR = {str(cache)!r}; print(c.kernel_cached({SMALL_KERNEL!r}))"
    )
    assert _run(["-c", probe], tmp_path).stdout.strip() == "False"
    module, _, name = SMALL_KERNEL.rpartition(".")
    call = f"import {module} as m; m.{name}(0.1, 0.2, 0.3)"
    first = _run(["-c", call], tmp_path, NUMBA_CACHE_DIR=str(cache), NUMBA_DEBUG_CACHE="1")
    assert first.returncode == 0, first.stderr[-400:]
    second = _run(["-c", call], tmp_path, NUMBA_CACHE_DIR=str(cache), NUMBA_DEBUG_CACHE="1")
    assert "data loaded" in second.stdout + second.stderr  # numba's own verdict: cached
    assert _run(["-c", probe], tmp_path).stdout.strip() == "True"
    # an index written for another source is stale for numba, and so for kernel_cached
    (index,) = cache.rglob("rotations.quaternion_from_euler-*.nbi")
    with open(index, "rb") as f:
        version = pickle.load(f)
        _, overloads = pickle.loads(f.read())
    with open(index, "wb") as f:
        pickle.dump(version, f)
        f.write(pickle.dumps((b"another source", overloads)))
    assert _run(["-c", probe], tmp_path).stdout.strip() == "False"


def test_an_interpreted_flight_is_the_compiled_flight(tmp_path: Path) -> None:
    done = _run(
        ["-m", "highalpha", "sim", "pitch-doublet", "--duration", "3", "--out", "python.csv"],
        tmp_path,
        HIGHALPHA_JIT="0",
    )
    assert done.returncode == 0, done.stderr[-400:]
    sim_command("pitch-doublet", tmp_path / "compiled.csv", duration=3.0)
    python = pd.read_csv(tmp_path / "python.csv")
    compiled = pd.read_csv(tmp_path / "compiled.csv")
    assert list(python.columns) == list(compiled.columns)
    assert len(python) == 361
    np.testing.assert_array_equal(python.to_numpy(), compiled.to_numpy())


def test_a_cold_model_eval_says_so_and_prints_what_the_compiled_one_prints(
    tmp_path: Path,
) -> None:
    args = ["model", "eval", "alpha=35", "beta=-5", "V=300", "--json"]
    done = _run(
        ["-m", "highalpha", *args],
        tmp_path,
        NUMBA_CACHE_DIR=str(tmp_path / "empty"),
        HIGHALPHA_COMPILE_BACKGROUND="0",
    )
    assert done.returncode == 0, done.stderr[-400:]
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(NOTICE)
    assert "background" not in lines[0]  # none was started
    compiled = CliRunner().invoke(app, args)
    assert compiled.exit_code == 0
    assert json.loads(done.stdout) == json.loads(compiled.stdout)


def test_compile_names_an_unknown_job() -> None:
    result = CliRunner().invoke(app, ["compile", "everything"])
    assert result.exit_code == 1
    assert "unknown job 'everything'" in result.output
    assert not compilation.interpreted()


def test_one_warm_up_at_a_time() -> None:
    job = "test-one-at-a-time"
    assert not compilation.warm_up_running(job)
    with compilation.warm_up_lock(job) as mine:
        assert mine
        assert compilation.warm_up_running(job)  # another opener is refused
        with compilation.warm_up_lock(job) as second:
            assert not second
    assert not compilation.warm_up_running(job)


@pytest.mark.skipif(sys.platform == "win32", reason="warm-ups are locked where POSIX has flock")
def test_waiting_for_a_warm_up_returns_after_its_process_releases_the_lock(tmp_path: Path) -> None:
    # A command that needs a kernel another process is compiling waits for that process's
    # lock (the demo before its replays): it must not go on while the lock is held.
    job = "test-wait-for-warm-up"
    marker = tmp_path / "done"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\n"
            "from highalpha import compilation\n"
            f"with compilation.warm_up_lock({job!r}) as mine:\n"
            "    print('held' if mine else 'refused', flush=True)\n"
            "    time.sleep(1.0)\n"
            f"    open({str(marker)!r}, 'w').close()\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    assert holder.stdout is not None
    assert holder.stdout.readline().strip() == "held"
    assert compilation.warm_up_running(job)
    compilation.wait_for_warm_up(job)
    assert marker.exists()  # written just before the holder let go
    assert not compilation.warm_up_running(job)
    assert holder.wait(timeout=30) == 0
