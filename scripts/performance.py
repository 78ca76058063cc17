#!/usr/bin/env python3
"""Generates docs/benchmarks/performance.md: the per-iteration split of a Newton iteration
(element evaluation, scatter, numeric factorization, solve) on the simply supported plate
of `scenes/ss-plate-64.toml` (benchmark B1, thin 36-dof C1 elements) for meshes 16² ...
128² (256² with --max 256), at one thread and at all threads, the memory per unknown, the
scaling exponent of each part, and the factorization of the same tangents by ancf and by
CHOLMOD (SuiteSparse), timed back to back.

Usage (from the repository root; builds nothing but the CHOLMOD timing program):

    cargo build --release
    python3 scripts/performance.py [--max 256] [--repeat 3] [--out docs/benchmarks/performance.md]

CHOLMOD needs `apt-get install libsuitesparse-dev libopenblas-dev`; without it the
reference columns say so. Timings are minima over --repeat whole runs (noise on a shared
machine only slows a run); the load average is printed beside them."""

import argparse
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ANCF = os.path.join(ROOT, "target", "release", "ancf")
SCENE = os.path.join(ROOT, "scenes", "ss-plate-64.toml")


def load():
    return os.getloadavg()[0]


def run(cmd, env=None, check=True):
    e = dict(os.environ)
    if env:
        e.update(env)
    p = subprocess.run(cmd, env=e, capture_output=True, text=True)
    if check and p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}")
    return p


def scene_for(n, tmp, reuse=True):
    """The scene with an n × n mesh; with `reuse=False` every Newton correction factorizes
    its tangent (`factorization_reuse.enabled = false`) and the converged check is made with
    a new tangent too (`converged_check = "tangent"`), so that each part is timed on the
    same work at every mesh."""
    text = open(SCENE).read().replace("nx = 64", f"nx = {n}").replace("ny = 64", f"ny = {n}")
    if not reuse:
        text = text.replace(
            "[analysis.newton]\n",
            '[analysis.newton]\nconverged_check = "tangent"\nfactorization_reuse = { enabled = false }\n',
        )
        assert "factorization_reuse" in text
    path = os.path.join(tmp, f"ss-plate-{n}{'' if reuse else '-factorizing'}.toml")
    open(path, "w").write(text)
    return path


def newton_split(scene, threads, repeat, tmp):
    """Minimum over `repeat` runs of each part per Newton iteration (the assemblies with
    a factorization), from result.json."""
    best = None
    for r in range(repeat):
        out = os.path.join(tmp, f"out-{os.path.basename(scene)}-{threads}-{r}")
        run([ANCF, "run", scene, "--out", out, "--force", "-q"], env={"RAYON_NUM_THREADS": str(threads)})
        res = json.load(open(os.path.join(out, "result.json")))
        n = res["newton"]
        lin = n["linear"]
        k = lin["numeric_factorizations"]
        split = {
            "unknowns": res["unknowns"],
            "iterations": res["newton_iterations"],
            "factorizations": k,
            "element": n["seconds"]["element"] / k,
            "scatter": n["seconds"]["scatter"] / k,
            "factorization": lin["factorization_seconds"] / k,
            "solve": lin["solve_seconds"] / k,
            "iteration": n["seconds"]["total"] / k,
            "total": n["seconds"]["total"],
            "held": lin.get("held_factorization_solves", 0),
            "checks": sum(1 for st in n["steps"] for it in st["records"] if it.get("held_check")),
            "symbolic": lin["symbolic_seconds"],
            "peak_memory": res.get("peak_memory_bytes") or 0,
            "deflection": res["points"]["center"]["displacement"][2],
        }
        if best is None:
            best = split
        else:
            for key in ("element", "scatter", "factorization", "solve", "iteration", "total", "symbolic"):
                best[key] = min(best[key], split[key])
            best["peak_memory"] = min(best["peak_memory"], split["peak_memory"])
    return best


def cholmod_binary(tmp):
    if not os.path.exists("/usr/include/suitesparse/cholmod.h"):
        return None
    exe = os.path.join(tmp, "cholmod_factor")
    p = run(
        ["gcc", "-O2", "-o", exe, os.path.join(ROOT, "scripts", "cholmod_factor.c"),
         "-I/usr/include/suitesparse", "-lcholmod"],
        check=False,
    )
    return exe if p.returncode == 0 else None


