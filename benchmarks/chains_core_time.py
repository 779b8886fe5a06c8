"""The running chains' core time left, measured from their processes' CPU time over a window.

    python benchmarks/chains_core_time.py [--results results] [--window 3600] [--json FILE]

Each chain process of the study (a ``chain.py`` that holds its folder's ``chain.log`` open,
docs/study.md "A chain folder") is read twice, ``--window`` seconds apart: its CPU time
(``/proc/<pid>/stat``, user + system, its worker processes included once they have ended) and its
trials done (the last generation line of its log, ``(done/total)``). Per chain: core-seconds per
trial in the window, trials left and core-hours left at that rate; in all: the core-hours left,
their wall time on the machine's cores, and the share of the cores the chains had in the window
(the rest went to other work), and when each chain and the last finish if the chains left share
the cores equally, none taking more than one (:func:`reflexlib.search.progress.shared_finish`:
the nice values all alike). A trial costs more as a chain walks more of them (docs/study.md,
"The chains' core time left"), so the numbers hold for the window measured. Linux only; reads
files; nothing is simulated.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import time
from pathlib import Path

from reflexlib.search.progress import shared_finish

TICK = os.sysconf("SC_CLK_TCK")
DONE = re.compile(r"\((\d+)/(\d+)\)\s*$")


def _trials(log: Path) -> tuple[int, int] | None:
    """(trials done, trials in all) from the last generation line of a chain's log."""
    for line in reversed(log.read_text().splitlines()):
        if line.startswith("target") and (m := DONE.search(line)):
            return int(m[1]), int(m[2])
    return None


def snapshot(results: Path) -> dict[str, dict]:
    """{chain folder (relative to ``results``): {pid, cpu (s), done, total}} of the running chains."""
    results = results.resolve()
    out = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if b"chain.py" not in Path(f"/proc/{pid}/cmdline").read_bytes():
                continue
            fds = [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
            log = next(Path(f) for f in fds if f.endswith("/chain.log"))
            stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, StopIteration):
            continue                  # gone, not ours to read, or not a chain's process
        if not log.is_relative_to(results) or (n := _trials(log)) is None:
            continue
        cpu = sum(int(v) for v in stat[11:15]) / TICK        # utime, stime, cutime, cstime
        out[str(log.parent.relative_to(results))] = dict(pid=int(pid), cpu=cpu, done=n[0], total=n[1])
    return out


def core_time(a: dict, b: dict, seconds: float, cores: int) -> dict:
    """The chains' core time left from snapshots ``a`` and ``b`` taken ``seconds`` apart."""
    rows, used = [], 0.0
    for chain, s in sorted(b.items()):
        r = a.get(chain)
        if r is None or r["pid"] != s["pid"]:
            continue                  # started within the window: no rate
        cpu, trials = s["cpu"] - r["cpu"], s["done"] - r["done"]
        used += cpu
        per_trial = cpu / trials if trials else float("nan")
        left = s["total"] - s["done"]
        rows.append(dict(chain=chain, cpu_s=round(cpu, 1), trials=trials,
                         core_s_per_trial=round(per_trial, 3), trials_left=left,
                         core_h_left=round(left * per_trial / 3600, 2)))
    finish = shared_finish({r["chain"]: r["core_h_left"] for r in rows if r["core_h_left"] > 0}, cores)
    for r in rows:
        r["finish_h_shared"] = round(finish.get(r["chain"], 0.0), 2)
    total = sum(r["core_h_left"] for r in rows)
    return dict(window_s=round(seconds, 1), cores=cores, chains=rows, core_h_left=round(total, 2),
                wall_h_left_on_cores=round(total / cores, 2), cores_used=round(used / seconds, 2),
                wall_h_left_shared=round(max(finish.values(), default=0.0), 2))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--window", type=float, default=3600.0, help="seconds between the two readings")
    ap.add_argument("--json", type=Path, help="write the numbers here too")
    args = ap.parse_args(argv)
    a, t0 = snapshot(args.results), time.time()
    if not a:
        raise SystemExit(f"no running chain under {args.results}: start the study first (docs/study.md)")
    time.sleep(args.window)
    b = snapshot(args.results)
    out = core_time(a, b, time.time() - t0, os.cpu_count() or 1)
    out["start_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t0))
    for r in out["chains"]:
        print(f"{r['chain']:32s} {r['trials']:5d} trials {r['core_s_per_trial']:6.3f} core-s/trial "
              f"{r['trials_left']:6d} left {r['core_h_left']:5.2f} core-h, done in {r['finish_h_shared']:.2f} h")
    print(f"in all {out['core_h_left']:.1f} core-hours left, {out['wall_h_left_on_cores']:.1f} h on "
          f"{out['cores']} cores at best, {out['wall_h_left_shared']:.1f} h in equal shares; "
          f"the chains had {out['cores_used']:.2f} of the cores over "
          f"{out['window_s']:.0f} s from {out['start_utc']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
