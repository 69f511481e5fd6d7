"""results/<study>/report.html: one self-contained page, checked as a file and in a real headless browser;
the Elfin3 animation as a GIF."""
import base64
import html
import io
import json
import os
import re
import shutil
import subprocess
import time
from html.parser import HTMLParser

import numpy as np
import pytest

from pcvg_fmu.report import CONTENT_SECURITY_POLICY, REPORT_NAME, write_report

#: Browsers tried, in this order; the Chromium family is driven over the DevTools protocol, Firefox
#: through a screenshot of a probe copy of the page.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FIREFOX_NAMES = ("firefox", "firefox-esr")
#: Seconds a browser gets to start, load the page and answer.
BROWSER_TIMEOUT = 60.0
MIME = {"image/png": "PNG", "image/gif": "GIF"}


# ------------------------------------------------------------------ a small fake study
def _metrics():
    joint = {"max_abs_error_0_0.5": 0.5, "max_abs_error_0.5_3": 0.003379, "max_abs_error_3_10": 0.0003278,
             "rms_error_1_10": 1.93e-05, "fraction_inside_bounds": 1.0, "first_violation_time": None,
             "max_abs_torque": 197.3, "fraction_saturated": 0.0, "peak_abs_x3_hat_0_0.5": 37.08}
    bad = dict(joint, fraction_inside_bounds=0.536, first_violation_time=0.927, max_abs_torque=300.0)
    bad["peak_abs_x3_hat_0_0.5"] = None
    return {"scenario": "fake-study", "engine": "python",
            "controllers": {"ppc_vgfeso": {"joints": [joint, joint]}, "pid": {"joints": [bad, bad]}},
            "observer_comparison": {"note": "x3_hat peaks <0.5 s>", "vgfeso_peak_abs_x3_hat_0_0.5": [37.08, 29.22]}}


def _png(path, color):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2.0, 1.5))
    ax.plot([0, 1, 2], [0, 1, 0], color=color)
    fig.savefig(path, dpi=40)
    plt.close(fig)
    return path


def _gif(path, frames=3):
    from PIL import Image

    images = [Image.new("RGB", (24, 16), (40 * k, 100, 200)) for k in range(frames)]
    images[0].save(path, save_all=True, append_images=images[1:], duration=100, loop=0)
    return path


@pytest.fixture(scope="module")
def fake_study(tmp_path_factory):
    """(folder, report path, the figures): a folder with two tiny PNGs and a GIF, and its report."""
    from pcvg_fmu.analysis.theorem1 import theorem1_diagnostic
    from pcvg_fmu.core.params import paper_pid_params, paper_ppc_params

    folder = tmp_path_factory.mktemp("fake-study")
    figs = [_png(folder / "fig2_errors_in_funnel.png", "tab:red"), _png(folder / "fig4_torques.png", "tab:blue")]
    gif = _gif(folder / "anim.gif")
    (folder / "metrics.json").write_text(json.dumps(_metrics()))
    before = sorted(p.name for p in folder.iterdir())
    ppc = paper_ppc_params()
    report = write_report(folder, "Fake study <Section 4> & co", _metrics(), [figs[0], (figs[1].name, "Torques")],
                          params={"ppc_vgfeso": ppc, "pid": paper_pid_params(), "mine": {"gain[1]": 2.5, "h": 1e-3}},
                          theorem1=theorem1_diagnostic(ppc), margins=None, animation=(gif, "the arm"),
                          command=["pcvg", "reproduce", "fake study"])
    return folder, report, before, figs + [gif]


class _Page(HTMLParser):
    """Every tag with its attributes, and the text."""

    def __init__(self):
        super().__init__()
        self.tags, self.text = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


def _parse(html_text):
    page = _Page()
    page.feed(html_text)
    return page


# ------------------------------------------------------------------ the file
def test_the_report_is_one_file_with_every_image_embedded(fake_study):
    from PIL import Image

    folder, report, before, images = fake_study
    assert report == folder / REPORT_NAME
    assert sorted(p.name for p in folder.iterdir()) == sorted(before + [REPORT_NAME])   # no temporary left
    text = report.read_text(encoding="utf-8")
    page = _parse(text)
    imgs = [a for t, a in page.tags if t == "img"]
    assert len(imgs) == len(images) == 3
    for attrs in imgs:
        head, _, b64 = attrs["src"].partition(",")
        mime = head.removeprefix("data:").removesuffix(";base64")
        assert head.startswith("data:") and head.endswith(";base64") and mime in MIME, head
        raw = base64.b64decode(b64, validate=True)
        with Image.open(io.BytesIO(raw)) as im:
            assert im.format == MIME[mime]
            assert im.size == (int(attrs["width"]), int(attrs["height"]))
            im.verify()
        assert attrs["alt"]
    assert sorted(base64.b64decode(a["src"].partition(",")[2]) for a in imgs) == sorted(p.read_bytes() for p in images)


