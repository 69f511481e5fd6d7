"""The rows of docs/compatibility.md: every host we run the FMUs in, what ran there, and the tests that prove it.

The page is generated from :data:`ROWS` and the versions installed here (:func:`render`), so it cannot go
stale: ``tests/fmi/test_compatibility_page.py`` compares the page with :func:`render`, checks that every proving
test exists, and checks the outcomes that the proving tests recorded (``tests/conftest.py`` records the
outcome of each of them in pytest's cache): a "works" row whose test failed, or a "does not work" row whose
test no longer skips for the stated reason, fails it.

Regenerate the page: ``python -m tests.fmi.compat_hosts --write``.
"""
from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

PAGE = Path(__file__).resolve().parents[2] / "docs" / "compatibility.md"
#: pytest cache key of the recorded outcomes (conftest.py writes it).
CACHE_KEY = "pcvg/compat-outcomes"
WORKS, FAILS = "works", "does not work"


@dataclass(frozen=True)
class Row:
    host: str
    version_of: str          # a distribution (importlib.metadata) or "gcc" / "cmake"
    fmi: str
    what: str
    result: str              # WORKS or FAILS
    detail: str
    proof: tuple             # test node ids without parameters: "tests/test_x.py::test_y"
    skip_reason: str = ""    # FAILS rows: a phrase of the proving test's skip reason


ROWS = (
    Row("fmpy FMU2Slave (our master, pcvg_fmu.fmi.master)", "fmpy", "2.0",
        "the paper's two-link loop, pythonfmu and native controllers on the native and pythonfmu plants",
        WORKS, "native and pythonfmu controllers give the same torques bit for bit in the closed loop",
        ("tests/native/test_native_fmus.py::test_closed_loop_paper_case_is_bitwise_equal_with_the_native_controller",)),
    Row("fmpy FMU3Slave", "fmpy", "3.0", "the FMI 3 controllers on recorded inputs", WORKS,
        "torques equal the FMI 2 native and the pythonfmu ones bit for bit",
        ("tests/native/test_native_hosts.py::test_fmi3_torques_equal_fmi2_native_and_pythonfmu_on_recorded_inputs",)),
    Row("C host, no Python (pcvg_fmu/native/native_host.c)", "gcc", "2.0",
        "the paper's two-link loop, native controller and plant", WORKS,
        "q and tau of our master, bit for bit with the same native FMUs; libpython never loaded",
        ("tests/native/test_native_hosts.py::test_c_host_loop_equals_our_master_with_the_pythonfmu_fmus",
         "tests/native/test_native_hosts.py::test_host_and_native_binaries_need_no_libpython")),
    Row("libcosim (libcosimpy)", "libcosimpy", "2.0",
        "the native loop (Jacobi) and the pythonfmu controllers", WORKS,
        "within 1e-9 of our master in Jacobi order (PPC-VGFESO with loop delay: over its first second)",
        ("tests/native/test_native_hosts.py::test_libcosim_runs_the_native_loop_as_our_master",
         "tests/fmi/test_other_master.py::test_libcosim_equals_our_master_in_jacobi_order")),
    Row("libcosim (libcosimpy), paper reference from the reference FMU", "libcosimpy", "2.0",
        "PPC-VGFESO with loop_delay = 1 at 1 ms", WORKS, "100 % of the samples inside the funnel",
        ("tests/fmi/test_loop_delay.py::test_libcosim_with_the_paper_reference_holds_the_funnel_with_loop_delay_one",)),
    Row("Ecos (ecospy), in process", "ecospy", "2.0", "the native FMI 2 loop", WORKS,
        "within 1e-9 of our master in Jacobi order",
        ("tests/native/test_native_hosts.py::test_ecos_runs_the_native_fmi2_loop_as_our_master",)),
    Row("Ecos (ecospy), out of process (proxyfmu)", "ecospy", "2.0", "the native FMI 2 loop", WORKS,
        "within 1e-9 of our master in Jacobi order (proxyfmu needs its executable bit set, see the test)",
        ("tests/native/test_native_hosts.py::test_ecos_runs_the_native_fmi2_loop_as_our_master",)),
    Row("Ecos (ecospy)", "ecospy", "3.0", "the FMI 3 PID controller, open loop", FAILS,
        "Ecos reads and writes every FMI 3 variable as a scalar (nValues = the number of value references), so "
        "the FMU refuses every call on its array variables (q, tau, ...); an FMI 3 controller cannot be "
        "connected to a plant either",
        ("tests/native/test_native_hosts.py::test_ecos_with_the_fmi3_controller",), "as a scalar"),
    Row("libcosim and Ecos from an SSP 1.0 archive", "libcosimpy", "2.0",
        "the exported two-link loop (pcvg export-ssp), unchanged", WORKS,
        "within 1e-9 of our master in Jacobi order, every column (libcosim: ddq read before the step's torque)",
        ("tests/fmi/test_ssp_engines.py::test_engine_runs_the_ssp_as_our_master_in_jacobi_order",)),
    Row("fmpy simulate_ssp", "fmpy", "2.0", "the exported two-link loop", FAILS,
        "starts every connector at 0.0 instead of the FMUs' outputs after initialisation and ignores the "
        "ParameterBindings; agrees bit for bit only when the plant starts at q(0) = 0",
        ("tests/fmi/test_ssp_engines.py::test_fmpy_ssp_reader_on_the_exported_loop",
         "tests/fmi/test_ssp_engines.py::test_fmpy_ssp_reader_agrees_when_the_plant_starts_at_zero"),
        "cannot run this loop"),
    Row("FMI Cross-Check importer (fmpy.cross_check)", "fmpy", "2.0, 3.0",
        "every FMU of the cross-check tree from its folder's files (pcvg build --cross-check)", WORKS,
        "passes the rules' criterion; controllers bit for bit with the reference; a wrong reference fails",
        ("tests/fmi/test_cross_check.py::test_importer_passes", "tests/fmi/test_cross_check.py::test_wrong_reference_fails")),
    Row("fmpy's CMake source build (fmpy.build.build_platform_binary)", "cmake", "2.0, 3.0",
        "every native FMU rebuilt from sources/ alone", WORKS, "same outputs bit for bit as the shipped binary",
        ("tests/fmi/test_source_fmus.py::test_rebuilt_from_sources_is_bit_identical",)),
    Row("a plain compiler call from buildDescription.xml", "gcc", "3.0",
        "every native FMI 3 FMU, -std=c99 -pedantic -Wall -Wextra -Werror", WORKS,
        "no warning; same outputs bit for bit as the shipped binary",
        ("tests/fmi/test_source_fmus.py::test_rebuilt_from_sources_is_bit_identical",)),
    Row("an all-Reals FMI 2 bridge (ROS 2 fmi_adapter's way, through fmpy's FMI 2 calls)", "fmpy", "2.0",
        "the *_fmi2_reals controllers (pcvg build --all-reals), every variable read and written as a Real", WORKS,
        "the standard twin's values; flags as 0.0 / 1.0 (docs/ros.md)",
        ("tests/fmi/test_all_reals.py::test_every_variable_as_a_real",)),
)

