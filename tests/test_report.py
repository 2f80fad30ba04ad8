"""lt-report and lt-check on a small real sweep (3 s runs), built once per module.

The last tests check the report as a person would: the HTML page rendered by headless
Chromium (a screenshot that is not blank, no image the browser cannot decode) and every
PDF page rendered by poppler's pdftoppm (no blank page, none under a quarter full but
the last of its section). ``scripts/setup_report_tools.sh`` installs both tools.
"""

import base64
import io
import itertools
import json
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from lt import store
from lt.config import compose, conf_dir
from lt.report.build import write_report
from lt.report.claims import load_claims
from lt.stages import check, report
from lt.stages.run import run

REPO = Path(__file__).resolve().parent.parent
NOTES = REPO.parent / "shared" / "PAPER_NOTES.md"
MARKUP = "<script>alert(1)</script>"


def _grid(results_dir):
    """The reduced grid that conf/thresholds_ci.yaml is measured on (keep the two in step).

    The thresholds were measured with ideal sensing, the exact model and physical limits
    ignored, so the grid runs under those settings.
    """
    common = ["task.duration=3", "metrics.transient_s=1.5", "sensing=ideal", "mismatch=none", "sim.limits=ignore",
              f"results_dir={results_dir}"]
    jobs = [[f"robot={r}", f"ctrl={c}", f"task={t}", f"disturbance={d}"]
            for r, c, t, d in itertools.product(["3sps", "6pus"], ["smc", "fpd", "ctc"],
                                                ["regulation_scaled", "tracking_scaled"], ["none", "floor_5hz"])]
    jobs += [["robot=6pus", f"ctrl={c}", "task=circle", "disturbance=floor_5hz"] for c in ("fpd", "ctc")]
    jobs.append(["robot=6pus", "ctrl=pid", "task=regulation", "disturbance=none"])
    return [j + common for j in jobs]


def _inject_markup(results_dir):
    """A run row (no timeseries) whose message and a config string carry markup."""
    runs = store.load_runs(results_dir)
    row = runs[(runs.robot == "3sps") & (runs.task == "regulation_scaled") & (runs.ctrl == "smc")
               & (runs.disturbance == "none")].iloc[0].to_dict()
    cfg = json.loads(row["config_json"])
    cfg["task"]["label"] = MARKUP
    row.update(run_id="f" * 16, ctrl="pid", status="diverged", message=f"stopped {MARKUP}",
               config_json=json.dumps(cfg, sort_keys=True))
    store.write_run(results_dir, row.pop("run_id"), row, None)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    results = tmp_path_factory.mktemp("sweep") / "ci"
    for overrides in _grid(results):
        run(compose(overrides))
    return results


@pytest.fixture(scope="module")
def built(sweep, tmp_path_factory):
    results = tmp_path_factory.mktemp("marked") / "ci_marked"
    shutil.copytree(sweep, results)
    _inject_markup(results)
    out = tmp_path_factory.mktemp("report")
    outputs = write_report(results, out, n_jobs=2)
    return results, out, outputs


class _Checker(HTMLParser):
    VOID = {"meta", "img", "br", "hr", "link", "input", "col", "area", "base", "source", "wbr"}

    def __init__(self):
        super().__init__()
        self.stack, self.errors, self.images, self.tables = [], [], [], []
        self._cell = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if tag == "table":
            self.tables.append({"id": attrs.get("id"), "rows": []})
        if tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
        if tag in ("td", "th"):
            self._cell = []
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"unbalanced </{tag}> (open: {self.stack[-3:]})")
            return
        self.stack.pop()
        if tag in ("td", "th") and self.tables and self._cell is not None:
            self.tables[-1]["rows"][-1].append("".join(self._cell))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


@pytest.fixture(scope="module")
def page(built):
    _, out, _ = built
    text = (out / "report.html").read_text(encoding="utf-8")
    parser = _Checker()
    parser.feed(text)
    parser.close()
    return text, parser


