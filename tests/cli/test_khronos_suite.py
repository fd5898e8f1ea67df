#!/usr/bin/python3
"""`skelpipe validate` against the Khronos glTF-Validator's own test files and expected verdicts.

../shared/khronos-suite holds the validator's test files for skins, animation, nodes, accessors,
buffer views, mesh data, GLB and JSON (and two extensions), each `X.gltf` / `X.glb` with the
validator's report beside it (`X.gltf.report.json`: the codes, severities and JSON pointers it
expects). Every file is in scope unless OUT_OF_SCOPE below names it, with the reason.

  * Verdict: skelpipe fails exactly the files the validator reports an error for (a file with only
    warnings, infos or hints passes), unless DECIDED_DIFFERENTLY names the file and why.
  * Codes: on a failed file, skelpipe's error codes are the validator's: at least one of them is
    one the validator reports for that file, and none is a code the validator does not report
    there (CODES_DIFFER names the file where the codes differ on purpose, and why).
  * Paths: for each code both report, at least one finding is on an object the validator names for
    that code: the same top-level element ("accessors[0]" for "/accessors/0/type"; the validator
    sometimes points one level deeper, at ".target" where skelpipe names the channel, or at the
    other channel of a duplicate pair). How many are at exactly the same path is printed.
  * The reader: each file the validator rejects for its GLB container or JSON text is refused by
    `skelpipe inspect` too (exit 1, one error line naming the file): every verb reads through it.
  * None crashes: one `validate` run over the whole suite exits 0 or 1, never with a signal.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_khronos_suite.py [-v] [-k PATTERN]

Environment: SKELPIPE_BIN (default /work/main/build/src/skelpipe), SKELPIPE_SOURCE_DIR (default: two
folders up from this script), SKELPIPE_CORPUS_DIR (the suite is its sibling folder khronos-suite),
SKELPIPE_KHRONOS_SUITE_DIR (overrides that). The last line printed is "N passed, M failed".
"""

import json
import os
import re
import subprocess
import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, str(HERE.parent / "support"))
import harness  # noqa: E402

SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent)).resolve()
BIN = Path(os.path.abspath(os.environ.get("SKELPIPE_BIN", "/work/main/build/src/skelpipe")))
CORPUS_DIR = Path(os.environ.get("SKELPIPE_CORPUS_DIR", SOURCE_DIR.parent / "shared" / "corpus")).resolve()
SUITE_DIR = Path(os.environ.get("SKELPIPE_KHRONOS_SUITE_DIR", CORPUS_DIR.parent / "khronos-suite")).resolve()

# The suite as copied (its README): 143 files with a report. A different count means the suite
# changed, or the search below lost some.
EXPECTED_FILES = 143

# Files this test does not hold skelpipe to, path relative to SUITE_DIR/test -> why.
OUT_OF_SCOPE = {}

# Files skelpipe decides differently from the validator on purpose, path -> why.
DECIDED_DIFFERENTLY = {}

# Files both tools fail, under different codes on purpose, path -> why.
CODES_DIFFER = {
    "base/data/node/infinite_transform.gltf":
        "a translation written as 1e309: the validator's JSON parser (Dart) reads it as Infinity and "
        "reports VALUE_NOT_IN_RANGE at /nodes/0/translation/0; skelpipe's parser refuses a number "
        "beyond the range of a double as invalid JSON (INVALID_JSON at line 8, column 17), since no "
        "reader of the file could hold its value",
}

# Codes of the validator's that mean "the container or JSON text is broken": the reader refuses
# such a file for every verb, not only validate.
READER_CODES = re.compile(r"^(GLB_.*|INVALID_JSON)$")

RUN_TIMEOUT = 300


def pointer_to_path(pointer):
    """The validator's JSON pointer as skelpipe writes the path: "/accessors/0/type" ->
    "accessors[0].type"; "" (the document) -> ""."""
    out = ""
    for part in pointer.split("/")[1:]:
        part = part.replace("~1", "/").replace("~0", "~")
        if part.isdigit():
            out += f"[{part}]"
        else:
            out += ("." if out else "") + part
    return out


def element(path):
    """The top-level element a skelpipe path is in: "animations[0].channels[1]" -> "animations[0]";
    a path without an index (the document, "asset", "extensionsUsed") is itself."""
    m = re.match(r"^[A-Za-z]+\[\d+\]", path)
    return m.group(0) if m else path


def load_suite():
    """[(relative path, absolute path, report)] of every suite file with a report, sorted."""
    files = []
    for report in sorted((SUITE_DIR / "test").rglob("*.report.json")):
        asset = report.with_name(report.name[: -len(".report.json")])
        with open(report, encoding="utf-8") as f:
            files.append((asset.relative_to(SUITE_DIR / "test").as_posix(), asset, json.load(f)))
    return files


def expected_errors(report):
    """code -> set of skelpipe-style paths, for the validator's error messages."""
    out = {}
    for m in report["issues"]["messages"]:
        if m["severity"] == 0:
            out.setdefault(m["code"], set()).add(pointer_to_path(m.get("pointer", "")))
    return out


