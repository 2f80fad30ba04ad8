"""lt-report and lt-check on a small real sweep (3 s runs), built once per module."""

import base64
import io
import itertools
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml
from PIL import Image

from lt import store
from lt.config import compose, conf_dir
from lt.report.claims import load_claims
from lt.stages import check, report
from lt.stages.run import run

REPO = Path(__file__).resolve().parent.parent
NOTES = REPO.parent / "shared" / "PAPER_NOTES.md"
MARKUP = "<script>alert(1)</script>"


def _grid(results_dir):
    """The reduced grid that conf/thresholds_ci.yaml is measured on (keep the two in step)."""
    common = ["task.duration=3", "metrics.transient_s=1.5", f"results_dir={results_dir}"]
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
    assert report.main([str(results), "--out", str(out)]) == 0
    return results, out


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
    _, out = built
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
    _, out = built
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
    ctrl, dist, rid = header.index("controller"), header.index("disturbance"), header.index("run")
    body = [cells for cells in body if cells[rid] != "f" * 8]  # less the injected run (not in the sweep)
    assert len(body) == 6
    for cells in body:
        row = runs[(runs.robot == "3sps") & (runs.task == "tracking_scaled") & (runs.ctrl == cells[ctrl])
                   & (runs.disturbance == cells[dist])].iloc[0]
        assert float(cells[col]) == pytest.approx(row["miss_rms_mm"], rel=5e-3)
        assert float(cells[rmse]) == pytest.approx(row["rmse_phi"] * 1e3, rel=5e-3)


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
    verdicts = {cells[table["rows"][0].index("verdict")] for cells in body}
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
    _, out = built
    raw = (out / "report.pdf").read_bytes()
    assert raw.startswith(b"%PDF")
    pages = len(re.findall(rb"/Type\s*/Page[^s]", raw))
    assert pages >= 20


def _chromium():
    for name in ("/usr/bin/chromium", "chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return None


@pytest.mark.skipif(_chromium() is None, reason="no chromium (/usr/bin/chromium or on PATH): headless render "
                                                  "check skipped")
def test_renders_in_headless_chromium(built, tmp_path):
    _, out = built
    proc = subprocess.run([_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                           "--disable-component-update", "--disable-sync", "--no-first-run",
                           f"--user-data-dir={tmp_path}", "--enable-logging=stderr", "--v=0", "--dump-dom",
                           (out / "report.html").resolve().as_uri()], capture_output=True, text=True, timeout=120, check=False)
    assert "Laser-tracker parallel robots" in proc.stdout
    bad = [line for line in proc.stderr.splitlines() if "Uncaught" in line or "CONSOLE" in line and "error" in line.lower()]
    assert not bad, bad


def test_partial_sweep_lists_missing(built, capsys):
    # The injected run adds PID to the grid; its other combinations are missing.
    _, out = built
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