def test_html_balanced_and_offline(page):
    text, parser = page
    assert not parser.errors, parser.errors[:5]
    assert parser.stack == [], parser.stack
    assert "Laser-tracker parallel robots" in text
    # Nothing fetched from a network: no external scripts, styles, fonts or images.
    assert not re.search(r'(src|href)="(https?:)?//', text)
    assert "@import" not in text and "url(http" not in text


def test_every_image_decodes(page, built):
    _, parser = page
    _, out, _ = built
    assert len(parser.images) >= 10
    for src in parser.images:
        if src.startswith("data:"):
            head, data = src.split(",", 1)
            raw = base64.b64decode(data)
            assert raw, head
            with Image.open(io.BytesIO(raw)) as im:
                assert im.size[0] > 0 and im.size[1] > 0
        else:
            path = out / src
            assert path.is_file() and path.stat().st_size > 0, src


def test_comparison_numbers_match_parquet(page, sweep):
    _, parser = page
    runs = store.load_runs(sweep)
    table = next(t for t in parser.tables if t["id"] == "compare-3sps-tracking_scaled")
    header, body = table["rows"][0], table["rows"][1:]
    col = header.index("miss RMS (mm)")
    rmse = header.index("RMSE phi (mrad)")
    ctrl, dist, rid = header.index("controller"), header.index("disturbance"), header.index("run (id)")
    body = [cells for cells in body if cells[rid] != "f" * 8]  # less the injected run (not in the sweep)
    assert len(body) == 6
    for cells in body:
        row = runs[(runs.robot == "3sps") & (runs.task == "tracking_scaled") & (runs.ctrl == cells[ctrl])
                   & (runs.disturbance == cells[dist])].iloc[0]
        for shown, stored in ((cells[col], row["miss_rms_mm"]), (cells[rmse], row["rmse_phi"] * 1e3)):
            # A run that stopped before the transient ended has no value after it: "n/a".
            if shown == "n/a":
                assert not np.isfinite(stored)
            else:
                assert float(shown) == pytest.approx(stored, rel=5e-3)


def _notes_claim_rows():
    text = NOTES.read_text()
    section = text[text.index("## What the paper reports"):]
    rows = [line for line in section.splitlines() if line.startswith("|")]
    return rows[2:]  # less the header and the |---| line


def test_claims_table_one_row_per_claim(page):
    _, parser = page
    table = next(t for t in parser.tables if t["id"] == "claims")
    body = table["rows"][1:]
    expected = len(_notes_claim_rows()) if NOTES.is_file() else len(load_claims()[0])
    assert len(body) == expected
    assert len(load_claims()[0]) == expected
    verdicts = {cells[table["rows"][0].index("printed task: verdict")] for cells in body}
    assert verdicts <= {"agree", "disagree", "not comparable"}
    # The CI grid has no printed regulation/tracking for the wrist: those claims can't be compared.
    assert "not comparable" in verdicts


@pytest.mark.skipif(not NOTES.is_file(), reason="../shared/PAPER_NOTES.md is not beside the repository")
def test_claims_quote_the_paper_verbatim():
    notes = [line.split("|")[4].strip() for line in _notes_claim_rows()]
    assert [c.paper for c in load_claims()[0]] == notes


def test_markup_from_data_is_escaped(page):
    text, _ = page
    assert MARKUP not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    # Only the report's own inline sorting script.
    assert text.count("<script>") == 1


def test_pdf_page_count(built):
    _, out, _ = built
    raw = (out / "report.pdf").read_bytes()
    assert raw.startswith(b"%PDF")
    pages = len(re.findall(rb"/Type\s*/Page[^s]", raw))
    assert pages >= 20


def _tool(*names):
    """A render tool's path; a missing tool fails (CI installs it) unless LT_SKIP_RENDER_CHECKS=1."""
    for name in names:
        found = shutil.which(name)
        if found:
            return found
    if os.environ.get("LT_SKIP_RENDER_CHECKS") == "1":
        pytest.skip(f"{names[0]} absent and LT_SKIP_RENDER_CHECKS=1")
    pytest.fail(f"{names[0]} is not installed: run scripts/setup_report_tools.sh (Debian: chromium, poppler-utils)")