def factor_pair(scene, threads, repeat, cholmod, tmp):
    """ancf's and CHOLMOD's factorization of the same tangent, back to back."""
    mtx = os.path.join(tmp, os.path.basename(scene) + ".mtx")
    run([ANCF, "export-tangent", scene, mtx, "--force"])
    rows = []
    for t in threads:
        ours = json.loads(
            run([ANCF, "factor-bench", mtx, "--threads", str(t), "--repeat", str(repeat), "--json",
                 "--ordering", "node_nested_dissection,scalar_amd"]).stdout
        )
        ref = None
        if cholmod:
            p = run([cholmod, mtx, str(repeat)], env={"OPENBLAS_NUM_THREADS": str(t), "OMP_NUM_THREADS": str(t)},
                    check=False)
            if p.returncode == 0:
                ref = json.loads(p.stdout)
        rows.append((t, ours, ref, load()))
    os.remove(mtx)
    return rows


def slope(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(max(y, 1e-12)) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    den = sum((a - mx) ** 2 for a in lx)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / den if den > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--max", type=int, default=128, help="largest mesh (elements per side)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "benchmarks", "performance.md"))
    args = ap.parse_args()
    if not os.path.exists(ANCF):
        sys.exit("build first: cargo build --release")
    meshes = [n for n in (16, 32, 64, 128, 256) if n <= args.max]
    cores = os.cpu_count() or 1
    threads = sorted({1, cores})
    t0 = time.time()
    load_start = os.getloadavg()
    tmp = tempfile.mkdtemp(prefix="ancf-perf-")
    try:
        cholmod = cholmod_binary(tmp)
        splits = {}
        factors = {}
        solves = {}
        for n in meshes:
            scene = scene_for(n, tmp, reuse=False)
            for t in threads:
                splits[(n, t)] = newton_split(scene, t, args.repeat, tmp)
                splits[(n, t)]["load"] = load()
                print(f"{n}² {t} thread(s): {splits[(n, t)]['iteration']:.4f} s per iteration", file=sys.stderr)
                solves[(n, t)] = newton_split(scene_for(n, tmp), t, args.repeat, tmp)
                solves[(n, t)]["load"] = load()
            factors[n] = factor_pair(scene, threads, args.repeat, cholmod, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    load_end = os.getloadavg()
    version = run([ANCF, "--version"]).stdout.strip()
    commit = run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], check=False).stdout.strip()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())

    L = []
    L.append("# Performance: where a Newton iteration's time goes\n")
    L.append(
        f"Generated by `python3 scripts/performance.py --max {args.max} --repeat {args.repeat}` "
        f"({version}, commit {commit}) in {time.time() - t0:.0f} s on {cores} cores ({cpu}). "
        f"Load average at the start {load_start[0]:.2f} / {load_start[1]:.2f} / {load_start[2]:.2f}, "
        f"at the end {load_end[0]:.2f} / {load_end[1]:.2f} / {load_end[2]:.2f} (1 / 5 / 15 min)"
        + (
            ": **measured on a loaded shared machine** (other work ran on the same cores), so "
            "absolute times are upper bounds and the all-thread figures gain less than on an idle machine."
            if max(load_start[0], load_end[0]) > 0.5 else "."
        )
        + " Every time is the minimum over the repetitions.\n"
    )
    L.append(
        "The scene is `scenes/ss-plate-64.toml` (benchmark B1: simply supported square plate, thin "
        "36-dof C1 elements, centre load, six Newton iterations) with the mesh replaced. A Newton "
        "iteration here is one assembly of residual and tangent, one numeric `LDLᵀ` factorization "
        "and one solve; the symbolic analysis (ordering and elimination tree) is done once per "
        "solve and listed apart. Element and scatter times come from `result.json`'s Newton "
        "timings, factorization and solve from its linear-solver statistics (divided by the "
        "number of factorizations). The split is measured with `factorization_reuse` off and "
        "`converged_check = \"tangent\"`, so that every iteration does the same work; the whole "
        "solve with the default options, where the last corrections reuse the previous "
        "factorization, follows it.\n"
    )
    for t in threads:
        L.append(f"\n## Per-iteration split, {t} thread{'s' if t > 1 else ''}\n")
        L.append("| mesh | unknowns | elements s | scatter s | factorization s | solve s | iteration s | symbolic s (once) | peak memory | bytes / unknown | load |")
        L.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for n in meshes:
            s = splits[(n, t)]
            L.append(
                f"| {n}² | {s['unknowns']} | {s['element']:.4f} | {s['scatter']:.4f} | {s['factorization']:.4f} | "
                f"{s['solve']:.4f} | {s['iteration']:.4f} | {s['symbolic']:.3f} | {s['peak_memory'] / 2**20:.0f} MiB | "
                f"{s['peak_memory'] / s['unknowns']:.0f} | {s['load']:.2f} |"
            )
    L.append("\n## Whole Newton solve with the default options\n")
    L.append(
        "`[analysis.newton.factorization_reuse]` on (the default): near convergence a correction "
        "is solved with the previous iteration's factorization by preconditioned refinement to "
        "the exact tangent's correction; and `converged_check = \"held_factorization\"` (the "
        "default): the increment test after a very small correction uses the held factorization "
        "and the residual alone, without a new tangent. Newton s is `newton.seconds.total` (all "
        "iterations, the converged check included); per iteration = Newton s / Newton iterations. "
        "Without reuse is the same solve with every correction and the converged check "
        "factorizing (the split above).\n"
    )
    L.append("| mesh | threads | Newton iterations | factorizations | corrections with the previous factorization | converged checks without a tangent | Newton s | per iteration s | without reuse: Newton s | per iteration s | ratio | load |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n in meshes:
        for t in threads:
            a, b = solves[(n, t)], splits[(n, t)]
            L.append(
                f"| {n}² | {t} | {a['iterations']} | {a['factorizations']} | {a['held']} | {a['checks']} | {a['total']:.3f} | "
                f"{a['total'] / a['iterations']:.4f} | {b['total']:.3f} | {b['total'] / b['iterations']:.4f} | "
                f"{a['total'] / b['total']:.2f} | {a['load']:.2f} |"
            )
    if len(threads) > 1:
        L.append(f"\n## Speedup {threads[0]} → {threads[-1]} threads (whole iteration and parts)\n")
        L.append("| mesh | iteration | elements | scatter | factorization | solve |")
        L.append("|---|---|---|---|---|---|")
        for n in meshes:
            a, b = splits[(n, threads[0])], splits[(n, threads[-1])]
            r = lambda k: a[k] / b[k] if b[k] > 0 else float("nan")
            L.append(
                f"| {n}² | {r('iteration'):.2f}× | {r('element'):.2f}× | {r('scatter'):.2f}× | "
                f"{r('factorization'):.2f}× | {r('solve'):.2f}× |"
            )
    if len(meshes) >= 2:
        L.append("\n## Scaling exponents\n")
        L.append(
            "Least-squares slope of log(time) over log(unknowns) across the meshes: time ∝ nᵖ. The "
            "element and scatter work is linear in the elements (p ≈ 1); a nested-dissection "
            "factorization of a 2-D mesh costs O(n^1.5) flops and holds O(n log n) factor entries "
            "(George 1973), so its p lies between 1 and 1.5 while the dense kernels are not yet at "
            "full speed on the small meshes.\n"
        )
        L.append("| threads | elements | scatter | factorization | solve | iteration | peak memory |")
        L.append("|---|---|---|---|---|---|---|")
        xs = [splits[(n, threads[0])]["unknowns"] for n in meshes]
        for t in threads:
            p = lambda k: slope(xs, [splits[(n, t)][k] for n in meshes])
            L.append(
                f"| {t} | {p('element'):.2f} | {p('scatter'):.2f} | {p('factorization'):.2f} | {p('solve'):.2f} | "
                f"{p('iteration'):.2f} | {p('peak_memory'):.2f} |"
            )
    L.append("\n## Factorization of the same tangent: ancf against CHOLMOD\n")
    L.append(
        "The tangent of the first Newton iteration (`ancf export-tangent`, Matrix Market), "
        "factorized by `ancf factor-bench` (faer's symbolic analysis, the node-block orderings, the "
        "tree-parallel supernodal `LDLᵀ` of `solvers/src/supernodal.rs`) and right after by "
        "CHOLMOD's supernodal `LLᵀ` (`scripts/cholmod_factor.c`: SuiteSparse's CHOLMOD with its "
        "default ordering choice, dense kernels from OpenBLAS with `OPENBLAS_NUM_THREADS` threads), "
        "each the minimum of "
        f"{args.repeat} numeric factorizations reusing one analysis. Ratio = ancf / CHOLMOD "
        "(below 1: ancf faster). `parallelism` is the factor's flops over the flops of the longest "
        "dependent chain of its elimination tree (the bound on the tree-parallel speedup).\n"
    )
    L.append("| mesh | threads | ancf ordering | nnz(L) | Gflop | parallelism | ancf numeric s | CHOLMOD ordering | CHOLMOD nnz(L) | CHOLMOD numeric s | ratio | load |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n in meshes:
        for t, ours, ref, ld in factors[n]:
            for o in ours:
                st = o["statistics"]
                par = st["flops"] / max(st["critical_path_flops"], 1.0)
                if ref:
                    rc = (f"{ref['ordering']} | {ref['factor_nonzeros']:.3e} | {ref['numeric_seconds']:.4f} | "
                          f"{o['numeric_seconds'] / ref['numeric_seconds']:.2f}")
                else:
                    rc = "not installed | | |"
                L.append(
                    f"| {n}² | {t} | {o['ordering']} | {st['factor_nonzeros']:.3e} | {st['flops'] * 1e-9:.3f} | {par:.1f} | "
                    f"{o['numeric_seconds']:.4f} | {rc} | {ld:.2f} |"
                )
    L.append("")
    open(args.out, "w").write("\n".join(L))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
