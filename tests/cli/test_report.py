#!/usr/bin/python3
"""Acceptance 4 of issue 14: the `report` stage's pages and index, and `skelpipe report`, opened
in headless Chromium (Debian's `chromium`).

A pipeline load -> validate (fail_on: never) -> resample 30 fps -> reduce 1e-4 m -> report (with
index) -> write runs on CesiumMan and PAB_Walk (skinned meshes) and BoxAnimated (no skin, no
mesh to pose); the verb runs on the reduced CesiumMan against the corpus file, and on one file
alone. For every page and the index:
  - the HTML (and the DOM Chromium builds from it) has no script, frame, object or stylesheet
    link, and every src / href / CSS url() is a data: URI or a relative .html / .png file that
    exists;
  - Chromium prints no console message (--enable-logging=stderr --v=0 prints each as an
    `INFO:CONSOLE` line), and its NetLog (--log-net-log) has no request the page made, through
    a proxy that refuses everything (--proxy-server=127.0.0.1:9); a control page with a script
    error and an http image shows that both checks see such things on this machine;
  - the screenshot (1100 x 2400) is not blank and, on pages with error curves, shows the charts'
    curve colours.
The contact sheet beside each skinned page is a PNG of frames x 150 by 4 x 220 pixels, the same
bytes as the page embeds, with the character drawn in every tile (grey before, blue after); the
mesh-less page has none. The index lists the three inputs worst first (parsed from its table) and
its links resolve to the pages.

PNGs are decoded here with zlib and numpy (no imaging library). With SKELPIPE_KEEP_TMP=1 the
pages and screenshots stay for a person to look at. Without chromium every test that needs it
fails, saying how to install it.

Run by ctest as `/usr/bin/python3 test_report.py`; environment: SKELPIPE_BIN, SKELPIPE_CORPUS_DIR,
SKELPIPE_SOURCE_DIR. `-k TEXT` selects tests. Ends with "N passed, M failed".
"""

import base64
import html.parser
import json
import os
import re
import struct
import subprocess
import sys
import unittest
import urllib.parse
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "support"))
import harness  # noqa: E402
from pages import CHROMIUM, INSTALL_HINT, Opened, decode_png, open_errors, reference_errors, references  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
TMP = None  # set by harness.run_module_in_tmp

RUN_TIMEOUT = 600
SKINNED = ("CesiumMan", "PAB_Walk")
MESHLESS = "BoxAnimated"
FRAMES = 6                      # the report's default contact sheet columns
TILE_W, TILE_H = 150, 220       # stages/report.h: frames x 150 by 4 x 220
TILE_BACKGROUND = (252, 246)    # before rows, after rows
CHART_RED = (214, 39, 40)       # #d62728: the joint error curve
CHART_BLUE = (31, 119, 180)     # #1f77b4: the skinned-vertex error curve


def corpus_file(asset):
    return harness.corpus_main_file(CORPUS, asset)


def run(argv):
    return harness.run_ok(argv, RUN_TIMEOUT)


def stem(path):
    return os.path.splitext(os.path.basename(path))[0]


def near(image, rgb, tolerance=24):
    """Pixels within `tolerance` of `rgb` in every channel."""
    return int((np.abs(image[..., :3].astype(int) - np.array(rgb)).max(axis=-1) <= tolerance).sum())


# --------------------------------------------------------------------------------------------
# the runs, once
# --------------------------------------------------------------------------------------------


class Runs:
    _done = None

    @classmethod
    def get(cls):
        if cls._done is None:
            cls._done = cls()
        return cls._done

    def __init__(self):
        self.inputs = [corpus_file(a) for a in SKINNED + (MESHLESS,)]
        work = harness.fresh_dir(TMP, "pipeline")
        self.pages_dir = work / "pages"
        self.out_dir = work / "out"
        self.index = self.pages_dir / "index.html"
        yaml = "\n".join([
            "version: 1",
            "inputs: " + json.dumps(self.inputs),
            "output: " + json.dumps(str(self.out_dir / "{stem}.glb")),
            "stages:",
            "  - load: {}",
            "  - validate: { fail_on: never }",
            "  - resample: { fps: 30 }",
            "  - reduce: { tolerance_m: 1.0e-4 }",
            "  - report: { output: " + json.dumps(str(self.pages_dir / "{stem}.html")) + ", index: "
            + json.dumps(str(self.index)) + " }",
            "  - write: {}",
        ]) + "\n"
        (work / "pipeline.yaml").write_text(yaml)
        report = work / "report.json"
        run([BIN, "run", str(work / "pipeline.yaml"), "--report", str(report), "--force", "-q", "-j", "2"])
        self.files = {f["input"]: f for f in json.loads(report.read_text())["files"]}
        for path, f in self.files.items():
            assert f["status"] == "ok", f
        self.pages = {p: str(self.pages_dir / f"{stem(p)}.html") for p in self.inputs}
        # The verb: the reduced CesiumMan against the file as read, and one file on its own.
        verb = harness.fresh_dir(TMP, "verb")
        cesium = corpus_file("CesiumMan")
        self.pair_page = str(verb / "cesium_reduced.html")
        run([BIN, "report", str(self.out_dir / f"{stem(cesium)}.glb"), cesium, "-o", self.pair_page])
        self.single_page = str(verb / "pab_walk.html")
        run([BIN, "report", corpus_file("PAB_Walk"), "-o", self.single_page])
        self._opened = {}

    def report_figures(self, path):
        return next(s for s in self.files[path]["stages"] if s["stage"] == "report")["figures"]

    def opened(self, page):
        """(errors, Opened, screenshot) of the page opened in Chromium (once): pages.open_errors."""
        if page not in self._opened:
            n = len(self._opened)
            self._opened[page] = open_errors(page, os.path.join(TMP, "chromium", f"{n}_{stem(page)}"))
        return self._opened[page]


