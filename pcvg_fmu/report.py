"""One self-contained HTML page per study: ``results/<study>/report.html``.

:func:`write_report` gathers what a controls engineer shares about a run into
one file that opens offline in any browser and can be mailed as it is: the
study's figures (``figN_...`` in the order of N, each with its caption) and (for the Elfin3 Cartesian study) the animation of
:func:`pcvg_fmu.animation.elfin_animation`, embedded as ``data:`` URIs; the
metrics of ``metrics.json`` as tables (per controller and joint, as
:func:`pcvg_fmu.analysis.metrics.metrics_table`, plus the Cartesian Me / Ae
and every other entry); the parameters of each controller under their FMI
names (:func:`pcvg_fmu.core.params.flat_params`), with units and a copyable
``--start-values`` section; Theorem 1's diagnostic
(:func:`pcvg_fmu.analysis.theorem1.theorem1_diagnostic`); and the stability
margins when given, as tables (``margins=None``: the section says "not computed").

The page has no script and no reference outside itself: every text is
escaped, and a Content-Security-Policy (``default-src 'none'; img-src data:;
style-src 'unsafe-inline'``) keeps a browser from fetching anything at all.
It is written atomically (:func:`pcvg_fmu.io.atomic_open`); call it inside a
:func:`pcvg_fmu.io.result_folder` block, before the folder is committed, and
the manifest lists it.

Examples
--------
>>> from pcvg_fmu.report import write_report
>>> write_report("results/demo", "Section 4", metrics, ["results/demo/fig2_errors_in_funnel.png"],
...              params={"pid": paper_pid_params()})                       # doctest: +SKIP
PosixPath('results/demo/report.html')
"""
from __future__ import annotations

import base64
import html
import json
import math
import numbers
import re
import shlex
import time
from collections.abc import Mapping
from pathlib import Path

__all__ = ["write_report", "render_report", "REPORT_NAME", "IMAGE_TYPES", "CONTENT_SECURITY_POLICY"]

#: File name of the report inside a result folder.
REPORT_NAME = "report.html"
#: Image formats the page embeds (PIL's format name -> MIME type).
IMAGE_TYPES = {"PNG": "image/png", "GIF": "image/gif", "JPEG": "image/jpeg", "WEBP": "image/webp"}
#: What the page may load: images from data: URIs and its own style sheet, nothing else.
CONTENT_SECURITY_POLICY = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
#: Lists longer than this are shown in a collapsed block instead of a table cell.
_INLINE_LIST = 8

#: Columns of the per-joint metrics table: key (or key prefix, for windowed metrics), header, unit, format.
_JOINT_COLUMNS = (
    ("max_abs_error_", "max |e|", "rad", "{:.4g}"),
    ("rms_error_", "RMS e", "rad", "{:.3g}"),
    ("fraction_inside_bounds", "inside bounds", "", "pct"),
    ("first_violation_time", "first exit", "s", "{:.3f}"),
    ("max_abs_torque", "max |\u03c4|", "N m", "{:.1f}"),
    ("fraction_saturated", "saturated", "", "pct"),
    ("peak_abs_x3_hat_", "peak |x\u03023|", "rad/s\u00b2", "{:.4g}"),
)
#: Per-controller scalars of a case (the paper's Table 4): key -> (header, format).
_CONTROLLER_SCALARS = {"Me_mm": ("Me (mm), max end-point error", "{:.4g}"),
                       "Ae_mm": ("Ae (mm), mean end-point error", "{:.4g}")}
#: Entries of metrics.json shown elsewhere on the page (the tables, the facts; ``gains`` is left to the
#: Parameters section when parameters are given).
_SHOWN_ELSEWHERE = ("controllers", "cases", "cartesian", "scenario", "engine")

