#!/usr/bin/python3
"""Track the benchmarks' medians per machine kind; report what moved beyond its noise band.

usage: bench_track.py [--record] [--build DIR] [--repetitions N] [--filter REGEX] [bench ...]
  bench: names of programs in <build>/bench (default: bench_kernel bench_vsa bench_dynamics)
  --record   write the medians and bands to docs/bench/<machine kind>.json (merged with
             the benchmarks already recorded there), after reporting
  --filter   Google Benchmark's --benchmark_filter for every program
Each benchmark runs N repetitions (default 5); its figure is the median, its noise band
the range of the repetitions. A benchmark moved when its new median is outside the
recorded band widened by the new run's own band: reported, never a failure (exit 0 unless
a program could not run). The machine kind is the CPU's vendor, family, model and widest
SIMD (a Zen 1 EPYC and an AVX-512 one get separate records: their figures do not compare).
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

NS_PER = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def machine_kind():
    info = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if ":" in line:
                    k, v = (x.strip() for x in line.split(":", 1))
                    info.setdefault(k, v)
    except OSError:
        pass
    flags = info.get("flags", "").split()
    simd = "avx512" if "avx512f" in flags else "avx2" if "avx2" in flags else "sse2"
    vendor = info.get("vendor_id", platform.machine())
    kind = "%s-family%s-model%s-%s" % (vendor, info.get("cpu family", "?"), info.get("model", "?"), simd)
    return kind, info.get("model name", "unknown CPU"), simd


def run_program(path, repetitions, filter_regex):
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tmp:
        out = tmp.name
    cmd = [path, "--benchmark_repetitions=%d" % repetitions, "--benchmark_out=" + out,
           "--benchmark_out_format=json", "--benchmark_display_aggregates_only=true"]
    if filter_regex:
        cmd.append("--benchmark_filter=" + filter_regex)
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise RuntimeError("%s failed (%d): %s" % (" ".join(cmd), done.returncode, done.stderr[-500:]))
    with open(out) as f:
        data = json.load(f)
    os.unlink(out)
    runs = {}
    for b in data["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        # every time in ns, whatever unit a benchmark chose to print in
        runs.setdefault(b["run_name"], []).append(b["real_time"] * NS_PER[b["time_unit"]])
    figures = {}
    for name, times in runs.items():
        figures[name] = {"median": statistics.median(times), "lo": min(times), "hi": max(times),
                         "unit": "ns", "repetitions": len(times)}
    return figures


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("benches", nargs="*", default=["bench_kernel", "bench_vsa", "bench_dynamics"])
    p.add_argument("--record", action="store_true")
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--repetitions", type=int, default=5)
    p.add_argument("--filter", default="")
    a = p.parse_args(argv[1:])
    kind, model, simd = machine_kind()
    record_path = os.path.join(ROOT, "docs", "bench", kind + ".json")
    recorded = {}
    if os.path.exists(record_path):
        with open(record_path) as f:
            recorded = json.load(f).get("benchmarks", {})
    print("machine kind %s (%s); record %s" % (kind, model, os.path.relpath(record_path, ROOT)))
    now = {}
    for bench in a.benches:
        path = os.path.join(a.build, "bench", bench)
        started = time.time()
        figures = run_program(path, a.repetitions, a.filter)
        print("%s: %d benchmarks in %.0f s" % (bench, len(figures), time.time() - started))
        for name, fig in figures.items():
            now["%s/%s" % (bench, name)] = fig
    moved = 0
    print("%-70s %12s %12s %8s  %s" % ("benchmark", "recorded", "now", "ratio", "verdict"))
    for name, fig in sorted(now.items()):
        old = recorded.get(name)
        if not old:
            print("%-70s %12s %10.4g%-2s %8s  new" % (name[:70], "-", fig["median"], fig["unit"], "-"))
            continue
        to_ns = NS_PER.get(old.get("unit", "ns"), 1.0)  # a record in another unit
        old = {"median": old["median"] * to_ns, "lo": old["lo"] * to_ns, "hi": old["hi"] * to_ns, "unit": "ns"}
        half_old = (old["hi"] - old["lo"]) / 2
        half_now = (fig["hi"] - fig["lo"]) / 2
        beyond = abs(fig["median"] - old["median"]) > half_old + half_now
        moved += beyond
        verdict = ("slower" if fig["median"] > old["median"] else "faster") if beyond else "within noise"
        print("%-70s %10.4g%-2s %10.4g%-2s %8.3f  %s" % (name[:70], old["median"], old["unit"], fig["median"],
                                                        fig["unit"], fig["median"] / old["median"], verdict))
    print("%d of %d moved beyond their noise band (informative: speed is never a test failure)" % (moved, len(now)))
    if a.record:
        merged = dict(recorded)
        merged.update(now)
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short=12", "HEAD"], capture_output=True,
                                text=True).stdout.strip()
        os.makedirs(os.path.dirname(record_path), exist_ok=True)
        with open(record_path, "w") as f:
            json.dump({"machine_kind": kind, "cpu": model, "simd": simd, "commit": commit,
                       "date": time.strftime("%Y-%m-%d", time.gmtime()),
                       "load_average": os.getloadavg()[0], "benchmarks": merged}, f, indent=1, sort_keys=True)
        print("recorded %d benchmarks in %s" % (len(now), os.path.relpath(record_path, ROOT)))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except RuntimeError as e:
        print("error: %s" % e, file=sys.stderr)
        sys.exit(1)
