"""`pcvg reproduce elfin-joint | elfin-cartesian`: the paper's Section 5 experiments on the simulated Elfin3.

Cases and gains are those of :mod:`pcvg_fmu.studies.elfin` (tuned once on Case 1,
then fixed).  With ``engine="fmu"`` (the default) every run is the six-joint
controller FMU co-simulated with the Elfin3 plant FMU; the controllers see
joint positions from the home pose (an offset on the q connection, as a
drive zeroes its encoders), and the results are returned in absolute angles,
like the pure-Python loop's.
"""
from __future__ import annotations

import re
from pathlib import Path


from .cases import CONTROLLER_ORDER, PAPER_TABLE4_MM, elfin_case
from .gains import elfin_controller_params
from .loop import run_case_python
from .scoring import score_case
from ...fmi.loops import DEFAULT_FMU_DIR, LoopConfig, cosimulate_closed_loop, ensure_fmus, fmu_path, plant_path
from ...core.params import flat_params
from ...simulation import ClosedLoopResult, with_columns, write_csv

__all__ = ["STUDIES", "cosimulate_elfin_case", "run_elfin_cases", "reproduce_elfin", "table4_markdown", "variant_label"]

STUDIES = {"elfin-joint": (1, 2), "elfin-cartesian": (3, 4, 5)}
#: Headings of the studies' report.html.
STUDY_TITLES = {"elfin-joint": "Elfin3 joint tests (Cases 1-2)",
                "elfin-cartesian": "Elfin3 Cartesian square (Cases 3-5)"}
#: The run whose animation the Cartesian study's report shows: (case, controller).
ANIMATED_RUN = (3, "ppc_vgfeso")
#: Columns that hold joint positions: shifted back from the controller's frame to absolute angles.
_POSITION_COLUMNS = ("q", "q_ref", "x1_hat")
#: Joints shown in the joint-case figures (the paper's Figures 7-10: joints 2 and 3).
FIGURE_JOINTS = (2, 3)
#: Transient window of Figures 7 and 9 (s).
TRANSIENT_WINDOW = 1.0


def cosimulate_elfin_case(case, kind: str, params=None, fmu_dir=DEFAULT_FMU_DIR, progress=None,
                          native: bool = False, drive: str = "ideal", plant_values: dict | None = None,
                          gains=None) -> ClosedLoopResult:
    """One case for controller ``kind`` through the 6-joint controller FMU and the Elfin3 plant FMU
    (``native``: their C twins), with the plant FMU's drive preset ``drive`` (:mod:`pcvg_fmu.fmi.drive`) and the
    plant values ``plant_values`` on top of it; the gains ``params``, by default those of ``gains`` (a gains file)
    or of the file tuned for that plant (:func:`~.gains.find_gains_file`)."""
    from ...fmi.drive import drive_preset

    fmu_dir = Path(fmu_dir)
    ensure_fmus(fmu_dir, kinds=(kind,), joints=(6,), plants=("elfin3",), native=native)
    params = params or elfin_controller_params(case.sample_period, drive,
                                               _gains_path(drive, plant_values, gains))[kind]
    offset = [-float(o) for o in case.joint_offset]
    plant = plant_path(fmu_dir, "elfin3", native)
    drive_values = {**drive_preset(plant, drive), **{k: float(v) for k, v in dict(plant_values or {}).items()}}
    config = LoopConfig(fmu_path(fmu_dir, kind, 6, native), plant,
                        case.controller_reference(),
                        case.duration, case.sample_period, controller_params=flat_params(params),
                        plant_params={**case.plant_params(), **drive_values}, controller_name=kind,
                        label=f"elfin case {case.number} {kind} (fmu{', ' + drive + ' drive' if drive != 'ideal' else ''}"
                              f"{', plant values set' if plant_values else ''})",
                        q_offset=offset)
    res = cosimulate_closed_loop(config, progress=progress)
    data = res.data.copy()
    for base in _POSITION_COLUMNS[1:]:          # the plant's q is absolute already
        if f"{base}[1]" in data.dtype.names:
            for j, off in enumerate(case.joint_offset):
                data[f"{base}[{j + 1}]"] += off
    res = ClosedLoopResult(data, kind, res.n_joints, res.sample_period,
                           dict(res.meta, case=case.number, payload_mass=case.payload_mass, drive=drive,
                                drive_values=drive_values))
    if case.cartesian:
        p_d = case.desired_points(res.data["time"])
        res = with_columns(res, {"x_d": p_d[:, 0], "y_d": p_d[:, 1], "z_d": p_d[:, 2]})
    return res