_STYLE = """
:root { --fg: #1d232b; --muted: #5b6673; --rule: #d5dae0; --band: #f4f6f8; --accent: #1f5f9e; --bad: #a61b1b; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); background: #fff;
       font: 16px/1.5 -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, "Liberation Sans", sans-serif; }
main { max-width: 72rem; margin: 0 auto; padding: 1.5rem 1.25rem 4rem; }
h1 { font-size: 1.75rem; line-height: 1.25; margin: 0 0 .25rem; }
h2 { font-size: 1.35rem; margin: 2.5rem 0 .75rem; padding-bottom: .25rem; border-bottom: 2px solid var(--rule); }
h3 { font-size: 1.1rem; margin: 1.75rem 0 .5rem; }
p, li { max-width: 48rem; }
a { color: var(--accent); }
.muted { color: var(--muted); }
nav.toc { background: var(--band); border: 1px solid var(--rule); border-radius: 6px; padding: .5rem 1.25rem;
          margin: 1.25rem 0; max-width: 40rem; }
nav.toc ol { margin: .25rem 0; padding-left: 1.25rem; }
nav.toc ol ol { padding-left: 1.25rem; font-size: .95em; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: .2rem 1rem; margin: 1rem 0; }
dl.facts dt { color: var(--muted); }
dl.facts dd { margin: 0; }
code, pre, .num { font-family: "SFMono-Regular", Menlo, Consolas, "Liberation Mono", monospace; font-size: .88em; }
pre { background: var(--band); border: 1px solid var(--rule); border-radius: 4px; padding: .75rem; overflow: auto;
      max-height: 30rem; }
.scroll { overflow-x: auto; margin: .5rem 0 1rem; }
table { border-collapse: collapse; font-size: .9rem; }
caption { text-align: left; font-weight: 600; padding: .25rem 0; }
th, td { padding: .3rem .6rem; border-bottom: 1px solid var(--rule); vertical-align: top; }
thead th { background: var(--band); border-bottom: 2px solid var(--rule); text-align: right; white-space: nowrap; }
thead th:first-child, thead th.text, tbody th { text-align: left; }
tbody th { font-weight: 600; white-space: nowrap; }
td { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.text { text-align: left; white-space: normal; }
tbody tr:nth-child(even) { background: #fafbfc; }
td.bad, span.bad { color: var(--bad); font-weight: 600; }
td.good, span.good { color: #1b6e2e; }
th .unit { display: block; font-weight: normal; color: var(--muted); font-size: .85em; }
figure { margin: 1rem 0 2rem; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid var(--rule); border-radius: 4px; }
figcaption { color: var(--muted); font-size: .92rem; margin-top: .35rem; }
details { margin: .5rem 0 1rem; }
summary { cursor: pointer; color: var(--accent); }
@media print { nav.toc { display: none; } figure, table { break-inside: avoid; } pre { max-height: none; } }
"""


# --------------------------------------------------------------------------- escaping and numbers
def _e(text) -> str:
    """Text escaped for an element's content or a quoted attribute."""
    return html.escape(str(text), quote=True)


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _number(v, fmt: str = "{:.4g}") -> str:
    """A number as text: ``None`` is a dash, booleans yes/no, non-finite floats as inf / nan."""
    if v is None:
        return "\u2013"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if not _is_number(v):
        return str(v)
    if isinstance(v, numbers.Integral):
        return str(int(v))
    v = float(v)
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if fmt == "pct":
        return f"{100.0 * v:.1f} %"
    return fmt.format(v)


def _shown(v) -> str:
    """A parameter value to 12 significant digits (2.4000000000000004 reads 2.4; the JSON block is exact)."""
    return _number(v, "{:.12g}")


def _slug(text: str, taken: set) -> str:
    """A unique HTML id made of ``text``."""
    base = re.sub(r"[^a-z0-9]+", "-", str(text).lower()).strip("-") or "section"
    slug, k = base, 2
    while slug in taken:
        slug, k = f"{base}-{k}", k + 1
    taken.add(slug)
    return slug


