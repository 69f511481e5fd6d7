"""docs/compatibility.md is what tests/fmi/compat_hosts.py renders from its rows and the installed versions, every
row names tests that exist, and no proving test's recorded outcome contradicts its row."""
from __future__ import annotations

import ast
from pathlib import Path

from tests.fmi import compat_hosts as ch

ROOT = Path(__file__).resolve().parents[2]


def _versions_masked(text: str) -> str:
    """The page with every version that a row shows replaced by ``<v>`` (a table's second cell, and the
    ``(distribution version)`` of the bullets)."""
    import re

    dists = sorted({r.version_of for r in ch.ROWS}, key=len, reverse=True)
    alt = "|".join(re.escape(d) for d in dists)
    text = re.sub(rf"^(\| [^|]+ \| (?:{alt})) [^|]+ \|", r"\1 <v> |", text, flags=re.M)
    return re.sub(rf"\(((?:{alt})) [^)]+\):", r"(\1 <v>):", text)


def test_the_page_is_generated_from_the_rows():
    """Rows, results and proofs exactly; the versions shown are those of the machine that wrote the page (a
    newer package elsewhere is reported, not failed: the proving tests' outcomes are what is checked)."""
    import warnings

    page = ch.PAGE.read_text(encoding="utf-8")
    assert _versions_masked(page) == ch.render(lambda of: "<v>"), (
        "docs/compatibility.md is stale: python -m tests.fmi.compat_hosts --write")
    if page != ch.render():
        warnings.warn("docs/compatibility.md shows other versions than this machine has: regenerate it with "
                      "python -m tests.fmi.compat_hosts --write")


def test_every_proving_test_exists():
    for node in ch.proving_tests():
        path, name = node.split("::")
        tree = ast.parse((ROOT / path).read_text(encoding="utf-8"))
        names = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        assert name in names, node


def test_recorded_outcomes_agree_with_the_rows(request):
    import pytest

    cache = getattr(request.config, "cache", None)
    if cache is None:
        pytest.skip("pytest's cache is off (-p no:cacheprovider): no recorded outcomes to compare")
    assert ch.contradictions(cache.get(ch.CACHE_KEY, {})) == []


def test_a_contradicting_record_is_caught():
    """On made-up records: a failed proof of a working host, and Ecos's FMI 3 test passing (its row stale)."""
    ecos3 = "tests/native/test_native_hosts.py::test_ecos_with_the_fmi3_controller"
    c_host = "tests/native/test_native_hosts.py::test_c_host_loop_equals_our_master_with_the_pythonfmu_fmus[pid]"
    assert ch.contradictions({ecos3: {"outcome": "skipped", "reason": "reads ... every variable as a scalar"}}) == []
    found = ch.contradictions({ecos3: {"outcome": "passed", "reason": ""}, c_host: {"outcome": "failed", "reason": ""}})
    assert len(found) == 2 and "may work now" in found[0] + found[1] and "no longer holds" in found[0] + found[1]