def _chromium_args(tmp_path):
    return ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
            f"--user-data-dir={tmp_path / 'profile'}"]


def test_renders_in_headless_chromium(built, tmp_path):
    _, out, _ = built
    chromium = _tool("chromium", "chromium-browser")
    proc = subprocess.run([chromium, *_chromium_args(tmp_path), "--enable-logging=stderr", "--v=0", "--dump-dom",
                           (out / "report.html").resolve().as_uri()], capture_output=True, text=True, timeout=180,
                          check=False)
    assert "Laser-tracker parallel robots" in proc.stdout
    bad = [line for line in proc.stderr.splitlines() if "Uncaught" in line or "CONSOLE" in line and "error" in line.lower()]
    assert not bad, bad


def test_browser_decodes_every_image(built, tmp_path):
    # The browser's own verdict: an image it cannot decode has naturalWidth 0.
    _, out, _ = built
    chromium = _tool("chromium", "chromium-browser")
    probe = ("<script>window.addEventListener('load',function(){var im=document.images,bad=0;"
             "for(var i=0;i<im.length;i++){if(!im[i].complete||im[i].naturalWidth===0){bad++;}}"
             "document.body.setAttribute('data-images',im.length+' '+bad);});</script>")
    page = tmp_path / "probe.html"
    page.write_text((out / "report.html").read_text(encoding="utf-8").replace("</body>", probe + "</body>"),
                    encoding="utf-8")
    proc = subprocess.run([chromium, *_chromium_args(tmp_path), "--virtual-time-budget=20000", "--dump-dom",
                           page.resolve().as_uri()], capture_output=True, text=True, timeout=180, check=False)
    found = re.search(r'data-images="(\d+) (\d+)"', proc.stdout)
    assert found, proc.stderr[-2000:]
    total, broken = map(int, found.groups())
    assert total >= 10 and broken == 0, (total, broken)


def _ink(path) -> tuple[float, float]:
    """(share of non-white pixels, lowest inked row as a share of the height) of a page image."""
    with Image.open(path) as im:
        grey = np.asarray(im.convert("L"), float)
    ink = grey < 235
    rows = np.flatnonzero(ink.any(axis=1))
    return float(ink.mean()), (float(rows.max() + 1) / grey.shape[0] if rows.size else 0.0)


def test_html_screenshot_is_not_blank(built, tmp_path):
    _, out, _ = built
    chromium = _tool("chromium", "chromium-browser")
    shot = tmp_path / "shot.png"
    subprocess.run([chromium, *_chromium_args(tmp_path), "--window-size=1280,2400", f"--screenshot={shot}",
                    "--virtual-time-budget=20000", (out / "report.html").resolve().as_uri()], capture_output=True,
                   timeout=180, check=False)
    assert shot.is_file()
    share, lowest = _ink(shot)
    # The first screen holds the title, the answer's paragraphs and the first table.
    assert share > 0.03 and lowest > 0.5, (share, lowest)


@pytest.fixture(scope="module")
def pdf_pages(built, tmp_path_factory):
    """Every PDF page as a PNG (pdftoppm) with its footer's section (pdftotext)."""
    _, out, outputs = built
    pdftoppm, pdftotext = _tool("pdftoppm"), _tool("pdftotext")
    folder = tmp_path_factory.mktemp("pages")
    subprocess.run([pdftoppm, "-r", "40", "-png", str(out / "report.pdf"), str(folder / "p")], check=True,
                   timeout=300)
    images = sorted(folder.glob("p-*.png"))
    sections = []
    for k in range(1, len(images) + 1):
        text = subprocess.run([pdftotext, "-f", str(k), "-l", str(k), "-layout", str(out / "report.pdf"), "-"],
                              capture_output=True, text=True, check=True).stdout
        footer = [line for line in text.splitlines() if "page " in line and " - " in line]
        sections.append(footer[-1].split(" - ")[1].strip() if footer else "")
    return images, sections, outputs


def test_no_blank_pdf_page(pdf_pages):
    images, _, outputs = pdf_pages
    assert len(images) == len(outputs.pages)
    for path in images:
        share, lowest = _ink(path)
        assert share > 0.004 and lowest > 0.15, f"{path.name}: near-blank (ink {share:.4f}, to {lowest:.2f})"


