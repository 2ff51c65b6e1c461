"""Stored runs rerun under each BLAS and SIMD kernel family this CPU can run.

    python benchmarks/kernel_agreement.py > docs/kernel_agreement.md

The sample: seed 0 of one class per method of the full protocol's store
(`docs/results.sqlite`): each sweep method at friction 0.01, and every class of the bicycle
table (the physics-floor page's classes, `physics_floor.classes`). Each setting reruns the
whole sample in a fresh process with its environment: OpenBLAS's kernels chosen by
`OPENBLAS_CORETYPE` (Haswell wherever the CPU has AVX2; SkylakeX only where it lists
`avx512f`) and numpy's own SIMD loops with AVX-512 switched off (`NPY_DISABLE_CPU_FEATURES`).
A rerun agrees with its stored row when every metric but the timings is equal (the store's
JSON, compared leaf by leaf). Nothing here is set for the tests or for CI: a user's
machine picks its own kernels.
"""

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from page import header  # benchmarks/: the import path
from physics_floor import DOCS_STORE, classes

from diva.study.runs.jobs import result_changes, run_results

HERE = Path(__file__).resolve().parent
NUMPY_AVX512_OFF = "X86_V4 AVX512_ICL"  # numpy 2.4's groups that hold its AVX-512 loops


def _cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    line = next((line for line in text.splitlines() if line.startswith("flags")), "")
    return set(line.split(":", 1)[-1].split())


def settings() -> list[tuple[str, dict]]:
    """(label, environment changes) of every kernel family this CPU can run."""
    flags = _cpu_flags()
    found = [("this machine's own choice (nothing set)", {})]
    if "avx2" in flags:
        found.append(("OpenBLAS Haswell kernels", {"OPENBLAS_CORETYPE": "Haswell"}))
    if "avx512f" in flags:
        found.append(("OpenBLAS SkylakeX kernels", {"OPENBLAS_CORETYPE": "SkylakeX"}))
        found.append(("numpy's AVX-512 loops off",
                      {"NPY_DISABLE_CPU_FEATURES": NUMPY_AVX512_OFF}))
        found.append(("OpenBLAS Haswell kernels and numpy's AVX-512 loops off",
                      {"OPENBLAS_CORETYPE": "Haswell",
                       "NPY_DISABLE_CPU_FEATURES": NUMPY_AVX512_OFF}))
    return found


def sample(store_path: Path) -> list[tuple[str, object, dict]]:
    """(label, seed-0 job, its stored row) of one class per method (module docstring)."""
    from diva.study.runs.store import ResultStore

    store = ResultStore(store_path, readonly=True)
    try:
        work = list(classes(store))
    finally:
        store.close()
    chosen = []
    for part, label, job, rows in work:
        if part == "sweep" and not (job.friction == 0.01 and label.count(",") == 1):
            continue
        chosen.append((f"{part}: {label}", job, next(r for r in rows if r["seed"] == 0)))
    return chosen


def child(store_path: Path) -> None:
    """Reruns the sample in this process; prints {label: results} as JSON."""
    out = {}
    for label, job, _ in sample(store_path):
        out[label] = run_results(json.loads(json.dumps(job.run())))
    print(json.dumps(out))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", type=Path, default=DOCS_STORE,
                        help="the store holding the full protocol (default docs/results.sqlite)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.db)
        return
    stored = {label: row["metrics"] for label, _, row in sample(args.db)}
    clean = {k: v for k, v in os.environ.items()
             if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    table, notes, reruns = [], [], []
    moved: dict[str, set] = {}
    for name, changes in settings():
        print(f"kernel_agreement: {name} ...", file=sys.stderr, flush=True)
        done = subprocess.run([sys.executable, __file__, "--db", str(args.db), "--child"],
                              env={**clean, **changes}, cwd=HERE, capture_output=True,
                              text=True, check=True)
        fresh = json.loads(done.stdout.strip().splitlines()[-1])
        reruns.append(fresh)
        agree = 0
        for label, results in fresh.items():
            changed = result_changes(stored[label], results)
            agree += not changed
            for metric, a, b in changed:
                moved.setdefault(metric.split(".")[0], set()).add(label)
                notes.append(f"- {name}, {label}: `{metric}` {a!r} -> {b!r}")
        env = " ".join(f"`{k}={v}`" for k, v in changes.items()) or "—"
        table.append(f"| {name} | {env} | {agree} of {len(fresh)} |")
    alike = sum(all(r[label] == reruns[0][label] for r in reruns) for label in reruns[0])
    out = sys.stdout.write
    out(header("Stored runs under each kernel family", "docs/kernel_agreement.md",
               f"CPU flags: {'avx512f' if 'avx512f' in _cpu_flags() else 'no avx512f'}, "
               f"{'avx2' if 'avx2' in _cpu_flags() else 'no avx2'}.")
        + "Seed 0 of one class per "
        "method of the full protocol (each sweep method at friction 0.01, every class of "
        "the bicycle table), rerun in a fresh process under each setting and compared "
        "with its row in `docs/results.sqlite` (every metric but the timings). The rows "
        "were stored by earlier code on this machine type, with nothing set.\n\n"
        "| setting | environment | runs that agree in every metric |\n|---|---|---|\n"
        + "\n".join(table) + "\n\n"
        f"Across the {len(reruns)} settings the reruns agree with each other in every "
        f"metric in {alike} of {len(reruns[0])} runs"
        + (": where a run differs from its stored row, it differs the same way under every "
           "setting (a change of the code since the row was stored, not of the kernels)."
           if alike == len(reruns[0]) else ".") + "\n\n")
    if notes:
        out("Metrics that moved (stored -> rerun), and the runs they moved in:\n\n"
            + "\n".join(f"- `{metric}`: {len(labels)} runs" for metric, labels
                        in sorted(moved.items())) + "\n\nEach difference:\n\n"
            + "\n".join(notes) + "\n")
    else:
        out("No metric moved under any setting.\n")


if __name__ == "__main__":
    main()
