#!/usr/bin/python3
"""Scores the same inputs with two builds (e.g. the default -march=native one and -DUNIHM_NATIVE=OFF)
and states the largest difference between their results, next to the smallest 95% CI (README "Other
CPUs"). Usage:
    /usr/bin/python3 scripts/compare_cpu_builds.py build build-portable [--replications 5]
Exit status 1 when a difference reaches a hundredth of the smallest CI (then `track check` could see it)."""
import argparse
import json
import math
import pathlib
import subprocess
import sys
import tempfile


def run(cli, *args):
    r = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, timeout=3600)
    if r.returncode != 0:
        sys.exit(f"{cli} {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr}")


def values(results):
    """{(row, metric): (per-replication values, ci95)}"""
    out = {}
    for row in results["rows"]:
        for name, m in row["metrics"].items():
            out[(row["model"], name)] = ([math.nan if v is None else v for v in m["values"]], m["ci95"])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", type=pathlib.Path, help="first build folder (holds unihm-eval)")
    ap.add_argument("b", type=pathlib.Path, help="second build folder")
    ap.add_argument("--replications", type=int, default=5)
    ap.add_argument("--features", default="embedded", help="score --features (default: the trained evaluator)")
    o = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sets = pathlib.Path(tmp) / "sets"
        run(o.a / "unihm-eval", "demo", "--export-only", "--export", sets)
        gens = sorted(p for p in sets.glob("*.npz") if p.stem not in ("train", "test") and not p.stem.endswith("_mm"))
        scored = {}
        for build in (o.a, o.b):
            out = pathlib.Path(tmp) / f"{build.name}.json"
            args = ["score", "--gt", sets / "test.npz", "--features", o.features, "--replications", o.replications,
                    "--quiet", "--no-physical", "--out", out]
            for g in gens:
                args += ["--gen", g]
            run(build / "unihm-eval", *args)
            scored[build] = values(json.loads(out.read_text()))
    va, vb = scored[o.a], scored[o.b]
    worst_abs, worst_rel, worst_key, identical, total = 0.0, 0.0, None, 0, 0
    smallest_ci = min((ci for _, ci in va.values() if ci is not None and ci > 0), default=math.inf)
    for key, (xs, _) in va.items():
        for x, y in zip(xs, vb[key][0]):
            total += 1
            if x == y or (math.isnan(x) and math.isnan(y)):
                identical += 1
                continue
            d = abs(x - y)
            if d > worst_abs:
                worst_abs, worst_key = d, key
            worst_rel = max(worst_rel, d / max(abs(x), abs(y)))
    print(f"{o.a} vs {o.b}: {total} per-replication values over {len(va)} (row, metric) pairs, {identical} identical")
    print(f"largest absolute difference {worst_abs:.3g}" + (f" ({worst_key[1]} of {worst_key[0]})" if worst_key else ""))
    print(f"largest relative difference {worst_rel:.3g}")
    print(f"smallest ci95 {smallest_ci:.3g}; largest difference / smallest ci95 = {worst_abs / smallest_ci:.2g}")
    return 1 if worst_abs >= 0.01 * smallest_ci else 0


if __name__ == "__main__":
    sys.exit(main())
