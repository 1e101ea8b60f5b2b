"""Mutation fuzz of the problem-file reader: bad input never crashes, never gives NaN.

Documents are mutated copies of the shipped ``problems/**/*.toml``, made by the small
deterministic generator below (``random.Random`` with a fixed seed: the Mersenne Twister and
``Random.randrange`` give the same stream on every Python ≥ 3.2, unlike hypothesis, whose
examples change between versions). Each document is read and analysed in-process exactly as the
CLI does (load, analyse, validate every extension section); the only exceptions allowed are
:class:`~mountopt.errors.MountoptError` subclasses, and an accepted document must give finite
numbers everywhere. A sample goes through the real ``mountopt analyze`` command.

Run this file as a script to print the counts (the figure of issue 10, section 5)::

    PYTHONPATH=. python tests/test_fuzz_problem_files.py [COUNT]
"""

from __future__ import annotations

import copy
import math
import random
import subprocess
import sys
import tomllib
import traceback
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
# The shipped problems, and the fixture with one mount of each frequency-dependent model.
SOURCES = sorted((ROOT / "problems").rglob("*.toml")) + [ROOT / "tests" / "data" / "dynamic-mounts.toml"]
SEED = 20261215
COUNT = 1000

# Replacement values: huge, tiny, negative, zero, non-finite, strings, wrong types, big
# integers, empty and wrong-length arrays.
BIG_INT = 10**400
REPLACEMENTS = (
    1e300, -1e300, 1e306, -1e306, 1e-300, -1e-300, 0, 0.0, -1, -1.0, 1e12, -1e12,
    BIG_INT, -BIG_INT, 2**63, math.nan, math.inf, -math.inf, "abc", "", "nan", True, False,
    [], {}, [1.0], [1.0, 2.0], [1.0, 2.0, 3.0, 4.0], [[1.0, 2.0, 3.0]], [1e306, 0.0, 0.0],
    [math.nan, 0.0, 0.0], [BIG_INT, 0, 0], ["a", "b", "c"], {"x": 1.0},
)
SCALE_FACTORS = (1e3, 1e-3, 1e6, -1.0, 1e300)


def _paths(node, prefix=()):
    """Every (path, value) of a document, tables and arrays included (not the root)."""
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    else:
        return
    for key, value in items:
        path = prefix + (key,)
        yield path, value
        yield from _paths(value, path)


def _parent(document, path):
    node = document
    for key in path[:-1]:
        node = node[key]
    return node


def _scale(value, factor):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, int) and abs(factor) >= 1 and float(factor).is_integer():
        return value * int(factor)
    return value * factor


def _mutate_once(document, rng):
    """Apply one mutation in place; return its description."""
    paths = list(_paths(document))
    path, value = paths[rng.randrange(len(paths))]
    parent, key = _parent(document, path), path[-1]
    kind = rng.randrange(8)
    if kind <= 2:  # replace by a hostile value
        new = copy.deepcopy(REPLACEMENTS[rng.randrange(len(REPLACEMENTS))])
        parent[key] = new
        return f"replace {path} by {new!r:.40}"
    if kind == 3:  # scale a number (unit slips, sign flips, overflow)
        factor = SCALE_FACTORS[rng.randrange(len(SCALE_FACTORS))]
        new = _scale(value, factor)
        if new is None and isinstance(value, list) and value and all(
                _scale(v, factor) is not None for v in value):
            new = [_scale(v, factor) for v in value]
        if new is None:
            parent[key] = copy.deepcopy(REPLACEMENTS[rng.randrange(len(REPLACEMENTS))])
            return f"replace {path}"
        parent[key] = new
        return f"scale {path} by {factor}"
    if kind == 4:  # drop the key (or list entry)
        del parent[key]
        return f"drop {path}"
    if kind == 5:  # duplicate: a list entry twice, or a key under another name
        if isinstance(parent, list):
            parent.insert(key, copy.deepcopy(value))
            return f"duplicate {path}"
        if isinstance(value, list):
            parent[key] = value + copy.deepcopy(value[:1])
            return f"lengthen {path}"
        parent[f"{key}2"] = copy.deepcopy(value)
        return f"copy {path}"
    if kind == 6:  # misspell a key
        if isinstance(parent, dict) and isinstance(key, str) and len(key) > 1:
            i = rng.randrange(len(key) - 1)
            misspelt = key[:i] + key[i + 1] + key[i] + key[i + 2:]
            parent[misspelt if misspelt != key else key + "s"] = parent.pop(key)
            return f"misspell {path}"
        del parent[key]
        return f"drop {path}"
    # shorten an array, or remove a whole top-level section
    if isinstance(value, list) and value:
        parent[key] = value[:-1]
        return f"shorten {path}"
    section = list(document)[rng.randrange(len(document))]
    del document[section]
    return f"remove section {section}"


def mutated_documents(count: int = COUNT, seed: int = SEED):
    """``count`` (name, description, document) triples, the same on every run and machine."""
    rng = random.Random(seed)
    bases = [(p.relative_to(ROOT).as_posix(), tomllib.loads(p.read_text(encoding="utf-8")))
             for p in SOURCES]
    for _ in range(count):
        name, base = bases[rng.randrange(len(bases))]
        document = copy.deepcopy(base)
        steps = [_mutate_once(document, rng) for _ in range(1 + (rng.random() < 0.25))]
        yield name, "; ".join(steps), document