def _gains_path(drive: str, plant_values, gains):
    """The gains file of a run: ``gains`` if given, else the one tuned for ``drive`` and ``plant_values``
    (:func:`~.gains.find_gains_file`); InputError says how to tune one when there is none."""
    from ...io import InputError
    from .gains import find_gains_file

    if gains is not None:
        path = Path(gains)
        if not path.is_file():
            raise InputError(f"--gains {gains}: no such file")
        return path
    path = find_gains_file(drive, plant_values)
    if path is None:
        sets = " ".join(f"--set plant.{k}={v:g}" for k, v in dict(plant_values).items())
        raise InputError(f"no gains tuned for the {drive} drive with {sets}: tune them with python -m "
                         f"pcvg_fmu.studies.elfin.retune --drive {drive} {sets} --out pcvg_fmu/data/elfin3_gains_NAME.json "
                         "(or give a gains file with --gains)")
    return path


def variant_label(drive: str, plant_values: dict, label: str | None = None) -> str:
    """How tables name a run of the preset ``drive`` with ``plant_values`` on top: ``label`` (the gains file's), else
    the values, a per-joint value given once when every joint has it ("encoder_noise=3.5e-06")."""
    head = f"{drive} drive"
    if label:
        return f"{head}, {label}"
    groups = {}
    for key, v in plant_values.items():
        groups.setdefault(key.partition("[")[0], []).append((key, v))
    parts = []
    for base, items in groups.items():
        if len(items) > 1 and len({v for _, v in items}) == 1:
            parts.append(f"{base}={items[0][1]:g}")
        else:
            parts += [f"{k}={v:g}" for k, v in items]
    return f"{head}, " + ", ".join(parts)


def run_elfin_cases(numbers, engine: str = "fmu", fmu_dir=DEFAULT_FMU_DIR, progress=None,
                    controllers=CONTROLLER_ORDER, drive: str = "ideal", plant_values: dict | None = None,
                    gains=None) -> dict:
    """``{case: {controller: ClosedLoopResult}}`` with the fixed gains of the plant's drive preset ``drive`` and the
    plant values ``plant_values`` on top (the gains file ``gains``, or the one tuned for that plant)."""
    from ...io import InputError

    if (drive != "ideal" or plant_values) and engine == "python":
        what = f"--drive {drive}" if drive != "ideal" else "--set plant.NAME=VALUE"
        raise InputError(f"{what}: the drive presets and plant values are the plant FMU's; use --engine fmu or native")
    params = elfin_controller_params(drive=drive, path=_gains_path(drive, plant_values, gains)
                                     if (plant_values or gains) else None)
    out = {}
    for n in numbers:
        case = elfin_case(n)
        out[n] = {}
        for name in controllers:
            if engine in ("fmu", "native"):
                out[n][name] = cosimulate_elfin_case(case, name, params[name], fmu_dir, progress,
                                                     native=engine == "native", drive=drive,
                                                     plant_values=plant_values)
            elif engine == "python":
                out[n][name] = run_case_python(case, name, params[name], progress)
            else:
                raise ValueError(f"engine = {engine!r}: must be 'python', 'fmu' or 'native'")
    return out


