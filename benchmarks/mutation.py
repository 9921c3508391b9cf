"""Mutation check of the modules that carry the headline claims (not run in CI).

Each mutant is one small edit of one module (an arithmetic or comparison operator swapped, a
sign dropped, a number changed by 5 % or by one, a boolean or ``and``/``or`` flipped), written
into a scratch copy of the repository; the module's fast, relevant test files then run there
(``pytest -x``) with a per-mutant timeout. A mutant is *killed* when the tests fail (or time
out), *survives* when they pass. The source edit is real, so numba kernels, FMU builds (their
cache is keyed by the sources' content) and child processes all see the mutant.

Usage (a few minutes per module on an idle two-core machine)::

    python benchmarks/mutation.py                      # every module, every mutant
    python benchmarks/mutation.py --module stabilizer --max-mutants 20 --json out.json

Prints one line per mutant, then per module: mutants, killed, survived, timeouts, score, and
the survivors (line, edit, source line). ``--max-mutants N`` checks N mutants spread evenly
over the module (the same ones on every run).
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: module name -> (source file, the fast test files that check it)
MODULES = {
    "stepping": ("src/ehst/cosim/stepping.py",
                 ["tests/cosim/test_cosim_master.py", "tests/cosim/test_cosim_checkpoint.py"]),
    "checkpoint_taker": ("src/ehst/cosim/checkpoint_taker.py",
                         ["tests/cosim/test_cosim_checkpoint.py"]),
    "master": ("src/ehst/cosim/master.py",
               ["tests/cosim/test_cosim_master.py", "tests/cosim/test_cosim_checkpoint.py",
                "tests/reliability/test_reliability_stop.py"]),
    "sliding_mode": ("src/ehst/control/sliding_mode.py",
                     ["tests/control/test_control_sliding_mode.py"]),
    "sliding_mode_kernel": ("src/ehst/control/sliding_mode_kernel.py",
                            ["tests/control/test_control_sliding_mode.py"]),
    "kinematics": ("src/ehst/physics/kinematics.py",
                   ["tests/physics/test_physics_geometry.py",
                    "tests/control/test_control_pressure_stabilizer.py",
                    "tests/control/test_control_nominal.py"]),
    "stabilizer": ("src/ehst/control/pressure_stabilizer.py",
                   ["tests/control/test_control_pressure_stabilizer.py"]),
    "ssp_export": ("src/ehst/ssp/export.py", ["tests/interop/test_interop_ssp_export.py"]),
    "ssp_importer": ("src/ehst/ssp/importer.py", ["tests/interop/test_interop_ssp_import.py",
                                                  "tests/interop/test_interop_ssp_export.py"]),
    "interlocks": ("src/ehst/cosim/interlocks.py", ["tests/cosim/test_cosim_interlocks.py"]),
    "predictor": ("src/ehst/control/predictor.py", ["tests/control/test_control_predictor.py"]),
}

_BINOP_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
               ast.FloorDiv: ast.Div, ast.Mod: ast.FloorDiv, ast.Pow: ast.Mult,
               ast.MatMult: ast.Mult}
_CMP_SWAP = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
             ast.Eq: ast.NotEq, ast.NotEq: ast.Eq, ast.Is: ast.IsNot, ast.IsNot: ast.Is,
             ast.In: ast.NotIn, ast.NotIn: ast.In}
_SYMBOL = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//",
           ast.Mod: "%", ast.Pow: "**", ast.MatMult: "@", ast.Lt: "<", ast.LtE: "<=",
           ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!=", ast.Is: "is",
           ast.IsNot: "is not", ast.In: "in", ast.NotIn: "not in", ast.And: "and",
           ast.Or: "or"}


def _docstrings(tree) -> set[int]:
    """ids of the docstring constants (never mutated)."""
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value,
                                                                      ast.Constant):
                ids.add(id(body[0].value))
    return ids


def mutation_sites(tree, source_lines) -> list[tuple]:
    """(line, description, node, edit) for every mutable spot of ``tree``: ``edit(node)``
    changes the node in place (or "unwrap": the node is replaced by its operand)."""
    skip = _docstrings(tree)
    sites = []
    for node in ast.walk(tree):
        line = getattr(node, "lineno", 0)
        if line and "no mutate" in source_lines[line - 1]:
            continue
        if isinstance(node, (ast.BinOp, ast.AugAssign)) and type(node.op) in _BINOP_SWAP:
            new = _BINOP_SWAP[type(node.op)]
            sites.append((line, f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[new]}",
                          node, lambda n, new=new: setattr(n, "op", new())))
        elif isinstance(node, ast.Compare):
            for i, op in enumerate(node.ops):
                if type(op) in _CMP_SWAP:
                    new = _CMP_SWAP[type(op)]
                    sites.append((line, f"{_SYMBOL[type(op)]} -> {_SYMBOL[new]}", node,
                                  lambda n, i=i, new=new: n.ops.__setitem__(i, new())))
        elif isinstance(node, ast.BoolOp):
            new = ast.Or if isinstance(node.op, ast.And) else ast.And
            sites.append((line, f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[new]}", node,
                          lambda n, new=new: setattr(n, "op", new())))
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.Not)):
            sites.append((line, "drop unary " + ("-" if isinstance(node.op, ast.USub)
                                                  else "not"), node, "unwrap"))
        elif isinstance(node, ast.Constant) and id(node) not in skip:
            value = node.value
            if isinstance(value, bool):
                sites.append((line, f"{value} -> {not value}", node,
                              lambda n: setattr(n, "value", not n.value)))
            elif isinstance(value, int):
                sites.append((line, f"{value} -> {value + 1}", node,
                              lambda n: setattr(n, "value", n.value + 1)))
            elif isinstance(value, float):
                new = value * 1.05 if value != 0.0 else 1.0
                sites.append((line, f"{value!r} -> {new!r}", node,
                              lambda n, new=new: setattr(n, "value", new)))
    return sites


def mutant_source(source: str, index: int) -> tuple[str, int, str]:
    """The module source with mutation ``index`` applied: (source, line, description)."""
    tree = ast.parse(source)
    lines = source.splitlines()
    sites = mutation_sites(tree, lines)
    line, what, node, apply = sites[index]
    if apply == "unwrap":
        operand = node.operand

        class Unwrap(ast.NodeTransformer):
            def visit_UnaryOp(self, n):
                return operand if n is node else self.generic_visit(n)

        tree = Unwrap().visit(tree)
    else:
        apply(node)
    return ast.unparse(ast.fix_missing_locations(tree)) + "\n", line, what


def count_sites(source: str) -> int:
    return len(mutation_sites(ast.parse(source), source.splitlines()))


def _scratch() -> Path:
    folder = Path(tempfile.mkdtemp(prefix="ehst_mutation_"))
    for name in ("src", "tests", "scenarios", "fmus", "pyproject.toml"):
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, folder / name, ignore=shutil.ignore_patterns(
                "__pycache__", "*.pyc", ".pytest_cache"))
        elif source.exists():
            shutil.copy2(source, folder / name)
    return folder


def _pytest(folder: Path, tests, timeout: float, cache: Path) -> tuple[str, float]:
    env = dict(os.environ, PYTHONPATH=str(folder / "src"), PYTHONDONTWRITEBYTECODE="1")
    env.setdefault("EHST_FMU_CACHE", str(cache / "fmus"))  # keyed by the FMU sources' content
    env.setdefault("EHST_NUMBA_CACHE", str(cache / "numba"))
    started = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                               "no:cacheprovider", *tests], cwd=folder, env=env,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - started
    return ("survived" if done.returncode == 0 else "killed"), time.perf_counter() - started


def check_module(name: str, max_mutants: int | None, factor: float, cache: Path,
                 only=None) -> dict:
    path, tests = MODULES[name]
    folder = _scratch()
    try:
        target = folder / path
        original = target.read_text(encoding="utf-8")
        outcome, baseline = _pytest(folder, tests, 1800.0, cache)
        if outcome != "survived":
            raise SystemExit(f"{name}: the tests fail without a mutant ({' '.join(tests)})")
        n = count_sites(original)
        chosen = sorted(only) if only else (range(n) if max_mutants is None or max_mutants >= n else
                  sorted({round(i * (n - 1) / max(1, max_mutants - 1))
                          for i in range(max_mutants)}))
        # the floor leaves room for what the unmutated run had cached: a mutant of a numba
        # module recompiles its kernels (measured 20-35 s under load for the predictor's)
        timeout = max(factor * baseline, baseline + 90.0)
        print(f"{name}: {n} mutants, checking {len(chosen)}; tests {baseline:.1f} s, "
              f"timeout {timeout:.0f} s", flush=True)
        results = []
        lines = original.splitlines()
        for index in chosen:
            mutated, line, what = mutant_source(original, index)
            target.write_text(mutated, encoding="utf-8")
            outcome, seconds = _pytest(folder, tests, timeout, cache)
            target.write_text(original, encoding="utf-8")
            results.append({"index": index, "line": line, "edit": what, "outcome": outcome,
                            "seconds": round(seconds, 1), "source": lines[line - 1].strip()})
            print(f"  #{index} line {line}: {what}: {outcome} ({seconds:.1f} s)", flush=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    killed = sum(r["outcome"] != "survived" for r in results)
    return {"module": path, "tests": tests, "sites": n, "checked": len(results),
            "killed": killed, "timeouts": sum(r["outcome"] == "timeout" for r in results),
            "score": killed / len(results) if results else None,
            "survivors": [r for r in results if r["outcome"] == "survived"],
            "baseline_s": round(baseline, 1)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--module", action="append", choices=sorted(MODULES),
                        help="a module to check (repeatable; default all)")
    parser.add_argument("--max-mutants", type=int, default=None,
                        help="check at most N mutants per module, spread evenly")
    parser.add_argument("--timeout-factor", type=float, default=3.0,
                        help="per-mutant timeout as a multiple of the unmutated tests' time")
    parser.add_argument("--index", type=int, action="append", default=None,
                        help="check only the mutant with this index (repeatable; e.g. the "
                             "survivors of an earlier run, to see a new test kill them)")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    args = parser.parse_args(argv)
    cache = Path(os.environ.get("EHST_MUTATION_CACHE", tempfile.gettempdir())) / \
        "ehst_mutation_cache"
    report = {}
    for name in args.module or list(MODULES):
        report[name] = result = check_module(name, args.max_mutants, args.timeout_factor,
                                             cache, args.index)
        score = "-" if result["score"] is None else f"{100 * result['score']:.0f} %"
        print(f"{name}: {result['killed']}/{result['checked']} killed "
              f"({result['timeouts']} by timeout) of {result['sites']} sites: {score}")
        for s in result["survivors"]:
            print(f"  survivor line {s['line']}: {s['edit']}: {s['source']}")
        if args.json is not None:
            args.json.write_text(json.dumps(report, indent=1), encoding="utf-8")
    print("command: python benchmarks/mutation.py " + " ".join(sys.argv[1:] if argv is None
                                                               else argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
