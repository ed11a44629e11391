"""Mutation testing of the verdict path with mutmut: ``python tools/mutation.py [MODULE ...]``.

Each MODULE (a key of :data:`MODULES`, e.g. ``loops`` or ``certificates``; all of them when none
is given) is mutated on its own, in a scratch copy of the tracked files (the working tree is
never touched), and only the fast tests that exercise it are run against each mutant (mutmut
then narrows them further to the tests that reach the mutated function). The script prints,
per module, the mutants killed, survived, timed out and not covered, the score
``killed / (killed + survived)`` and the survivors' names (``mutmut show NAME`` in the printed
scratch folder shows a diff). Needs the ``mutation`` extra (``pip install -e ".[mutation]"``).

mutmut (BSD-3-Clause) does what a hand-written mutator would not: it mutates every function once
into a trampoline, so all mutants of a module share one import of the package and one test
collection, and it runs each mutant only against the tests whose calls reached it.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: module key -> (file to mutate, tests selected for it). The tests are the fast ones that
#: decide the module's verdicts; slow (end-to-end) ones are deselected with ``-m "not slow"``.
MODULES = {
    "loops": ("tcscframe/lti/loops.py", [
        "tests/core/test_core.py", "tests/core/test_loops.py"]),
    "certificates": ("tcscframe/analysis/certificates.py", [
        "tests/core/test_certificate_margins.py", "tests/core/test_certificate_rules.py",
        "tests/core/test_robust_lmi.py",
        "tests/core/test_verification.py"]),
    "verification": ("tcscframe/analysis/verification.py", [
        "tests/core/test_verification.py",
        "tests/core/test_rigid_body.py::test_diagnosis_and_verification_leave_the_pair_out"]),
    "modal": ("tcscframe/analysis/modal.py", [
        "tests/core/test_modal_tables.py", "tests/core/test_modal.py",
        "-k", "not eigenvalue_map"]),
    "modal_lmi": ("tcscframe/analysis/modal_lmi.py", [
        "tests/core/test_modal_lmi.py", "tests/core/test_modal_basis.py",
        "tests/core/test_scale_design.py::test_modal_basis_block_diagonalises"]),
    "diagnosis": ("tcscframe/analysis/diagnosis.py", [
        "tests/core/test_diagnosis.py", "tests/core/test_rigid_body.py",
        "-k", "not 68_bus"]),
    # the analytic region blocks and the certificate rule (no solver: a second per mutant)
    "regions": ("tcscframe/lmi/regions.py", [
        "tests/core/test_regions.py", "tests/core/test_dstab_lmi.py"]),
    "reduction": ("tcscframe/reduction/core.py", [
        "tests/core/test_reduction_verdicts.py", "tests/core/test_reduction_core.py",
        "tests/core/test_reduction_selection.py", "tests/plugins/test_reduction_loop.py",
        "tests/core/test_reduction_keeps_specification.py::"
        "test_the_smallest_order_that_keeps_the_specification_is_chosen",
        "tests/core/test_reduction_keeps_specification.py::"
        "test_when_no_order_keeps_it_the_record_says_what_is_lost",
        # the trampoline adds a frame: a warning's stacklevel cannot be checked under mutmut
        "-k", "not bode_figure and not warning_points_at_the_caller"]),
    "reduced_design": ("tcscframe/reduction/reduced_design.py", [
        "tests/core/test_scale_design.py",
        "tests/core/test_verdicts.py::test_a_too_small_design_order_says_which_order_would_do",
        "tests/core/test_verdicts.py::"
        "test_an_uncertified_controller_meeting_the_specification_is_kept",
        "tests/core/test_verdicts.py::test_a_controller_missing_the_specification_is_still_refused",
        "tests/core/test_reduced_design.py", "tests/core/test_reduce_then_design.py"]),
    # the engineer's specification through the LMI route: the target projection, the
    # regions and the floor certificate
    "reduction_targeted": ("tcscframe/reduction/targeted.py", [
        "tests/core/test_targeted_lmi.py", "tests/core/test_targeted_regions.py"]),
    "run_verify": ("tcscframe/run/verify.py", [
        "tests/core/test_run_verify.py",
        "tests/e2e/test_pipeline.py::test_design_reduce_verify_report",
        "tests/e2e/test_pipeline.py::"
        "test_the_design_certificate_is_reused_and_agrees_with_the_lmi"]),
    "run_reduce": ("tcscframe/run/reduce.py", [
        "tests/core/test_run_reduce.py",
        "tests/e2e/test_pipeline.py::test_design_reduce_verify_report",
        "tests/e2e/test_pipeline.py::"
        "test_error_bound_selection_picks_the_smallest_order_within_the_tolerance",
        "tests/e2e/test_pipeline.py::test_closed_loop_weighted_reduction_gets_the_vertices",
        "tests/e2e/test_pipeline.py::"
        "test_verification_selection_picks_an_order_that_meets_the_specification"]),
    "statuses": ("plugins/tcscframe_solvers/statuses.py", [
        "tests/plugins/test_statuses.py", "tests/plugins/test_solver_backend_choice.py"]),
    "ipm": ("plugins/tcscframe_solvers/ipm.py", [
        "tests/plugins/test_ipm_verdicts.py", "tests/plugins/test_ipm.py",
        "tests/plugins/test_ipm_products.py"]),
}

_COUNTS = re.compile(r"^\s*(\S+): (killed|survived|timeout|no tests|suspicious|segfault|"
                     r"skipped|check was interrupted by user|not checked|caught by type check)",
                     re.M)


def scratch_copy(destination: Path) -> None:
    """The working tree's files that git does not ignore, copied to ``destination``."""
    listing = ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"]
    files = subprocess.run(listing, cwd=REPO, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for name in filter(None, files):
        source = REPO / name
        if source.is_file():
            target = destination / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)