# --------------------------------------------------------------------------- images
def _image(path) -> tuple[str, int, int]:
    """(data: URI, width, height) of an image file; ValueError naming the file if it is not an image we embed."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    data = path.read_bytes()
    try:
        with Image.open(path) as im:
            fmt, (w, h) = im.format, im.size
            im.verify()
    except (UnidentifiedImageError, OSError, SyntaxError) as exc:
        raise ValueError(f"{path}: not a readable image ({exc})") from None
    if fmt not in IMAGE_TYPES:
        raise ValueError(f"{path}: a {fmt} image; the report embeds {', '.join(IMAGE_TYPES)}")
    return f"data:{IMAGE_TYPES[fmt]};base64,{base64.b64encode(data).decode('ascii')}", int(w), int(h)


def _caption_of(path: Path) -> str:
    """``fig2_errors_in_funnel.png`` -> ``Figure 2: errors in funnel``."""
    m = re.match(r"fig(\d+)[_-]?(.*)$", path.stem)
    if m:
        rest = m.group(2).replace("_", " ").replace("-", " ").strip()
        return f"Figure {m.group(1)}" + (f": {rest}" if rest else "")
    return path.stem.replace("_", " ")


def _pairs(items, folder: Path) -> list[tuple[Path, str]]:
    """Figures as (path, caption): a path, or a (path, caption) pair; relative paths are in ``folder``."""
    out = []
    if items is None:
        return out
    if isinstance(items, (str, Path)) or (isinstance(items, tuple) and len(items) == 2
                                          and isinstance(items[1], str) and not isinstance(items[0], tuple)):
        items = [items]
    for item in items:
        if isinstance(item, (tuple, list)):
            if len(item) != 2:
                raise ValueError(f"figure {item!r}: expected a path or a (path, caption) pair")
            path, caption = Path(item[0]), str(item[1])
        else:
            path, caption = Path(item), None
        path = path if path.is_absolute() else folder / path
        out.append((path, caption if caption is not None else _caption_of(path)))
    return out


def _in_figure_order(figures: list[tuple[Path, str]]) -> list[tuple[Path, str]]:
    """``figN_...`` files by N (Figure 2, 3, 4 whatever order they were written in), then the others as given."""
    def key(item):
        m = re.match(r"fig(\d+)", item[0].name)
        return (0, int(m.group(1))) if m else (1, 0)

    return sorted(figures, key=key)                      # stable: one figure number keeps the given order


def _figure(path: Path, caption: str, ident: str) -> str:
    uri, w, h = _image(path)
    return (f'<figure id="{_e(ident)}"><img src="{uri}" width="{w}" height="{h}" alt="{_e(caption)}">'
            f"<figcaption>{_e(caption)} <span class=\"muted\">({_e(path.name)}, {w} \u00d7 {h} px)</span>"
            "</figcaption></figure>")


# --------------------------------------------------------------------------- tables
def _table(head, rows, caption=None, cls=None) -> str:
    """An HTML table: ``head`` a list of header cells (text, or (text, unit[, css class])); ``rows`` lists of
    (html, css class or None) cells, the first a row header."""
    out = [f'<div class="scroll"><table class="{cls}">' if cls else '<div class="scroll"><table>']
    if caption:
        out.append(f"<caption>{_e(caption)}</caption>")
    cells = []
    for h in head:
        text, unit, css = (tuple(h) + ("", ""))[:3] if isinstance(h, tuple) else (h, "", "")
        cells.append((f'<th class="{css}">' if css else "<th>") + _e(text) +
                     (f'<span class="unit">{_e(unit)}</span>' if unit else "") + "</th>")
    out.append("<thead><tr>" + "".join(cells) + "</tr></thead><tbody>")
    for row in rows:
        first, rest = row[0], row[1:]
        line = [f"<th>{first[0]}</th>"]
        for body, css in rest:
            line.append(f'<td class="{css}">{body}</td>' if css else f"<td>{body}</td>")
        out.append("<tr>" + "".join(line) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _window_label(suffix: str) -> str:
    """``0.5_3`` -> ``0.5\u20133 s``."""
    lo, _, hi = suffix.partition("_")
    return f"{lo}\u2013{hi} s" if hi else suffix


def _joint_column(key: str):
    """(header, unit, format) of a per-joint metric."""
    for prefix, header, unit, fmt in _JOINT_COLUMNS:
        if key == prefix:
            return header, unit, fmt
        if prefix.endswith("_") and key.startswith(prefix):
            return f"{header} {_window_label(key[len(prefix):])}", unit, fmt
    return key.replace("_", " "), "", "{:.4g}"


def _controller_label(name: str) -> str:
    try:
        from .core.controllers import KINDS

        return KINDS[name].label if name in KINDS else str(name)
    except ImportError:                      # pragma: no cover - the core is part of the package
        return str(name)


def _joint_metrics_table(controllers: Mapping, caption=None) -> str:
    """The per-controller, per-joint metrics (the layout of metrics_table) as an HTML table."""
    keys = []
    for entry in controllers.values():
        for joint in entry.get("joints", ()):
            for key in joint:
                if key not in keys:
                    keys.append(key)
    cols = [(key, *_joint_column(key)) for key in keys]
    head = ["controller", "joint"] + [(h, u) for _, h, u, _ in cols]
    rows = []
    for name, entry in controllers.items():
        for j, joint in enumerate(entry.get("joints", ())):
            row = [(_e(_controller_label(name)), None), (str(j + 1), None)]
            for key, _, _, fmt in cols:
                v = joint.get(key)
                css = None
                if key == "fraction_inside_bounds" and _is_number(v):
                    css = "good" if v >= 1.0 else "bad"
                elif key == "first_violation_time" and v is None and "fraction_inside_bounds" in joint:
                    row.append(("none", "good"))
                    continue
                row.append((_e(_number(v, fmt)), css))
            rows.append(row)
    return _table(head, rows, caption)


def _controller_scalars_table(controllers: Mapping) -> str:
    """Per-controller scalars of a case (Me / Ae and any other), one row per controller."""
    keys = []
    for entry in controllers.values():
        for key, v in entry.items():
            if key != "joints" and (_is_number(v) or v is None) and key not in keys:
                keys.append(key)
    if not keys:
        return ""
    head = ["controller"] + [_CONTROLLER_SCALARS.get(k, (k.replace("_", " "), ""))[0] for k in keys]
    rows = [[(_e(_controller_label(name)), None)] +
            [(_e(_number(entry.get(k), _CONTROLLER_SCALARS.get(k, ("", "{:.4g}"))[1])), None) for k in keys]
            for name, entry in controllers.items()]
    return _table(head, rows)


def _is_scalar(v) -> bool:
    return v is None or isinstance(v, (bool, str)) or _is_number(v)


def _short_list(v) -> bool:
    return isinstance(v, (list, tuple)) and len(v) <= _INLINE_LIST and all(_is_scalar(x) for x in v)


def _plain(v) -> str:
    """A scalar or a short list as plain (unescaped) text."""
    return ", ".join(_number(x) for x in v) if isinstance(v, (list, tuple)) else _number(v)


def _value_html(v) -> tuple[str, str | None]:
    """A cell for any value: numbers formatted, short lists and small mappings inline, anything larger as
    collapsed JSON."""
    if isinstance(v, str):
        return _e(v), "text"
    if _is_scalar(v) or _short_list(v):
        return _e(_plain(v)), None
    if isinstance(v, Mapping) and len(v) <= _INLINE_LIST and all(_is_scalar(x) or _short_list(x) for x in v.values()):
        return _e("; ".join(f"{k} = {_plain(x)}" for k, x in v.items())), "text"
    return _json_block(v, "show"), "text"


def _json_block(data, summary: str) -> str:
    text = json.dumps(data, indent=2, sort_keys=False, default=str)
    return f"<details><summary>{_e(summary)}</summary><pre>{_e(text)}</pre></details>"


def _data_html(data, caption=None) -> str:
    """Any JSON-like data as tables: a mapping of values (key | value), a mapping of mappings (a row per
    key, a column per inner key), a list of mappings (a row per item); otherwise a JSON block."""
    if isinstance(data, Mapping):
        inner = [v for v in data.values() if isinstance(v, Mapping)]
        if data and len(inner) == len(data) and all(all(_is_scalar(x) or _short_list(x) for x in v.values())
                                                    for v in inner):
            keys = []
            for v in inner:
                keys += [k for k in v if k not in keys]
            rows = [[(_e(_controller_label(k)), None)] + [_value_html(v.get(c)) for c in keys] for k, v in data.items()]
            return _table([""] + [str(c) for c in keys], rows, caption)
        if data:
            rows = [[(_e(k), None), _value_html(v)] for k, v in data.items()]
            return _table(["", "value"], rows, caption, cls="kv")
        return '<p class="muted">(empty)</p>'
    if isinstance(data, (list, tuple)) and data and all(isinstance(v, Mapping) for v in data):
        keys = []
        for v in data:
            keys += [k for k in v if k not in keys]
        rows = [[(str(i + 1), None)] + [_value_html(v.get(c)) for c in keys] for i, v in enumerate(data)]
        return _table(["#"] + [str(c) for c in keys], rows, caption)
    body, _ = _value_html(data)
    return f"<p>{body}</p>"


# --------------------------------------------------------------------------- sections
def _metric_groups(metrics: Mapping):
    """(heading, group) for every part of metrics.json that scores controllers (``{"controllers": ...}``)."""
    if isinstance(metrics.get("controllers"), Mapping):
        yield str(metrics.get("scenario") or "all controllers"), metrics
    cases = metrics.get("cases")
    if isinstance(cases, Mapping):
        for key, group in cases.items():
            if isinstance(group, Mapping) and isinstance(group.get("controllers"), Mapping):
                number = group.get("case")
                heading = f"Case {number}" if number is not None else str(key)
                if group.get("title"):
                    heading += f": {group['title']}"
                yield heading, group


def _metrics_section(metrics: Mapping, add_toc, params_shown: bool) -> str:
    parts = []
    for heading, group in _metric_groups(metrics):
        ident = add_toc(heading, level=2)
        parts.append(f'<h3 id="{ident}">{_e(heading)}</h3>')
        parts.append(_joint_metrics_table(group["controllers"], "Per controller and joint (tracking error e = q \u2212 "
                                                               "q_ref; the bounds are the prescribed funnel)"))
        parts.append(_controller_scalars_table(group["controllers"]))
        extras = {k: v for k, v in group.items() if k not in ("controllers", "case", "title") and group is not metrics}
        if extras:
            parts.append(_data_html(extras, "About this case"))
    others = {k: v for k, v in metrics.items()
              if k not in _SHOWN_ELSEWHERE and not (k == "gains" and params_shown)}
    for key, value in others.items():
        heading = key.replace("_", " ")
        ident = add_toc(heading, level=2)
        parts.append(f'<h3 id="{ident}">{_e(heading)}</h3>')
        if isinstance(value, Mapping) and isinstance(value.get("note"), str):
            parts.append(f"<p>{_e(value['note'])}</p>")
            value = {k: v for k, v in value.items() if k != "note"}
        parts.append(_data_html(value))
    if not parts:
        parts.append('<p class="muted">No controller metrics in this study.</p>')
    parts.append(_json_block(metrics, "metrics.json, as written"))
    return "".join(parts)


def _flat(params) -> dict:
    """FMI name -> value of a parameter set (a params dataclass or already a flat mapping)."""
    if isinstance(params, Mapping):
        return dict(params)
    from .core.params import flat_params

    return flat_params(params)


_INDEXED = re.compile(r"^(.+)\[(\d+)\]$")


def _params_section(params: Mapping, add_toc) -> str:
    parts = ['<p>The start values of each controller FMU under their FMI names (<code>NAME[i]</code> is joint '
             "<i>i</i>); the block under each table is a <code>--start-values</code> file for "
             "<code>pcvg simulate</code>.</p>"]
    for name, p in params.items():
        flat = _flat(p)
        label = _controller_label(name)
        ident = add_toc(label, level=2)
        parts.append(f'<h3 id="{ident}">{_e(label)}</h3>')
        grid, scalars = {}, {}
        for key, value in flat.items():
            m = _INDEXED.match(key)
            if m:
                grid.setdefault(m.group(1), {})[int(m.group(2))] = value
            else:
                scalars[key] = value
        joints = sorted({j for row in grid.values() for j in row})

        def info(key):
            try:
                from .core.controllers import KINDS

                return KINDS[name].parameter_info(key) if name in KINDS else ("", "")
            except KeyError:
                return "", ""

        columns = [f"joint {j}" for j in joints] or ["value"]
        head = ["FMI name", ("unit", "", "text")] + columns + [("meaning", "", "text")]
        rows = []
        for base, values in grid.items():
            unit, desc = info(base)
            rows.append([(f"<code>{_e(base)}[i]</code>", None), (_e(unit), "text")] +
                        [(_e(_shown(values.get(j))), "num") for j in joints] + [(_e(desc), "text")])
        for key, value in scalars.items():
            unit, desc = info(key)
            rows.append([(f"<code>{_e(key)}</code>", None), (_e(unit), "text"), (_e(_shown(value)), "num")] +
                        [("", None)] * (len(columns) - 1) + [(_e(desc), "text")])
        parts.append(_table(head, rows))
        values = {"controller": {k: (float(v) if _is_number(v) else v) for k, v in flat.items()}}
        parts.append(_json_block(values, f"{label}: the {len(flat)} values as --start-values JSON"))
    return "".join(parts)


def _theorem1_section(theorem1) -> str:
    if theorem1 is None:
        return '<p class="muted">Not computed for this study.</p>'
    sets = {"": theorem1} if "P_norm" in theorem1 else dict(theorem1)
    parts = ["<p>Theorem 1 asks for an observer bandwidth \u03c9 \u2265 4 c \u2016P\u2016, c the Lipschitz "
             "constant of the friction model (20) and P the solution of A\u1d40P + PA = \u2212I; the table "
             "compares it with each joint's final bandwidth \u03c9T.</p>"]
    for label, d in sets.items():
        if label:
            parts.append(f"<h3>{_e(_controller_label(label))}</h3>")
        ok = list(d.get("satisfied", ()))
        met = sum(bool(v) for v in ok)
        parts.append(f'<p>\u2016P\u2016 = <span class="num">{_e(_number(d.get("P_norm"), "{:.4f}"))}</span>; '
                     f"the condition is met on {met} of {len(ok)} joints.</p>")
        rows = []
        for j, (c, b, w, s) in enumerate(zip(d.get("c", ()), d.get("bound", ()), d.get("omegaT", ()), ok)):
            rows.append([(str(j + 1), None), (_e(_number(c, "{:.4g}")), None), (_e(_number(b, "{:.4g}")), None),
                         (_e(_number(w, "{:.4g}")), None), ("met" if s else "not met", "good" if s else "bad")])
        parts.append(_table(["joint", "c", ("4 c \u2016P\u2016", "rad/s"), ("\u03c9T", "rad/s"),
                             "condition"], rows))
        if d.get("note"):
            parts.append(f'<p class="muted">{_e(d["note"])}</p>')
    return "".join(parts)


#: The per-joint margins of :func:`pcvg_fmu.analysis.margins.study_margins`: (key, header, unit, format).
_MARGIN_COLUMNS = (("delay_margin_ms", "delay margin", "ms", "{:.3g}"),
                   ("delay_margin_samples", "delay margin", "samples", "{:.3g}"),
                   ("small_signal_delay_margin_ms", "small-signal delay margin", "ms", "{:.3g}"),
                   ("gain_margin_down", "gain margin K from", "", "{:.3g}"),
                   ("gain_margin_up", "gain margin K to", "", "{:.3g}"),
                   ("spectral_radius", "spectral radius at design", "", "{:.4f}"))
_PARALLEL_MASTER = "parallel (Jacobi) master"


def _margins_tables(data: Mapping) -> str | None:
    """The margins of every controller as two tables (per joint; one step of a parallel master), or None when
    ``data`` is not shaped like :func:`~pcvg_fmu.analysis.margins.study_margins`' (then a generic view)."""
    if not data or not all(isinstance(v, Mapping) for v in data.values()):
        return None
    known = {c[0] for c in _MARGIN_COLUMNS}
    rows, verdicts = [], []
    for kind, entry in data.items():
        label = _e(_controller_label(kind))
        if set(entry) == {"not computed"}:
            verdicts.append([(label, None), (_e(f"not computed: {entry['not computed']}"), "text")])
            continue
        joints = {k: v for k, v in entry.items() if k != _PARALLEL_MASTER}
        if not joints or not all(isinstance(v, Mapping) and set(v) <= known for v in joints.values()):
            return None
        for joint, values in joints.items():
            rows.append([(label, None), (_e(str(joint).removeprefix("joint ")), None)]
                        + [(_e(_number(values.get(key), fmt)), None) for key, _, _, fmt in _MARGIN_COLUMNS])
        verdict = entry.get(_PARALLEL_MASTER)
        if isinstance(verdict, str):
            verdicts.append([(label, None), (_e(verdict), "bad" if verdict.startswith("warning") else "good")])
    out = []
    if rows:
        out.append(_table(["controller", "joint"] + [(h, u) for _, h, u, _ in _MARGIN_COLUMNS], rows,
                          "Delay and gain margins per joint"))
    if verdicts:
        out.append(_table(["controller", "one communication step of delay (a parallel master)"], verdicts))
    return "".join(out)


