#!/usr/bin/python3
"""Issue 15, acceptance 1: the README's first command runs the design's whole chain.

pipeline/default.yaml (load -> validate -> twists .npz -> resample 30 fps -> ik, both feet locked
-> reduce -> report -> write) runs on the bundled walk fixtures/PAB_Walk/PAB_Walk_skating.glb. Here
it runs on a copy of the pipeline and its fixture laid out as in the repository (pipeline/,
fixtures/PAB_Walk/), so that its relative paths put everything in that copy's out/, as command 1
puts it in the checkout's. Checked:
  - the bundled files are what fixtures/PAB_Walk/README.md says: PAB_Walk.glb is the corpus file
    byte for byte, PAB_Walk_skating.glb is tests/tools/skate_clip.py's output, byte for byte;
  - out/ holds exactly the cleaned .glb, the .npz, the HTML report and its contact sheet (and the
    run report asked for), and `run` names each side file it wrote;
  - the .glb passes the Khronos glTF-Validator with no error and no finding the input lacks;
  - the .npz loads with numpy: one frame per key of the input's walk, 66 joints;
  - the report opens in headless Chromium (no console message, no request, not blank:
    tests/support/pages.py), and the foot slide it shows is below 1 mm for both feet, as in
    `run --report`'s figures, where the skated input slid by more than 1 cm;
  - the cleaned walk itself: during the contacts the feet stand still in the written file and
    slide in the input (tests/acceptance/gltf_reference.py, the independent sampler, 30 fps).

Run by ctest as `/usr/bin/python3 test_default_pipeline.py`; environment: SKELPIPE_BIN,
SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR, SKELPIPE_TOOLS_DIR. Ends with "N passed, M failed".
"""

import functools
import json
import os
import re
import shutil
import subprocess
import sys
import unittest
from pathlib import Path

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE)))
sys.dont_write_bytecode = True
sys.path.insert(0, str(SOURCE_DIR / "tests" / "support"))
sys.path.insert(0, str(SOURCE_DIR / "tests" / "acceptance"))
import gltf_reference as ref  # noqa: E402
import harness  # noqa: E402
import pages  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN") or str(SOURCE_DIR / "build" / "src" / "skelpipe")
CORPUS = Path(os.environ.get("SKELPIPE_CORPUS_DIR") or SOURCE_DIR.parent / "shared" / "corpus")
TOOLS = os.environ.get("SKELPIPE_TOOLS_DIR") or str(SOURCE_DIR / "tests" / "tools")
FIXTURE = SOURCE_DIR / "fixtures" / "PAB_Walk"
TMP = None  # set by harness.run_module_in_tmp
TIMEOUT = 600
SLIDE_MAX_M = 1e-3
FEET = ("LeftFoot", "RightFoot")


class Run:
    """pipeline/default.yaml on a copy of its layout (once: the_run())."""

    def __init__(self):
        self.root = harness.fresh_dir(TMP, "checkout")
        (self.root / "pipeline").mkdir()
        shutil.copy(SOURCE_DIR / "pipeline" / "default.yaml", self.root / "pipeline" / "default.yaml")
        shutil.copytree(FIXTURE, self.root / "fixtures" / "PAB_Walk")
        self.out = self.root / "out"
        # As scripts/run-default.sh runs it: from the checkout's root, relative paths.
        p = subprocess.run([BIN, "run", "pipeline/default.yaml", "--force", "--report", "out/run-report.json"],
                           cwd=self.root, capture_output=True, text=True, timeout=TIMEOUT)
        if p.returncode != 0:
            raise AssertionError(f"skelpipe run pipeline/default.yaml: exit {p.returncode}\n{p.stderr[-3000:]}")
        self.stderr = p.stderr
        self.report = json.loads((self.out / "run-report.json").read_text())
        self.stages = {s["stage"]: s for s in self.report["files"][0]["stages"]}
        self.glb = self.out / "PAB_Walk_skating.glb"
        self.page = self.out / "PAB_Walk_skating.html"
        self.sheet = self.out / "PAB_Walk_skating_walk.png"
        self.npz = self.out / "PAB_Walk_skating_walk.npz"


@functools.cache
def the_run():
    return Run()