#: Hosts we did not run, and why (no proving test: nothing ran).
NOT_RUN = (
    ("OMSimulator", "its pip package downloads binaries while it installs, so it cannot be installed here"),
    ("fmpy's fmucontainer", "not tested"),
    ("the FMU Compliance Checker", "not installable here; the cross-check tree's _cc.log says what ran instead"),
    ("ROS 2 fmi_adapter itself", "no ROS 2 here; its way of calling the FMU is emulated through fmpy (above)"),
)


def contradictions(outcomes: dict) -> list[str]:
    """What in ``outcomes`` (node id -> {"outcome", "reason"}, as conftest.py records them) contradicts a row."""
    found = []
    for row in ROWS:
        for node, rec in sorted(outcomes.items()):
            base = node.split("[")[0]
            if base not in row.proof:
                continue
            if rec["outcome"] == "failed":
                found.append(f"{node} failed: the row {row.host!r} (FMI {row.fmi}) no longer holds")
            elif row.result == FAILS and base == row.proof[0] and not (
                    rec["outcome"] == "skipped" and row.skip_reason in rec["reason"]):
                found.append(f"{node} {rec['outcome']}: {row.host!r} (FMI {row.fmi}) may work now -- update the row")
    return found


def proving_tests() -> set:
    return {p for row in ROWS for p in row.proof}


def version(of: str) -> str:
    if of in ("gcc", "cmake"):
        try:
            out = subprocess.run([of, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
        except (OSError, IndexError):
            return "not installed"
        return out.split()[-1] if of == "gcc" else out.split()[2]
    from importlib import metadata

    try:
        return metadata.version(of)
    except metadata.PackageNotFoundError:
        return "not installed"


def render(version_of=None) -> str:
    """The page; ``version_of(distribution)``: the version shown (default: the one installed here)."""
    version_of = version_of or version
    lines = ["# Compatibility: the hosts our FMUs run in", "",
             "Generated by `tests/fmi/compat_hosts.py` from the tests that prove each line (do not edit by hand; "
             "regenerate with `python -m tests.fmi.compat_hosts --write`). "
             "`tests/fmi/test_compatibility_page.py` fails when this page differs from what the rows and the installed "
             "versions give, or when a proving test's last recorded outcome contradicts its row.", "",
             "| host | version | FMI | what ran | result | detail | proved by |", "|---|---|---|---|---|---|---|"]
    for r in ROWS:
        proof = "<br>".join(f"`{p.split('::')[0].removeprefix('tests/')}::{p.split('::')[1]}`" for p in r.proof)
        lines.append(f"| {r.host} | {r.version_of} {version_of(r.version_of)} | {r.fmi} | {r.what} | **{r.result}** | "
                     f"{r.detail} | {proof} |")
    lines += ["", "## Not run here", "", "| host | why |", "|---|---|"]
    lines += [f"| {h} | {why} |" for h, why in NOT_RUN]
    lines += ["", "## What does not work, and why", ""]
    for r in ROWS:
        if r.result == FAILS:
            lines.append(f"- **{r.host}, FMI {r.fmi}** ({r.version_of} {version_of(r.version_of)}): {r.detail}.")
    lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = render()
    if "--write" in argv:
        PAGE.write_text(text, encoding="utf-8")
        print(PAGE)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