def require_chromium(test):
    if CHROMIUM is None:
        test.fail(INSTALL_HINT)


# --------------------------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------------------------


class Chromium(unittest.TestCase):
    def test_chromium_is_installed(self):
        require_chromium(self)

    def test_checks_see_console_errors_and_network_requests(self):
        # A control page: a script error, a console message, an http image, a CSS import. If
        # this machine's Chromium stopped reporting these, the checks below would pass on nothing.
        require_chromium(self)
        d = harness.fresh_dir(TMP, "control")
        page = d / "bad.html"
        page.write_text('<!doctype html><html><head><style>@import "http://example.invalid/a.css";</style>'
                        '</head><body><img src="http://example.invalid/x.png">'
                        '<script>console.error("boom"); undefinedFunction();</script></body></html>')
        o = Opened(str(page), str(d / "chromium"))
        self.assertEqual(o.returncode, 0, o.stderr[-2000:])
        self.assertTrue(any('"boom"' in c for c in o.console), o.console)
        self.assertTrue(any("undefinedFunction" in c for c in o.console), o.console)
        self.assertIn("http://example.invalid/x.png", o.requests)
        errs = reference_errors(page.read_text(), str(d), "bad.html")
        self.assertTrue(any("<script>" in e for e in errs), errs)
        self.assertTrue(any("example.invalid/x.png" in e for e in errs), errs)
        self.assertTrue(any("example.invalid/a.css" in e for e in errs), errs)