def _margins_section(margins) -> str:
    if margins is None:
        return ('<p class="muted">Not computed: this study does not compute stability margins (no margins were '
                "given to the report).</p>")
    parts = []
    data = margins
    if isinstance(margins, Mapping) and isinstance(margins.get("note"), str):
        parts.append(f"<p>{_e(margins['note'])}</p>")
        data = {k: v for k, v in margins.items() if k != "note"}
    tables = _margins_tables(data) if isinstance(data, Mapping) else None
    if tables is not None:
        parts.append(tables)
    elif isinstance(data, Mapping) and data and all(isinstance(v, Mapping) for v in data.values()) and \
            not all(all(_is_scalar(x) or _short_list(x) for x in v.values()) for v in data.values()):
        for key, value in data.items():           # one table per controller (or per case)
            parts.append(f"<h3>{_e(_controller_label(key))}</h3>")
            parts.append(_data_html(value))
    else:
        parts.append(_data_html(data))
    return "".join(parts)


# --------------------------------------------------------------------------- the page
def render_report(title, metrics, figures, params=None, theorem1=None, margins=None, animation=None,
                  command=None, folder=".") -> str:
    """The page of :func:`write_report` as a string (nothing is written)."""
    from . import __version__

    folder = Path(folder)
    if not isinstance(metrics, Mapping):
        raise TypeError(f"metrics: expected the mapping of metrics.json, got {type(metrics).__name__}")
    if params is not None and not isinstance(params, Mapping):
        raise TypeError(f"params: expected {{controller: parameters}}, got {type(params).__name__}")
    if theorem1 is not None and not isinstance(theorem1, Mapping):
        raise TypeError(f"theorem1: expected a theorem1_diagnostic dict (or {{label: dict}}), "
                        f"got {type(theorem1).__name__}")
    figs = _in_figure_order(_pairs(figures, folder))
    anims = _pairs(animation, folder)
    taken: set = set()
    toc: list[tuple[int, str, str]] = []

    def add_toc(text, level=1):
        ident = _slug(text, taken)
        toc.append((level, ident, str(text)))
        return ident

    sections = []

    def section(heading, body_fn):
        ident = add_toc(heading)
        body = body_fn()                       # subsections register themselves after their section
        sections.append(f'<section><h2 id="{ident}">{_e(heading)}</h2>{body}</section>')

    def figures_body(items, empty):
        if not items:
            return f'<p class="muted">{_e(empty)}</p>'
        return "".join(_figure(path, caption, add_toc(caption, level=2)) for path, caption in items)

    if anims:
        section("Animation", lambda: figures_body(anims, ""))
    section("Figures", lambda: figures_body(figs, "This study wrote no figures."))
    section("Metrics", lambda: _metrics_section(metrics, add_toc, bool(params)))
    section("Parameters", lambda: _params_section(params, add_toc) if params else
            '<p class="muted">Not given.</p>')
    section("Theorem 1", lambda: _theorem1_section(theorem1))
    section("Margins", lambda: _margins_section(margins))

    nav = ['<nav class="toc" aria-label="Contents"><strong>Contents</strong><ol>']
    open_sub = False
    for level, ident, text in toc:
        if level == 1:
            if open_sub:
                nav.append("</ol></li>")
                open_sub = False
            elif len(nav) > 1:
                nav.append("</li>")
            nav.append(f'<li><a href="#{ident}">{_e(text)}</a>')
        else:
            if not open_sub:
                nav.append("<ol>")
                open_sub = True
            nav.append(f'<li><a href="#{ident}">{_e(text)}</a></li>')
    nav.append("</ol></li>" if open_sub else "</li>")
    nav.append("</ol></nav>")

    cmd = command if command is None or isinstance(command, str) else shlex.join(str(c) for c in command)
    facts = [("study", metrics.get("scenario")), ("engine", metrics.get("engine")), ("command", cmd),
             ("written", time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())), ("pcvg-fmu", __version__)]
    dl = "".join(f"<dt>{_e(k)}</dt><dd>{f'<code>{_e(v)}</code>' if k == 'command' else _e(v)}</dd>"
                 for k, v in facts if v not in (None, ""))
    return ("<!DOCTYPE html>\n"
            '<html lang="en"><head><meta charset="utf-8">'
            f'<meta http-equiv="Content-Security-Policy" content="{_e(CONTENT_SECURITY_POLICY)}">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            '<meta name="generator" content="pcvg-fmu">'
            f"<title>{_e(title)}</title><style>{_STYLE}</style></head>\n<body><main>"
            f"<header><h1>{_e(title)}</h1>"
            '<p class="muted">PPC-VGFESO (Chen et al., Symmetry 2024, 16(4), 423) with the paper\'s ADRC and PID '
            "baselines, as FMI co-simulation FMUs.</p>"
            f'<dl class="facts">{dl}</dl></header>\n'
            + "".join(nav) + "\n" + "\n".join(sections) + "\n</main></body></html>\n")


