#!/usr/bin/python3
"""Acceptance test of issue 10, item 5: `skelpipe check` and `run` on pipeline files with many
errors, and `--set` aimed at one of two stages of the same name.

  * Every error of a file in one pass: `check` and `run` each exit 2 and list the same `error:`
    lines, in file order, each FILE:LINE:COL read off the file written here; nothing on stdout,
    nothing written. Past 50 errors the list stops with `note: N more errors not shown`.
  * --set with two `resample` stages (ids and positions): the run report's per-stage key counts
    show which stage an override reached (a stage's output key count depends only on its own fps
    and the clip's duration, so stage 2 at 5 fps has the key count stage 1 has at 5 fps).
    `--set resample.fps=...` sets both. An id or position that matches nothing: exit 2, one
    error naming the --set as typed. `run --help` documents the forms.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_check.py [-k PATTERN]

Environment: SKELPIPE_BIN, SKELPIPE_SOURCE_DIR (default: two folders up from this script),
SKELPIPE_KEEP_TMP=1 (keep the temporary folder). The last line printed is "N passed, M failed".
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import error_lines  # noqa: E402

HERE = Path(__file__).resolve().parent
SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent)).resolve()
BIN = Path(os.environ.get("SKELPIPE_BIN", "/work/main/build/src/skelpipe"))
TMP = None


def run(args, cwd=None, timeout=300):
    return subprocess.run([str(BIN)] + [str(a) for a in args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


def at(path, text, needle, nth=1):
    """"PATH:LINE:COL" of the nth occurrence of `needle` in `text` (1-based, as skelpipe counts)."""
    pos = -1
    for _ in range(nth):
        pos = text.index(needle, pos + 1)
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return f"{path}:{line}:{col}"


class EveryError(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = harness.fresh_dir(TMP, "every_error")
        shutil.copy(SOURCE_DIR / "fixtures" / "two_bone_arm.gltf", cls.dir / "arm.gltf")

    def refused(self, path, expected, note=None):
        """`check` and `run` exit 2 with exactly `expected` (position, part) error lines, in order."""
        for verb in ("check", "run"):
            with self.subTest(verb=verb):
                r = run([verb, path], cwd=self.dir)
                self.assertEqual(r.returncode, 2, r.stderr)
                errors = error_lines(r.stderr)
                self.assertEqual(len(errors), len(expected), r.stderr)
                for line, (where, part) in zip(errors, expected):
                    self.assertTrue(line.startswith(f"error: {where}: "), f"{where}:\n  {line}")
                    self.assertIn(part, line)
                notes = [x for x in r.stderr.splitlines() if x.startswith("note: ")]
                self.assertEqual(notes, [note] if note else [], r.stderr)
                self.assertEqual(r.stdout, "")
                self.assertFalse((self.dir / "out").exists(), f"{verb} wrote out/")

    def test_every_error_of_the_file_in_file_order(self):
        text = ("version: 1\n"
                'inputs: ["arm.gltf"]\n'
                'output: "out/{stem}.glb"\n'
                "on_eror: stop\n"
                "stages:\n"
                "  - load: {}\n"
                "  - resample: { fps: 0 }\n"
                "  - resampel: {}\n"
                "  - reduce: { tolerance_mm: 1 }\n"
                "  - validate: { fail_on: eror }\n"
                "  - write: {}\n"
                "overwrite: maybe\n")
        p = self.dir / "many.yaml"
        p.write_text(text)
        self.refused(p, [(at(p, text, "on_eror"), "unknown key `on_eror`"),
                         (at(p, text, "0 }"), "must be > 0"),
                         (at(p, text, "resampel"), "did you mean 'resample'"),
                         (at(p, text, "tolerance_mm"), "unknown option 'tolerance_mm'"),
                         (at(p, text, "eror }"), 'did you mean "error"'),
                         (at(p, text, "maybe"), "`overwrite` must be true or false")])

    def test_the_list_stops_at_50_and_counts_the_rest(self):
        text = "version: 1\nstages:\n  - load: {}\n" + "".join(
            f"  - resample: {{ fps: -{i + 1} }}\n" for i in range(57))
        p = self.dir / "capped.yaml"
        p.write_text(text)
        self.refused(p, [(at(p, text, f"-{i + 1} }}"), f"got -{i + 1}") for i in range(50)],
                     note="note: 7 more errors not shown")

    def test_a_good_file_still_passes(self):
        p = self.dir / "good.yaml"
        p.write_text('version: 1\ninputs: ["arm.gltf"]\nstages:\n  - load: {}\n'
                     "  - resample: { id: coarse, fps: 10 }\n  - resample: { fps: 30 }\n")
        r = run(["check", p], cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("ok (3 stages", r.stdout)


class SetOneStage(unittest.TestCase):
    """Two resample stages, the first with `id: coarse`; the report says each one's key count."""

    TEXT = ('version: 1\ninputs: ["arm.gltf"]\nstages:\n  - load: {}\n'
            "  - resample: { id: coarse, fps: 10 }\n  - resample: { fps: 30 }\n")

    @classmethod
    def setUpClass(cls):
        cls.dir = harness.fresh_dir(TMP, "set_one_stage")
        shutil.copy(SOURCE_DIR / "fixtures" / "two_bone_arm.gltf", cls.dir / "arm.gltf")
        cls.pipeline = cls.dir / "two.yaml"
        cls.pipeline.write_text(cls.TEXT)
        cls.runs = 0

    def keys(self, *sets):
        """keys_after of the two resample stages, run with `--set` each of `sets`."""
        type(self).runs += 1
        report = self.dir / f"report{self.runs}.json"
        args = ["run", self.pipeline, "--report", report]
        for s in sets:
            args += ["--set", s]
        r = run(args, cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        stages = json.loads(report.read_text())["files"][0]["stages"]
        counts = [s["figures"]["keys_after"] for s in stages if s["stage"] == "resample"]
        self.assertEqual(len(counts), 2, stages)
        return tuple(counts)

    def test_an_id_or_a_position_sets_one_stage_and_a_name_sets_both(self):
        c10, c30 = self.keys()
        self.assertLess(c10, c30, "10 fps has fewer keys than 30 fps")
        c5, same30 = self.keys("coarse.fps=5")
        self.assertLess(c5, c10)
        self.assertEqual(same30, c30, "the second stage kept its fps")
        self.assertEqual(self.keys("resample#2.fps=5"), (c10, c5))
        self.assertEqual(self.keys("resample#1.fps=5"), (c5, c30))
        self.assertEqual(self.keys("resample.fps=5"), (c5, c5))
        self.assertEqual(self.keys("resample.fps=5", "coarse.fps=10"), (c10, c5), "the later --set wins")

    def refused(self, args, first):
        """`check` and `run` exit 2 with one error line starting with `first`; returns it."""
        lines = []
        for verb in ("check", "run"):
            r = run([verb, self.pipeline] + args, cwd=self.dir)
            self.assertEqual(r.returncode, 2, f"{verb}: {r.stderr}")
            errors = error_lines(r.stderr)
            self.assertEqual(len(errors), 1, f"{verb}: {r.stderr}")
            self.assertTrue(errors[0].startswith(first), f"{verb}: {errors[0]}")
            lines.append(errors[0])
        self.assertEqual(lines[0], lines[1], "check and run say the same")
        return lines[0]

    def test_an_unknown_id_or_position_names_the_set_as_typed(self):
        e = self.refused(["--set", "corse.fps=5"], "error: --set corse.fps=5: ")
        self.assertIn("did you mean 'coarse'", e)
        e = self.refused(["--set", "resample#3.fps=5"], "error: --set resample#3.fps=5: ")
        self.assertIn("2 'resample' stages", e)
        self.refused(["--set", "resample#0.fps=5"], "error: --set resample#0.fps=5: ")
        e = self.refused(["--set", "coarse.fps=-5"], "error: --set coarse.fps: ")
        self.assertIn("must be > 0", e)

    def test_run_help_documents_the_forms(self):
        r = run(["run", "--help"])
        self.assertEqual(r.returncode, 0, r.stderr)
        for part in ("STAGE#N.OPTION=VALUE", "ID.OPTION=VALUE", "resample#2.fps=30", "id: coarse"):
            self.assertIn(part, " ".join(r.stdout.split()))


def main():
    global TMP
    TMP = tempfile.mkdtemp(prefix="skelpipe_check_")
    try:
        return harness.run_module(sys.modules[__name__], sys.argv[1:])
    finally:
        harness.remove_tmp(TMP)


if __name__ == "__main__":
    sys.exit(main())
