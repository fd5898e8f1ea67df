#!/usr/bin/python3
"""Acceptance test 1 of issue 10: no write replaces a file the user has.

Every way an output can land on an input or a part of one (the main file, the .bin sidecar, an
image copy, the run report, validate's and sample's reports; by name, through `..`, through a
symlink to the file or to its folder, through a hard link) is tried through `copy`, `resample`,
`reduce`, `run`, `check`, `validate -o` and `sample --out`. Each must be refused before anything
is written: exit 2, exactly one `error:` line naming both files (the one that would be written
and the one it would replace), every input byte-identical afterwards (sha256) and no new file
anywhere in the tree. Includes the issue's repro (SimpleMorph.gltf -> simpleMorphAnimation.gltf in
the asset's folder, on a copy of the corpus asset). Then what must still work: a .gltf output
carries copies of its images beside it (the folder can be moved), and rewriting a previous output
replaces its own sidecars.

    SKELPIPE_BIN=build/src/skelpipe SKELPIPE_CORPUS_DIR=../shared/corpus \\
        /usr/bin/python3 tests/cli/test_output_safety.py [-k PATTERN]

Environment: SKELPIPE_BIN, SKELPIPE_SOURCE_DIR (default two folders up), SKELPIPE_CORPUS_DIR
(default SOURCE_DIR/../shared/corpus), SKELPIPE_KEEP_TMP=1. Last line: "N passed, M failed".
"""

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
import harness  # noqa: E402

SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent))
BIN = Path(os.environ.get("SKELPIPE_BIN", "/work/main/build/src/skelpipe"))
CORPUS = Path(os.environ.get("SKELPIPE_CORPUS_DIR", SOURCE_DIR.parent / "shared" / "corpus"))
FIXTURE = SOURCE_DIR / "fixtures" / "two_bone_arm.gltf"
TMP = None  # set in main()

# A 1x1 PNG (any bytes would do: images pass through undecoded).
PNG = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010806000000"
                    "1f15c4890000000d49444154789c6360f8cf00000301010018dd8db00000000049454e44ae426082")

VERBS = {  # verb -> extra flags
    "copy": [],
    "resample": ["--fps", "10"],
    "reduce": [],
}


def sha_tree(root):
    """{relative path: sha256} of every file below `root` (symlinks listed by their target)."""
    out = {}
    for dirpath, _dirs, files in os.walk(root):
        for f in files:
            p = Path(dirpath) / f
            rel = str(p.relative_to(root))
            if p.is_symlink():
                out[rel] = "link:" + os.readlink(p)
            else:
                out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def run(args, cwd):
    return subprocess.run([str(BIN)] + [str(a) for a in args], cwd=cwd, capture_output=True, text=True,
                          timeout=60)


class Tree:
    """A temporary tree: src/arm.gltf (+ arm.bin, + tex.png, + arm2.image0.png), a copy of
    corpus/SimpleMorph in sm/, a glb copy of the arm named after SimpleMorph's geometry buffer."""

    def __init__(self, name):
        self.root = harness.fresh_dir(TMP, name)
        src = self.root / "src"
        src.mkdir()
        p = run(["copy", FIXTURE, src / "arm.gltf"], self.root)
        assert p.returncode == 0, p.stderr
        doc = json.loads((src / "arm.gltf").read_text())
        # Two external images: tex.png, and one whose name is what `copy src/arm2.gltf` would
        # give its first image copy.
        doc["images"] = [{"uri": "tex.png"}, {"uri": "arm2.image0.png"}]
        (src / "arm.gltf").write_text(json.dumps(doc, indent=2))
        (src / "tex.png").write_bytes(PNG)
        (src / "arm2.image0.png").write_bytes(PNG + b"2")
        shutil.copytree(CORPUS / "SimpleMorph", self.root / "sm")
        for p in [self.root / "sm"] + list((self.root / "sm").iterdir()):  # the corpus is read-only
            p.chmod(p.stat().st_mode | 0o200)
        (self.root / "a").mkdir()
        p = run(["copy", FIXTURE, self.root / "a" / "simpleMorphGeometry.glb"], self.root)
        assert p.returncode == 0, p.stderr

    def snapshot(self):
        return sha_tree(self.root)