def table4_markdown(cartesian: dict, real: dict | None = None, variants=()) -> str:
    """A markdown table laid out like the paper's Table 4, with the paper's values and the ratios; ``real``: the
    same metrics under the plant's real-drive preset, in rows of their own beside the ideal drive's; ``variants``:
    ``(label, metrics)`` pairs of further plants (a preset with plant values on top), in rows of their own after.

    Below it, per metric and plant, the ratios PPC-VGFESO / PID and ADRC / PID beside the paper's."""
    cases = sorted(int(k[4:]) for k in cartesian)
    head = "| | " + " | ".join(f"Case {n}: {name}" for n in cases for name in ("PID", "ADRC", "PPC-VGFESO")) + " |"
    sep = "|---" * (1 + 3 * len(cases)) + "|"
    rows = [head, sep]
    sources = [("this simulation" if real is None and not variants else "ideal drive", cartesian)]
    if real is not None:
        sources.append(("real drive", real))
    sources += [(str(label), data) for label, data in variants]
    lines = [(f"{m} (mm), {label}", data, key) for m, key in (("Me", "Me_mm"), ("Ae", "Ae_mm"))
             for label, data in sources]
    lines += [("Me (mm), paper", None, 0), ("Ae (mm), paper", None, 1)]
    for metric, data, key in lines:
        cells = []
        for n in cases:
            for name in ("pid", "adrc", "ppc_vgfeso"):
                if data is not None:
                    cells.append(f"{data[f'case{n}'][name][key]:.4g}")
                else:
                    cells.append(f"{PAPER_TABLE4_MM[n][name][key]:.4f}")
        rows.append(f"| {metric} | " + " | ".join(cells) + " |")
    for kind, title in (("ppc_vgfeso", "PPC-VGFESO / PID"), ("adrc", "ADRC / PID")):
        rows.append("")
        rows.append(f"| {title} | " + " | ".join(f"Case {n}" for n in cases) + " |")
        rows.append("|---" * (1 + len(cases)) + "|")
        for key, idx in (("Me_mm", 0), ("Ae_mm", 1)):
            paper = [PAPER_TABLE4_MM[n][kind][idx] / PAPER_TABLE4_MM[n]["pid"][idx] for n in cases]
            for label, data in sources:
                ours = [data[f"case{n}"][kind][key] / data[f"case{n}"]["pid"][key] for n in cases]
                rows.append(f"| {key[:2]}: {label} (paper) | " +
                            " | ".join(f"{a:.3f} ({b:.2f})" for a, b in zip(ours, paper)) + " |")
    return "\n".join(rows) + "\n"


def reproduce_elfin(study: str, out_dir=None, engine: str = "fmu", fmu_dir=DEFAULT_FMU_DIR, progress=None,
                    drive: str = "ideal", plant_values: dict | None = None, gains=None):
    """Run, score and write one Section 5 study (``report.html`` included; for the Cartesian study also the GIF
    of :data:`ANIMATED_RUN` it shows); returns (metrics, written paths, table).

    ``drive="real"``: the cases also run with the plant FMU's real-drive preset and the gains tuned under it
    (:data:`~.gains.GAINS_FILES`); Table 4 then has the real drive's rows beside the ideal drive's and the paper's.
    ``plant_values`` (``pcvg reproduce ... --set plant.NAME=VALUE``): the cases run once more, with these values on
    top of the preset ``drive`` and the gains tuned for that plant (``gains``, or the gains file of this package
    that records this drive and these values: :func:`~.gains.find_gains_file`), in rows of their own.
    """
    from ...io import InputError, result_folder
    from .gains import gains_variant

    if study not in STUDIES:
        raise ValueError(f"study {study!r}: choose from {sorted(STUDIES)}")
    if (drive != "ideal" or plant_values or gains) and engine == "python":
        what = f"--drive {drive}" if drive != "ideal" else ("--set plant.NAME=VALUE" if plant_values else "--gains")
        raise InputError(f"{what}: the drive presets and plant values are the plant FMU's; use --engine fmu or native")
    if gains is not None and not plant_values:
        raise InputError("--gains: the gains of a plant given by --set plant.NAME=VALUE; give --set too")
    plant_values = {str(k): float(v) for k, v in dict(plant_values or {}).items()}
    variant = None
    if plant_values:
        from ...fmi.loops import plant_path
        from ...fmi.start_values import check_fmu_values

        check_fmu_values(plant_path(Path(fmu_dir), "elfin3", engine == "native"), "plant", plant_values)
        path = _gains_path(drive, plant_values, gains)
        found_drive, found_plant, label = gains_variant(path)
        if gains is not None and (found_drive, found_plant) != (drive, plant_values):
            raise InputError(f"--gains {gains}: tuned for the {found_drive} drive with "
                             f"{found_plant or 'no plant values'}, not for the {drive} drive with {plant_values}")
        tag = re.sub(r"\W+", "_", path.stem.removeprefix("elfin3_gains_")) or "variant"
        variant = {"label": variant_label(drive, plant_values, label), "tag": tag, "plant_values": plant_values,
                   "gains_file": path, "drive": drive}
    numbers = STUDIES[study]
    with result_folder(out_dir or f"results/{study}") as folder:   # checked writable before the runs
        results = run_elfin_cases(numbers, engine, fmu_dir, progress)
        real = run_elfin_cases(numbers, engine, fmu_dir, progress, drive=drive) if drive != "ideal" else None
        if variant is not None:
            variant["results"] = run_elfin_cases(numbers, engine, fmu_dir, progress, drive=drive,
                                                 plant_values=plant_values, gains=variant["gains_file"])
        metrics, written, table = _write_elfin(study, numbers, results, engine, folder.path, real, drive, variant)
        written += _write_elfin_report(study, results, metrics, written, folder)
        written = folder.final(written)
    return metrics, written, table