class Fixture(unittest.TestCase):
    def test_the_walk_is_the_corpus_file(self):
        self.assertEqual((FIXTURE / "PAB_Walk.glb").read_bytes(), (CORPUS / "PAB_Walk" / "PAB_Walk.glb").read_bytes())

    def test_the_skating_walk_is_what_the_tool_makes(self):
        made = harness.fresh_dir(TMP, "skate") / "PAB_Walk_skating.glb"
        harness.run_ok([sys.executable, str(SOURCE_DIR / "tests" / "tools" / "skate_clip.py"),
                        str(FIXTURE / "PAB_Walk.glb"), str(made), "--factor", "0.15"], TIMEOUT)
        self.assertEqual(made.read_bytes(), (FIXTURE / "PAB_Walk_skating.glb").read_bytes(),
                         "fixtures/PAB_Walk/PAB_Walk_skating.glb is not what its README's command makes")

    def test_the_license_and_attribution_are_there(self):
        text = (FIXTURE / "LICENSE").read_text()
        for words in ("MIT License", "Copyright (c) 2020 Guillaume Blanc", "ProAnimationBank"):
            self.assertIn(words, text)


class Outputs(unittest.TestCase):
    def test_out_holds_the_cleaned_clip_the_npz_and_the_report(self):
        run = the_run()
        files = sorted(p.name for p in run.out.iterdir() if not p.name.startswith("."))
        self.assertEqual(files, ["PAB_Walk_skating.glb", "PAB_Walk_skating.html", "PAB_Walk_skating_walk.npz",
                                 "PAB_Walk_skating_walk.png", "run-report.json"])
        self.assertEqual(harness.temporaries(run.root), [])
        self.assertEqual(run.report["files"][0]["status"], "ok")
        self.assertEqual([s["stage"] for s in run.report["files"][0]["stages"]],
                         ["load", "validate", "twists", "resample", "ik", "reduce", "report", "write"])

    def test_run_says_where_each_file_went(self):
        run = the_run()
        self.assertIn("ok      fixtures/PAB_Walk/PAB_Walk_skating.glb -> out/PAB_Walk_skating.glb", run.stderr)
        listed = [ln.strip() for ln in run.stderr.splitlines() if ln.startswith("        + ")]
        self.assertEqual(listed, ["+ out/PAB_Walk_skating_walk.npz (twists)",
                                  "+ out/PAB_Walk_skating_walk.png (report)",
                                  "+ out/PAB_Walk_skating.html (report)"])

    def test_run_prints_three_warnings_of_a_code_and_counts_the_rest(self):
        # twists warns once per scaled joint (55 of them here): the log shows 3 and a count, -v and
        # --report every one; validate's findings are all printed.
        run = the_run()
        kept = [w for s in run.report["files"][0]["stages"] if s["stage"] == "twists" for w in s["warnings"]
                if w["code"] == "TWISTS_SCALED_JOINT"]
        self.assertGreater(len(kept), 10)
        printed = [ln for ln in run.stderr.splitlines() if "TWISTS_SCALED_JOINT," in ln]
        self.assertEqual(len(printed), 3, run.stderr)
        self.assertIn(f"note: {len(kept) - 3} more TWISTS_SCALED_JOINT warnings from twists", run.stderr)
        findings = [w for w in run.stages["validate"]["warnings"] if w["severity"] != "info"]
        self.assertEqual(len(findings), sum(1 for ln in run.stderr.splitlines() if ln.endswith("]")
                                            and "warning: animations[" in ln))
        p = subprocess.run([BIN, "run", "pipeline/default.yaml", "--force", "-v", "--output", "verbose/{stem}.glb"],
                           cwd=run.root, capture_output=True, text=True, timeout=TIMEOUT)
        self.assertEqual(p.returncode, 0, p.stderr[-2000:])
        self.assertEqual(sum(1 for ln in p.stderr.splitlines() if "TWISTS_SCALED_JOINT," in ln), len(kept))
        self.assertNotIn("more TWISTS_SCALED_JOINT", p.stderr)

    def test_the_glb_passes_the_khronos_validator(self):
        run = the_run()
        source = run.root / "fixtures" / "PAB_Walk" / "PAB_Walk_skating.glb"
        reports = harness.run_validator([str(run.glb), str(source)], TOOLS)
        out, src = reports[str(run.glb)], reports[str(source)]
        self.assertNotIn("fatal", out, out)
        errors = {c for c, sev in out["codes"].items() if sev == 0}
        self.assertEqual(errors, set(), out.get("messages"))
        # What it does say (a warning and infos on the mesh node and unused objects) is the input's.
        self.assertLessEqual(set(out["codes"]), set(src["codes"]), out.get("messages"))

    def test_the_npz_holds_the_input_walk_as_twists(self):
        run = the_run()
        with np.load(run.npz) as z:
            self.assertEqual(z["poses"].shape, (41, 66 * 3))
            self.assertEqual(z["twists"].shape, (41, 66, 6))
            self.assertEqual(len(z["joint_names"]), 66)
            self.assertTrue(np.isfinite(z["poses"]).all())
            np.testing.assert_allclose(z["times"], np.arange(41) / 30.0 + 1 / 30.0, atol=1e-6)