class KhronosSuite(unittest.TestCase):
    files = []
    reports = {}  # absolute path -> skelpipe's file report (validate --format json)
    validate_run = None

    @classmethod
    def setUpClass(cls):
        if not (SUITE_DIR / "test").is_dir():
            raise RuntimeError(f"Khronos suite not found at {SUITE_DIR} (SKELPIPE_KHRONOS_SUITE_DIR)")
        cls.files = load_suite()
        paths = [str(f[1]) for f in cls.files]
        cls.validate_run = subprocess.run([str(BIN), "validate", "--format", "json", "-j", "2"] + paths,
                                 capture_output=True, text=True, timeout=RUN_TIMEOUT)
        if cls.validate_run.returncode in (0, 1):
            for rep in json.loads(cls.validate_run.stdout)["files"]:
                cls.reports[os.path.abspath(rep["file"])] = rep

    def test_suite_is_complete(self):
        self.assertEqual(len(self.files), EXPECTED_FILES, f"files with a report under {SUITE_DIR}")
        names = {f[0] for f in self.files}
        for listed in list(OUT_OF_SCOPE) + list(DECIDED_DIFFERENTLY) + list(CODES_DIFFER):
            self.assertIn(listed, names, "a listed file that the suite does not have")

    def test_no_crash(self):
        self.assertIn(self.validate_run.returncode, (0, 1),
                      f"validate over the suite exited {self.validate_run.returncode}: {self.validate_run.stderr[-2000:]}")
        self.assertEqual(len(self.reports), len(self.files), "one file report per suite file")

    def in_scope(self):
        for name, path, report in self.files:
            if name not in OUT_OF_SCOPE:
                yield name, path, report

    def test_verdicts_agree(self):
        agree, total = 0, 0
        for name, path, report in self.in_scope():
            total += 1
            rep = self.reports.get(str(path))
            with self.subTest(file=name):
                self.assertIsNotNone(rep, "no report")
                khronos_fails = report["issues"]["numErrors"] > 0
                skelpipe_fails = rep["status"] != "passed"
                got = sorted({f["code"] for f in rep["findings"] if f["severity"] == "error"})
                if name in DECIDED_DIFFERENTLY:
                    self.assertNotEqual(skelpipe_fails, khronos_fails,
                                        f"listed as decided differently ({DECIDED_DIFFERENTLY[name]}) "
                                        "but now agrees: remove it from the list")
                    continue
                self.assertEqual(skelpipe_fails, khronos_fails,
                                 f"Khronos errors {sorted(expected_errors(report))}, skelpipe {got}")
                agree += 1
        print(f"verdicts: {agree} of {total} in-scope files agree "
              f"({len(DECIDED_DIFFERENTLY)} decided differently on purpose, "
              f"{len(OUT_OF_SCOPE)} out of scope)")

    def test_codes_and_paths_agree(self):
        same_set = failing = exact_paths = shared_codes = 0
        for name, path, report in self.in_scope():
            rep = self.reports.get(str(path))
            expected = expected_errors(report)
            if rep is None or not expected or name in DECIDED_DIFFERENTLY:
                continue
            if name in CODES_DIFFER:
                self.assertNotEqual(rep["status"], "passed", f"{name} must fail ({CODES_DIFFER[name]})")
                continue
            failing += 1
            got = {}
            for f in rep["findings"]:
                if f["severity"] == "error":
                    got.setdefault(f["code"], set()).add(f["path"])
            with self.subTest(file=name):
                shared = set(got) & set(expected)
                self.assertTrue(shared, f"Khronos {sorted(expected)}, skelpipe {sorted(got)}")
                self.assertEqual(set(got) - set(expected), set(),
                                 f"codes the validator does not report here (it has {sorted(expected)})")
                for code in shared:
                    shared_codes += 1
                    exact_paths += bool(got[code] & expected[code])
                    self.assertTrue({element(p) for p in got[code]} & {element(p) for p in expected[code]},
                                    f"{code}: skelpipe at {sorted(got[code])}, "
                                    f"Khronos at {sorted(expected[code])}")
                if set(got) == set(expected):
                    same_set += 1
        print(f"codes: {same_set} of {failing} failing files get exactly the validator's error codes "
              f"({len(CODES_DIFFER)} under other codes on purpose); "
              f"{exact_paths} of {shared_codes} shared codes are at exactly the validator's path")

    def test_reader_refuses_broken_containers(self):
        for name, path, report in self.in_scope():
            codes = set(expected_errors(report))
            if not codes or not all(READER_CODES.match(c) for c in codes):
                continue
            with self.subTest(file=name):
                p = subprocess.run([str(BIN), "inspect", str(path)], capture_output=True, text=True,
                                   timeout=RUN_TIMEOUT)
                self.assertEqual(p.returncode, 1, p.stderr)
                errors = harness.error_lines(p.stderr)
                self.assertEqual(len(errors), 1, p.stderr)
                self.assertIn(path.name, errors[0])


if __name__ == "__main__":
    sys.exit(harness.run_module(sys.modules[__name__], sys.argv))