class Pages(unittest.TestCase):
    maxDiff = None

    def check_opens_clean(self, page, charts):
        """Self-contained, no console message, no request, a screenshot that shows something
        (and, with `charts`, the error curves' colours)."""
        require_chromium(self)
        runs = Runs.get()
        self.assertTrue(os.path.isfile(page), page)
        with open(page, encoding="utf-8") as f:
            text = f.read()
        errs, o, shot = runs.opened(page)
        if shot is None:
            self.fail(f"{page}: {errs}")
        errs = list(errs)
        # The page is 1000 px wide, centred: in a 1100 px window nothing is drawn in the last
        # 40 columns, unless something (a wide table) is wider than the page and cut off.
        if (shot[:, -40:, :3].min(axis=-1) < 235).any():
            errs.append("something is wider than the page: drawn in the window's last 40 pixel columns")
        if not (shot[:200, :, :3].min(axis=-1) < 128).any():
            errs.append("screenshot has no dark text in its top 200 pixels (no heading)")
        if charts:
            for name, rgb in (("joint error (red)", CHART_RED), ("vertex error (blue)", CHART_BLUE)):
                if near(shot, rgb, 12) < 40:
                    errs.append(f"screenshot shows no {name} curve: {near(shot, rgb, 12)} pixels of {rgb}")
        if errs:
            self.fail(f"\n{page}:\n  " + "\n  ".join(errs[:30]))
        return text, o, shot

    def check_contact_sheet(self, page, text):
        """Every contact sheet the page embeds is the PNG beside it, of the documented size, with
        the character drawn in each of its tiles."""
        r = references(text)
        sheets = [i for i in r.imgs if i.get("class") == "sheet"]
        self.assertTrue(sheets, f"{page}: no contact sheet")
        files = sorted(f for f in os.listdir(os.path.dirname(page))
                       if f.startswith(stem(page) + "_") and f.endswith(".png"))
        self.assertEqual(len(files), len(sheets), f"{page}: {len(sheets)} sheets embedded, files {files}")
        embedded = [base64.b64decode(i["src"].split(",", 1)[1]) for i in sheets]
        for name in files:
            data = open(os.path.join(os.path.dirname(page), name), "rb").read()
            self.assertIn(data, embedded, f"{name} is not the picture the page embeds")
            image = decode_png(data)
            self.assertEqual(image.shape, (4 * TILE_H, FRAMES * TILE_W, 3), name)
            for row in range(4):
                background = TILE_BACKGROUND[row % 2]
                for col in range(FRAMES):
                    tile = image[row * TILE_H:(row + 1) * TILE_H, col * TILE_W:(col + 1) * TILE_W].astype(int)
                    drawn = np.abs(tile - background).max(axis=-1) > 8
                    where = f"{name} tile row {row} column {col}"
                    self.assertGreater(drawn.mean(), 0.03, f"{where}: the character covers {drawn.mean():.1%}")
                    self.assertLess(drawn.mean(), 0.6, f"{where}: {drawn.mean():.1%} drawn")
                    # Its silhouette sits inside the tile (the 5% margin), not cut at an edge.
                    self.assertFalse(drawn[0].any() or drawn[-1].any() or drawn[:, 0].any() or drawn[:, -1].any(),
                                     f"{where}: drawn up to the tile's edge")
                    px = tile[drawn]
                    blue = float((px[:, 2] - px[:, 0]).mean())
                    if row % 2:  # after: blue (70, 130, 215) shaded
                        self.assertGreater(blue, 60, f"{where}: the after mesh is not blue")
                    else:        # before: grey
                        self.assertLess(abs(blue), 3, f"{where}: the before mesh is not grey")
                    # Flat shading: the faces are not all one shade.
                    self.assertGreater(len(np.unique(px[:, 2])), 5, f"{where}: one flat colour, no shading")

    def test_skinned_pages(self):
        runs = Runs.get()
        for path in runs.inputs[:len(SKINNED)]:
            with self.subTest(page=runs.pages[path]):
                text, _, _ = self.check_opens_clean(runs.pages[path], charts=True)
                self.check_contact_sheet(runs.pages[path], text)
                figures = runs.report_figures(path)
                self.assertGreater(figures["vertex_error_max_m"], 0)
                self.assertIn("largest skinned-vertex error", text)

    def test_page_without_mesh(self):
        runs = Runs.get()
        path = corpus_file(MESHLESS)
        page = runs.pages[path]
        text, _, shot = self.check_opens_clean(page, charts=False)
        r = references(text)
        self.assertEqual(r.imgs, [], "a page without a skinned mesh has no pictures")
        self.assertGreaterEqual(r.svgs, 1, "no chart")
        self.assertEqual([f for f in os.listdir(os.path.dirname(page)) if f.startswith(stem(page) + "_")], [])
        figures = runs.report_figures(path)
        self.assertNotIn("vertex_error_max_m", figures)
        self.assertGreater(figures["joint_error_max_m"], 0)
        self.assertGreater(near(shot, CHART_RED, 12), 40, "the joint error curve is not in the screenshot")

    def test_index(self):
        runs = Runs.get()
        self.check_opens_clean(str(runs.index), charts=False)
        rows = IndexTable.parse(runs.index.read_text(encoding="utf-8"))
        self.assertEqual(sorted(r["input"] for r in rows), sorted(runs.inputs))
        # Worst first: by skinned-vertex error (none: last), then joint error.
        keys = [(-1 if r["vertex"] is None else r["vertex"], r["joint"]) for r in rows]
        self.assertEqual(keys, sorted(keys, reverse=True), rows)
        self.assertIsNone(rows[-1]["vertex"], "the input without a mesh is not last")
        self.assertEqual(rows[-1]["input"], corpus_file(MESHLESS))
        for r in rows:
            target = os.path.normpath(os.path.join(os.path.dirname(runs.index), urllib.parse.unquote(r["href"])))
            self.assertEqual(target, os.path.normpath(runs.pages[r["input"]]), r)
            self.assertTrue(os.path.isfile(target), r)
            figures = runs.report_figures(r["input"])
            if r["vertex"] is not None:  # 4 significant digits on the page
                self.assertAlmostEqual(r["vertex"], figures["vertex_error_max_m"],
                                       delta=1e-3 * figures["vertex_error_max_m"])
            self.assertAlmostEqual(r["joint"], figures["joint_error_max_m"], delta=1e-3 * figures["joint_error_max_m"])
            stages = [s["stage"] for s in runs.files[r["input"]]["stages"]]
            before_report = runs.files[r["input"]]["stages"][:stages.index("report")]
            warnings = sum(len(s["warnings"]) for s in before_report)
            self.assertEqual(r["warnings"], warnings, r)

    def test_verb_pair_page(self):
        # The reduced file against the file as read: the same errors as the pipeline's page.
        runs = Runs.get()
        text, _, _ = self.check_opens_clean(runs.pair_page, charts=True)
        self.check_contact_sheet(runs.pair_page, text)
        m = re.search(r"largest skinned-vertex error ([0-9.e+-]+) m", text)
        self.assertIsNotNone(m, "no skinned-vertex error on the page")
        expected = runs.report_figures(corpus_file("CesiumMan"))["vertex_error_max_m"]
        self.assertAlmostEqual(float(m.group(1)), expected, delta=1e-3 * expected)

    def test_verb_single_page(self):
        # One file on its own: compared with itself, every error is 0.
        runs = Runs.get()
        text, _, _ = self.check_opens_clean(runs.single_page, charts=False)
        self.check_contact_sheet(runs.single_page, text)
        self.assertIn("Largest joint error 0 m, largest skinned-vertex error 0 m", text)