def test_no_page_under_a_quarter_full(pdf_pages):
    images, sections, _ = pdf_pages
    for k, path in enumerate(images):
        last_of_section = k + 1 == len(images) or sections[k + 1] != sections[k]
        if last_of_section:
            continue
        _, lowest = _ink(path)
        # The footer sits at the bottom: measure the content above it (top margin 6 %, footer 4 %).
        with Image.open(path) as im:
            grey = np.asarray(im.convert("L"), float)[: int(0.9 * im.height)]
        rows = np.flatnonzero((grey < 235).any(axis=1))
        fill = (rows.max() / grey.shape[0] - 0.06) / 0.85 if rows.size else 0.0
        assert fill >= 0.25, f"page {k + 1} ({sections[k]}) is {fill:.0%} full and not its section's last"


def test_every_figure_has_axis_labels(built):
    _, _, outputs = built
    assert len(outputs.figures) >= 10
    for name, axes in outputs.figures:
        assert axes, f"figure {name} records no axes"
        for ax in axes:
            assert ax.xlabel.strip() and ax.ylabel.strip(), f"figure {name}, axes {ax.title!r}: no axis label"


def test_answer_on_page_one(built):
    _, out, _ = built
    text = subprocess.run([_tool("pdftotext"), "-f", "1", "-l", "1", str(out / "report.pdf"), "-"],
                          capture_output=True, text=True, check=True).stdout
    flat = " ".join(text.split())
    for phrase in ("Use the ", "Can either robot be a tracker", "How robust", "What limits performance"):
        assert phrase in flat, phrase
    # The CI grid has no verdict or robustness stage: the page says what is missing.
    assert "verdict table" in flat and "absent" in flat


def test_animation_saved_and_readable(built):
    _, out, outputs = built
    gifs = [p for p in outputs.animations if p.suffix == ".gif"]
    assert {p.name for p in gifs} == {"animation-3sps.gif", "animation-6pus.gif"}
    for path in gifs:
        with Image.open(path) as im:
            assert im.size[0] >= 800 and im.n_frames >= 60
    if shutil.which("ffmpeg"):
        assert {p.name for p in outputs.animations if p.suffix == ".mp4"} == {"animation-3sps.mp4",
                                                                              "animation-6pus.mp4"}


def test_numeric_columns_name_their_unit(page):
    _, parser = page
    number = re.compile(r"^\s*(-?[\d.]+(e[-+]?\d+)?|n/a|-|never|inf)\s*\*?\s*$")
    for table in parser.tables:
        header, body = table["rows"][0], table["rows"][1:]
        for j, name in enumerate(header):
            cells = [r[j] for r in body if j < len(r)]
            if cells and all(number.match(c) for c in cells) and any(re.search(r"\d", c) for c in cells):
                assert "(" in name and ")" in name, f"table {table['id']}: column {name!r} has numbers but no unit"


def test_claims_headline_counts_both_task_sets(page):
    text, _ = page
    assert "On the tasks as printed:" in text
    assert "On the in-workspace variants" in text


def test_partial_sweep_lists_missing(built, capsys):
    # The injected run adds PID to the grid; its other combinations are missing.
    _, out, _ = built
    html = (out / "report.html").read_text()
    assert "missing from the data" in html
    assert "3sps / pid / tracking_scaled / none" in html and "6pus / pid / circle / floor_5hz" in html
    capsys.readouterr()