def write_report(folder, title, metrics, figures, params=None, theorem1=None, margins=None, animation=None,
                 command=None) -> Path:
    """Write ``folder/report.html``, one self-contained page of a study's results; returns its path.

    Parameters
    ----------
    folder : path
        The result folder (inside a :func:`pcvg_fmu.io.result_folder` block:
        its ``path``, so that the manifest lists the report).
    title : str
        The page's heading.
    metrics : mapping
        The content of ``metrics.json``: ``{"controllers": {name: {"joints":
        [...]}}}`` (Section 4) or ``{"cases": {"caseN": {...}}}`` (Elfin3);
        every other entry is shown too, and the whole file in a collapsed block.
    figures : iterable
        Image files (PNG, GIF, JPEG), each a path or a ``(path, caption)``
        pair; relative paths are taken in ``folder``.  The caption defaults to
        the file name (``fig2_errors_in_funnel.png`` -> "Figure 2: errors in funnel").
        ``figN_...`` files are shown in the order of N, then the others as given.
    params : mapping, optional
        ``{controller: parameters}``: a parameter dataclass (shown through
        :func:`pcvg_fmu.core.params.flat_params`) or a flat ``{FMI name: value}``.
    theorem1 : mapping, optional
        :func:`pcvg_fmu.analysis.theorem1.theorem1_diagnostic`'s dict, or
        ``{label: dict}`` for several parameter sets.
    margins : optional
        Stability margins as JSON-like data (a mapping per controller, ...);
        ``None``: the section says "not computed".
    animation : path or (path, caption), optional
        A GIF (:func:`pcvg_fmu.animation.elfin_animation`), shown first.
    command : str or sequence of str, optional
        The command line that made the results.

    Raises
    ------
    FileNotFoundError
        A figure or the animation does not exist.
    ValueError
        A figure is not an image of :data:`IMAGE_TYPES` (the message names it).
    """
    from .io import atomic_open

    folder = Path(folder)
    page = render_report(title, metrics, figures, params, theorem1, margins, animation, command, folder)
    path = folder / REPORT_NAME
    with atomic_open(path) as fh:
        fh.write(page)
    return path