class OutputSafety(unittest.TestCase):
    def setUp(self):
        self.tree = Tree(self.id().split(".")[-1])
        self.root = self.tree.root

    def assert_refused(self, args, written, replaced, exit_code=2, where=None, cwd=None):
        """Runs skelpipe `args` in the tree: refused with `exit_code`, one error line naming the
        basenames `written` and `replaced`, and the tree (inputs, links, everything) unchanged."""
        before = self.tree.snapshot()
        p = run(args, cwd or self.root)
        msg = f"skelpipe {' '.join(map(str, args))}\nstdout: {p.stdout}\nstderr: {p.stderr}"
        self.assertEqual(p.returncode, exit_code, msg)
        errors = harness.error_lines(p.stderr)
        self.assertEqual(len(errors), 1, msg)
        self.assertEqual(len(p.stderr.strip().splitlines()), 1, msg)
        self.assertIn(written, errors[0], msg)
        self.assertIn(replaced, errors[0], msg)
        if where:
            self.assertRegex(errors[0], where, msg)
        self.assertEqual(self.tree.snapshot(), before, "the tree changed: " + msg)
        self.assertEqual(harness.temporaries(self.root), [], msg)
        return errors[0]

    # --- the single-file verbs -------------------------------------------------------------------

    def test_issue_repro_sidecar_onto_the_inputs_buffer(self):
        # Run in the asset's own folder, as the issue did.
        for verb, flags in VERBS.items():
            with self.subTest(verb=verb):
                err = self.assert_refused([verb, "SimpleMorph.gltf", "simpleMorphAnimation.gltf"] + flags,
                                          "simpleMorphAnimation.bin (the .bin of output simpleMorphAnimation.gltf)",
                                          "simpleMorphAnimation.bin (buffers[1] of input SimpleMorph.gltf)",
                                          cwd=self.root / "sm")
                self.assertTrue(err.startswith("error: simpleMorphAnimation.bin"), err)
                # And the input still loads.
                self.assertEqual(run(["inspect", "sm/SimpleMorph.gltf"], self.root).returncode, 0)

    def test_main_file_onto_the_input(self):
        os.symlink("src/arm.gltf", self.root / "link.gltf")
        os.link(self.root / "src" / "arm.gltf", self.root / "hard.gltf")
        os.symlink("src", self.root / "linkdir")
        ways = {
            "by name": "src/arm.gltf",
            "through ..": "src/../src/arm.gltf",
            "through a symlink": "link.gltf",
            "through a hard link": "hard.gltf",
            "through a symlinked folder": "linkdir/arm.gltf",
        }
        for verb, flags in VERBS.items():
            for way, out in ways.items():
                with self.subTest(verb=verb, way=way):
                    self.assert_refused([verb, "src/arm.gltf", out] + flags, Path(out).name, "input src/arm.gltf")

    def test_bin_sidecar_onto_a_buffer_of_the_input(self):
        os.symlink("src/arm.bin", self.root / "alias.bin")
        os.link(self.root / "src" / "arm.bin", self.root / "hl.bin")
        os.symlink("sm", self.root / "smlink")
        ways = {  # verb input, output, the .bin it would write
            "through ..": ("sm/SimpleMorph.gltf", "sm/../sm/simpleMorphGeometry.gltf", "simpleMorphGeometry.bin"),
            "through a symlink": ("src/arm.gltf", "alias.gltf", "alias.bin"),
            "through a hard link": ("src/arm.gltf", "hl.gltf", "hl.bin"),
            "through a symlinked folder": ("sm/SimpleMorph.gltf", "smlink/simpleMorphAnimation.gltf",
                                           "simpleMorphAnimation.bin"),
        }
        # By name: the issue's repro above.
        for verb, flags in VERBS.items():
            for way, (src, out, bin_name) in ways.items():
                with self.subTest(verb=verb, way=way):
                    self.assert_refused([verb, src, out] + flags, bin_name, "buffers[")

    def test_image_copy_onto_an_image_of_the_input(self):
        os.symlink("src/tex.png", self.root / "pic.image0.png")
        os.link(self.root / "src" / "tex.png", self.root / "hardpic.image0.png")
        ways = {
            "by name": ("src/arm2.gltf", "arm2.image0.png", "images[1]"),
            "through ..": ("src/../src/arm2.gltf", "arm2.image0.png", "images[1]"),
            "through a symlink": ("pic.gltf", "pic.image0.png", "images[0]"),
            "through a hard link": ("hardpic.gltf", "hardpic.image0.png", "images[0]"),
        }
        for verb, flags in VERBS.items():
            for way, (out, image, part) in ways.items():
                with self.subTest(verb=verb, way=way):
                    self.assert_refused([verb, "src/arm.gltf", out] + flags, image, part + " of input src/arm.gltf")

    def test_sidecar_onto_a_file_no_previous_output_claims(self):
        (self.root / "mine.bin").write_bytes(b"the user's own data")
        (self.root / "mine.image0.png").write_bytes(b"the user's own picture")
        (self.root / "pic.bin").write_bytes(b"")  # pic.gltf's .bin is free, its image copy is not
        os.rename(self.root / "mine.image0.png", self.root / "pic.image0.png")
        for verb, flags in VERBS.items():
            with self.subTest(verb=verb, sidecar=".bin"):
                self.assert_refused([verb, "src/arm.gltf", "mine.gltf"] + flags, "mine.bin", "previous mine.gltf")
            with self.subTest(verb=verb, sidecar="image"):
                (self.root / "pic.bin").unlink(missing_ok=True)
                self.assert_refused([verb, "src/arm.gltf", "pic.gltf"] + flags, "pic.image0.png", "previous pic.gltf")

    def test_sample_and_validate_reports_onto_an_input_or_a_part(self):
        os.symlink("sm/simpleMorphAnimation.bin", self.root / "report.json")
        cases = {
            "sample --out onto the input": (["sample", "src/arm.gltf", "--keys", "--out", "src/arm.gltf"], "arm.gltf"),
            "sample --out onto a buffer": (["sample", "sm/SimpleMorph.gltf", "--keys", "--out", "sm/../sm/simpleMorphGeometry.bin"],
                                           "simpleMorphGeometry.bin"),
            "validate -o onto an image": (["validate", "src/arm.gltf", "-o", "src/tex.png"], "tex.png"),
            "validate -o through a symlink": (["validate", "sm/SimpleMorph.gltf", "-o", "report.json"],
                                              "simpleMorphAnimation.bin"),
        }
        for name, (args, part) in cases.items():
            with self.subTest(case=name):
                self.assert_refused(args, Path(args[-1]).name, part)

    # --- pipelines: check and run ----------------------------------------------------------------

    def pipeline(self, name, inputs, output, overwrite=False):
        text = "version: 1\n" f"inputs: {json.dumps(inputs)}\n" f"output: {json.dumps(output)}\n"
        if overwrite:
            text += "overwrite: true\n"
        text += "stages:\n  - load: {}\n  - resample: { fps: 10 }\n  - write: {}\n"
        (self.root / name).write_text(text)
        return name

    def test_pipeline_outputs_onto_inputs_and_their_parts(self):
        os.link(self.root / "src" / "arm.gltf", self.root / "hard_arm.gltf")
        os.symlink("src", self.root / "srclink")
        (self.root / "hard").mkdir()
        os.link(self.root / "src" / "arm.gltf", self.root / "hard" / "arm.gltf")
        cases = {  # name -> (inputs, output template, written, replaced)
            "main by name": (["src/arm.gltf"], "src/{stem}.gltf", "arm.gltf", "input "),
            "main through ..": (["src/arm.gltf"], "src/../src/{stem}.gltf", "arm.gltf", "input "),
            "main through a symlinked folder": (["src/arm.gltf"], "srclink/{stem}.gltf", "arm.gltf", "input "),
            "main through a hard link": (["src/arm.gltf"], "hard/{stem}.gltf", "arm.gltf", "input "),
            "the issue's repro": (["sm/SimpleMorph.gltf"], "sm/simpleMorphAnimation.gltf",
                                  "simpleMorphAnimation.bin", "buffers[1] of input sm/SimpleMorph.gltf"),
            ".bin onto another input's buffer": (["a/simpleMorphGeometry.glb", "sm/SimpleMorph.gltf"],
                                                 "sm/{stem}.gltf", "simpleMorphGeometry.bin",
                                                 "buffers[0] of input sm/SimpleMorph.gltf"),
            "image copy onto an image": (["src/arm.gltf"], "src/{stem}2.gltf", "arm2.image0.png",
                                         "images[1] of input"),
        }
        for name, (inputs, output, written, replaced) in cases.items():
            for overwrite in (False, True):
                yaml = self.pipeline("p.yaml", inputs, output, overwrite)
                with self.subTest(case=name, overwrite=overwrite, verb="check"):
                    self.assert_refused(["check", yaml], written, replaced, where=r"p\.yaml:3:9: ")
                with self.subTest(case=name, overwrite=overwrite, verb="run"):
                    self.assert_refused(["run", yaml], written, replaced, where=r"p\.yaml:3:9: ")
                (self.root / "p.yaml").unlink()

    def test_run_output_flag_and_report_onto_inputs(self):
        yaml = self.pipeline("p.yaml", ["src/arm.gltf", "sm/SimpleMorph.gltf"], "out/{stem}.glb")
        os.symlink("sm/simpleMorphGeometry.bin", self.root / "geom_link.json")
        cases = {
            "--output onto an input": (["--output", "sm/{stem}.gltf"], "SimpleMorph.gltf", "input "),
            "--report onto an input": (["--report", "src/arm.gltf"], "arm.gltf", "input "),
            "--report onto a buffer through ..": (["--report", "sm/../sm/simpleMorphAnimation.bin"],
                                                  "simpleMorphAnimation.bin", "buffers[1]"),
            "--report onto a buffer through a symlink": (["--report", "geom_link.json"], "geom_link.json",
                                                         "simpleMorphGeometry.bin"),
            "--report onto an output": (["--report", "out/arm.glb"], "arm.glb", "output out/arm.glb"),
            "--report onto the pipeline file": (["--report", "p.yaml"], "p.yaml", "pipeline file"),
            "--report below a file": (["--report", "src/arm.gltf/run.json"], "src/arm.gltf/run.json",
                                      "is not a folder"),
        }
        for name, (flags, written, replaced) in cases.items():
            with self.subTest(case=name):
                where = r"error: --report: " if flags[0] == "--report" else r"error: --output: "
                self.assert_refused(["run", yaml] + flags, written, replaced, where=where)
        self.assertFalse((self.root / "out").exists(), "refused runs must write no output")

    # --- what must still work --------------------------------------------------------------------

    def test_report_folder_is_made_as_the_outputs_are(self):
        # README command 1 writes out/default-report.json into an out/ that does not exist yet.
        yaml = self.pipeline("p.yaml", ["src/arm.gltf"], "out/{stem}.glb")
        p = run(["run", yaml, "--report", "reports/today/run.json"], cwd=self.root)
        self.assertEqual(p.returncode, 0, p.stderr)
        report = json.loads((self.root / "reports" / "today" / "run.json").read_text())
        self.assertEqual(report["counts"]["ok"], 1)

    def test_gltf_output_carries_its_images_and_can_be_moved(self):
        (self.root / "ship").mkdir()
        p = run(["copy", "src/arm.gltf", "ship/arm.gltf"], self.root)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(sorted(os.listdir(self.root / "ship")),
                         ["arm.bin", "arm.gltf", "arm.image0.png", "arm.image1.png"])
        doc = json.loads((self.root / "ship" / "arm.gltf").read_text())
        self.assertEqual([i["uri"] for i in doc["images"]], ["arm.image0.png", "arm.image1.png"])
        self.assertEqual((self.root / "ship" / "arm.image0.png").read_bytes(), PNG)
        self.assertEqual((self.root / "ship" / "arm.image1.png").read_bytes(), PNG + b"2")
        # A previous output's sidecars are its own: writing it again replaces them.
        p = run(["resample", "src/arm.gltf", "ship/arm.gltf", "--fps", "10"], self.root)
        self.assertEqual(p.returncode, 0, p.stderr)
        # The folder moves: its copy into a .glb embeds the images without a warning.
        shutil.move(self.root / "ship", self.root / "shipped")
        p = run(["copy", "shipped/arm.gltf", "moved.glb"], self.root)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertNotIn("warning", p.stderr)


def main():
    return harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_output_safety_")


if __name__ == "__main__":
    sys.exit(main())