class RelativePaths(unittest.TestCase):
    def test_sheets_land_beside_a_page_named_relative_to_a_relative_pipeline(self):
        # A pipeline named by a relative path whose page is "../pages/..": the contact sheet goes
        # beside the page, not below the pipeline's folder (it did: pipe/pages/*.png), and `run`
        # lists where each side file went.
        work = harness.fresh_dir(TMP, "relative")
        (work / "pipe").mkdir()
        (work / "pipe" / "p.yaml").write_text("\n".join([
            "version: 1",
            "inputs: " + json.dumps([corpus_file("PAB_Walk")]),
            'output: "../out/{stem}.glb"',
            "stages:",
            "  - load: {}",
            '  - report: { output: "../pages/{stem}.html", frames: 2 }',
            "  - write: {}",
        ]) + "\n")
        p = subprocess.run([BIN, "run", "pipe/p.yaml", "--report", "r.json"], cwd=work, capture_output=True,
                           text=True, timeout=RUN_TIMEOUT)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(sorted(os.listdir(work / "pipe")), ["p.yaml"], "nothing is written below the pipeline")
        self.assertEqual(sorted(os.listdir(work / "pages")), ["PAB_Walk.html", "PAB_Walk_walk.png"])
        listed = [ln.strip() for ln in p.stderr.splitlines() if ln.startswith("        + ")]
        self.assertEqual(listed, ["+ pages/PAB_Walk_walk.png (report)", "+ pages/PAB_Walk.html (report)"], p.stderr)
        stage = next(s for s in json.loads((work / "r.json").read_text())["files"][0]["stages"]
                     if s["stage"] == "report")
        self.assertEqual(stage["files"], ["pages/PAB_Walk_walk.png", "pages/PAB_Walk.html"])


class IndexTable(html.parser.HTMLParser):
    """The rows of the index's table: input, link, vertex error, joint error, warnings, errors."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.rows, self._row, self._cell, self._href = [], None, None, None

    @classmethod
    def parse(cls, text):
        p = cls()
        p.feed(text)
        out = []
        for cells, href in p.rows:
            if href is None:
                continue  # the header row

            def number(s):
                s = s.strip()
                return None if s in ("\u2013", "-", "") else float(s)
            out.append({"input": cells[0].strip(), "href": href, "vertex": number(cells[1]),
                        "joint": number(cells[2]), "warnings": int(cells[3]), "errors": int(cells[4])})
        return out

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self._row, self._href = [], None
        elif tag in ("td", "th") and self._row is not None:
            self._cell = ""
        elif tag == "a" and self._row is not None:
            self._href = dict(attrs).get("href")

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(self._cell)
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.append((self._row, self._href))
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


class PngDecoder(unittest.TestCase):
    """The decoder above on a PNG written here (each filter type, RGB), so that a broken decoder
    cannot pass a blank picture."""

    def test_decodes_every_filter_type(self):
        rng = np.random.default_rng(14)
        image = rng.integers(0, 256, size=(5, 7, 3), dtype=np.uint8)
        rows = []
        prior = np.zeros(21, dtype=np.int64)
        for y, kind in enumerate((0, 1, 2, 3, 4)):
            x = image[y].reshape(-1).astype(np.int64)
            filt = np.zeros(21, dtype=np.int64)
            for i in range(21):
                a = x[i - 3] if i >= 3 else 0
                b = prior[i]
                c = prior[i - 3] if i >= 3 else 0
                p = a + b - c
                pred = [0, a, b, (a + b) >> 1,
                        a if abs(p - a) <= abs(p - b) and abs(p - a) <= abs(p - c) else b if abs(p - b) <= abs(p - c) else c][kind]
                filt[i] = (x[i] - pred) & 255
            rows.append(bytes([kind]) + bytes(filt.astype(np.uint8)))
            prior = x

        def chunk(kind, body):
            return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 7, 5, 8, 2, 0, 0, 0))
               + chunk(b"IDAT", zlib.compress(b"".join(rows))) + chunk(b"IEND", b""))
        np.testing.assert_array_equal(decode_png(png), image)
        with self.assertRaises(ValueError):
            decode_png(png[:40] + bytes([png[40] ^ 1]) + png[41:])  # a flipped bit: CRC


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv[1:], "skelpipe_report_"))