def _write_elfin_report(study, results, metrics, written, folder) -> list[Path]:
    """``report.html`` of one study into the result folder being written and, for the Cartesian study, the GIF
    of :data:`ANIMATED_RUN` that it shows (both listed in the manifest); returns their paths."""
    from ...analysis.margins import study_margins
    from ...analysis.theorem1 import theorem1_diagnostic
    from ...plots import LABELS
    from ...report import write_report

    params = elfin_controller_params()
    number, kind = ANIMATED_RUN
    paths, animation = [], None
    if study == "elfin-cartesian" and kind in results.get(number, {}):
        from ...animation import elfin_animation

        gif = elfin_animation(results[number][kind], elfin_case(number), folder.path / f"anim_case{number}_{kind}.gif")
        animation = (gif, f"Case {number}, {LABELS.get(kind, kind)}: the arm drawing the square, beside every joint's "
                          "error in the prescribed funnel and the end-point error")
        paths.append(gif)
    title = f"{STUDY_TITLES[study]} ({metrics.get('engine')})"
    figures = [(p, _figure_caption(p)) for p in written if p.suffix == ".png"]
    paths.append(write_report(folder.path, title, metrics, figures,
                              params=params, theorem1=theorem1_diagnostic(params["ppc_vgfeso"]),
                              margins=study_margins(params),
                              animation=animation, command=folder.command))
    return paths


def _figure_caption(path: Path) -> str:
    """The report's caption of a figure that :func:`_write_elfin` draws, from its file name."""
    from ...plots import CAPTIONS

    if m := re.fullmatch(r"fig(\d+)_case(\d+)_(transient|steady)\.png", path.name):
        fig, n, label = int(m.group(1)), int(m.group(2)), m.group(3)
        return (f"Figure {fig}: Case {n} ({elfin_case(n).title}), the {label} tracking error of joints "
                f"{', '.join(map(str, FIGURE_JOINTS))} of each controller against the prescribed bounds.")
    if m := re.fullmatch(r"fig11_cartesian_errors_(\w+)_drive\.png", path.name):
        return (f"Figure 11 under the {m.group(1)} drive: the end-point error |p \u2212 p_d| (mm, log scale) of each "
                "controller in each Cartesian case, with the gains tuned under that drive.")
    if m := re.fullmatch(r"fig11_cartesian_errors_(\w+)\.png", path.name):
        return (f"Figure 11 on the plant of gains file elfin3_gains_{m.group(1)}.json (a drive preset with plant "
                "values on top, see metrics.json 'variant'): the end-point error |p \u2212 p_d| (mm, log scale) of each "
                "controller in each Cartesian case, with the gains tuned for that plant.")
    return CAPTIONS.get(path.name) or path.stem.replace("_", " ")