def report_figures(html_text):
    """The figures table of the report page: {name: value}."""
    rows = re.findall(r'<tr><td>([^<]+)</td><td class="n">([^<]+)</td>', html_text)
    return {name: float(value) for name, value in rows}


class Report(unittest.TestCase):
    def test_the_report_opens_clean_in_chromium(self):
        if pages.CHROMIUM is None:
            self.fail(pages.INSTALL_HINT)
        run = the_run()
        errs, _, _ = pages.open_errors(str(run.page), str(harness.fresh_dir(TMP, "chromium")))
        self.assertEqual(errs, [])
        self.assertIn("data:image/png;base64,", run.page.read_text(encoding="utf-8"), "the contact sheet is embedded")
        self.assertEqual(pages.decode_png(run.sheet.read_bytes()).shape[2], 3)

    def test_the_foot_slide_it_shows_is_below_a_millimetre(self):
        run = the_run()
        shown = report_figures(run.page.read_text(encoding="utf-8"))
        figures = run.stages["ik"]["figures"]
        for c, foot in enumerate(FEET):
            at = f"animations[0].constraints[{c}]."
            with self.subTest(foot=foot):
                self.assertLess(shown[at + "slide_after_m"], SLIDE_MAX_M)
                self.assertGreater(shown[at + "slide_before_m"], 10 * SLIDE_MAX_M, "the input skates")
                # The page shows 4 significant digits of the run's figure.
                self.assertAlmostEqual(shown[at + "slide_after_m"], figures[at + "slide_after_m"],
                                       delta=1e-3 * figures[at + "slide_after_m"] + 1e-12)

    def test_the_foot_curves_are_charted_before_and_after(self):
        # The ik stage's series: each foot's height and horizontal speed, before and after, one
        # chart per quantity, named for it (they read only "ik (m)" before).
        run = the_run()
        svgs = re.findall(r"<svg\b.*?</svg>", run.page.read_text(encoding="utf-8"), re.S)
        charts = {m.group(1): svg for svg in svgs if (m := re.search(r"<title>([^<]*)</title>", svg))}
        for title, what in (("ik: foot height", "height"), ("ik: foot horizontal speed", "speed")):
            with self.subTest(chart=title):
                self.assertIn(title, charts, sorted(charts))
                for foot in FEET:
                    for when in ("before", "after"):
                        self.assertIn(f"{foot} {what} {when}", charts[title])

    def test_the_planted_feet_stand_still_in_the_written_file(self):
        # Measured by the independent sampler on the files, not by the stage: a contact of n frames
        # has n - 1 frame-to-frame steps, each below 0.1 mm horizontally once the foot is held;
        # in the skating input hardly any step is.
        run = the_run()
        figures = run.stages["ik"]["figures"]
        times = np.arange(42) / 30.0  # the 30 fps frames of the 1.37 s clip
        written = ref.Gltf(str(run.glb))
        skating = ref.Gltf(str(run.root / "fixtures" / "PAB_Walk" / "PAB_Walk_skating.glb"))
        for c, foot in enumerate(FEET):
            at = f"animations[0].constraints[{c}]."
            held = figures[at + "frames_constrained"] - figures[at + "contacts"]
            with self.subTest(foot=foot):
                self.assertGreater(held, 10)
                self.assertGreaterEqual(still_steps(written, foot, times), held)
                self.assertLessEqual(still_steps(skating, foot, times), 2)


def still_steps(g, name, times, below_m=1e-4):
    """How many frame-to-frame steps of joint `name` are shorter than `below_m` horizontally."""
    node = next(i for i, n in enumerate(g.nodes) if n.get("name") == name)
    xz = g.pose(0, times, [node])[node]["world_position"][:, [0, 2]]
    return int((np.linalg.norm(np.diff(xz, axis=0), axis=1) < below_m).sum())

if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv[1:], "skelpipe_default_"))
