"""Cold start: the first `highalpha sim pitch-doublet` and the first `highalpha demo` of a fresh
install, against the goals (60 s and 5 min on 2 cores) and against a second, warm run.

A fresh install is emulated by an empty numba cache folder (``NUMBA_CACHE_DIR``). Each command
runs as its own process, as a user would start it (``python -m highalpha``, the console
script's entry point). On the empty cache the first sim runs its kernels as Python and starts
``highalpha compile`` in the background (:mod:`highalpha.launch`); the benchmark times that
first sim, waits for the background compilation (timed from the first sim's start), then times
a second sim, which must load the compiled kernels. ``--compiled-first`` also times a first sim
that compiles in the foreground (``HIGHALPHA_JIT=1``, on another empty cache), as every first
run did before. The compile notices on stderr (one line per outermost kernel compiled,
:mod:`highalpha.compilation`) are counted and shown. The peer figure is JSBSim's first flight
of its F-16 over the same 10 s (it compiles nothing: a C++ library), started the same way.

``--demo`` adds the first and the second `highalpha demo` (about 7 minutes together on 2 cores).
The last line printed is one JSON object of figures.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL_SIM_S = 60.0
GOAL_DEMO_S = 300.0
NOTICE = "highalpha: compiling "
INTERPRETED = "highalpha: the compiled kernels are not in the cache yet"

_JSBSIM_FLIGHT = """
import jsbsim
fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
fdm.set_debug_level(0)
fdm.load_model("f16")
fdm["ic/h-sl-ft"] = 10000.0
fdm["ic/vt-kts"] = 400.0
fdm.run_ic()
fdm["simulation/do_simple_trim"] = 1
fdm.set_dt(1.0 / 120.0)
while fdm.get_sim_time() < 10.0:
    fdm["fcs/elevator-cmd-norm"] = -0.1 if 1.0 < fdm.get_sim_time() < 2.0 else 0.0
    fdm.run()
"""


def timed(command: list[str], cache: Path, cwd: Path, **environ: str) -> dict[str, object]:
    """Run one command as a process with the given numba cache; wall time and its notices."""
    env = {k: v for k, v in os.environ.items() if k not in ("HIGHALPHA_JIT", "NUMBA_DISABLE_JIT")}
    env.update(NUMBA_CACHE_DIR=str(cache), HIGHALPHA_COMPILE_NOTICE="1", **environ)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed: {done.stderr.strip()[-400:]}")
    lines = done.stderr.splitlines()
    notices = [line for line in lines if line.startswith(NOTICE)]
    interpreted = [line for line in lines if line.startswith(INTERPRETED)]
    return {"seconds": round(seconds, 1), "notices": notices, "interpreted": interpreted}


def wait_for(pid: int) -> None:
    """Until the process ``pid`` (not our child: started in its own session) has exited."""
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(1.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demo", action="store_true", help="also time the first demo")
    parser.add_argument(
        "--compiled-first", action="store_true", help="also time a first sim compiling at once"
    )
    arguments = parser.parse_args()
    highalpha = [sys.executable, "-m", "highalpha"]
    figures: dict[str, object] = {"load_1min": round(os.getloadavg()[0], 2)}
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        cache = root / "numba-cache"
        sim = [*highalpha, "sim", "pitch-doublet", "--duration", "10", "--out"]
        # each run its own output: the command never overwrites a file
        start = time.perf_counter()
        cold = timed([*sim, "cold.parquet"], cache, root)
        started = re.search(r"pid (\d+)", " ".join(cold["interpreted"]))
        if not started:
            raise SystemExit(f"the first sim did not start a background compilation: {cold}")
        wait_for(int(started.group(1)))
        compiled_after = time.perf_counter() - start
        warm = timed([*sim, "warm.parquet"], cache, root)
        if warm["interpreted"] or warm["notices"]:
            raise SystemExit(f"the second sim did not load the compiled kernels: {warm}")
        peer = timed([sys.executable, "-c", _JSBSIM_FLIGHT], cache, root)
        figures["sim_cold_s"] = cold["seconds"]
        figures["sim_cold_interpreted"] = bool(cold["interpreted"])
        figures["background_compile_done_after_s"] = round(compiled_after, 1)
        figures["sim_warm_s"] = warm["seconds"]
        figures["jsbsim_first_flight_s"] = peer["seconds"]
        figures["sim_cold_over_goal"] = round(float(cold["seconds"]) / GOAL_SIM_S, 2)
        figures["sim_cold_over_jsbsim"] = round(float(cold["seconds"]) / float(peer["seconds"]), 1)
        print(f"first sim {cold['seconds']} s (goal {GOAL_SIM_S:.0f} s), interpreted; kernels")
        print(f"  compiled in the background {compiled_after:.0f} s after its start; second sim")
        print(f"  {warm['seconds']} s; JSBSim's first F-16 flight {peer['seconds']} s")
        if arguments.compiled_first:
            compiled = timed([*sim, "compiled.parquet"], root / "cache-2", root, HIGHALPHA_JIT="1")
            figures["sim_cold_compiled_s"] = compiled["seconds"]
            figures["sim_notices"] = compiled["notices"]
            print(f"first sim compiling in the foreground {compiled['seconds']} s; notices:")
            for line in compiled["notices"]:
                print(f"    {line}")
        if arguments.demo:
            demo_cache = root / "numba-cache-demo"
            first = timed([*highalpha, "demo", "--out", "demo1"], demo_cache, root)
            second = timed([*highalpha, "demo", "--out", "demo2"], demo_cache, root)
            figures["demo_cold_s"] = first["seconds"]
            figures["demo_warm_s"] = second["seconds"]
            figures["demo_notices"] = first["notices"]
            figures["demo_cold_over_goal"] = round(float(first["seconds"]) / GOAL_DEMO_S, 2)
            print(f"first demo {first['seconds']} s (goal {GOAL_DEMO_S:.0f} s), ")
            print(f"  warm {second['seconds']} s; notices: {len(first['notices'])}")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