def _write_elfin(study, numbers, results, engine, out: Path, real=None, drive: str = "ideal", variant=None):
    """metrics.json, the time series, the figures and tables of one study into ``out`` (``real``: the runs under
    the plant's ``drive`` preset, written beside the ideal ones with ``_<drive>`` in their names; ``variant``: the
    runs with plant values on top of the preset (:func:`reproduce_elfin`), with ``_<tag>`` in their names)."""
    from ...analysis.metrics import metrics_table
    from ...plots import plot_cartesian_errors, plot_joint_errors
    from ...io import atomic_open, write_json

    params = elfin_controller_params()
    metrics = {"scenario": study, "engine": engine,
               "gains": {name: p.to_dict() for name, p in params.items()}, "cases": {}}
    if real is not None:
        first = next(iter(next(iter(real.values())).values()))
        metrics["drive"] = {"preset": drive, "plant_values": dict(first.meta.get("drive_values", {})),
                            "gains": {name: p.to_dict() for name, p in elfin_controller_params(drive=drive).items()},
                            "cases": {}}
    if variant is not None:
        first = next(iter(next(iter(variant["results"].values())).values()))
        metrics["variant"] = {"label": variant["label"], "preset": variant["drive"],
                              "plant_overrides": dict(variant["plant_values"]),
                              "plant_values": dict(first.meta.get("drive_values", {})),
                              "gains_file": variant["gains_file"].name,
                              "gains": {name: p.to_dict() for name, p in
                                        elfin_controller_params(drive=variant["drive"],
                                                                path=variant["gains_file"]).items()},
                              "cases": {}}
    written = []
    for n in numbers:
        case = elfin_case(n)
        scored = score_case(results[n], case)
        metrics["cases"][f"case{n}"] = scored
        if variant is not None:
            metrics["variant"]["cases"][f"case{n}"] = score_case(variant["results"][n], case)
            for name, res in variant["results"][n].items():
                path = out / f"timeseries_case{n}_{name}_{variant['tag']}.csv"
                write_csv(res.data, path)
                written.append(path)
        for name, res in results[n].items():
            path = out / f"timeseries_case{n}_{name}.csv"
            write_csv(res.data, path)
            written.append(path)
        if real is not None:
            metrics["drive"]["cases"][f"case{n}"] = score_case(real[n], case)
            for name, res in real[n].items():
                path = out / f"timeseries_case{n}_{name}_{drive}.csv"
                write_csv(res.data, path)
                written.append(path)

    def cartesian(cases):
        return {f"case{n}": {name: {"Me_mm": c["Me_mm"], "Ae_mm": c["Ae_mm"]}
                             for name, c in cases[f"case{n}"]["controllers"].items()} for n in numbers}

    if study == "elfin-cartesian":
        metrics["cartesian"] = cartesian(metrics["cases"])
        if real is not None:
            metrics["drive"]["cartesian"] = cartesian(metrics["drive"]["cases"])
        if variant is not None:
            metrics["variant"]["cartesian"] = cartesian(metrics["variant"]["cases"])
    path = out / "metrics.json"
    write_json(metrics, path)
    written.append(path)
    tables = []
    for n in numbers:
        tables.append(f"Case {n}: {elfin_case(n).title}\n" + metrics_table(metrics["cases"][f"case{n}"]))
    if real is not None:
        for n in numbers:
            tables.append(f"Case {n}: {elfin_case(n).title}, {drive} drive (joint errors as the encoders measure "
                          "them)\n" + metrics_table(metrics["drive"]["cases"][f"case{n}"]))
    if variant is not None:
        for n in numbers:
            tables.append(f"Case {n}: {elfin_case(n).title}, {variant['label']} (joint errors as the encoders "
                          "measure them)\n" + metrics_table(metrics["variant"]["cases"][f"case{n}"]))
    if study == "elfin-joint":
        fig = 7
        for n in numbers:
            case = elfin_case(n)
            for window, label in (((0.0, TRANSIENT_WINDOW), "transient"), ((TRANSIENT_WINDOW, case.duration), "steady")):
                path = out / f"fig{fig}_case{n}_{label}.png"
                plot_joint_errors(results[n], case.funnel(), FIGURE_JOINTS, window, path,
                                  f"Case {n} ({case.title}): {label} tracking error")
                written.append(path)
                fig += 1
    else:
        path = out / "fig11_cartesian_errors.png"
        plot_cartesian_errors(results, {n: elfin_case(n).score_window for n in numbers}, path)
        written.append(path)
        if real is not None:
            path = out / f"fig11_cartesian_errors_{drive}_drive.png"
            plot_cartesian_errors(real, {n: elfin_case(n).score_window for n in numbers}, path)
            written.append(path)
        if variant is not None:
            path = out / f"fig11_cartesian_errors_{variant['tag']}.png"
            plot_cartesian_errors(variant["results"], {n: elfin_case(n).score_window for n in numbers}, path)
            written.append(path)
        md = table4_markdown(metrics["cartesian"], metrics["drive"]["cartesian"] if real is not None else None,
                             [(variant["label"], metrics["variant"]["cartesian"])] if variant is not None else ())
        with atomic_open(out / "table4.md") as fh:
            fh.write(md)
        written.append(out / "table4.md")
        tables.append(md)
    with atomic_open(out / "table.txt") as fh:
        fh.write("\n\n".join(tables) + "\n")
    written.append(out / "table.txt")
    return metrics, written, "\n\n".join(tables)