def configure(folder: Path, module_file: str, tests: list[str]) -> None:
    """Append mutmut's settings for one module to the copy's pyproject.toml.

    mutmut names a mutant by its file's path (``plugins.tcscframe_solvers.x`` for a plugin)
    but the trampoline records the imported module's name (``tcscframe_solvers.x``), so a
    plugin's mutants would find no test. Only a ``src.`` prefix is stripped by mutmut: the
    plugins are therefore copied to ``src/`` in the scratch copy and mutated there."""
    source = "plugins"
    if module_file.startswith("plugins/"):
        shutil.copytree(folder / "plugins", folder / "src")
        module_file, source = "src/" + module_file.removeprefix("plugins/"), "src"
    lines = [
        "", "[tool.mutmut]",
        f'source_paths = ["tcscframe", "{source}"]',
        f"only_mutate = [{json.dumps(module_file)}]",
        f"pytest_add_cli_args_test_selection = {json.dumps(tests)}",
        'pytest_add_cli_args = ["-m", "not slow", "-p", "no:cacheprovider", "-q"]',
        "use_git_change_detection = false",
    ]
    with open(folder / "pyproject.toml", "a", encoding="utf-8") as handle:
        handle.write("\n".join(lines) + "\n")


def dotted_name(module_file: str) -> str:
    """mutmut's module name of ``module_file`` (a plugin's without its ``plugins.``)."""
    return module_file.removesuffix(".py").replace("/", ".").removeprefix("plugins.")


def mutant_patterns(module_file: str, functions) -> list[str]:
    """mutmut's names for the mutants of ``functions`` of ``module_file`` (all when None)."""
    dotted = dotted_name(module_file)
    if not functions:
        return []
    return [f"{dotted}.x_{name}__mutmut_*" for name in functions]


def sampled_mutants(module_file: str, function: str, numbers: range, size: int,
                    seed: int) -> list[str]:
    """A seeded sample of ``size`` of ``function``'s mutants numbered in ``numbers`` (mutmut
    numbers a function's mutants from 1), for a function too large to run whole."""
    dotted = dotted_name(module_file)
    chosen = sorted(random.Random(seed).sample(numbers, min(size, len(numbers))))
    return [f"{dotted}.x_{function}__mutmut_{k}" for k in chosen]