def test_lt_report_and_lt_check_errors(tmp_path, capsys):
    assert report.main([str(tmp_path / "nope")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert report.main([str(tmp_path / "empty")]) == 2
    assert "no complete runs" in capsys.readouterr().err
    assert check.main([str(tmp_path / "empty")]) == 2


def test_lt_check_passes_on_the_ci_grid(sweep, capsys):
    assert check.main([str(sweep), "--thresholds", str(conf_dir() / "thresholds_ci.yaml")]) == 0
    out = capsys.readouterr().out
    assert "FAIL" not in out and "PASS" in out


def test_lt_check_fails_on_tightened_and_missing(sweep, tmp_path, capsys):
    doc = yaml.safe_load((conf_dir() / "thresholds_ci.yaml").read_text())
    for entry in doc["thresholds"]:
        for metric in entry.get("max") or {}:
            entry["max"][metric] /= 10
    tight = tmp_path / "tight.yaml"
    tight.write_text(yaml.safe_dump(doc))
    assert check.main([str(sweep), "--thresholds", str(tight)]) == 1
    assert "FAIL" in capsys.readouterr().out
    doc["thresholds"] = [{"name": "absent", "select": {"robot": "3sps", "task": "letter_m"}, "status": "ok"}]
    absent = tmp_path / "absent.yaml"
    absent.write_text(yaml.safe_dump(doc))
    assert check.main([str(sweep), "--thresholds", str(absent)]) == 1
    captured = capsys.readouterr()
    assert "matches no run" in captured.err and "missing" in captured.out


def test_animation_miss_matches_the_stored_metric(sweep):
    # The animation recomputes the miss from the stored poses; the run's metric came from
    # the simulation itself. After the transient, their RMS must agree.
    from lt.report.animation import scene_of
    from lt.report.data import load_report_data

    data = load_report_data(sweep)
    row = data.select(robot="3sps", ctrl="smc", task="tracking_scaled", disturbance="floor_5hz").iloc[0]
    cfg = data.configs[row["run_id"]]
    scene = scene_of(cfg, data.timeseries(row["run_id"]), row["pose_names"], frames=30)
    after = scene.t_all >= float(cfg["metrics"]["transient_s"])
    rms = float(np.sqrt(np.nanmean(scene.miss_all[after] ** 2)))
    assert rms == pytest.approx(row["miss_rms_mm"], rel=0.05)
    assert np.isfinite(scene.smr).all() and len(scene.t) == 30


def test_lt_report_with_baseline(sweep, tmp_path, capsys):
    # Two copies of a small slice of the sweep: every matched metric is unchanged.
    runs = store.load_runs(sweep)
    keep = runs[(runs.robot == "3sps") & (runs.ctrl == "smc") & (runs.task == "tracking_scaled")]["run_id"]
    for name in ("a", "b"):
        for sub in (store.RUNS, store.TIMESERIES):
            (tmp_path / name / sub).mkdir(parents=True)
            for rid in keep:
                src = sweep / sub / f"{rid}.parquet"
                if src.is_file():
                    shutil.copy(src, tmp_path / name / sub / src.name)
    out = tmp_path / "out"
    assert report.main([str(tmp_path / "a"), "--baseline", str(tmp_path / "b"), "--out", str(out), "--jobs", "1"]) == 0
    assert "lt-report: [" in capsys.readouterr().err
    html = (out / "report.html").read_text()
    assert "Change against the baseline" in html and "beyond noise" in html
    changes = __import__("pandas").read_csv(out / "baseline_changes.csv")
    assert len(changes) > 10 and set(changes["robot"]) == {"3sps"}
    assert (changes["change"].fillna(0.0) == 0.0).all()


def test_commanded_axes_shared_by_config_match_each_runs_own_reference(sweep):
    """The axes a reference moves are read once per (robot, task, sim) config; every run's
    own full timeseries gives the same answer, and a run without one gets its config's."""
    from lt.report.data import load_report_data

    data = load_report_data(sweep)
    checked = 0
    for row in data.runs.to_dict("records"):
        names = list(row["pose_names"])
        ts = store.load_timeseries(sweep, row["run_id"])
        if ts.empty:
            continue
        own = [n for n in names
               if np.nanmax(np.abs(ts[f"ref_{n}"].to_numpy(float) - ts[f"x_{n}"].to_numpy(float)[0])) > 1e-9]
        assert data.commanded_axes(row["run_id"], names) == own, row["run_id"]
        assert data.has_timeseries(row["run_id"])
        checked += 1
    assert checked >= 2
    assert len(data._commanded) < checked, "runs that share a config should share one read"
