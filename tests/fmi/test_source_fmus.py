"""Source FMUs that build elsewhere: every native FMU rebuilt from its sources/ alone gives the same outputs,
bit for bit, as the one we ship.

Two rebuilds, neither with our compiler options: fmpy's CMake build (``fmpy.build.build_platform_binary``,
which ignores ``compilerOptions`` and ``<Library>``) and, for FMI 3, one plain compiler call written from
``buildDescription.xml`` with ``-std=c99 -pedantic -Wall -Wextra -Werror``.  What the arithmetic depends on
(no FMA contraction, no fast-math, libm) is stated in the sources: their floating-point block refuses the
builds that would break it.
"""
from __future__ import annotations


import pytest

from pcvg_fmu.fmi import rebuild

TWO_JOINT = [f"{m}2_fmi{v}" for m in ("PcvgPpcVgfeso", "PcvgPpcVgfesoAs", "PcvgAdrc", "PcvgPid") for v in (2, 3)]
PLANTS = [f"{p}_fmi{v}" for p in ("TwoLinkArm", "Elfin3Arm") for v in (2, 3)]
SIX_JOINT = [f"{m}6_fmi{v}" for m in ("PcvgPpcVgfeso", "PcvgPpcVgfesoAs", "PcvgAdrc", "PcvgPid") for v in (2, 3)]
#: The default suite rebuilds one FMU of each controller law and each plant model from its sources, the FMI 2
#: and FMI 3 glues taken in turn; the other two-joint FMUs (the same sources under the other glue) are rebuilt
#: in the slow suite, as the six-joint ones are.
REPRESENTATIVE = ("PcvgPpcVgfeso2_fmi3", "PcvgPpcVgfesoAs2_fmi2", "PcvgAdrc2_fmi3", "PcvgPid2_fmi2",
                  "TwoLinkArm_fmi3", "Elfin3Arm_fmi2")
FAST = [name if name in REPRESENTATIVE else pytest.param(name, marks=pytest.mark.slow, id=name)
        for name in TWO_JOINT + PLANTS]


@pytest.fixture(scope="module")
def native_dir(fmu_dir):
    from pcvg_fmu.fmi.build import native_available

    if not native_available():
        pytest.skip("no C compiler: no native FMUs")
    import shutil

    if shutil.which("cmake") is None:
        pytest.skip("no cmake: fmpy's source build needs it")
    return fmu_dir


def _check(native_dir, name, tmp_path):
    fmu = native_dir / f"{name}.fmu"
    assert rebuild.strict_compile_check(fmu) == []
    rebuilt = rebuild.rebuild_with_cmake(fmu, tmp_path / f"{name}.fmu")
    assert rebuild.same_outputs(fmu, rebuilt) == []
    if name.endswith("_fmi3"):
        plain = rebuild.rebuild_from_build_description(fmu, tmp_path / f"{name}_plain.fmu")
        assert rebuild.same_outputs(fmu, plain) == []


@pytest.mark.parametrize("name", FAST)
def test_rebuilt_from_sources_is_bit_identical(native_dir, name, tmp_path):
    _check(native_dir, name, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", SIX_JOINT)
def test_six_joint_rebuilt_from_sources_is_bit_identical(native_dir, name, tmp_path):
    _check(native_dir, name, tmp_path)


def test_the_inputs_move_the_outputs(native_dir):
    """The fixed input sequence is no trivial test: the outputs change over it."""
    import numpy as np
    from fmpy import simulate_fmu

    fmu = native_dir / "PcvgPpcVgfeso2_fmi2.fmu"
    res = simulate_fmu(str(fmu), stop_time=0.4, step_size=1e-3, input=rebuild.fixed_inputs(fmu),
                       output=["tau[1]", "tau[2]"])
    assert np.ptp(res["tau[1]"]) > 1 and np.ptp(res["tau[2]"]) > 1


def test_binary_free_fmu_has_no_binaries(native_dir, tmp_path):
    import zipfile

    out = rebuild.copy_binary_free(native_dir / "TwoLinkArm_fmi3.fmu", tmp_path / "src.fmu")
    names = zipfile.ZipFile(out).namelist()
    assert not any(n.startswith("binaries/") for n in names) and "sources/buildDescription.xml" in names


@pytest.mark.parametrize("name, prefix", [("PcvgPpcVgfeso2_fmi3", "PCVG"), ("TwoLinkArm_fmi3", "PLANT")])
def test_the_sources_refuse_a_contracting_build(native_dir, name, prefix, tmp_path):
    """GCC ignores STDC FP_CONTRACT; in a GNU mode on an FMA target it would fuse a*b+c: the sources refuse
    that build (and fast-math), and accept ISO C99 on the same target or -ffp-contract=off when stated."""
    from pcvg_fmu.fmi.ccompiler import WARNINGS, find_compiler, fmi_headers, run_compiler

    cc = find_compiler()
    probe = run_compiler([cc, "--version"]).stdout
    if "gcc" not in probe.lower() and "free software" not in probe.lower():
        pytest.skip("the refusal is for GCC")
    src = rebuild.strip_binaries(native_dir / f"{name}.fmu", tmp_path) / "sources"
    files = [str(p) for p in sorted(src.glob("*.c"))]

    def compiles(*flags):
        return run_compiler([cc, *flags, "-fsyntax-only", f"-I{src}", f"-I{fmi_headers()}", *files]).returncode == 0

    assert not compiles("-std=gnu99", "-mfma")
    assert not compiles("-std=c99", "-ffast-math")
    assert compiles("-std=c99", "-mfma", *WARNINGS, "-Werror")
    assert compiles("-std=gnu99", "-mfma", "-ffp-contract=off", f"-D{prefix}_FP_CONTRACT_OFF")