def run_module(key: str, jobs: int, keep: bool, functions=None, tests=None,
               mutants=None) -> dict:
    module_file, default_tests = MODULES[key]
    tests = tests or default_tests
    folder = Path(tempfile.mkdtemp(prefix=f"tcscframe-mutation-{key}-"))
    scratch_copy(folder)
    configure(folder, module_file, tests)
    # mutmut puts its mutated copy first on the path itself; one BLAS thread per child
    environment = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    mutmut = [sys.executable, "-m", "mutmut"]
    started = time.perf_counter()
    run = subprocess.run(mutmut + ["run", "--max-children", str(jobs),
                                   *(mutants or mutant_patterns(module_file, functions))],
                         cwd=folder, env=environment, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True, check=False)
    listing = subprocess.run(mutmut + ["results", "--all", "true"], cwd=folder,
                             env=environment, capture_output=True, text=True).stdout
    elapsed = time.perf_counter() - started
    outcome: dict[str, list[str]] = {}
    for name, status in _COUNTS.findall(listing):
        outcome.setdefault(status, []).append(name)
    killed, survived = len(outcome.get("killed", [])), len(outcome.get("survived", []))
    error = run.stderr.strip().splitlines()[-1] if run.returncode and run.stderr.strip() else ""
    record = {"error": error, "module": module_file, "functions": functions or "all", "counts": {k: len(v) for k, v in outcome.items()},
              "score": killed / (killed + survived) if killed + survived else None,
              "survived": outcome.get("survived", []), "no tests": outcome.get("no tests", []),
              "time_s": round(elapsed, 1), "folder": str(folder)}
    if not keep:
        shutil.rmtree(folder, ignore_errors=True)
        record["folder"] = None
    return record


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help=f"one or more of {', '.join(MODULES)} (default: all)")
    parser.add_argument("--jobs", type=int, default=max(1, (os.cpu_count() or 2) - 1))
    parser.add_argument("--functions", default=None,
                        help="comma-separated function names: mutate only these (one module)")
    parser.add_argument("--tests", default=None,
                        help="comma-separated test files or node ids instead of the module's")
    parser.add_argument("--sample", default=None, metavar="FUNCTION:FIRST-LAST:SIZE:SEED",
                        help="run only a seeded sample of SIZE of FUNCTION's mutants numbered "
                             "FIRST to LAST (one module)")
    parser.add_argument("--mutants", action="append", default=None,
                        metavar="FUNCTION:N,N,...",
                        help="run only these numbered mutants of FUNCTION (one module; may be "
                             "repeated), e.g. the survivors of an earlier run after new tests")
    parser.add_argument("--keep", action="store_true",
                        help="keep the scratch folder (to run `mutmut show NAME` there)")
    arguments = parser.parse_args(argv)
    unknown = sorted(set(arguments.modules) - set(MODULES))
    if unknown:
        parser.error(f"unknown module(s) {', '.join(unknown)}; choose from {', '.join(MODULES)}")
    functions = arguments.functions.split(",") if arguments.functions else None
    mutants = None
    if arguments.sample:
        try:
            function, span, size, seed = arguments.sample.split(":")
            first, last = (int(k) for k in span.split("-"))
            mutants = sampled_mutants(MODULES[arguments.modules[0]][0], function,
                                      range(first, last + 1), int(size), int(seed))
            functions = [function]
        except (ValueError, IndexError):
            parser.error("--sample takes FUNCTION:FIRST-LAST:SIZE:SEED and one MODULE, e.g. "
                         "modal_certificate:57-373:30:26")
    if arguments.mutants:
        try:
            dotted = dotted_name(MODULES[arguments.modules[0]][0])
            mutants, functions = [], []
            for entry in arguments.mutants:
                function, numbers = entry.split(":")
                mutants += [f"{dotted}.x_{function}__mutmut_{int(k)}"
                            for k in numbers.split(",")]
                functions.append(function)
        except (ValueError, IndexError):
            parser.error("--mutants takes FUNCTION:N,N,... and one MODULE, e.g. "
                         "modal_certificate:3,4,5")
    for key in arguments.modules or list(MODULES):
        tests = arguments.tests.split(",") if arguments.tests else None
        record = run_module(key, arguments.jobs, arguments.keep, functions, tests, mutants)
        score = "n/a" if record["score"] is None else f"{100 * record['score']:.1f} %"
        print(f"{key} ({record['module']}, functions: {record['functions']}): "
              f"{record['counts']} killed {score} "
              f"in {record['time_s']} s")
        if record["error"]:
            print(f"  mutmut failed: {record['error']}")
        for name in record["survived"]:
            print(f"  survived: {name}")
        if record["folder"]:
            print(f"  scratch folder: {record['folder']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