def test_the_report_refers_to_nothing_outside_itself(fake_study):
    _, report, _, _ = fake_study
    text = report.read_text(encoding="utf-8")
    assert "http://" not in text and "https://" not in text
    page = _parse(text)
    for tag, attrs in page.tags:
        for name in ("src", "href", "srcset", "action", "poster", "data"):
            value = attrs.get(name)
            if value is not None:
                assert value.startswith("data:") or value.startswith("#"), (tag, name, value[:60])
        assert tag not in ("script", "link", "iframe", "object", "embed", "base"), tag
    csp = [a for t, a in page.tags if t == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert csp and csp[0]["content"] == CONTENT_SECURITY_POLICY
    ids = {a["id"] for _, a in page.tags if "id" in a}
    links = [a["href"][1:] for t, a in page.tags if t == "a" and a.get("href", "").startswith("#")]
    assert len(links) >= 10 and set(links) <= ids                       # the table of contents resolves


def test_metrics_parameters_theorem1_and_margins_are_on_the_page(fake_study):
    from pcvg_fmu.core.params import flat_params, paper_ppc_params

    _, report, _, _ = fake_study
    raw = report.read_text(encoding="utf-8")
    text = " ".join(_parse(raw).text)
    for heading in ("Contents", "Animation", "Figures", "Metrics", "Parameters", "Theorem 1", "Margins"):
        assert heading in text
    # metrics: the table's headers and values, the bad fractions marked, the other entries, the raw file
    for cell in ("max |e| 0.5\u20133 s", "RMS e 1\u201310 s", "inside bounds", "PPC-VGFESO", "PID", "0.003379",
                 "1.93e-05", "100.0 %", "53.6 %", "0.927", "197.3", "37.08, 29.22", "x3_hat peaks <0.5 s>"):
        assert cell in text, cell
    assert raw.count('<td class="bad">53.6 %</td>') == 2
    assert "metrics.json, as written" in text and '"max_abs_error_0.5_3": 0.003379' in html.unescape(raw)
    # parameters: every FMI name and value of the PPC-VGFESO, exactly, in the --start-values block
    flat = flat_params(paper_ppc_params())
    blocks = [json.loads(html.unescape(b.split(">", 1)[1])) for b in raw.split("<pre")[1:]
              for b in [b.split("</pre>")[0]] if "&quot;controller&quot;" in b]
    assert {"controller": flat} in blocks
    assert {"controller": {"gain[1]": 2.5, "h": 0.001}} in blocks
    for cell in ("k2[i]", "friction_g6[i]", "sample_period", "control gain k2 (eq. 26)", "rad/s", "Torques"):
        assert cell in text, cell
    # Theorem 1 and margins
    assert "4 c \u2016P\u2016" in text and "not met" in text and "met on 0 of 2 joints" in text
    assert "Not computed" in text.split("Margins")[-1]
    # the command, escaped like every text
    assert "pcvg reproduce 'fake study'" in text
    assert "<title>Fake study &lt;Section 4&gt; &amp; co</title>" in raw


def test_every_text_is_escaped(tmp_path):
    evil = "<script>alert(1)</script>"
    metrics = {"scenario": evil, "controllers": {evil: {"joints": [{evil: 1.0}]}}, evil: {evil: evil}}
    report = write_report(tmp_path, evil, metrics, [], params={evil: {f"{evil}[1]": 1.0}},
                          margins={evil: {"phase_margin_deg": 45.0}}, command=evil)
    raw = report.read_text(encoding="utf-8")
    assert "<script" not in raw.lower() and "&lt;script&gt;" in raw
    assert not [t for t, _ in _parse(raw).tags if t == "script"]


def test_given_margins_are_tabulated(tmp_path):
    report = write_report(tmp_path, "m", _metrics(), [], margins={
        "note": "loop broken at the plant input", "ppc_vgfeso": {"gain_margin_db": 12.25, "phase_margin_deg": 45.5}})
    text = " ".join(_parse(report.read_text(encoding="utf-8")).text).split("Margins")[-1]
    assert "Not computed" not in text
    for cell in ("loop broken at the plant input", "gain_margin_db", "PPC-VGFESO", "12.25", "45.5"):
        assert cell in text, cell


def test_a_studys_margins_are_one_table_of_numbers(tmp_path):
    from pcvg_fmu.analysis.margins import study_margins
    from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

    report = write_report(tmp_path, "m", _metrics(), [], margins=study_margins(PaperTwoLinkCase().controller_params()))
    raw = report.read_text(encoding="utf-8").split('id="margins"')[-1]
    cells = [html.unescape(c) for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", raw)]
    assert "delay margin<span class=\"unit\">ms</span>" in cells and "spectral radius at design" in cells
    assert not [c for c in cells if " = " in c and not c.startswith("warning")], "a key = value cell"
    assert raw.count("<tr><th>PPC-VGFESO</th><td>") == 2 and "0.394" in cells and "13.4" in cells
    assert re.search(r'<td class="bad">warning: the delay margin of joint 2', raw)


def test_figures_are_in_figure_order_with_their_captions(tmp_path):
    names = ["fig2_errors_in_funnel.png", "fig4_torques.png", "fig3_observer_errors.png", "extra.png"]
    figures = [(_png(tmp_path / n, "k"), f"caption of {n}") if n != "extra.png" else _png(tmp_path / n, "k")
               for n in names]
    raw = write_report(tmp_path, "f", _metrics(), figures).read_text(encoding="utf-8")
    captions = [html.unescape(c) for c in re.findall(r"<figcaption>(.*?) <span", raw)]
    assert captions == ["caption of fig2_errors_in_funnel.png", "caption of fig3_observer_errors.png",
                        "caption of fig4_torques.png", "extra"]


def test_the_paper_studys_figures_have_real_captions():
    from pcvg_fmu.plots import CAPTIONS

    for name in ("fig2_errors_in_funnel.png", "fig3_observer_errors.png", "fig4_torques.png"):
        assert CAPTIONS[name].startswith(f"Figure {name[3]}: ") and len(CAPTIONS[name]) > 40


def test_a_figure_that_is_not_an_image_is_named(tmp_path):
    bad = tmp_path / "fig9_broken.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(ValueError, match=r"fig9_broken\.png: not a readable image"):
        write_report(tmp_path, "t", _metrics(), [bad])
    assert not (tmp_path / REPORT_NAME).exists()
    with pytest.raises(FileNotFoundError):
        write_report(tmp_path, "t", _metrics(), ["fig_missing.png"])


def test_the_report_of_a_result_folder_is_in_its_manifest(tmp_path):
    from pcvg_fmu.io import MANIFEST, result_folder, verify_result_folder

    target = tmp_path / "study"
    with result_folder(target, command=["pcvg", "demo"]) as folder:
        fig = _png(folder.path / "fig2_errors_in_funnel.png", "k")
        write_report(folder.path, "demo", _metrics(), [fig], command=folder.command)
    manifest = json.loads((target / MANIFEST).read_text())
    assert REPORT_NAME in {f["name"] for f in manifest["files"]}
    assert verify_result_folder(target) == []


# ------------------------------------------------------------------ a real browser
def _find(names):
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


class _DevTools:
    """The Chrome DevTools protocol over --remote-debugging-pipe (fd 3 in, fd 4 out; messages end in NUL)."""

    def __init__(self, exe, profile):
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def fds():                                   # the child's fd 3 reads commands, fd 4 writes answers
            import fcntl

            high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_browser_r, from_browser_w)]
            for fd, target in zip(high, (3, 4)):     # via fds >= 10: neither clobbers the other, both inheritable
                os.dup2(fd, target)

        args = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
                "--no-default-browser-check", "--disable-extensions", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--mute-audio", "--remote-debugging-pipe",
                f"--user-data-dir={profile}", "about:blank"]
        self.proc = subprocess.Popen(args, preexec_fn=fds, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, close_fds=False)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buf, self._next, self.events = b"", 0, []

    def _read(self, deadline):
        import select

        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("the browser did not answer in time")
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if ready:
                chunk = os.read(self._from_browser, 1 << 20)
                if not chunk:
                    raise EOFError(f"the browser closed its pipe (exit {self.proc.poll()})")
                self._buf += chunk
        msg, _, self._buf = self._buf.partition(b"\0")
        return json.loads(msg)

    def call(self, method, session=None, **params):
        self._next += 1
        msg = {"id": self._next, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        os.write(self._to_browser, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + BROWSER_TIMEOUT
        while True:
            answer = self._read(deadline)
            if answer.get("id") == self._next:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer.get("result", {})
            self.events.append(answer)

    def wait_for(self, method):
        deadline = time.monotonic() + BROWSER_TIMEOUT
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self._read(deadline))

    def close(self):
        try:
            self.call("Browser.close")
        except (OSError, EOFError, TimeoutError, RuntimeError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)


_IMAGES_JS = """Promise.all(Array.from(document.images).map(img => img.decode().then(
    () => ({ok: true, w: img.naturalWidth, h: img.naturalHeight, aw: img.width, complete: img.complete,
            type: img.currentSrc.slice(5, img.currentSrc.indexOf(';'))}),
    err => ({ok: false, error: String(err), src: img.currentSrc.slice(0, 40)}))))"""
_MISSING_JS = """Array.from(document.querySelectorAll('a[href^="#"]')).map(a => a.getAttribute('href').slice(1))
    .filter(id => !document.getElementById(id))"""


def _chromium_check(exe, page, profile):
    """What Chromium saw: the decoded images, the requests, the console's errors, the unresolved anchors."""
    dt = _DevTools(exe, profile)
    try:
        target = dt.call("Target.createTarget", url="about:blank")["targetId"]
        session = dt.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Network", "Log", "Runtime"):
            dt.call(f"{domain}.enable", session)
        dt.call("Page.navigate", session, url=page.as_uri())
        dt.wait_for("Page.loadEventFired")
        images = dt.call("Runtime.evaluate", session, expression=_IMAGES_JS, awaitPromise=True,
                         returnByValue=True)["result"]["value"]
        missing = dt.call("Runtime.evaluate", session, expression=_MISSING_JS, returnByValue=True)["result"]["value"]
        tables = dt.call("Runtime.evaluate", session, expression="document.querySelectorAll('table').length",
                         returnByValue=True)["result"]["value"]
    finally:
        dt.close()
    requests = [e["params"]["request"]["url"] for e in dt.events if e.get("method") == "Network.requestWillBeSent"]
    errors = [e["params"]["entry"] for e in dt.events if e.get("method") == "Log.entryAdded"
              and e["params"]["entry"].get("level") == "error"]
    errors += [e["params"] for e in dt.events if e.get("method") in ("Runtime.exceptionThrown",)]
    return images, requests, errors, missing, tables


def _firefox_check(exe, page, tmp_path):
    """Firefox has no DOM dump: a probe copy of the page (its policy also allowing the probe's inline script)
    checks at the load event that every image is decoded at its size and paints the verdict as the
    screenshot's top band: green, or red if one is not."""
    from PIL import Image

    probe = tmp_path / "probe.html"
    script = ("<script>window.addEventListener('load', () => {const imgs = Array.from(document.images);"
              "const ok = imgs.length > 0 && imgs.every(i => i.complete && i.naturalWidth > 0 && "
              "i.naturalWidth == i.getAttribute('width') && i.naturalHeight == i.getAttribute('height'));"
              "const b = document.createElement('div');"
              "b.style.cssText = 'position:fixed;top:0;left:0;width:100%;height:40px;z-index:9;background:' + "
              "(ok ? '#00ff00' : '#ff0000'); document.body.appendChild(b);});</script>")
    policy = html.escape(CONTENT_SECURITY_POLICY)    # as the page writes it in its <meta> attribute
    text = page.read_text(encoding="utf-8")
    assert policy in text
    text = text.replace(policy, html.escape(CONTENT_SECURITY_POLICY + "; script-src 'unsafe-inline'"))
    probe.write_text(text.replace("</body>", script + "</body>"), encoding="utf-8")
    shot, profile = tmp_path / "shot.png", tmp_path / "profile"
    profile.mkdir()                                  # Firefox waits forever on a --profile that does not exist
    subprocess.run([exe, "--headless", "--no-remote", "--profile", str(profile), "--window-size",
                    "1000,700", "--screenshot", str(shot), probe.as_uri()], timeout=BROWSER_TIMEOUT,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    with Image.open(shot) as im:
        return im.convert("RGB").getpixel((500, 20))


@pytest.mark.parametrize("family", ["chromium", "firefox"])
def test_a_headless_browser_decodes_every_image(family, fake_study, tmp_path):
    folder, report, _, images = fake_study
    names = CHROMIUM_NAMES if family == "chromium" else FIREFOX_NAMES
    exe = _find(names)
    if exe is None:
        pytest.skip(f"no {family} on PATH (looked for {', '.join(names)}); apt-get install -y "
                    f"{'chromium' if family == 'chromium' else 'firefox-esr'}")
    if family == "firefox":
        assert _firefox_check(exe, report, tmp_path) == (0, 255, 0)     # green: every image decoded
        return
    shown, requests, errors, missing, tables = _chromium_check(exe, report, tmp_path / "profile")
    assert len(shown) == len(images)
    for img in shown:
        assert img["ok"] and img["complete"] and img["w"] > 0 and img["h"] > 0, img
    assert sorted(i["type"] for i in shown) == ["image/gif", "image/png", "image/png"]
    assert all(u.startswith(("file:", "data:", "about:")) for u in requests), requests
    assert errors == [], errors                       # no resource blocked by the policy, nothing failed
    assert missing == [] and tables >= 5


# ------------------------------------------------------------------ the Elfin3 animation
def test_elfin_animation_is_a_gif_of_the_requested_frames(tmp_path):
    from PIL import Image

    from pcvg_fmu.animation import elfin_animation
    from pcvg_fmu.studies.elfin.cases import elfin_case
    from pcvg_fmu.studies.elfin.loop import run_case_python

    case = elfin_case(3)
    res = run_case_python(case, "pid", duration=0.5)
    gif = elfin_animation(res, case, tmp_path / "arm.gif", frames=12)
    assert gif == tmp_path / "arm.gif" and sorted(p.name for p in tmp_path.iterdir()) == ["arm.gif"]
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 12 and im.is_animated
        assert im.size == (864, 403)
    assert gif.stat().st_size < 2 * 1024 ** 2
    report = write_report(tmp_path, "Elfin3", {"cases": {}}, [], animation=gif)
    assert report.stat().st_size > gif.stat().st_size


def test_elfin_animation_refuses_what_it_cannot_draw(tmp_path):
    from pcvg_fmu.animation import elfin_animation
    from pcvg_fmu.simulation import ClosedLoopResult
    from pcvg_fmu.studies.elfin.cases import elfin_case

    t = np.arange(5) * 1e-3
    data = np.zeros(5, dtype=[("time", float)] + [(f"q[{j}]", float) for j in range(1, 7)])
    data["time"] = t
    res = ClosedLoopResult(data, "pid", 6, 1e-3)
    with pytest.raises(ValueError, match=r"lacks the columns x, y, z, x_d, y_d, z_d, q_ref\[1\]"):
        elfin_animation(res, elfin_case(3), tmp_path / "a.gif")
    with pytest.raises(ValueError, match="case 1 is a joint-space case"):
        elfin_animation(res, elfin_case(1), tmp_path / "a.gif")
    with pytest.raises(ValueError, match="frames = 1: must be an integer from 2 to 1000"):
        elfin_animation(res, elfin_case(3), tmp_path / "a.gif", frames=1)
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_the_default_animation_of_a_whole_square_stays_small(tmp_path):
    """The studies' GIF: the whole Case 3 square, the default 80 frames, well under 2 MB."""
    from PIL import Image

    from pcvg_fmu.animation import ANIMATION_FRAMES, elfin_animation
    from pcvg_fmu.studies.elfin.cases import elfin_case
    from pcvg_fmu.studies.elfin.loop import run_case_python

    case = elfin_case(3)
    gif = elfin_animation(run_case_python(case, "pid"), case, tmp_path / "arm.gif")
    with Image.open(gif) as im:
        assert im.n_frames == ANIMATION_FRAMES == 80
    assert gif.stat().st_size < 2 * 1024 ** 2


def test_nested_values_are_escaped_once(tmp_path):
    report = write_report(tmp_path, "t", {"extra": {"n": 1, "a": {"b": "x<y", "c": [1, 2]}}}, [])
    raw = report.read_text(encoding="utf-8")
    assert "b = x&lt;y; c = 1, 2" in raw and "&amp;lt;" not in raw