def _all_finite(value) -> bool:
    if isinstance(value, dict):
        return all(_all_finite(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_all_finite(v) for v in value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fc" or bool(np.all(np.isfinite(value)))
    if isinstance(value, (float, complex, np.floating, np.complexfloating)):
        return bool(np.isfinite(value))
    return True


def check_document(document, source: str = "<fuzz>"):
    """Read and analyse one document as the CLI does.

    Returns
    -------
    str
        ``"refused"`` (a MountoptError), or ``"accepted"`` (finite results).

    Raises
    ------
    AssertionError
        When an accepted document gives a non-finite number; any other exception propagates.
    """
    from mountopt.api import analyze
    from mountopt.errors import MountoptError
    from mountopt.io.problem_file import parse_problem

    try:
        from mountopt.design.plausibility import plausibility_warnings

        problem = parse_problem(document, source=source)
        plausibility_warnings(problem)
        analysis = analyze(problem)
        result = analysis.to_dict()
        if "load_cases" in problem.sections or "loads" in problem.sections:
            from mountopt.loads_api import analyze_loads

            result = {"analysis": result, "loads": analyze_loads(problem).to_dict()}
        sections = problem.sections
        if "optimize" in sections:
            from mountopt.design import design_problem

            design_problem(problem)
        if "identify" in sections:
            from mountopt.identify.settings import read_settings

            read_settings(sections["identify"], problem.vehicle, problem.reader())
        if problem.vehicle.has_chassis:
            from mountopt.coupling import coupling_model, read_excitation
            from mountopt.coupling import read_settings as read_coupling

            coupling_model(problem)
            read_coupling(problem)
            read_excitation(problem)
    except MountoptError:
        return "refused"
    assert _all_finite(result), "accepted with a non-finite result"
    return "accepted"


def survey(count: int = COUNT, seed: int = SEED) -> dict:
    """Counts for the issue's figure: refused, accepted, crashed (an exception other than a
    MountoptError: a traceback on the command line), non-finite (accepted with NaN or inf), and
    documents that printed a numpy warning (counted apart: they are extra lines, not tracebacks).
    """
    counts, crashes = Counter(), Counter()
    for name, steps, document in mutated_documents(count, seed):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                counts[check_document(document, name)] += 1
            except AssertionError:
                counts["non-finite"] += 1
                crashes[f"non-finite: {steps}"] += 1
            except Exception as exc:  # noqa: BLE001 - counting every crash is the point
                counts["crashed"] += 1
                crashes[f"{type(exc).__name__}: {steps}"] += 1
                counts[f"crashed with {type(exc).__name__}"] += 1
                if "-v" in sys.argv:
                    traceback.print_exc()
        if caught:
            counts["printed a warning"] += 1
    return {"documents": count, **counts, "examples": crashes.most_common(20)}


def test_the_generator_is_deterministic_and_varied():
    first = [steps for _, steps, _ in mutated_documents(50)]
    assert first == [steps for _, steps, _ in mutated_documents(50)]
    assert len(set(first)) >= 45  # a varied stream: nearly every mutation differs


@pytest.mark.slow  # about 15 s of CPU: 1,000 documents, each read and analysed
def test_no_mutated_document_crashes_or_gives_a_non_finite_result():
    failures = []
    counts = Counter()
    for name, steps, document in mutated_documents():
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy overflow warnings count as failures
            try:
                counts[check_document(document, name)] += 1
            except Exception as exc:  # noqa: BLE001 - every failure is collected and shown
                failures.append(f"{name}: {steps}: {type(exc).__name__}: {exc}"[:300])
    assert not failures, f"{len(failures)} of {COUNT} failed:\n" + "\n".join(failures[:20])
    # Both outcomes occur, so the generator neither breaks every file nor none.
    assert counts["refused"] > COUNT // 4 and counts["accepted"] > COUNT // 10, counts


CLI_SAMPLE = 6


@pytest.mark.slow  # a process start-up per document
def test_a_sample_through_the_command_line_gives_one_line_or_success(tmp_path):
    from mountopt.io.toml_writer import dumps_toml

    documents = list(mutated_documents(COUNT))[::COUNT // CLI_SAMPLE][:CLI_SAMPLE]
    for i, (_, steps, document) in enumerate(documents):
        path = tmp_path / f"case{i}.toml"
        path.write_text(dumps_toml(document), encoding="utf-8")
        run = subprocess.run([sys.executable, "-m", "mountopt", "analyze", str(path)],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode in (0, 2), (steps, run.stderr)
        assert "Traceback" not in run.stderr, (steps, run.stderr)
        if run.returncode == 2:
            errors = [line for line in run.stderr.splitlines() if line.startswith("mountopt")]
            assert len(errors) == 1 and "error:" in errors[0], (steps, run.stderr)
        else:
            assert "nan" not in run.stdout.lower(), (steps, run.stdout)


if __name__ == "__main__":
    import json

    number = int(next((a for a in sys.argv[1:] if a.isdigit()), COUNT))
    print(json.dumps(survey(number), indent=1, default=str))
