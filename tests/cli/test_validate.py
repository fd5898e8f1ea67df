#!/usr/bin/python3
"""Acceptance test of `skelpipe validate` (the verb) and the `validate` stage.

  * Exit codes: 0 when no file has an error (the fixtures, as .gltf and as .glb), 1 when one has,
    2 for usage and configuration errors (no input, a missing input, a bad --format or -j, a rules
    file with an error: exactly one `error:` line naming RULES:LINE:COL, positions read off the
    rules files written below).
  * Rules files: every key of ValidateRules accepted, and each one shown to act (a file built to
    cross the threshold gets the documented code, a file that stays inside it does not);
    `severity:` overrides (warning -> error fails the file, `off` removes the finding); `ignore:` by
    code, by glTF path (`*` wildcard, brackets literal) and by file glob.
  * --warnings-as-errors; -j 1, 3 and 4 give identical reports (but for timings), files sorted
    whatever the order of the arguments; text lines (infos listed with -v only); --format json
    fields; --format junit (xml.etree); findings over the per-code cap counted, not listed;
    --output writes atomically (rename: a hard link to the old report keeps the old bytes, no
    temporary left), and a failing run's report is written too.
  * --list-checks lists the catalogue (parsed from src/model/finding.cc) exactly once each, with
    its severities; every catalogue code is named in at least one test source; every code of the
    structure/skin/animation groups is a Khronos glTF-Validator error code (its ISSUES.md).
  * Structural mutations of fixtures/two_bone_arm.gltf, one or more per Khronos-shared code: the
    live Khronos validator (tests/tools/validate.mjs) and skelpipe both name the code, and report
    the same set of Khronos-shared error codes.
  * The corpus (../shared/corpus, 28 assets) in one `skelpipe validate --format json` call, compared
    asset by asset with a live Khronos run: no error where Khronos has none, and every Khronos error
    code of the catalogue reported (CesiumMan: ACCESSOR_WEIGHTS_NON_NORMALIZED; UnassignedSkeleton:
    ACCESSOR_INVALID_IBM and ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE).
  * Bad files (the cases of test_bad_input.py, imported, plus truncations, garbage, JSON that is not
    glTF, huge declared sizes, 10,000-deep nesting (refused past 128 levels), invalid UTF-8 and
    control characters in names and file names): exit 1 (0 allowed where the file may be valid), never a signal or a sanitizer
    report, an error finding with a catalogue code, within a 20 s hang guard; text reports are valid
    UTF-8 without control characters, JSON parses, JUnit parses.
  * The stage: load -> validate -> write; `fail_on: error` stops the bad file (finding in the
    message, no output), `fail_on: never` writes both; rules file and options of the stage;
    `skelpipe stages validate`.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_validate.py [-v] [-k PATTERN]

Environment: SKELPIPE_BIN (default /work/main/build/src/skelpipe), SKELPIPE_SOURCE_DIR (default: two
folders up from this script), SKELPIPE_CORPUS_DIR (default: SOURCE_DIR/../shared/corpus),
SKELPIPE_TOOLS_DIR (default: SOURCE_DIR/tests/tools), SKELPIPE_KEEP_TMP=1 (keep the temporary
folder). The last line printed is "N passed, M failed"; the exit code is non-zero when M > 0.
"""

import base64
import collections
import concurrent.futures
import hashlib
import json
import math
import os
import random
import re
import struct
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
from pathlib import Path, PurePosixPath

import numpy as np

HERE = Path(__file__).resolve().parent
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "support"))
import harness  # noqa: E402
# The broken-file builders and cases of the loader's own test, reused as they are.
import test_bad_input as bad  # noqa: E402

SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent)).resolve()
BIN = Path(os.path.abspath(os.environ.get("SKELPIPE_BIN", "/work/main/build/src/skelpipe")))
CORPUS_DIR = Path(os.environ.get("SKELPIPE_CORPUS_DIR", SOURCE_DIR.parent / "shared" / "corpus")).resolve()
TOOLS_DIR = Path(os.environ.get("SKELPIPE_TOOLS_DIR", SOURCE_DIR / "tests" / "tools")).resolve()
FIXTURES = SOURCE_DIR / "fixtures"
CATALOGUE_SOURCE = SOURCE_DIR / "src" / "model" / "finding.cc"

RUN_TIMEOUT = 300
HANG_GUARD_S = 20  # bad files: a run that takes longer is a hang (a guard, not a timing check)
from harness import error_lines, temporaries  # noqa: E402
SANITIZER_MARKERS = bad.SANITIZER_MARKERS
TMP = None  # the temporary folder, set in main()

# The keys of ValidateRules that read_rule_options declares (include/skelpipe/stages/validate.h),
# with the defaults and units the header documents.
RULE_KEYS = {
    "max_step_deg": (60, "deg"),
    "redundant_run": (3, None),
    "expect_fps": (0, "Hz"),
    "bone_length_tolerance_m": (1e-3, "m"),
    "ibm_tolerance_m": (1e-3, "m"),
    "ibm_tolerance_deg": (0.5, "deg"),
    "min_duration_s": (0, "s"),
    "max_duration_s": (0, "s"),
    "max_joints": (0, None),
    "min_rig_height_m": (0.01, "m"),
    "max_rig_height_m": (20, "m"),
    "required_animations": (None, None),
    "joint_name_pattern": (None, None),
    "animation_name_pattern": (None, None),
}
GROUP_ORDER = ["file", "schema", "extension", "structure", "skin", "animation", "quality", "policy"]


# ------------------------------------------------------------------------------------------------
# Running skelpipe

class Run:
    def __init__(self, argv, rc, out, err, seconds, timed_out=False):
        self.argv, self.rc, self.out, self.seconds, self.timed_out = argv, rc, out, seconds, timed_out
        self.err = err.decode("utf-8", "replace")

    def describe(self):
        what = "TIMEOUT" if self.timed_out else f"exit {self.rc}"
        err = self.err if len(self.err) < 3000 else self.err[:3000] + "...[truncated]"
        out = self.out[:1500]
        return (f"\n$ {' '.join(str(a) for a in self.argv)}\n  -> {what} in {self.seconds:.2f} s\n"
                f"  stderr: {err!r}\n  stdout: {out!r}")

    @property
    def text(self):
        """stdout as UTF-8 (strict: a report must be valid UTF-8)."""
        return self.out.decode("utf-8")

    def json(self):
        return json.loads(self.out.decode("utf-8"))


def run(args, cwd=None, timeout=RUN_TIMEOUT):
    argv = [str(BIN)] + [a if isinstance(a, (str, bytes)) else str(a) for a in args]
    start = time.monotonic()
    try:
        p = subprocess.run(argv, cwd=cwd, capture_output=True, timeout=timeout,
                           stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired as e:
        return Run(argv, None, e.stdout or b"", e.stderr or b"", time.monotonic() - start, True)
    return Run(argv, p.returncode, p.stdout, p.stderr, time.monotonic() - start)


def fresh_dir(name):
    return harness.fresh_dir(TMP, name)


def path_key(p):
    """The order of std::filesystem::path comparison: component by component."""
    return PurePosixPath(p).parts


class Case(unittest.TestCase):
    maxDiff = None

    def assert_clean_exit(self, r, codes, what=""):
        """Finished (no hang), not killed, no sanitizer report, exit code in `codes`."""
        info = (what + r.describe()) if what else r.describe()
        self.assertFalse(r.timed_out, "no hang" + info)
        self.assertIsNotNone(r.rc, info)
        self.assertGreaterEqual(r.rc, 0, "killed by a signal" + info)
        self.assertLess(r.rc, 128, "crashed (exit >= 128)" + info)
        for marker in SANITIZER_MARKERS:
            self.assertNotIn(marker, r.err, "sanitizer report" + info)
        self.assertIn(r.rc, codes, f"exit code in {codes}" + info)

    def validate_json(self, args, codes, cwd=None):
        r = run(["validate", "--format", "json"] + list(args), cwd=cwd)
        self.assert_clean_exit(r, codes)
        return r.json()

    def findings(self, report, file=None):
        if file is None:
            self.assertEqual(len(report["files"]), 1)
            return report["files"][0]["findings"]
        for f in report["files"]:
            if f["file"] == str(file):
                return f["findings"]
        self.fail(f"{file} not in the report: {[f['file'] for f in report['files']]}")

    def codes_of(self, findings, severity=None):
        return [f["code"] for f in findings if severity is None or f["severity"] == severity]


# ------------------------------------------------------------------------------------------------
# The catalogue, read from its source (src/model/finding.cc): code -> (severity, group)

def catalogue():
    text = CATALOGUE_SOURCE.read_text()
    body = text[text.index("kChecks[]"):]
    entries = re.findall(r'\{"([A-Z0-9_]+)",\s*(error|warning|info),\s*(\w+),', body)
    if len(entries) < 30:
        raise RuntimeError(f"cannot read the catalogue from {CATALOGUE_SOURCE}")
    return entries


# ------------------------------------------------------------------------------------------------
# Building files from fixtures/two_bone_arm.gltf (3 joints shoulder -> elbow -> hand, nodes 0-2;
# arm_mesh node 3; hand_target node 4; animation `wave`: 31 keys at 30 fps over 1 s, sampler k for
# channel k: 0 shoulder rotation, 1 shoulder translation, 2 elbow rotation, 3 hand rotation).

NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
ELBOW_ROTATION = 9   # accessor of sampler 2
TIMES = 6            # the shared time accessor


def arm():
    doc, data = bad.load_base()
    assert [n["name"] for n in doc["nodes"]] == ["shoulder", "elbow", "hand", "arm_mesh", "hand_target"]
    assert doc["animations"][0]["samplers"][2]["output"] == ELBOW_ROTATION
    return doc, data


def save(path, doc, data):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(bad.gltf_text(doc, data))
    return path


def _span(doc, a):
    acc = doc["accessors"][a]
    view = doc["bufferViews"][acc["bufferView"]]
    assert "byteStride" not in view
    offset = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    return offset, acc["count"], NCOMP[acc["type"]]


def read_floats(doc, data, a):
    offset, count, n = _span(doc, a)
    assert doc["accessors"][a]["componentType"] == 5126
    return np.frombuffer(bytes(data[offset: offset + 4 * count * n]), "<f4").reshape(count, n).astype(np.float64)


def write_floats(doc, data, a, values):
    offset, count, n = _span(doc, a)
    values = np.asarray(values, dtype="<f4").reshape(count, n)
    data[offset: offset + 4 * count * n] = values.tobytes()


def add_accessor(doc, data, values, type_, name):
    values = np.asarray(values, dtype="<f4")
    view = bad.append_view(doc, data, values.tobytes(), name)
    count = values.shape[0]
    doc["accessors"].append({"bufferView": view, "componentType": 5126, "count": count,
                             "type": type_, "name": name})
    return len(doc["accessors"]) - 1


def add_channel(doc, sampler, node, path):
    doc["animations"][0]["channels"].append({"sampler": sampler, "target": {"node": node, "path": path}})
    return len(doc["animations"][0]["channels"]) - 1


def add_sampler(doc, input_, output, interpolation="LINEAR"):
    doc["animations"][0]["samplers"].append({"input": input_, "output": output,
                                             "interpolation": interpolation})
    return len(doc["animations"][0]["samplers"]) - 1


def quaternion_steps_deg(q):
    """Rotation between neighbouring unit quaternion keys (q ~ -q), degrees."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    dots = np.abs(np.sum(q[1:] * q[:-1], axis=1))
    return np.degrees(2 * np.arccos(np.clip(dots, 0, 1)))


def mat4(column_major):
    return np.asarray(column_major, dtype=np.float64).reshape(4, 4).T


def build_base(path):
    doc, data = arm()
    return save(path, doc, data)


def build_flip(path, key=10):
    """The elbow's rotation key `key` negated: the same rotation, the other hemisphere (two
    neighbouring dots < 0 on channel 2); nothing else changes."""
    doc, data = arm()
    q = read_floats(doc, data, ELBOW_ROTATION)
    assert np.dot(q[key - 1], q[key]) > 0 and np.dot(q[key], q[key + 1]) > 0
    q[key] = -q[key]
    write_floats(doc, data, ELBOW_ROTATION, q)
    return save(path, doc, data)


def build_weights(path, scale=1.5):
    """Vertex 0's WEIGHTS_0 scaled by `scale`: its weights no longer sum to 1."""
    doc, data = arm()
    w_acc = doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]
    w = read_floats(doc, data, w_acc)
    assert abs(w[0].sum() - 1) < 1e-6
    w[0] *= scale
    write_floats(doc, data, w_acc, w)
    return save(path, doc, data)


def build_redundant(path, first=1, length=5):
    """Keys first..first+length-1 of the elbow's rotation all equal to key `first` (a run of
    exactly `length` keys: its neighbours differ from it)."""
    doc, data = arm()
    q = read_floats(doc, data, ELBOW_ROTATION)
    q[first: first + length] = q[first]
    for k in (first - 1, first + length):
        assert np.abs(q[k] - q[first]).max() > 1e-3, "the run must not extend to a neighbour"
    write_floats(doc, data, ELBOW_ROTATION, q)
    return save(path, doc, data)


def build_elbow_translation(path, values):
    """A LINEAR translation channel on the elbow (a non-root joint; rest (0.3, 0, 0)) with `values`
    at the 31 shared key times: channel 4."""
    doc, data = arm()
    out = add_accessor(doc, data, values, "VEC3", "elbow.translation")
    add_channel(doc, add_sampler(doc, TIMES, out), 1, "translation")
    return save(path, doc, data)


def build_elbow_scale(path, values):
    doc, data = arm()
    out = add_accessor(doc, data, values, "VEC3", "elbow.scale")
    add_channel(doc, add_sampler(doc, TIMES, out), 1, "scale")
    return save(path, doc, data)


def build_pivot(path):
    """A non-joint node `pivot` (identity) between shoulder and elbow, its rotation animated with
    the elbow's keys (channel 4): inside the skinned hierarchy but no joint."""
    doc, data = arm()
    doc["nodes"].append({"name": "pivot", "children": [1]})
    doc["nodes"][0]["children"] = [5]
    add_channel(doc, 2, 5, "rotation")
    return save(path, doc, data)


def build_target_animated(path):
    """hand_target (a scene root outside the skeleton) animated with the shoulder's translation."""
    doc, data = arm()
    add_channel(doc, 1, 4, "translation")
    return save(path, doc, data)


def build_ibm(path, matrix, joint=2):
    """The inverse bind matrix of skin joint `joint` pre-multiplied by `matrix` (4x4)."""
    doc, data = arm()
    m = read_floats(doc, data, 0)
    ibm = mat4(m[joint])
    m[joint] = (matrix @ ibm).T.reshape(16)
    write_floats(doc, data, 0, m)
    return save(path, doc, data)


def translation(d):
    m = np.eye(4)
    m[:3, 3] = d
    return m


def rotation_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    return m


def glb_of(gltf_path, glb_path):
    doc = json.loads(Path(gltf_path).read_text())
    uri = doc["buffers"][0]["uri"]
    data = bytearray(base64.b64decode(uri.split(",", 1)[1]))
    Path(glb_path).write_bytes(bad.glb_bytes(doc, data))
    return Path(glb_path)


# ------------------------------------------------------------------------------------------------
# Exit codes and usage

class ExitCodes(Case):
    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("exit")
        cls.base = build_base(cls.dir / "base.gltf")
        cls.weights = build_weights(cls.dir / "weights.gltf")

    def test_every_fixture_passes_with_no_error(self):
        # Every glTF below fixtures/ (PAB_Walk/ holds the default pipeline's walk).
        fixtures = sorted([p for p in FIXTURES.rglob("*") if p.suffix in (".gltf", ".glb")], key=path_key)
        self.assertGreaterEqual(len(fixtures), 9)
        r = run(["validate", "--format", "json", "fixtures"], cwd=SOURCE_DIR)
        self.assert_clean_exit(r, (0,))
        rep = r.json()
        self.assertEqual([f["file"] for f in rep["files"]],
                         [str(p.relative_to(SOURCE_DIR)) for p in fixtures],
                         "the folder is searched, files in sorted order, paths as spelled")
        for f in rep["files"]:
            with self.subTest(file=f["file"]):
                self.assertEqual(f["status"], "passed")
                self.assertEqual(self.codes_of(f["findings"], "error"), [])

    def test_every_fixture_as_glb_passes_with_no_error(self):
        d = fresh_dir("fixtures_glb")
        gltfs = sorted(FIXTURES.glob("*.gltf"))
        for p in gltfs:
            glb_of(p, d / (p.stem + ".glb"))
        rep = self.validate_json(["-j", "2", "."], (0,), cwd=d)
        self.assertEqual(len(rep["files"]), len(gltfs))
        for f in rep["files"]:
            with self.subTest(file=f["file"]):
                self.assertTrue(f["file"].endswith(".glb"))
                self.assertEqual(self.codes_of(f["findings"], "error"), [])

    def test_an_unreadable_file_is_a_finding(self):
        """chmod 000 (run as `nobody` when the test runs as root, who reads anything)."""
        d = Path(tempfile.mkdtemp(prefix="skelpipe-validate-unreadable-"))
        try:
            os.chmod(d, 0o755)
            p = build_base(d / "locked.gltf")
            os.chmod(p, 0)
            as_nobody = None
            binary = BIN
            if os.geteuid() == 0:
                def as_nobody():
                    os.setgroups([])
                    os.setgid(65534)
                    os.setuid(65534)
                # `nobody` must reach the binary: every folder above it searchable by others.
                if not all(os.stat(q).st_mode & 0o001 for q in [BIN, *BIN.parents]):
                    binary = d / "skelpipe"
                    shutil.copy(BIN, binary)
            argv = [str(binary), "validate", "--format", "json", "locked.gltf"]
            p_ = subprocess.run(argv, cwd=d, capture_output=True, timeout=RUN_TIMEOUT,
                                stdin=subprocess.DEVNULL, preexec_fn=as_nobody)
            r = Run(argv, p_.returncode, p_.stdout, p_.stderr, 0)
            self.assert_clean_exit(r, (1,))
            self.assertEqual(self.codes_of(self.findings(r.json()), "error"), ["FILE_UNREADABLE"])
        finally:
            shutil.rmtree(d, ignore_errors=True)

    def test_a_file_too_large_to_read_is_a_finding(self):
        p = self.dir / "huge.glb"
        with open(p, "wb") as f:
            f.truncate(2 ** 40)  # 1 TiB, sparse: no disk space used
        try:
            rep = self.validate_json(["huge.glb"], (1,), cwd=self.dir)
            self.assertEqual(self.codes_of(self.findings(rep), "error"), ["FILE_UNREADABLE"])
        finally:
            p.unlink()

    def test_minimal_gltf_passes(self):
        p = self.dir / "minimal.gltf"
        p.write_text('{"asset": {"version": "2.0"}}')
        rep = self.validate_json([p], (0,))
        self.assertEqual(self.codes_of(self.findings(rep), "error"), [])

    def test_a_broken_file_fails_with_exit_1(self):
        rep = self.validate_json([self.weights], (1,))
        self.assertEqual(rep["files"][0]["status"], "failed")
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", self.codes_of(self.findings(rep), "error"))

    def test_one_broken_file_among_good_ones_fails_the_run_and_only_itself(self):
        rep = self.validate_json(["base.gltf", "weights.gltf"], (1,), cwd=self.dir)
        status = {f["file"]: f["status"] for f in rep["files"]}
        self.assertEqual(status, {"base.gltf": "passed", "weights.gltf": "failed"})
        self.assertEqual(rep["summary"]["failed"], 1)

    def expect_usage_error(self, args, parts=(), one_error_line=True, cwd=None):
        r = run(["validate"] + args, cwd=cwd or self.dir)
        self.assert_clean_exit(r, (2,))
        self.assertEqual(r.out, b"", "no report on a usage error" + r.describe())
        if one_error_line:
            errors = error_lines(r.err)
            self.assertEqual(len(errors), 1, r.describe())
            for part in parts:
                self.assertIn(part, errors[0], r.describe())
        else:
            for part in parts:
                self.assertIn(part, r.err, r.describe())
        return r

    def test_no_input_is_a_usage_error(self):
        self.expect_usage_error([], ["no input"])

    def test_a_missing_input_is_a_usage_error(self):
        self.expect_usage_error(["base.gltf", "missing.gltf"], ["missing.gltf"])

    def test_a_glob_that_matches_nothing_is_a_usage_error(self):
        self.expect_usage_error(["nothing/**/*.glb"], ["nothing/**/*.glb"])

    def test_a_bad_format_is_a_usage_error(self):
        self.expect_usage_error(["--format", "xml", "base.gltf"], ["--format"], one_error_line=False)

    def test_negative_jobs_is_a_usage_error(self):
        # -j 0 is one job per core, as for `run` (tests/cli/test_cli_numbers.py feeds -j every
        # bad number); a negative count is refused, naming the flag as typed.
        self.expect_usage_error(["-j", "-1", "base.gltf"], ["-j"])

    def test_a_missing_rules_file_is_a_usage_error(self):
        self.expect_usage_error(["--rules", "nope.yaml", "base.gltf"], ["nope.yaml"], one_error_line=False)

    def test_an_output_in_a_missing_folder_is_an_error_and_writes_nothing(self):
        r = self.expect_usage_error(["-o", "no/such/folder/r.json", "--format", "json", "base.gltf"],
                                    ["no/such/folder/r.json"])
        self.assertFalse((self.dir / "no").exists(), r.describe())
        self.assertEqual(temporaries(self.dir), [])


# ------------------------------------------------------------------------------------------------
# Rules files

def position(text, marked):
    """(line, col), 1-based, of the '|' in `marked`, which occurs in `text` without the '|'."""
    needle = marked.replace("|", "")
    at = text.index(needle) + marked.index("|")
    line = text.count("\n", 0, at) + 1
    col = at - (text.rfind("\n", 0, at) + 1) + 1
    return line, col


# (name, rules text, the fault marked with '|' (a unique piece of the text), parts of the message)
BAD_RULES = [
    ("unknown_key", "version: 1\nmax_step_dg: 45\n", "|max_step_dg",
     ["unknown option 'max_step_dg'", "did you mean 'max_step_deg'"]),
    ("unknown_key_far_from_any", "version: 1\ncompletely_unrelated: 1\n", "|completely_unrelated",
     ["unknown option 'completely_unrelated'"]),
    ("max_step_deg_zero", "version: 1\nmax_step_deg: 0\n", "max_step_deg: |0",
     ["max_step_deg", "must be", "got 0"]),
    ("max_step_deg_not_a_number", "max_step_deg: lots\n", "max_step_deg: |lots", ["max_step_deg"]),
    ("redundant_run_below_3", "redundant_run: 2\n", "redundant_run: |2", ["redundant_run", "got 2"]),
    ("max_joints_not_an_integer", "max_joints: 2.5\n", "max_joints: |2.5", ["max_joints"]),
    ("expect_fps_negative", "expect_fps: -30\n", "expect_fps: |-30", ["expect_fps", "got -30"]),
    ("required_animations_a_map", "required_animations: {idle: 1}\n", "required_animations: |{",
     ["required_animations"]),
    ("version_2", "version: 2\nmax_step_deg: 45\n", "version: |2", ["`version` must be 1"]),
    ("duplicate_key", "max_step_deg: 30\nexpect_fps: 30\nmax_step_deg: 40\n", "fps: 30\n|max_step_deg",
     ["max_step_deg", "given twice"]),
    ("top_level_list", "- max_step_deg\n", "|- max_step_deg", ["map of rules"]),
    ("severity_code_typo", "version: 1\nseverity:\n  QUATERNION_HEMISPHERE_FLP: error\n",
     "|QUATERNION_HEMISPHERE_FLP",
     ["unknown check code 'QUATERNION_HEMISPHERE_FLP'", "did you mean 'QUATERNION_HEMISPHERE_FLIP'"]),
    ("severity_bad_value", "severity: { REDUNDANT_KEYS: loud }\n", "REDUNDANT_KEYS: |loud",
     ["REDUNDANT_KEYS", "loud", "error | warning | info | off"]),
    ("severity_not_a_map", "severity: [REDUNDANT_KEYS]\n", "severity: |[", ["severity"]),
    ("ignore_unknown_key", 'ignore:\n  - { code: REDUNDANT_KEYS, fiel: "a.gltf" }\n', "|fiel",
     ["unknown option 'ignore[0].fiel'", "did you mean 'file'"]),
    ("ignore_unknown_code", "ignore:\n  - NOT_A_CHECK_AT_ALL\n", "|NOT_A_CHECK_AT_ALL",
     ["unknown check code 'NOT_A_CHECK_AT_ALL'"]),
    ("ignore_code_typo_in_map", "ignore:\n  - { code: REDUNDANT_KEY }\n", "|{ code: REDUNDANT_KEY",
     ["did you mean 'REDUNDANT_KEYS'"]),
    ("ignore_empty_entry", "ignore:\n  - {}\n", "- |{}", ["at least one of"]),
    ("ignore_not_a_list", "ignore: REDUNDANT_KEYS\n", "ignore: |REDUNDANT_KEYS", ["ignore"]),
    ("joint_name_pattern_invalid_regex", 'version: 1\njoint_name_pattern: "([a-z"\n',
     'joint_name_pattern: |"', ["joint_name_pattern", "not a valid regular expression"]),
    ("animation_name_pattern_invalid_regex", 'animation_name_pattern: "*walk"\nmax_joints: 10\n',
     'animation_name_pattern: |"', ["animation_name_pattern", "not a valid regular expression"]),
]


class RulesFileErrors(Case):
    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("rules_errors")
        build_base(cls.dir / "base.gltf")
        (cls.dir / "rules").mkdir()

        def one(case):
            name, text = case[0], case[1]
            (cls.dir / f"rules/{name}.yaml").write_text(text)
            fmt = "json" if len(name) % 2 else "text"  # either format: the rules are read first
            return name, run(["validate", "--rules", f"rules/{name}.yaml", "--format", fmt,
                              "-o", f"out_{name}.txt", "base.gltf"], cwd=cls.dir)

        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            cls.results = dict(pool.map(one, BAD_RULES))

    def check_bad_rules(self, name, text, marked, parts):
        rules = f"rules/{name}.yaml"
        line, col = position(text, marked)
        r = self.results[name]
        self.assert_clean_exit(r, (2,))
        errors = error_lines(r.err)
        self.assertEqual(len(errors), 1, r.describe())
        prefix = f"error: {rules}:{line}:{col}: "
        self.assertTrue(errors[0].startswith(prefix), f"expected {prefix!r}" + r.describe())
        for part in parts:
            self.assertIn(part, errors[0], r.describe())
        self.assertEqual(r.out, b"")
        self.assertFalse((self.dir / f"out_{name}.txt").exists(), "no report after a rules error")

    def test_invalid_yaml_names_a_position(self):
        (self.dir / "rules" / "invalid.yaml").write_text("version: 1\nmax_step_deg: [1, 2\n")
        r = run(["validate", "--rules", "rules/invalid.yaml", "base.gltf"], cwd=self.dir)
        self.assert_clean_exit(r, (2,))
        errors = error_lines(r.err)
        self.assertEqual(len(errors), 1, r.describe())
        self.assertRegex(errors[0], r"^error: rules/invalid\.yaml:\d+:\d+: ")
        self.assertIn("invalid YAML", errors[0])
        self.assertEqual(r.out, b"")

    def test_an_empty_rules_file_is_the_defaults(self):
        (self.dir / "rules" / "empty.yaml").write_text("")
        a = run(["validate", "--rules", "rules/empty.yaml", "base.gltf"], cwd=self.dir)
        b = run(["validate", "base.gltf"], cwd=self.dir)
        self.assert_clean_exit(a, (0,))
        self.assertEqual(a.out, b.out)


def _add_bad_rules_case(case):
    def test(self):
        self.check_bad_rules(*case)
    test.__name__ = "test_" + case[0]
    setattr(RulesFileErrors, test.__name__, test)


for _case in BAD_RULES:
    _add_bad_rules_case(_case)


class Rules(Case):
    """Every rule key is accepted, and each acts: the documented code past its threshold, none
    inside it. Files are built so that the reference value is known here (steps computed with
    numpy from the keys, lengths and offsets chosen). To keep a sanitizer build quick, each rules
    text is run once over all the files below (findings are per file); the thresholds are set on
    both sides of each reference value by LOOSE (every key, nothing crossed) and TIGHT (every
    threshold crossed)."""

    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("rules")
        d = cls.dir
        cls.base = build_base(d / "base.gltf")
        cls.flip = build_flip(d / "flip.gltf")
        cls.weights = build_weights(d / "weights.gltf")
        cls.redundant = build_redundant(d / "redundant.gltf")  # a run of exactly 5 keys
        k = np.arange(31) / 30
        cls.stretch = build_elbow_translation(d / "stretch.gltf",  # 0.02 m longer at the end
                                              np.stack([0.3 + 0.02 * k, 0 * k, 0 * k], axis=1))
        theta = 0.5 * k
        cls.swing = build_elbow_translation(d / "swing.gltf",  # moves, keeps its 0.3 m length
                                            np.stack([0.3 * np.cos(theta), 0.3 * np.sin(theta), 0 * k], axis=1))
        cls.scaled = build_elbow_scale(d / "scaled.gltf",
                                       np.stack([1 + 0.2 * k, 1 + 0 * k, 1 + 0 * k], axis=1))
        cls.unit_scale = build_elbow_scale(d / "unit_scale.gltf", np.ones((31, 3)))
        cls.pivot = build_pivot(d / "pivot.gltf")
        cls.target = build_target_animated(d / "target.gltf")
        cls.ibm_moved = build_ibm(d / "ibm_moved.gltf", translation([0.005, 0, 0]))  # 5 mm
        cls.ibm_turned = build_ibm(d / "ibm_turned.gltf", rotation_z(2.0))            # 2 deg
        cls.files = sorted(p.name for p in d.glob("*.gltf"))
        doc, data = arm()
        rot_channels = {c: doc["animations"][0]["samplers"][ch["sampler"]]["output"]
                        for c, ch in enumerate(doc["animations"][0]["channels"])
                        if ch["target"]["path"] == "rotation"}
        cls.max_steps = {c: float(quaternion_steps_deg(read_floats(doc, data, a)).max())
                         for c, a in rot_channels.items()}
        low = min(cls.max_steps.values())
        others = max(v for c, v in cls.max_steps.items() if c != 2)
        cls.mid_step = (cls.max_steps[2] + others) / 2
        (d / "r").mkdir()
        cls.LOOSE = ("version: 1\n"
                     f"max_step_deg: {max(cls.max_steps.values()) * 1.5:.6f}\n"
                     "redundant_run: 6\n"
                     "expect_fps: 30\n"
                     "bone_length_tolerance_m: 0.05\n"
                     "ibm_tolerance_m: 0.01\n"
                     "ibm_tolerance_deg: 5\n"
                     "min_duration_s: 0.5\n"
                     "max_duration_s: 1.5\n"
                     "max_joints: 3\n"
                     "min_rig_height_m: 0.02\n"
                     "max_rig_height_m: 5\n"
                     "required_animations: [wave]\n"
                     'joint_name_pattern: "(shoulder|elbow|hand)"\n'
                     'animation_name_pattern: "idle|wave"\n'
                     "severity: { KEYS_OFF_RATE: error, ROTATION_STEP_TOO_LARGE: error }\n"
                     "ignore:\n"
                     "  - { code: ANIMATION_MISSING, file: 'nothing.gltf' }\n")
        cls.TIGHT = (f"max_step_deg: {low / 2:.6f}\n"
                     "redundant_run: 5\n"
                     "expect_fps: 24\n"
                     "bone_length_tolerance_m: 0.01\n"
                     "ibm_tolerance_m: 0.004\n"
                     "ibm_tolerance_deg: 1.5\n"
                     "min_duration_s: 1.5\n"
                     "max_duration_s: 0.5\n"
                     "max_joints: 2\n"
                     "min_rig_height_m: 0.001\n"
                     "max_rig_height_m: 0.05\n"
                     "required_animations: [wave, idle, walk]\n"
                     'joint_name_pattern: "sh.*"\n'
                     'animation_name_pattern: "idle|walk"\n')
        cls.TIGHT2 = f'max_step_deg: {cls.mid_step:.6f}\nexpect_fps: 15\njoint_name_pattern: "hand"\n'
        cls.TIGHT3 = 'joint_name_pattern: "han"\n'
        cls.cache = {}
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            keys = [None, cls.LOOSE, cls.TIGHT, cls.TIGHT2, cls.TIGHT3]
            for key, r in zip(keys, pool.map(cls.batch_run, keys)):
                cls.cache[key, ()] = r

    @classmethod
    def rules_file(cls, text):
        p = cls.dir / "r" / (hashlib.sha1(text.encode()).hexdigest()[:16] + ".yaml")
        p.write_text(text)
        return p

    @classmethod
    def batch_run(cls, rules_text, extra=()):
        args = list(extra) + (["--rules", cls.rules_file(rules_text)] if rules_text is not None else [])
        return run(["validate", "--format", "json"] + args + cls.files, cwd=cls.dir)

    def check(self, file, rules_text=None, codes=(0, 1), extra=()):
        """The findings of `file` under `rules_text` (one run over all the files per rules text);
        `codes`: the exit code the file alone would give (0 passed, 1 failed)."""
        key = (rules_text, tuple(extra))
        if key not in self.cache:
            self.cache[key] = self.batch_run(rules_text, extra)
        r = self.cache[key]
        self.assert_clean_exit(r, (0, 1))
        entries = {f["file"]: f for f in r.json()["files"]}
        self.assertEqual(sorted(entries), self.files)
        entry = entries[Path(file).name]
        self.assertIn(1 if entry["status"] == "failed" else 0, codes,
                      f"{Path(file).name} under\n{rules_text}: {entry}")
        return entry["findings"]

    def single(self, file, rules_text, codes, extra=()):
        """One run on `file` alone: the process's exit code is `codes`."""
        rep = self.validate_json(list(extra) + ["--rules", self.rules_file(rules_text), file], codes)
        return self.findings(rep)

    def with_code(self, findings, code, path=None):
        return [f for f in findings if f["code"] == code and (path is None or f["path"] == path)]

    def test_base_file_has_no_quality_finding(self):
        codes = set(self.codes_of(self.check(self.base, codes=(0,))))
        self.assertEqual(codes & {"QUATERNION_HEMISPHERE_FLIP", "ROTATION_STEP_TOO_LARGE",
                                  "KEYS_OFF_RATE", "BONE_LENGTH_ANIMATED", "SKIN_IBM_REST_MISMATCH",
                                  "JOINT_SCALE_ANIMATED", "ANIMATION_TARGET_NOT_JOINT"}, set())

    def test_every_rule_key_is_accepted_together(self):
        self.assertEqual(set(re.findall(r"^(\w+):", self.LOOSE, re.M)) - {"version", "severity", "ignore"},
                         set(RULE_KEYS))
        self.assertEqual(set(re.findall(r"^(\w+):", self.TIGHT, re.M)), set(RULE_KEYS))
        self.assertEqual(self.check(self.base, self.LOOSE, codes=(0,)), [],
                         "every rule is inside its threshold for the base file")

    def test_max_step_deg(self):
        self.assertEqual(sorted(self.max_steps), [0, 2, 3])
        self.assertGreater(min(self.max_steps.values()), 0.05, "every rotation channel moves")
        below = self.with_code(self.check(self.base, self.TIGHT), "ROTATION_STEP_TOO_LARGE")
        self.assertEqual(sorted(f["path"] for f in below), [f"animations[0].channels[{c}]" for c in (0, 2, 3)],
                         "one finding per rotation channel whose largest step is above the limit")
        self.assertEqual({f["severity"] for f in below}, {"warning"})
        self.assertEqual(self.with_code(self.check(self.base, self.LOOSE), "ROTATION_STEP_TOO_LARGE"), [])
        # Only channel 2 above: the limit between its largest step and the others'.
        others = max(v for c, v in self.max_steps.items() if c != 2)
        self.assertGreater(self.max_steps[2], others * 1.2, "the elbow turns fastest (construction)")
        mid = self.with_code(self.check(self.base, self.TIGHT2), "ROTATION_STEP_TOO_LARGE")
        self.assertEqual([f["path"] for f in mid], ["animations[0].channels[2]"])

    def test_rig_height_range(self):
        """The arm's joints (shoulder, elbow, hand) are well under a metre apart: inside LOOSE's
        0.02..5 m (its +Y extent at rest is 0.074 m: the arm is near horizontal); above TIGHT's 0.05 m;
        below a minimum of 10 m."""
        self.assertEqual(self.with_code(self.check(self.base, self.LOOSE, codes=(0,)), "RIG_SIZE_IMPLAUSIBLE"), [])
        above = self.with_code(self.check(self.base, self.TIGHT), "RIG_SIZE_IMPLAUSIBLE")
        self.assertEqual([(f["severity"], f["path"]) for f in above], [("warning", "skins")])
        self.assertIn("above max_rig_height_m 0.05", above[0]["message"])
        below = self.with_code(self.check(self.base, "min_rig_height_m: 10\nmax_rig_height_m: 100\n"),
                               "RIG_SIZE_IMPLAUSIBLE")
        self.assertEqual(len(below), 1)
        self.assertIn("below min_rig_height_m 10", below[0]["message"])

    def test_hemisphere_flip_is_one_warning_on_its_channel_naming_the_node(self):
        findings = self.check(self.flip, codes=(0,))
        flips = self.with_code(findings, "QUATERNION_HEMISPHERE_FLIP")
        self.assertEqual(len(flips), 1, findings)
        self.assertEqual(flips[0]["path"], "animations[0].channels[2]")
        self.assertEqual(flips[0]["severity"], "warning")
        self.assertIn("elbow", flips[0]["message"])
        self.assertEqual(self.with_code(findings, "ROTATION_STEP_TOO_LARGE"), [],
                         "q and -q are the same rotation: no step")
        self.assertEqual(self.with_code(self.check(self.base, codes=(0,)), "QUATERNION_HEMISPHERE_FLIP"), [])

    def test_redundant_run(self):
        elbow = "animations[0].channels[2]"
        default = self.with_code(self.check(self.redundant), "REDUNDANT_KEYS", elbow)  # redundant_run 3
        self.assertEqual(len(default), 1, "a run of 5 is one finding")
        self.assertEqual(default[0]["severity"], "info")
        self.assertIn("elbow", default[0]["message"])
        self.assertEqual(len(self.with_code(self.check(self.redundant, self.TIGHT), "REDUNDANT_KEYS", elbow)), 1,
                         "redundant_run 5: the run of 5 is found")
        self.assertEqual(self.with_code(self.check(self.redundant, self.LOOSE), "REDUNDANT_KEYS", elbow), [],
                         "redundant_run 6: the run of 5 is not")
        self.assertEqual(self.with_code(self.check(self.base), "REDUNDANT_KEYS", elbow), [],
                         "the base file has two equal keys at most")

    def test_expect_fps(self):
        self.assertEqual(self.with_code(self.check(self.base, self.LOOSE, codes=(0,)), "KEYS_OFF_RATE"), [],
                         "keys at 30 fps are on a 30 fps grid")
        self.assertEqual([f["severity"] for f in self.with_code(self.check(self.base, self.TIGHT2), "KEYS_OFF_RATE")],
                         ["warning"], "keys at 30 fps are off a 15 fps grid")
        off = self.with_code(self.check(self.base, self.TIGHT), "KEYS_OFF_RATE")
        self.assertEqual(len(off), 1, "one finding per animation")
        self.assertIn("wave", off[0]["message"])
        self.assertEqual(self.with_code(self.check(self.base), "KEYS_OFF_RATE"), [], "not checked by default")

    def test_bone_length_tolerance_m(self):
        stretched = self.with_code(self.check(self.stretch, self.TIGHT), "BONE_LENGTH_ANIMATED")
        self.assertEqual([f["path"] for f in stretched], ["animations[0].channels[4]"], "0.02 m > 0.01 m")
        self.assertIn("elbow", stretched[0]["message"])
        self.assertEqual(self.with_code(self.check(self.stretch, self.LOOSE), "BONE_LENGTH_ANIMATED"), [],
                         "0.02 m < 0.05 m")
        self.assertEqual(self.with_code(self.check(self.swing), "BONE_LENGTH_ANIMATED"), [],
                         "a translation that keeps its length is no stretch (default 1 mm)")
        self.assertEqual(len(self.with_code(self.check(self.stretch), "BONE_LENGTH_ANIMATED")), 1,
                         "0.02 m > the default 1 mm")

    def test_joint_scale_animated(self):
        scaled = self.with_code(self.check(self.scaled), "JOINT_SCALE_ANIMATED")
        self.assertEqual([f["path"] for f in scaled], ["animations[0].channels[4]"])
        self.assertIn("elbow", scaled[0]["message"])
        self.assertEqual(self.with_code(self.check(self.unit_scale), "JOINT_SCALE_ANIMATED"), [],
                         "a channel that repeats the rest scale is no finding")

    def test_animation_target_not_joint(self):
        inside = self.with_code(self.check(self.pivot), "ANIMATION_TARGET_NOT_JOINT")
        self.assertEqual([f["path"] for f in inside], ["animations[0].channels[4]"])
        self.assertIn("pivot", inside[0]["message"])
        self.assertEqual(self.with_code(self.check(self.target), "ANIMATION_TARGET_NOT_JOINT"), [],
                         "a node outside the skeleton may be animated")

    def test_ibm_tolerance_m(self):
        moved = self.with_code(self.check(self.ibm_moved, self.TIGHT), "SKIN_IBM_REST_MISMATCH")
        self.assertEqual([f["path"] for f in moved], ["skins[0]"], "5 mm > 4 mm")
        self.assertIn("hand", moved[0]["message"])
        self.assertEqual(self.with_code(self.check(self.ibm_moved, self.LOOSE), "SKIN_IBM_REST_MISMATCH"), [],
                         "5 mm < 10 mm")
        self.assertEqual(len(self.with_code(self.check(self.ibm_moved), "SKIN_IBM_REST_MISMATCH")), 1,
                         "5 mm > the default 1 mm")

    def test_ibm_tolerance_deg(self):
        turned = self.with_code(self.check(self.ibm_turned, self.TIGHT), "SKIN_IBM_REST_MISMATCH")
        self.assertEqual([f["path"] for f in turned], ["skins[0]"], "2 deg > 1.5 deg")
        self.assertEqual(self.with_code(self.check(self.ibm_turned, self.LOOSE), "SKIN_IBM_REST_MISMATCH"), [],
                         "2 deg < 5 deg, and no offset")
        self.assertEqual(self.with_code(self.check(self.base, self.TIGHT), "SKIN_IBM_REST_MISMATCH"), [],
                         "the fixture's matrices match its rest pose")

    def test_min_and_max_duration(self):
        tight = self.check(self.base, self.TIGHT, codes=(1,))
        self.assertEqual([(f["path"], f["severity"]) for f in self.with_code(tight, "ANIMATION_TOO_SHORT")],
                         [("animations[0]", "error")], "1 s < 1.5 s")
        self.assertEqual([(f["path"], f["severity"]) for f in self.with_code(tight, "ANIMATION_TOO_LONG")],
                         [("animations[0]", "error")], "1 s > 0.5 s")
        loose = self.check(self.base, self.LOOSE, codes=(0,))
        self.assertEqual(self.with_code(loose, "ANIMATION_TOO_SHORT") + self.with_code(loose, "ANIMATION_TOO_LONG"),
                         [], "0.5 s < 1 s < 1.5 s")

    def test_max_joints(self):
        many = self.with_code(self.check(self.base, self.TIGHT, codes=(1,)), "SKIN_TOO_MANY_JOINTS")
        self.assertEqual([(f["path"], f["severity"]) for f in many], [("skins[0]", "error")], "3 > 2")
        self.assertEqual(self.with_code(self.check(self.base, self.LOOSE), "SKIN_TOO_MANY_JOINTS"), [], "3 <= 3")

    def test_required_animations(self):
        missing = self.with_code(self.check(self.base, self.TIGHT, codes=(1,)), "ANIMATION_MISSING")
        self.assertEqual(len(missing), 2, missing)
        self.assertEqual(sorted("idle" in f["message"] for f in missing), [False, True])
        self.assertEqual(sorted("walk" in f["message"] for f in missing), [False, True])
        self.assertEqual(self.with_code(self.check(self.base, self.LOOSE), "ANIMATION_MISSING"), [])

    def test_joint_name_pattern(self):
        bad_names = self.with_code(self.check(self.base, self.TIGHT), "JOINT_NAME_MISMATCH")
        self.assertEqual(sorted(f["path"] for f in bad_names), ["nodes[1]", "nodes[2]"],
                         "elbow and hand do not match sh.*, shoulder does")
        self.assertEqual({f["severity"] for f in bad_names}, {"warning"})
        self.assertIn("elbow", [f for f in bad_names if f["path"] == "nodes[1]"][0]["message"])
        self.assertEqual(self.with_code(self.check(self.base, self.LOOSE), "JOINT_NAME_MISMATCH"), [])
        self.assertEqual(sorted(f["path"] for f in self.with_code(self.check(self.base, self.TIGHT2),
                                                                  "JOINT_NAME_MISMATCH")),
                         ["nodes[0]", "nodes[1]"], "the whole name must match: only hand matches hand")
        self.assertEqual(len(self.with_code(self.check(self.base, self.TIGHT3), "JOINT_NAME_MISMATCH")), 3,
                         "a prefix is no match")

    def test_animation_name_pattern(self):
        bad_names = self.with_code(self.check(self.base, self.TIGHT), "ANIMATION_NAME_MISMATCH")
        self.assertEqual([f["path"] for f in bad_names], ["animations[0]"])
        self.assertIn("wave", bad_names[0]["message"])
        self.assertEqual(self.with_code(self.check(self.base, self.LOOSE), "ANIMATION_NAME_MISMATCH"), [])

    # --- severity overrides (the process's exit code: one run per file)

    def test_severity_warning_to_error_fails_the_file(self):
        f = self.single(self.flip, "severity: { QUATERNION_HEMISPHERE_FLIP: error }\n", (1,))
        self.assertEqual([x["severity"] for x in self.with_code(f, "QUATERNION_HEMISPHERE_FLIP")], ["error"])

    def test_severity_off_removes_the_finding(self):
        f = self.single(self.flip, "severity: { QUATERNION_HEMISPHERE_FLIP: off }\n", (0,))
        self.assertEqual(self.with_code(f, "QUATERNION_HEMISPHERE_FLIP"), [])
        f = self.single(self.weights, "severity:\n  ACCESSOR_WEIGHTS_NON_NORMALIZED: off\n", (0,))
        self.assertEqual(self.with_code(f, "ACCESSOR_WEIGHTS_NON_NORMALIZED"), [])

    def test_severity_error_to_warning_passes_unless_warnings_are_errors(self):
        text = "severity: { ACCESSOR_WEIGHTS_NON_NORMALIZED: warning }\n"
        f = self.single(self.weights, text, (0,))
        self.assertEqual([x["severity"] for x in self.with_code(f, "ACCESSOR_WEIGHTS_NON_NORMALIZED")], ["warning"])
        self.single(self.weights, text, (1,), extra=["--warnings-as-errors"])

    def test_severity_info_is_below_warnings_as_errors(self):
        f = self.single(self.flip, "severity: { QUATERNION_HEMISPHERE_FLIP: info }\n", (0,),
                        extra=["--warnings-as-errors"])
        self.assertEqual([x["severity"] for x in self.with_code(f, "QUATERNION_HEMISPHERE_FLIP")], ["info"])

    def test_severity_of_a_policy_check(self):
        f = self.single(self.base, "max_joints: 2\nseverity: { SKIN_TOO_MANY_JOINTS: warning }\n", (0,))
        self.assertEqual([x["severity"] for x in self.with_code(f, "SKIN_TOO_MANY_JOINTS")], ["warning"])

    # --- ignores (JOINT_NAME_MISMATCH at nodes[0], nodes[1], nodes[2] with the pattern "x")

    def ignored_paths(self, ignore_yaml):
        f = self.check(self.base, 'joint_name_pattern: "x"\nignore:\n' + ignore_yaml)
        return sorted(x["path"] for x in self.with_code(f, "JOINT_NAME_MISMATCH"))

    def test_without_ignore_every_joint_is_reported(self):
        self.assertEqual(self.ignored_paths("  - ANIMATION_MISSING\n"), ["nodes[0]", "nodes[1]", "nodes[2]"])

    def test_ignore_by_code(self):
        self.assertEqual(self.ignored_paths("  - JOINT_NAME_MISMATCH\n"), [])
        self.assertEqual(self.ignored_paths("  - { code: JOINT_NAME_MISMATCH }\n"), [])

    def test_ignore_by_path_brackets_are_literal(self):
        self.assertEqual(self.ignored_paths("  - { path: 'nodes[1]' }\n"), ["nodes[0]", "nodes[2]"])
        # As a glob class, [01] would match "nodes0" or "nodes1"; literal, it matches nothing here.
        self.assertEqual(self.ignored_paths("  - { path: 'nodes[01]' }\n"), ["nodes[0]", "nodes[1]", "nodes[2]"])

    def test_ignore_by_path_wildcard(self):
        self.assertEqual(self.ignored_paths("  - { path: 'nodes[*]' }\n"), [])
        self.assertEqual(self.ignored_paths("  - { path: '*[2]' }\n"), ["nodes[0]", "nodes[1]"])
        self.assertEqual(self.ignored_paths("  - { path: 'nodes' }\n"), ["nodes[0]", "nodes[1]", "nodes[2]"],
                         "the pattern matches the whole path")

    def test_ignore_code_and_path_must_both_match(self):
        self.assertEqual(self.ignored_paths("  - { code: ANIMATION_NAME_MISMATCH, path: 'nodes[*]' }\n"),
                         ["nodes[0]", "nodes[1]", "nodes[2]"])
        self.assertEqual(self.ignored_paths("  - { code: JOINT_NAME_MISMATCH, path: 'nodes[0]' }\n"
                                            "  - { code: JOINT_NAME_MISMATCH, path: 'nodes[2]' }\n"),
                         ["nodes[1]"])

    def test_ignore_by_file_glob(self):
        d = fresh_dir("ignore_file")
        for sub in ("props/chair", "chars"):
            build_flip(d / sub / "clip.gltf")
        build_flip(d / "chars" / "hero.gltf")
        files = ["chars/clip.gltf", "chars/hero.gltf", "props/chair/clip.gltf"]
        cases = [("nothing.gltf", files),
                 ("props/**", ["chars/clip.gltf", "chars/hero.gltf"]),
                 ("chars/*.gltf", ["props/chair/clip.gltf"]),
                 ("clip.gltf", ["chars/hero.gltf"]),  # a bare name matches in any folder
                 ("h*.gltf", ["chars/clip.gltf", "props/chair/clip.gltf"]),
                 ("**/chair/*", ["chars/clip.gltf", "chars/hero.gltf"])]

        def one(i_case):
            i, (pattern, _want) = i_case
            rules = d / f"rules{i}.yaml"
            rules.write_text(f"ignore:\n  - {{ code: QUATERNION_HEMISPHERE_FLIP, file: '{pattern}' }}\n")
            return run(["validate", "--format", "json", "--rules", rules.name, "chars", "props"], cwd=d)

        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(one, enumerate(cases)))
        for (pattern, want), r in zip(cases, results):
            with self.subTest(file=pattern):
                self.assert_clean_exit(r, (0,))
                rep = r.json()
                self.assertEqual([f["file"] for f in rep["files"]], files)
                flagged = [f["file"] for f in rep["files"]
                           if "QUATERNION_HEMISPHERE_FLIP" in self.codes_of(f["findings"])]
                self.assertEqual(flagged, want)


# ------------------------------------------------------------------------------------------------
# Reports and flags

class Reports(Case):
    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("reports")
        build_base(cls.dir / "base.gltf")
        build_flip(cls.dir / "flip.gltf")
        build_weights(cls.dir / "weights.gltf")
        build_redundant(cls.dir / "redundant.gltf")
        (cls.dir / "policy.yaml").write_text("max_joints: 2\nrequired_animations: [wave, idle, walk]\n")

    def test_warnings_as_errors(self):
        r = run(["validate", "--format", "json", "flip.gltf"], cwd=self.dir)
        self.assert_clean_exit(r, (0,))
        self.assertEqual(r.json()["fail_on"], "error")
        self.assertEqual(r.json()["files"][0]["status"], "passed")
        r = run(["validate", "--format", "json", "--warnings-as-errors", "flip.gltf"], cwd=self.dir)
        self.assert_clean_exit(r, (1,))
        rep = r.json()
        self.assertEqual(rep["fail_on"], "warning")
        self.assertEqual(rep["files"][0]["status"], "failed")
        self.assertEqual(rep["summary"]["failed"], 1)
        # An error fails the file either way.
        r = run(["validate", "--warnings-as-errors", "weights.gltf"], cwd=self.dir)
        self.assert_clean_exit(r, (1,))

    def test_a_reader_refusal_says_its_path_once(self):
        # The reader's message begins with the glTF path; the finding takes it as its path, and
        # neither the text nor the JSON report says it twice.
        (self.dir / "joints.gltf").write_text('{"asset": {"version": "2.0"}, "skins": [{"joints": "x"}]}')
        r = run(["validate", "joints.gltf"], cwd=self.dir)
        self.assert_clean_exit(r, (1,))
        self.assertEqual(r.text.splitlines()[0],
                         'joints.gltf: error: skins[0].joints: Type mismatch. Property value "x" is not a \'array\'. '
                         '[TYPE_MISMATCH]')
        f = self.validate_json(["joints.gltf"], (1,), cwd=self.dir)["files"][0]["findings"]
        self.assertEqual([(x["code"], x["path"], x["message"]) for x in f],
                         [("TYPE_MISMATCH", "skins[0].joints", 'Type mismatch. Property value "x" is not a \'array\'.')])

    def test_text_report_lines(self):
        for verbose in (False, True):
            with self.subTest(verbose=verbose):
                self.check_text_report(["-v"] if verbose else [])

    def check_text_report(self, flags):
        files = ["base.gltf", "flip.gltf", "weights.gltf", "redundant.gltf"]
        r = run(["validate"] + flags + files, cwd=self.dir)
        self.assert_clean_exit(r, (1,))
        self.assertEqual(r.err, "", "the text report goes to stdout, nothing else is printed")
        lines = r.text.splitlines()
        rep = self.validate_json(files, (1,), cwd=self.dir)
        self.assertGreaterEqual(rep["summary"]["infos"], 1, "redundant.gltf has an info")
        finding_re = re.compile(r"^(\S+): (error|warning|info): (?:(\S+): )?(.*) \[([A-Z0-9_]+)\]$")
        verdict_re = re.compile(r"^(\S+): (passed|FAILED) \((\d+) errors?, (\d+) warnings?, (\d+) infos?\)$")
        verdicts = {}
        found = []
        for line in lines[:-1]:
            if m := verdict_re.match(line):
                verdicts[m[1]] = (m[2], int(m[3]), int(m[4]), int(m[5]))
            elif m := finding_re.match(line):
                found.append((m[1], m[5], m[2], m[3] or ""))
            else:
                self.assertRegex(line, r"^\S+: note: \d+ more findings", f"unexpected line {line!r}")
        self.assertEqual(list(verdicts), ["base.gltf", "flip.gltf", "redundant.gltf", "weights.gltf"])
        self.assertEqual(verdicts["flip.gltf"][0], "passed")
        self.assertEqual(verdicts["weights.gltf"][0], "FAILED")
        self.assertGreaterEqual(verdicts["flip.gltf"][2], 1)
        self.assertIn(("flip.gltf", "QUATERNION_HEMISPHERE_FLIP", "warning", "animations[0].channels[2]"), found)
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED",
                      [code for file, code, sev, _ in found if file == "weights.gltf" and sev == "error"])
        # The same findings as the JSON report, file by file; infos only with -v, counted always.
        verbose = "-v" in flags
        expected = [(f["file"], x["code"], x["severity"], x["path"]) for f in rep["files"] for x in f["findings"]
                    if verbose or x["severity"] != "info"]
        self.assertEqual(found, expected)
        self.assertEqual(verbose, any(sev == "info" for _f, _c, sev, _p in found))
        for f in rep["files"]:
            self.assertEqual(verdicts[f["file"]][1:], (f["errors"], f["warnings"], f["infos"]))
        s = rep["summary"]
        self.assertRegex(lines[-1], rf"^4 files, 1 failed: {s['errors']} errors?, {s['warnings']} warnings?, "
                                    rf"{s['infos']} infos?" + ("$" if verbose else r" \(infos not listed\)$"))

    def test_json_report_fields(self):
        rep = self.validate_json(["weights.gltf", "flip.gltf", "base.gltf", "redundant.gltf"], (1,), cwd=self.dir)
        self.assertEqual(set(rep), {"tool", "fail_on", "summary", "files"})
        self.assertEqual(rep["tool"], "skelpipe validate")
        self.assertEqual(rep["fail_on"], "error")
        self.assertEqual(set(rep["summary"]), {"files", "failed", "errors", "warnings", "infos"})
        self.assertEqual([f["file"] for f in rep["files"]], ["base.gltf", "flip.gltf", "redundant.gltf", "weights.gltf"])
        cat = {c: s for c, s, _ in catalogue()}
        totals = collections.Counter()
        for f in rep["files"]:
            with self.subTest(file=f["file"]):
                self.assertEqual(set(f), {"file", "status", "seconds", "errors", "warnings", "infos",
                                          "suppressed", "findings"})
                self.assertIsInstance(f["seconds"], (int, float))
                self.assertGreaterEqual(f["seconds"], 0)
                self.assertEqual(f["suppressed"], 0, "no code over the cap in these files")
                sev = collections.Counter(x["severity"] for x in f["findings"])
                self.assertEqual((f["errors"], f["warnings"], f["infos"]),
                                 (sev["error"], sev["warning"], sev["info"]))
                self.assertEqual(f["status"], "failed" if sev["error"] else "passed")
                for x in f["findings"]:
                    self.assertEqual(set(x), {"code", "severity", "path", "message"})
                    self.assertIn(x["code"], cat)
                    self.assertEqual(x["severity"], cat[x["code"]], "no override: the catalogue's severity")
                    self.assertTrue(x["message"])
                totals.update(sev)
        for severity in ("error", "warning", "info"):
            self.assertGreaterEqual(totals[severity], 1, f"the files have an {severity}")
        self.assertEqual(rep["summary"], {"files": 4, "failed": 1, "errors": totals["error"],
                                          "warnings": totals["warning"], "infos": totals["info"]})

    def junit(self, args, codes):
        r = run(["validate", "--format", "junit"] + args, cwd=self.dir)
        self.assert_clean_exit(r, codes)
        root = ET.fromstring(r.out)
        self.assertEqual(root.tag, "testsuites")
        suites = root.findall("testsuite")
        self.assertEqual(len(suites), 1)
        return root, suites[0]

    def test_junit_one_testcase_per_file_a_failure_per_failing_file(self):
        root, suite = self.junit(["base.gltf", "flip.gltf", "weights.gltf"], (1,))
        cases = suite.findall("testcase")
        self.assertEqual([c.get("name") for c in cases], ["base.gltf", "flip.gltf", "weights.gltf"])
        self.assertEqual((suite.get("tests"), suite.get("failures")), ("3", "1"))
        self.assertEqual((root.get("tests"), root.get("failures")), ("3", "1"))
        by_name = {c.get("name"): c for c in cases}
        self.assertEqual(by_name["base.gltf"].findall("failure"), [])
        self.assertEqual(by_name["flip.gltf"].findall("failure"), [], "a warning does not fail the file")
        out = by_name["flip.gltf"].findtext("system-out") or ""
        self.assertIn("QUATERNION_HEMISPHERE_FLIP", out, "findings below fail_on go to system-out")
        failures = by_name["weights.gltf"].findall("failure")
        self.assertEqual(len(failures), 1)
        self.assertEqual(failures[0].get("type"), "ACCESSOR_WEIGHTS_NON_NORMALIZED")
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", failures[0].get("message"))
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", failures[0].text)

    def test_junit_failure_lists_every_failing_finding(self):
        rep = self.validate_json(["--rules", "policy.yaml", "base.gltf"], (1,), cwd=self.dir)
        errors = [x for x in self.findings(rep) if x["severity"] == "error"]
        self.assertEqual(sorted(x["code"] for x in errors),
                         ["ANIMATION_MISSING", "ANIMATION_MISSING", "SKIN_TOO_MANY_JOINTS"])
        _root, suite = self.junit(["--rules", "policy.yaml", "base.gltf"], (1,))
        failure = suite.find("testcase").find("failure")
        self.assertIsNotNone(failure)
        body = failure.text.strip().splitlines()
        self.assertEqual(len(body), len(errors), failure.text)
        for line, x in zip(body, errors):
            self.assertIn(f"[{x['code']}]", line)
            self.assertIn(x["message"], line)
        self.assertIn("3 errors", failure.get("message"))

    def test_junit_warnings_as_errors_fails_the_warning_file(self):
        _root, suite = self.junit(["--warnings-as-errors", "flip.gltf"], (1,))
        failure = suite.find("testcase").find("failure")
        self.assertIsNotNone(failure)
        self.assertEqual(failure.get("type"), "QUATERNION_HEMISPHERE_FLIP")

    def test_output_is_written_atomically_even_for_a_failing_run(self):
        d = fresh_dir("output")
        build_base(d / "base.gltf")
        build_weights(d / "weights.gltf")
        target = d / "reports" / "validate.json"
        target.parent.mkdir()
        target.write_text("old report\n")
        os.link(target, d / "reports" / "old.json")  # the same inode: a rewrite in place would show here
        r = run(["validate", "--format", "json", "-o", "reports/validate.json", "base.gltf", "weights.gltf"], cwd=d)
        self.assert_clean_exit(r, (1,))
        self.assertEqual(r.out, b"", "the report goes to the file, not stdout")
        self.assertIn("reports/validate.json", r.err)
        rep = json.loads(target.read_bytes().decode("utf-8"))
        self.assertEqual([f["status"] for f in rep["files"]], ["passed", "failed"])
        self.assertEqual((d / "reports" / "old.json").read_text(), "old report\n",
                         "replaced by a rename, not rewritten in place")
        self.assertEqual(temporaries(d), [])
        self.assertEqual(sorted(os.listdir(d / "reports")), ["old.json", "validate.json"])
        for fmt in ("text", "junit"):
            with self.subTest(format=fmt):
                r = run(["validate", "--format", fmt, "-q", "-o", f"reports/v.{fmt}", "base.gltf", "weights.gltf"], cwd=d)
                self.assert_clean_exit(r, (1,))
                self.assertEqual((r.out, r.err), (b"", ""), "-q: nothing printed")
                plain = run(["validate", "--format", fmt, "base.gltf", "weights.gltf"], cwd=d)
                written = (d / "reports" / f"v.{fmt}").read_bytes()
                if fmt == "text":
                    self.assertEqual(written, plain.out, "the file holds what stdout would")
                else:
                    self.assertEqual(re.sub(rb'time="[^"]*"', b"", written), re.sub(rb'time="[^"]*"', b"", plain.out))
        self.assertEqual(temporaries(d), [])

    def test_findings_over_the_cap_are_counted_not_listed(self):
        doc, data = arm()
        doc["skins"][0]["joints"] = list(range(100, 126))  # 26 joints, none exists
        save(self.dir / "many.gltf", doc, data)
        rep = self.validate_json(["many.gltf"], (1,), cwd=self.dir)
        f = rep["files"][0]
        kept = self.codes_of(f["findings"]).count("UNRESOLVED_REFERENCE")
        self.assertEqual(kept, 20, "20 findings of a code are kept")
        self.assertGreaterEqual(f["suppressed"], 6)
        self.assertEqual(f["errors"] + f["warnings"] + f["infos"], len(f["findings"]) + f["suppressed"],
                         "counts include the findings over the cap")
        self.assertEqual(rep["summary"]["errors"], f["errors"])
        r = run(["validate", "many.gltf"], cwd=self.dir)
        self.assertIn(f"many.gltf: note: {f['suppressed']} more findings", r.text)
        self.assertIn(f"many.gltf: FAILED ({f['errors']} errors", r.text)
        _root, suite = self.junit(["many.gltf"], (1,))
        self.assertIn(f"{f['errors']} errors", suite.find("testcase").find("failure").get("message"))
        # Rules apply to them: by code, an ignore or an override covers the uncounted ones too.
        (self.dir / "many_off.yaml").write_text("severity: { UNRESOLVED_REFERENCE: warning }\n"
                                                "ignore: [INVALID_IBM_ACCESSOR_COUNT]\n")
        rep = self.validate_json(["--rules", "many_off.yaml", "many.gltf"], (0, 1), cwd=self.dir)
        f2 = rep["files"][0]
        self.assertGreaterEqual(f2["warnings"], 26, "kept and uncounted findings made warnings")
        self.assertEqual(f2["suppressed"], f["suppressed"])
        self.assertNotIn("UNRESOLVED_REFERENCE", self.codes_of(f2["findings"], "error"))
        (self.dir / "many_ignored.yaml").write_text("ignore: [UNRESOLVED_REFERENCE]\n")
        rep = self.validate_json(["--rules", "many_ignored.yaml", "many.gltf"], (0, 1), cwd=self.dir)
        f3 = rep["files"][0]
        self.assertNotIn("UNRESOLVED_REFERENCE", self.codes_of(f3["findings"]))
        self.assertEqual(f3["suppressed"], 0, "the ignored code's uncounted findings are gone too")

    def test_jobs_give_identical_reports_in_sorted_order(self):
        d = fresh_dir("jobs")
        for p in sorted(FIXTURES.glob("*.gltf")):
            shutil.copy(p, d / p.name)
        (d / "more").mkdir()
        build_flip(d / "more" / "flip.gltf")
        build_weights(d / "more" / "weights.gltf")
        build_redundant(d / "more" / "b_redundant.gltf")
        (d / "more" / "garbage.gltf").write_bytes(random.Random(7).randbytes(3000))
        doc, data = arm()
        doc["nodes"][2]["children"] = [0]
        save(d / "more" / "loop.gltf", doc, data)
        glb = bad.glb_bytes(*arm())
        (d / "cut.glb").write_bytes(glb[: len(glb) // 2])
        args = ["more/weights.gltf", "*.gltf", "more", "cut.glb", "step.gltf", "more/flip.gltf"]
        expected = sorted({str(p.relative_to(d)) for p in d.rglob("*") if p.suffix in (".gltf", ".glb")},
                          key=path_key)
        runs = [(fmt, jobs) for fmt in ("text", "json", "junit") for jobs in ("1", "4")]
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(lambda fj: run(["validate", "--format", fj[0], "-j", fj[1]] + args, cwd=d), runs))
        reports = {}
        for key, r in zip(runs, results):
            self.assert_clean_exit(r, (1,))
            reports[key] = r.out
        self.assertEqual(reports["text", "4"], reports["text", "1"], "text -j 4 vs -j 1: byte-identical")
        strip = lambda b: re.sub(rb'"seconds": [0-9.e+-]+', b"", b)
        self.assertEqual(strip(reports["json", "4"]), strip(reports["json", "1"]), "json, but for timings")
        strip = lambda b: re.sub(rb'time="[^"]*"', b"", b)
        self.assertEqual(strip(reports["junit", "4"]), strip(reports["junit", "1"]), "junit, but for timings")
        rep = json.loads(reports["json", "4"])
        self.assertEqual([f["file"] for f in rep["files"]], expected, "sorted, each file once")
        self.assertEqual(rep["summary"]["files"], len(expected))
        failed = {f["file"] for f in rep["files"] if f["status"] == "failed"}
        self.assertEqual(failed, {"more/weights.gltf", "more/garbage.gltf", "more/loop.gltf", "cut.glb"})


class Catalogue(Case):
    def test_list_checks_lists_every_code_once_with_its_severity_and_group(self):
        r = run(["validate", "--list-checks"])
        self.assert_clean_exit(r, (0,))
        lines = [l for l in r.text.splitlines() if l.strip()]
        self.assertEqual(lines[0].split(), ["CODE", "SEVERITY", "GROUP", "FINDS"])
        rows = [l.split(None, 3) for l in lines[1:]]
        listed = collections.Counter(row[0] for row in rows)
        self.assertEqual([c for c, n in listed.items() if n > 1], [], "each code once")
        cat = catalogue()
        self.assertEqual(sorted(listed), sorted(c for c, _, _ in cat))
        self.assertEqual([(row[0], row[1], row[2]) for row in rows], cat, "catalogue order, severity, group")
        for row in rows:
            self.assertEqual(len(row), 4, f"no summary: {row}")
        groups = [GROUP_ORDER.index(row[2]) for row in rows]
        self.assertEqual(groups, sorted(groups), "groups in order")

    def test_every_code_is_asserted_by_name_in_a_test(self):
        sources = [HERE / "test_validate.py"] + sorted((SOURCE_DIR / "tests" / "io").glob("*_test.cc")) \
            + sorted((SOURCE_DIR / "tests" / "stages").glob("*_test.cc"))
        named = set()
        for src in sources:
            named |= set(re.findall(r'"([A-Z][A-Z0-9_]+)"', src.read_text()))
        missing = [c for c, _, _ in catalogue() if c not in named]
        self.assertEqual(missing, [], "codes no test names (searched: "
                         + ", ".join(str(s.relative_to(SOURCE_DIR)) for s in sources) + ")")

    def test_khronos_shared_codes_are_khronos_errors(self):
        issues = (TOOLS_DIR / "node_modules" / "gltf-validator" / "ISSUES.md").read_text()
        khronos = {m[0]: m[1] for m in re.findall(r"^\|([A-Z][A-Z0-9_]+)\|.*\|(Error|Warning|Information|Hint)\|$",
                                                 issues, re.M)}
        self.assertGreater(len(khronos), 100)
        for code, severity, group in catalogue():
            if group in ("structure", "skin", "animation"):
                with self.subTest(code=code):
                    self.assertIn(khronos.get(code), ("Error", "Warning"), "a Khronos code")
                    self.assertEqual(severity, khronos[code].lower(), "with its severity")


# ------------------------------------------------------------------------------------------------
# The live Khronos validator

def khronos(files, cwd):
    """Runs tests/tools/validate.mjs on `files`; {path as given: result line}."""
    node = shutil.which("node")
    if node is None:
        raise RuntimeError("the Khronos validator needs `node` on PATH")
    script = TOOLS_DIR / "validate.mjs"
    if not (TOOLS_DIR / "node_modules" / "gltf-validator").is_dir():
        raise RuntimeError(f"{TOOLS_DIR}/node_modules/gltf-validator missing (npm ci in tests/tools)")
    env = dict(os.environ, NODE_PATH=str(TOOLS_DIR / "node_modules"))
    return subprocess.Popen([node, str(script)] + [str(f) for f in files], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def khronos_results(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    lines = [json.loads(l) for l in out.splitlines() if l.strip()]
    if not lines:
        raise RuntimeError(f"the Khronos validator printed nothing: {err[-2000:]}")
    return {l["file"]: l for l in lines}


def khronos_errors(line):
    return {c for c, s in line.get("codes", {}).items() if s == 0}


# (name, the code both tools must name, mutation of two_bone_arm's (doc, data))
def _m_weights(doc, data):
    a = doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]
    w = read_floats(doc, data, a)
    w[0] *= 1.5
    write_floats(doc, data, a, w)


def _m_weights_negative(doc, data):
    a = doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]
    w = read_floats(doc, data, a)
    v = next(i for i in range(len(w)) if np.count_nonzero(w[i]) == 2)  # a 0.5 / 0.5 vertex
    j = np.nonzero(w[v])[0]
    w[v, j[0]], w[v, j[1]] = 1.25, -0.25
    write_floats(doc, data, a, w)


def _m_joints_oob(doc, data):
    a = doc["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"]
    offset = doc["bufferViews"][doc["accessors"][a]["bufferView"]].get("byteOffset", 0)
    data[offset] = 3  # the skin has joints 0..2


def _m_joints_without_weights(doc, data):
    attrs = doc["meshes"][0]["primitives"][0]["attributes"]
    attrs["JOINTS_1"] = attrs["JOINTS_0"]


def _m_times(k, times):
    def mutate(doc, data):
        doc["animations"][0]["samplers"][k]["input"] = bad.append_times(doc, data, times, "bad.time")
    return mutate


def _m_rotation_key(scale=None, nan=False):
    def mutate(doc, data):
        q = read_floats(doc, data, ELBOW_ROTATION)
        if nan:
            q[3, 0] = float("nan")
        else:
            q[4] *= scale
        write_floats(doc, data, ELBOW_ROTATION, q)
    return mutate


def _m_ibm_not_affine(doc, data):
    m = read_floats(doc, data, 0)
    m[1, 3] = 0.5  # column 0, row 3
    write_floats(doc, data, 0, m)


def _m_target_matrix(doc, data):
    t = doc["nodes"][4].pop("translation")
    doc["nodes"][4]["matrix"] = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t[0], t[1], t[2], 1]
    add_channel(doc, 1, 4, "translation")


def _m_cubic_one_key(doc, data):
    t = bad.append_times(doc, data, [0.0], "one.time")
    q = read_floats(doc, data, ELBOW_ROTATION)
    out = add_accessor(doc, data, np.stack([np.zeros(4), q[0], np.zeros(4)]), "VEC4", "one.rotation")
    doc["animations"][0]["samplers"][3] = {"input": t, "output": out, "interpolation": "CUBICSPLINE"}


def _m_weights_channel(doc, data):
    add_channel(doc, add_sampler(doc, TIMES, TIMES), 3, "weights")


def _m_skin_no_common_root(doc, data):
    doc["skins"][0]["joints"] = [1, 2, 4]
    del doc["skins"][0]["skeleton"]


def _m_node_matrix_zero_scale(doc, data):
    doc["nodes"][4].pop("translation")
    doc["nodes"][4]["matrix"] = [0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.45, 1.75, 0.1, 1]


def _m_skin_on_unskinned_mesh(doc, data):
    doc["meshes"].append({"primitives": [{"attributes": {"POSITION": 1}}]})
    doc["nodes"][4].update(mesh=len(doc["meshes"]) - 1, skin=0)


def _set(path, value):
    def mutate(doc, data):
        target = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return mutate


def _times_with(i, v):
    t = [k / 30 for k in range(31)]
    t[i] = v if not callable(v) else v(t)
    return t


MUTATIONS = [
    ("weights_non_normalized", "ACCESSOR_WEIGHTS_NON_NORMALIZED", _m_weights),
    ("weights_negative", "ACCESSOR_WEIGHTS_NEGATIVE", _m_weights_negative),
    ("joints_index_oob", "ACCESSOR_JOINTS_INDEX_OOB", _m_joints_oob),
    ("joints_without_weights", "MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH", _m_joints_without_weights),
    ("node_loop", "NODE_LOOP", _set(["nodes", 2, "children"], [0])),
    ("node_own_child", "NODE_LOOP", _set(["nodes", 2, "children"], [2])),
    ("node_parent_override", "NODE_PARENT_OVERRIDE", _set(["nodes", 0, "children"], [1, 2])),
    ("skin_joint_unresolved", "UNRESOLVED_REFERENCE", _set(["skins", 0, "joints", 1], 77)),
    ("channel_node_unresolved", "UNRESOLVED_REFERENCE",
     _set(["animations", 0, "channels", 1, "target", "node"], 99)),
    ("skin_no_common_root", "SKIN_NO_COMMON_ROOT", _m_skin_no_common_root),
    ("skin_skeleton_invalid", "SKIN_SKELETON_INVALID", _set(["skins", 0, "skeleton"], 4)),
    ("ibm_mat3", "SKIN_IBM_INVALID_FORMAT", _set(["accessors", 0, "type"], "MAT3")),
    ("ibm_too_few", "INVALID_IBM_ACCESSOR_COUNT", _set(["accessors", 0, "count"], 2)),
    ("ibm_not_affine", "ACCESSOR_INVALID_IBM", _m_ibm_not_affine),
    ("input_vec3", "ANIMATION_SAMPLER_INPUT_ACCESSOR_INVALID_FORMAT",
     _set(["animations", 0, "samplers", 3, "input"], 8)),
    ("rotation_output_vec3", "ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT",
     _set(["animations", 0, "samplers", 0, "output"], 8)),
    ("sampler_byte_stride", "ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", _set(["bufferViews", 7, "byteStride"], 16)),
    ("input_negative", "ACCESSOR_ANIMATION_INPUT_NEGATIVE", _m_times(3, _times_with(0, -0.1))),
    ("input_equal_keys", "ACCESSOR_ANIMATION_INPUT_NON_INCREASING", _m_times(2, _times_with(7, lambda t: t[6]))),
    ("output_count", "ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT", _set(["accessors", 8, "count"], 30)),
    ("cubic_one_key", "ANIMATION_SAMPLER_INPUT_ACCESSOR_TOO_FEW_ELEMENTS", _m_cubic_one_key),
    ("output_nan", "ACCESSOR_INVALID_FLOAT", _m_rotation_key(nan=True)),
    ("input_nan", "ACCESSOR_INVALID_FLOAT", _m_times(3, _times_with(3, float("nan")))),
    ("rotation_not_unit", "ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION", _m_rotation_key(scale=1.1)),
    ("channel_on_matrix_node", "ANIMATION_CHANNEL_TARGET_NODE_MATRIX", _m_target_matrix),
    ("duplicate_targets", "ANIMATION_DUPLICATE_TARGETS", lambda doc, data: add_channel(doc, 2, 1, "rotation")),
    ("weights_channel_without_morphs", "ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS", _m_weights_channel),
    # The validator's checks of one node, its scenes, and its skin's data layout.
    ("node_matrix_and_trs", "NODE_MATRIX_TRS",
     _set(["nodes", 4, "matrix"], [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.45, 1.75, 0.1, 1])),
    ("node_matrix_zero_scale", "NODE_MATRIX_NON_TRS", _m_node_matrix_zero_scale),
    ("node_rotation_non_unit", "ROTATION_NON_UNIT", _set(["nodes", 4, "rotation"], [0, 0, 0.5, 0.5])),
    ("node_weights_without_targets", "NODE_WEIGHTS_INVALID", _set(["nodes", 3, "weights"], [0.5])),
    ("node_skin_unskinned_mesh", "NODE_SKIN_WITH_NON_SKINNED_MESH", _m_skin_on_unskinned_mesh),
    ("node_skin_without_mesh", "UNSATISFIED_DEPENDENCY", _set(["nodes", 4, "skin"], 0)),
    ("scene_lists_a_child", "SCENE_NON_ROOT_NODE", _set(["scenes", 0, "nodes"], [0, 3, 4, 2])),
    ("skinned_node_scene_without_joints", "NODE_SKIN_NO_SCENE",
     lambda doc, data: doc["scenes"].append({"nodes": [3]})),
    ("ibm_view_with_stride", "SKIN_IBM_ACCESSOR_WITH_BYTESTRIDE", _set(["bufferViews", 0, "byteStride"], 64)),
    ("times_without_max", "ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS",
     lambda doc, data: doc["accessors"][TIMES].pop("max")),
]


class StructureAgainstKhronos(Case):
    """Each mutation: the live Khronos validator names the code (the file is built right), and
    skelpipe names it too; and on every mutation, the error codes of the Khronos-shared groups
    (structure, skin, animation) skelpipe reports are exactly those Khronos reports (no check
    missed, none under a wrong name)."""

    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("mutations")
        files = []
        for name, _code, mutate in MUTATIONS:
            doc, data = arm()
            mutate(doc, data)
            files.append(save(cls.dir / f"{name}.gltf", doc, data))
        files.append(build_base(cls.dir / "unchanged.gltf"))
        names = [f.name for f in files]
        proc = khronos(names, cls.dir)
        try:
            cls.skelpipe = run(["validate", "--format", "json", "-j", "2"] + names, cwd=cls.dir)
        finally:
            cls.khronos = khronos_results(proc)
        cls.shared = {c for c, _s, g in catalogue() if g in ("structure", "skin", "animation")}

    def test_skelpipe_ran_cleanly_over_all_mutations(self):
        self.assert_clean_exit(self.skelpipe, (1,))
        self.assertEqual(len(self.skelpipe.json()["files"]), len(MUTATIONS) + 1)

    def test_unchanged_base_passes_both(self):
        self.assertEqual(khronos_errors(self.khronos["unchanged.gltf"]), set())
        rep = self.skelpipe.json()
        self.assertEqual(self.codes_of(self.findings(rep, "unchanged.gltf"), "error"), [])

    def check_mutation(self, name, code):
        file = f"{name}.gltf"
        k = khronos_errors(self.khronos[file])
        self.assertIn(code, k, f"the Khronos validator names {code} on {file} (test construction): "
                               f"{self.khronos[file].get('messages')}")
        rep = self.skelpipe.json()
        findings = self.findings(rep, file)
        got = set(self.codes_of(findings, "error"))
        self.assertIn(code, got, f"skelpipe on {file}: {findings}")
        compared = set(self.shared)
        if "NODE_LOOP" in got and "NODE_LOOP" in k:
            # A joint in a node loop is reported as NODE_LOOP. The Khronos validator's
            # common-root walk adds skin errors for some loops (a node made its own child after
            # a first parent) and not for others (a three-node loop): not compared there.
            compared -= {"SKIN_NO_COMMON_ROOT", "SKIN_SKELETON_INVALID"}
        self.assertEqual((got & compared) - k, set(),
                         f"codes skelpipe reports on {file} that the Khronos validator does not: {findings}\n"
                         f"Khronos: {self.khronos[file].get('messages')}")
        self.assertEqual((k & compared) - got, set(),
                         f"Khronos error codes of the catalogue that skelpipe does not report on {file}: "
                         f"{findings}\nKhronos: {self.khronos[file].get('messages')}")
        finding = next(f for f in findings if f["code"] == code)
        self.assertTrue(finding["path"], "a structural finding names its glTF path")


def _add_mutation_case(name, code):
    def test(self):
        self.check_mutation(name, code)
    test.__name__ = f"test_{name}__{code}"
    setattr(StructureAgainstKhronos, test.__name__, test)


for _name, _code, _m in MUTATIONS:
    _add_mutation_case(_name, _code)


# ------------------------------------------------------------------------------------------------
# The corpus

class Corpus(Case):
    @classmethod
    def setUpClass(cls):
        manifest = json.loads((CORPUS_DIR / "manifest.json").read_text())
        cls.assets = corpus_assets()
        cls.manifest = {a["name"]: a["validator"] for a in manifest["assets"]}
        cls.names = {str(p): n for n, p in cls.assets.items()}
        files = list(cls.assets.values())
        for f in files:
            if not f.is_file():
                raise RuntimeError(f"corpus file missing: {f}")
        proc = khronos(files, TMP)  # the two tools run at once
        try:
            cls.validation = run(["validate", "--format", "json", "-j", "2"] + files, cwd=TMP)
        finally:
            live = khronos_results(proc)
        cls.live = {cls.names[str(Path(f))]: line for f, line in live.items()}
        rep = cls.validation.json() if cls.validation.rc in (0, 1) else {"files": []}
        cls.report = {cls.names.get(f["file"], f["file"]): f for f in rep["files"]}

    def test_one_call_over_all_28_assets_exits_1_in_sorted_order(self):
        self.assertEqual(len(self.assets), 28)
        self.assert_clean_exit(self.validation, (1,))
        rep = self.validation.json()
        self.assertEqual([f["file"] for f in rep["files"]],
                         sorted((str(p) for p in self.assets.values()), key=path_key))
        self.assertEqual(rep["summary"]["files"], 28)

    def test_live_validator_agrees_with_the_manifest(self):
        self.assertEqual(set(self.live), set(self.assets))
        for name, line in self.live.items():
            with self.subTest(asset=name):
                self.assertNotIn("fatal", line)
                self.assertEqual(line["errors"], self.manifest[name]["numErrors"])

    def test_no_false_positive_on_any_asset_khronos_passes(self):
        passing = [n for n, line in self.live.items() if line["errors"] == 0]
        self.assertEqual(len(passing), 26)
        for name in passing:
            with self.subTest(asset=name):
                f = self.report[name]
                errors = [x for x in f["findings"] if x["severity"] == "error"]
                self.assertEqual(errors, [], f"{name}: skelpipe errors where Khronos has none")
                self.assertEqual(f["status"], "passed")

    def test_every_asset_khronos_rejects_is_rejected_with_the_same_codes(self):
        rejected = {n for n, line in self.live.items() if line["errors"] > 0}
        self.assertEqual(rejected, {"CesiumMan", "UnassignedSkeleton"})
        ours = {c for c, _s, _g in catalogue()}
        for name in sorted(rejected):
            with self.subTest(asset=name):
                f = self.report[name]
                self.assertEqual(f["status"], "failed")
                got = set(self.codes_of(f["findings"], "error"))
                want = khronos_errors(self.live[name]) & ours
                self.assertEqual(want - got, set(), f"{name}: Khronos error codes skelpipe does not name")
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", self.codes_of(self.report["CesiumMan"]["findings"], "error"))
        unassigned = self.codes_of(self.report["UnassignedSkeleton"]["findings"], "error")
        self.assertIn("ACCESSOR_INVALID_IBM", unassigned)
        self.assertIn("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", unassigned)

    def test_cesium_man_weights_are_counted_as_khronos_counts_them(self):
        f = self.report["CesiumMan"]
        kept = self.codes_of(f["findings"]).count("ACCESSOR_WEIGHTS_NON_NORMALIZED")
        total = self.live["CesiumMan"]["counts"]["ACCESSOR_WEIGHTS_NON_NORMALIZED"]
        self.assertEqual(total, 210)
        self.assertEqual(kept, 20, "the per-code cap")
        self.assertGreaterEqual(f["suppressed"], total - kept, "the rest counted as suppressed")
        self.assertGreaterEqual(f["errors"], total, "and in the error count")

    def test_cesium_man_weights_made_a_warning_or_ignored_pass(self):
        d = fresh_dir("cesium_rules")
        (d / "warn.yaml").write_text("severity: { ACCESSOR_WEIGHTS_NON_NORMALIZED: warning }\n")
        (d / "ignore.yaml").write_text("ignore: [ACCESSOR_WEIGHTS_NON_NORMALIZED]\n")
        total = self.live["CesiumMan"]["counts"]["ACCESSOR_WEIGHTS_NON_NORMALIZED"]
        rep = self.validate_json(["--rules", d / "warn.yaml", self.assets["CesiumMan"]], (0,))
        f = rep["files"][0]
        self.assertEqual(f["errors"], 0)
        self.assertGreaterEqual(f["warnings"], total)
        rep = self.validate_json(["--rules", d / "ignore.yaml", self.assets["CesiumMan"]], (0,))
        f = rep["files"][0]
        self.assertEqual(f["errors"], 0)
        self.assertNotIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", self.codes_of(f["findings"]))


# ------------------------------------------------------------------------------------------------
# Bad files: no crash, no hang, a finding with a code, valid reports

EXPECT_CODES = {  # cases of test_bad_input.py whose code the catalogue makes unambiguous
    "invalid_json_truncated": {"INVALID_JSON"},
    "invalid_json_garbage_bytes": {"INVALID_JSON"},
    "json_array_at_top_level": {"TYPE_MISMATCH"},  # JSON, but not a glTF object (the validator's code)
    "node_translation_nan_literal_is_invalid_json": {"INVALID_JSON"},
    "glb_truncated_inside_header": {"GLB_UNEXPECTED_END_OF_HEADER"},
    "glb_truncated_inside_json_chunk_header": {"GLB_UNEXPECTED_END_OF_CHUNK_HEADER"},
    "glb_truncated_inside_json_chunk": {"GLB_UNEXPECTED_END_OF_CHUNK_DATA"},
    "glb_truncated_inside_bin_chunk_header": {"GLB_UNEXPECTED_END_OF_CHUNK_HEADER"},
    "glb_truncated_inside_bin_chunk": {"GLB_UNEXPECTED_END_OF_CHUNK_DATA"},
    "glb_truncated_last_byte": {"GLB_UNEXPECTED_END_OF_CHUNK_DATA"},
    "glb_json_chunk_length_past_end": {"GLB_CHUNK_TOO_BIG"},
    "glb_json_chunk_length_0xffffffff": {"GLB_CHUNK_LENGTH_UNALIGNED"},
    "glb_header_length_larger_than_file": {"GLB_LENGTH_MISMATCH"},
    "glb_version_1": {"GLB_INVALID_VERSION"},
    "node_cycle_detached": {"NODE_LOOP"},
    "node_cycle_through_scene_root": {"NODE_LOOP"},
    "node_is_its_own_child": {"NODE_LOOP"},
    "node_with_two_parents": {"NODE_PARENT_OVERRIDE"},
    "node_child_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "node_child_index_negative": {"INVALID_INDEX"},  # the Khronos code; tinygltf would read -1 as no node
    "scene_root_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "skin_joint_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "channel_targets_missing_node": {"UNRESOLVED_REFERENCE"},
    "channel_sampler_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "sampler_output_accessor_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "sampler_input_accessor_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "accessor_buffer_view_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "buffer_view_buffer_index_out_of_range": {"UNRESOLVED_REFERENCE"},
    "time_array_not_increasing": {"ACCESSOR_ANIMATION_INPUT_NON_INCREASING"},
    "time_array_decreasing": {"ACCESSOR_ANIMATION_INPUT_NON_INCREASING"},
    "time_array_nan": {"ACCESSOR_INVALID_FLOAT"},
    "time_array_infinite": {"ACCESSOR_INVALID_FLOAT"},
    "output_count_mismatch": {"ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT"},
    "cubicspline_output_not_3x": {"ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT"},
    "rotation_output_is_vec3": {"ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT"},
    # Buffers, bufferViews and accessors whose data cannot be read.
    "glb_buffer_bytelength_2GB_small_bin_chunk": {"BUFFER_BYTE_LENGTH_MISMATCH"},
    "missing_external_buffer_file": {"GLTF_INVALID"},
    "external_buffer_declared_2GB_small_file": {"BUFFER_BYTE_LENGTH_MISMATCH"},
    "data_uri_declared_2GB": {"BUFFER_BYTE_LENGTH_MISMATCH"},
    "data_uri_invalid_base64": {"GLTF_INVALID"},
    "data_uri_base64_too_short": {"BUFFER_BYTE_LENGTH_MISMATCH"},
    "accessor_past_its_buffer_view": {"ACCESSOR_TOO_LONG"},
    "buffer_view_past_its_buffer": {"BUFFER_VIEW_TOO_LONG"},
    "buffer_view_offset_2pow32": {"BUFFER_VIEW_TOO_LONG"},
    "mesh_accessor_past_its_buffer_view": {"ACCESSOR_TOO_LONG"},
    "accessor_byte_offset_misaligned": {"ACCESSOR_OFFSET_ALIGNMENT"},
    "buffer_view_byte_offset_misaligned": {"ACCESSOR_TOTAL_OFFSET_ALIGNMENT"},
    "accessor_count_2pow31": {"ACCESSOR_TOO_LONG"},
    "accessor_count_negative": {"VALUE_NOT_IN_RANGE"},
    "sparse_index_out_of_range": {"ACCESSOR_SPARSE_INDEX_OOB"},
    "sparse_index_0xffffffff": {"ACCESSOR_SPARSE_INDEX_OOB"},
    "sparse_indices_not_increasing": {"ACCESSOR_SPARSE_INDICES_NON_INCREASING"},
    "sparse_count_2pow31": {"ACCESSOR_SPARSE_COUNT_OUT_OF_RANGE"},
    # No check names an unknown interpolation: the reader's refusal, as it is.
    "unknown_interpolation": {"LOAD_FAILED"},
}
NOT_FILES = {"file_does_not_exist", "directory_instead_of_file"}  # input errors: exit 2, see ExitCodes

DEEP = 10_000
NAME_RULES = ('joint_name_pattern: "[a-z_]+"\nanimation_name_pattern: "[a-z_]+"\n'
              "severity: { JOINT_NAME_MISMATCH: error, ANIMATION_NAME_MISMATCH: error }\n")


def _write(folder, name, content):
    p = Path(folder) / name
    p.write_bytes(content)
    return p


def _arm_text():
    return bad.gltf_text(*arm())


def _arm_glb():
    return bad.glb_bytes(*arm())


def _doc_case(mutate, name="arm.gltf"):
    def build(folder):
        doc, data = arm()
        mutate(doc, data)
        return _write(folder, name, bad.gltf_text(doc, data))
    return build


def _text_case(make, name="arm.gltf"):
    return lambda folder: _write(folder, name, make())


def _renamed(old, new_bytes, count=1):
    """two_bone_arm's JSON text with `"name": "old"` replaced by raw `new_bytes` (may be invalid
    UTF-8 or hold JSON escapes of control characters)."""
    def make():
        text = _arm_text()
        needle = b'"name": "' + old.encode() + b'"'
        assert needle in text
        return text.replace(needle, b'"name": "' + new_bytes + b'"', count)
    return make


def bad_file_cases():
    """(name, build(folder) -> path, allowed exit codes, expected codes or None, extra args)."""
    cases = []
    for spec in bad.CASES:
        if spec["name"] in NOT_FILES:
            continue

        def build(folder, spec=spec):
            built = spec["build"](folder)
            return built[0] if isinstance(built, tuple) else built
        codes = (0,) if spec["codes"] == (0,) else (1,) if spec["codes"] == (1,) else (0, 1)
        cases.append(("bad_input." + spec["name"], build, codes, EXPECT_CODES.get(spec["name"]), ()))

    def add(name, build, codes=(1,), expect=None, extra=()):
        cases.append((name, build, codes, expect, extra))

    text_len = len(_arm_text())
    for n in (1, 2, 17, 100, text_len // 3, text_len // 2, text_len - 2, text_len - 1):
        add(f"gltf_truncated_at_{n}", _text_case(lambda n=n: _arm_text()[:n]), expect={"INVALID_JSON"})
    glb_len = len(_arm_glb())
    bin_header = 20 + struct.unpack_from("<I", _arm_glb(), 12)[0]  # where the BIN chunk's header starts

    def cut_code(n):
        """The Khronos validator's code for the GLB cut after n bytes (read as a stream, section 4.4)."""
        if n < 12:
            return "GLB_UNEXPECTED_END_OF_HEADER"
        if n in (12, bin_header):  # between chunks: short of the header's declared length
            return "GLB_LENGTH_MISMATCH"
        if n < 20 or bin_header < n < bin_header + 8:
            return "GLB_UNEXPECTED_END_OF_CHUNK_HEADER"
        return "GLB_UNEXPECTED_END_OF_CHUNK_DATA"
    for n in (4, 11, 12, 13, 19, 20, 21, 28, glb_len // 4, glb_len // 2, glb_len * 3 // 4, bin_header,
              bin_header + 4, glb_len - 4, glb_len - 1):
        add(f"glb_truncated_at_{n}", _text_case(lambda n=n: _arm_glb()[:n], "arm.glb"), expect={cut_code(n)})
    rng = random.Random(20240611)
    garbage = rng.randbytes(4096)
    add("garbage_gltf", _text_case(lambda: garbage), expect={"INVALID_JSON"})
    add("garbage_glb", _text_case(lambda: garbage, "g.glb"), expect={"GLB_INVALID_MAGIC"})
    add("glb_magic_then_garbage", _text_case(lambda: b"glTF" + garbage, "g.glb"), expect={"GLB_INVALID_VERSION"})
    add("json_named_glb", _text_case(lambda: _arm_text(), "arm.glb"), expect={"GLB_INVALID_MAGIC"})
    add("png_named_gltf", _text_case(lambda: b"\x89PNG\r\n\x1a\n" + garbage[:200]), expect={"INVALID_JSON"})
    add("utf8_bom_then_garbage", _text_case(lambda: b"\xef\xbb\xbf" + garbage[:500]), expect={"INVALID_JSON"})
    add("utf8_bom_then_the_arm", _text_case(lambda: b"\xef\xbb\xbf" + _arm_text()), expect={"INVALID_JSON"})
    add("nul_bytes", _text_case(lambda: bytes(1000)), expect={"INVALID_JSON"})
    # JSON that is not glTF.
    for i, text in enumerate([b"42", b'"a string"', b"null", b"[1, 2, 3]", b"true"]):
        add(f"json_scalar_or_array_{i}", _text_case(lambda text=text: text), expect={"TYPE_MISMATCH"})
    add("json_object_without_asset", _text_case(lambda: b'{"hello": "world"}'))
    add("json_asset_version_1", _text_case(lambda: b'{"asset": {"version": "1.0"}}'))
    add("json_nodes_not_a_list", _text_case(lambda: b'{"asset": {"version": "2.0"}, "nodes": 5}'))
    add("json_node_is_a_string", _text_case(lambda: b'{"asset": {"version": "2.0"}, "nodes": ["n"]}'))
    add("json_animation_channels_null",
        _text_case(lambda: b'{"asset": {"version": "2.0"}, "animations": [{"channels": null, "samplers": []}]}'))
    # Huge declared sizes and counts.
    add("buffer_view_byte_length_2pow40", _doc_case(_set(["bufferViews", 6, "byteLength"], 2 ** 40)))
    add("buffer_byte_length_2pow62", _doc_case(_set(["buffers", 0, "byteLength"], 2 ** 62)))
    add("weights_accessor_count_2pow40",
        _doc_case(lambda doc, data: doc["accessors"][4].update(count=2 ** 40)))
    add("joints_accessor_count_2pow32_plus_1",
        _doc_case(lambda doc, data: doc["accessors"][3].update(count=2 ** 32 + 1)))
    add("ibm_accessor_count_2pow31", _doc_case(lambda doc, data: doc["accessors"][0].update(count=2 ** 31)))
    add("times_accessor_count_2pow31", _doc_case(lambda doc, data: doc["accessors"][TIMES].update(count=2 ** 31)))
    add("accessor_byte_offset_2pow63_minus_1",
        _doc_case(lambda doc, data: doc["accessors"][9].update(byteOffset=2 ** 63 - 1)))
    add("accessor_count_1e300", _doc_case(lambda doc, data: doc["accessors"][8].update(count=1e300)))
    add("skin_with_100000_joints_out_of_range",
        _doc_case(lambda doc, data: doc["skins"][0].update(joints=list(range(5, 100005)))))
    # Deep nesting: more than 128 levels is INVALID_JSON (io/json_text.h), valid JSON or not.
    head = b'{"asset": {"version": "2.0"}, '
    add("deep_arrays_as_nodes", _text_case(lambda: head + b'"nodes": ' + b"[" * DEEP + b"]" * DEEP + b"}"),
        expect={"INVALID_JSON"})
    add("deep_arrays_unterminated", _text_case(lambda: head + b'"extras": ' + b"[" * DEEP), expect={"INVALID_JSON"})
    add("deep_objects_unterminated", _text_case(lambda: head + b'"extras": ' + b'{"a": ' * DEEP),
        expect={"INVALID_JSON"})
    add("deep_arrays_in_extras", _text_case(lambda: head + b'"extras": ' + b"[" * DEEP + b"]" * DEEP + b"}"),
        expect={"INVALID_JSON"})
    add("deep_objects_in_node_extras",
        _text_case(lambda: head + b'"nodes": [{"extras": ' + b'{"a": ' * DEEP + b"1" + b"}" * DEEP + b"}]}"),
        expect={"INVALID_JSON"})
    add("deep_arrays_in_animation_extras_of_the_arm",
        _text_case(lambda: _arm_text().replace(b'"name": "wave"', b'"name": "wave", "extras": '
                                               + b"[" * DEEP + b"]" * DEEP, 1)), expect={"INVALID_JSON"})
    # At the bound: the animation's extras start at level 4 (document, animations, animation), so 125
    # levels of arrays reach exactly 128; one more is refused.
    for levels, codes, expect in ((125, (0,), None), (126, (1,), {"INVALID_JSON"})):
        add(f"arm_animation_extras_{levels}_levels_deep",
            _text_case(lambda levels=levels: _arm_text().replace(
                b'"name": "wave"', b'"name": "wave", "extras": ' + b"[" * levels + b"]" * levels, 1)),
            codes=codes, expect=expect)
    # Names: invalid UTF-8 and control characters (exit 1 through the name rules).
    rules = ["--rules", "names.yaml"]
    add("name_invalid_utf8_joint", _text_case(_renamed("hand", b"ha\xff\xfend\xc0\xaf\xe2\x82")), extra=rules)
    add("name_control_chars_joint", _text_case(_renamed("elbow", b"el\\u0007bow\\u001b[31m\\u0000x\\u007f")),
        extra=rules)
    add("name_invalid_utf8_animation", _text_case(_renamed("wave", b"wa\xffve\\u0001\\u009b")), extra=rules)
    add("name_lone_surrogate_escape", _text_case(_renamed("shoulder", b"sh\\ud800oulder")), extra=rules)
    add("name_overlong_and_surrogate_bytes", _text_case(_renamed("shoulder", b"sh\xed\xa0\x80\xf8\x88\x80\x80\x80")),
        extra=rules)
    add("name_very_long", _text_case(_renamed("hand", b"\xff" * 100000)), extra=rules)
    # File names that are not UTF-8 or hold control characters (the file itself is garbage).
    add("file_name_invalid_utf8", lambda folder: _write(folder, os.fsdecode(b"bad\xff\xfe.gltf"), garbage[:300]),
        expect={"INVALID_JSON"})
    add("file_name_escape_sequence", lambda folder: _write(folder, "bad\x1b[2J\x07.gltf", garbage[:300]),
        expect={"INVALID_JSON"})
    return cases


def text_is_clean(text):
    """No control characters but newline and tab."""
    return not re.search(r"[\x00-\x08\x0b-\x1f\x7f]", text)


class BadFiles(Case):
    """All bad files are checked in a few batch runs (one per report format and rules group; a
    sanitizer build pays its start-up once). A batch that crashes, hangs or breaks its report is
    re-run file by file, each under the 20 s hang guard, so that the file at fault is named."""

    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("bad")
        (cls.dir / "names.yaml").write_text(NAME_RULES)
        cls.cases = bad_file_cases()
        cls.paths = {}
        for name, build, _codes, _expect, _extra in cls.cases:
            folder = cls.dir / name
            folder.mkdir()
            cls.paths[name] = build(folder)
        cls.catalogue = {c for c, _s, _g in catalogue()}
        # Groups by extra arguments: (extra args, case names).
        groups = collections.OrderedDict()
        for name, _b, _c, _e, extra in cls.cases:
            groups.setdefault(tuple(extra), []).append(name)
        cls.groups = groups
        cls.batches = {}   # (extra, format) -> Run
        jobs = []
        for extra, names in groups.items():
            for fmt in ("json", "text", "junit"):
                jobs.append((extra, fmt, names))

        def batch(job):
            extra, fmt, names = job
            args = [cls.dir / a if a == "names.yaml" else a for a in extra]
            files = [str(cls.paths[n].relative_to(cls.dir)) for n in names]
            return (extra, fmt), run(["validate", "--format", fmt, "-j", "2"] + args + files, cwd=cls.dir,
                                     timeout=HANG_GUARD_S * 6)

        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            cls.batches = dict(pool.map(batch, jobs))
        # Per file: its entry of the JSON batch, or its own run when the batch went wrong.
        cls.entries, cls.singles = {}, {}
        for extra, names in groups.items():
            r = cls.batches[extra, "json"]
            rep = None
            if not r.timed_out and r.rc in (0, 1) and not any(m in r.err for m in SANITIZER_MARKERS):
                try:
                    rep = r.json()
                except ValueError:
                    rep = None
            # Each case has its own folder, named after it: the first component of the path.
            by_folder = {f["file"].split("/", 1)[0]: f for f in rep["files"]} if rep else {}
            if rep is not None and sorted(by_folder) == sorted(names) and len(rep["files"]) == len(names):
                cls.entries.update(by_folder)
            else:
                for name in names:
                    args = [cls.dir / a if a == "names.yaml" else a for a in extra]
                    cls.singles[name] = run(["validate", "--format", "json"] + args + [cls.paths[name].name],
                                            cwd=cls.paths[name].parent, timeout=HANG_GUARD_S)

    def check_case(self, name, codes, expect):
        if name in self.singles:  # the batch failed: this file's own run says why
            r = self.singles[name]
            self.assert_clean_exit(r, codes, f"[{name}]")
            try:
                entry = r.json()["files"][0]
            except (UnicodeDecodeError, ValueError) as e:
                self.fail(f"[{name}] the JSON report does not parse: {e}" + r.describe())
            failed = r.rc == 1
        else:
            entry = self.entries[name]
            failed = entry["status"] == "failed"
            self.assertIn(1 if failed else 0, codes, f"[{name}] {entry}")
        if name != "file_name_invalid_utf8":  # its name is not UTF-8: see the names test
            self.assertEqual(entry["file"], self.paths[name].name if name in self.singles
                             else str(self.paths[name].relative_to(self.dir)), "the entry is this file's")
        findings = entry["findings"]
        for f in findings:
            self.assertIn(f["code"], self.catalogue)
            self.assertIn(f["severity"], ("error", "warning", "info"))
        if failed:
            errors = [f for f in findings if f["severity"] == "error"]
            self.assertTrue(errors, f"[{name}] failed with an error finding: {findings}")
            for f in errors:
                self.assertTrue(f["message"], f)
            if expect:
                self.assertTrue(expect & {f["code"] for f in errors},
                                f"[{name}] one of {sorted(expect)} expected, got {findings}")
        else:
            self.assertEqual(entry["errors"], 0)

    def test_every_batch_runs_cleanly_and_its_report_is_valid(self):
        for (extra, fmt), r in self.batches.items():
            names = self.groups[extra]
            with self.subTest(rules=bool(extra), format=fmt):
                self.assert_clean_exit(r, (1,))
                try:
                    text = r.out.decode("utf-8")
                except UnicodeDecodeError as e:
                    self.fail(f"{fmt} report is not UTF-8: {e}")
                if fmt == "text":
                    self.assertTrue(text_is_clean(text), "no control characters in the text report")
                    verdicts = [l for l in text.splitlines() if re.search(r": (passed|FAILED) \(", l)]
                    self.assertEqual(len(verdicts), len(names))
                elif fmt == "json":
                    self.assertEqual(len(json.loads(text)["files"]), len(names))
                else:
                    suite = ET.fromstring(r.out).find("testsuite")
                    cases = suite.findall("testcase")
                    self.assertEqual(len(cases), len(names))
                    for case in cases:
                        self.assertTrue(text_is_clean(case.get("name")))
                    failing = [c for c in cases if c.find("failure") is not None]
                    self.assertEqual(suite.get("failures"), str(len(failing)))
                    self.assertEqual(len(failing), len([n for n in names if self.entries.get(n, {}).get("status") == "failed"]))

    def test_names_with_invalid_utf8_and_control_characters(self):
        names = [c[0] for c in self.cases if c[0].startswith("name_") or c[0].startswith("file_name_")]
        self.assertEqual(len(names), 8)
        rules = ("--rules", "names.yaml")
        self.assertEqual(sorted(self.groups[rules]), sorted(n for n in names if n.startswith("name_")))
        # Invalid bytes show as U+FFFD: in a message that quotes the name (as a joint name or in
        # the JSON parser's excerpt) and in the file's name, in every format.
        text = self.batches[rules, "text"].out.decode("utf-8")
        lines = [l for l in text.splitlines() if l.startswith("name_invalid_utf8_joint/")]
        self.assertTrue(any("ha\ufffd" in l for l in lines), lines)
        control = [l for l in text.splitlines() if l.startswith("name_control_chars_joint/") and "[JOINT_NAME_MISMATCH]" in l]
        self.assertEqual(len(control), 1, text)
        self.assertIn("el", control[0])
        self.assertIn("bow", control[0])
        entry = self.entries["name_control_chars_joint"]
        messages = [f["message"] for f in entry["findings"] if f["code"] == "JOINT_NAME_MISMATCH"]
        self.assertEqual(len(messages), 1)
        self.assertIn("el\x07bow\x1b[31m\x00x", messages[0], "JSON keeps the name, escaped")
        for fmt in ("text", "json", "junit"):
            out = self.batches[(), fmt].out.decode("utf-8")
            self.assertIn("file_name_invalid_utf8/bad\ufffd\ufffd.gltf", out, fmt)
            self.assertIn("[2J", out, fmt)
        self.assertEqual(self.entries["file_name_invalid_utf8"]["file"], "file_name_invalid_utf8/bad\ufffd\ufffd.gltf")


def _add_bad_file_case(case):
    name, _build, codes, expect, _extra = case

    def test(self):
        self.check_case(name, codes, expect)
    test.__name__ = "test_" + re.sub(r"\W", "_", name)
    setattr(BadFiles, test.__name__, test)


for _case in bad_file_cases():
    _add_bad_file_case(_case)


# ------------------------------------------------------------------------------------------------
# The stage

class Stage(Case):
    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("stage")
        build_base(cls.dir / "in" / "good.gltf")
        build_weights(cls.dir / "in" / "bad.gltf")

    def pipeline(self, name, validate_options):
        p = self.dir / f"{name}.yaml"
        p.write_text("version: 1\n"
                     'inputs: ["in/*.gltf"]\n'
                     f'output: "out_{name}/{{stem}}.glb"\n'
                     "on_error: continue\n"
                     "stages:\n"
                     "  - load: {}\n"
                     f"  - validate: {validate_options}\n"
                     "  - write: {}\n")
        return p

    def run_pipeline(self, name, validate_options, codes):
        p = self.pipeline(name, validate_options)
        report = self.dir / f"{name}.report.json"
        r = run(["run", p, "--force", "--report", report], cwd=self.dir)
        self.assert_clean_exit(r, codes)
        out = sorted(x.name for x in (self.dir / f"out_{name}").glob("*.glb")) if (self.dir / f"out_{name}").exists() else []
        rep = json.loads(report.read_text())
        return r, out, {Path(f["input"]).name: f for f in rep["files"]}

    def test_fail_on_error_stops_the_bad_file_and_writes_the_good_one(self):
        r, out, files = self.run_pipeline("fail_on_error", "{ fail_on: error }", (1,))
        self.assertEqual(out, ["good.glb"], "no output for the file that failed validation")
        self.assertEqual(files["good.gltf"]["status"], "ok")
        self.assertEqual(files["bad.gltf"]["status"], "failed")
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", files["bad.gltf"]["error"])
        self.assertIn("validate", files["bad.gltf"]["error"])
        errors = error_lines(r.err)
        self.assertEqual(len(errors), 1, r.describe())
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", errors[0])
        self.assertIn("bad.gltf", r.err)
        stage = [s for s in files["bad.gltf"]["stages"] if s["stage"] == "validate"][0]
        self.assertGreaterEqual(stage["figures"]["errors"], 1)
        self.assertTrue(any(w["code"] == "ACCESSOR_WEIGHTS_NON_NORMALIZED" and w["severity"] == "error"
                            and w["path"] == "meshes[0].primitives[0].attributes.WEIGHTS_0" for w in stage["warnings"]), stage["warnings"])
        good = [s for s in files["good.gltf"]["stages"] if s["stage"] == "validate"][0]
        self.assertEqual(good["figures"]["errors"], 0)
        self.assertEqual([s["stage"] for s in files["bad.gltf"]["stages"]], ["load", "validate"],
                         "write never ran for the bad file")
        self.assertEqual(temporaries(self.dir), [])

    def test_fail_on_never_writes_both(self):
        _r, out, files = self.run_pipeline("fail_on_never", "{ fail_on: never }", (0,))
        self.assertEqual(out, ["bad.glb", "good.glb"])
        stage = [s for s in files["bad.gltf"]["stages"] if s["stage"] == "validate"][0]
        self.assertGreaterEqual(stage["figures"]["errors"], 1, "the findings are still reported")
        ok, err = bad_inspect(self.dir / "out_fail_on_never" / "bad.glb")
        self.assertTrue(ok, err)

    def test_default_fail_on_is_error(self):
        _r, out, _files = self.run_pipeline("default", "{}", (1,))
        self.assertEqual(out, ["good.glb"])

    def test_fail_on_warning_with_a_rules_file(self):
        (self.dir / "stage_rules.yaml").write_text("severity: { ACCESSOR_WEIGHTS_NON_NORMALIZED: warning }\n")
        _r, out, files = self.run_pipeline("rules_error", "{ rules: stage_rules.yaml, fail_on: error }", (0,))
        self.assertEqual(out, ["bad.glb", "good.glb"], "the override made the finding a warning")
        _r, out, files = self.run_pipeline("rules_warning", "{ rules: stage_rules.yaml, fail_on: warning }", (1,))
        self.assertEqual(out, ["good.glb"])
        self.assertIn("ACCESSOR_WEIGHTS_NON_NORMALIZED", files["bad.gltf"]["error"])

    def test_severity_and_ignore_given_inline_act_as_in_a_rules_file(self):
        _r, out, _files = self.run_pipeline(
            "inline_severity", "{ severity: { ACCESSOR_WEIGHTS_NON_NORMALIZED: warning } }", (0,))
        self.assertEqual(out, ["bad.glb", "good.glb"], "the inline override made the finding a warning")
        _r, out, _files = self.run_pipeline(
            "inline_ignore", '{ ignore: [{ code: ACCESSOR_WEIGHTS_NON_NORMALIZED, file: "bad.gltf" }] }', (0,))
        self.assertEqual(out, ["bad.glb", "good.glb"], "the inline ignore dropped the finding")
        _r, out, _files = self.run_pipeline(
            "inline_ignore_other_file", '{ ignore: [{ code: ACCESSOR_WEIGHTS_NON_NORMALIZED, file: "good.gltf" }] }',
            (1,))
        self.assertEqual(out, ["good.glb"], "an ignore for another file leaves bad.gltf failing")

    def test_stage_rule_options_act(self):
        _r, out, files = self.run_pipeline("max_joints", "{ max_joints: 2 }", (1,))
        self.assertEqual(out, [])
        self.assertIn("SKIN_TOO_MANY_JOINTS", files["good.gltf"]["error"])

    def test_stage_option_errors_are_configuration_errors(self):
        cases = [("bad_fail_on", "{ fail_on: eror }", ["fail_on", 'did you mean "error"']),
                 ("unknown_option", "{ max_step_dg: 3 }", ["unknown option 'max_step_dg'", "did you mean 'max_step_deg'"]),
                 ("missing_rules", "{ rules: nowhere.yaml }", ["nowhere.yaml"]),
                 ("bad_regex", '{ joint_name_pattern: "(" }', ["joint_name_pattern", "not a valid regular expression"]),
                 # Inside a nested entry: the position is the inner key's, the suggestion from its map.
                 ("nested_typo", "{ ignore: [{ code: NODE_LOOP, paht: x }] }",
                  ["7:45:", "unknown option 'ignore[0].paht'", "did you mean 'path'", "options in ignore[0]: code, path, file"]),
                 ("nested_code_typo", "{ severity: { NODE_LOOOP: off } }",
                  ["7:29:", "unknown check code 'NODE_LOOOP'", "did you mean 'NODE_LOOP'"])]
        jobs = [(verb, self.pipeline(name, options)) for name, options, _parts in cases for verb in ("check", "run")]
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            results = dict(zip(jobs, pool.map(lambda vp: run([vp[0], vp[1]], cwd=self.dir), jobs)))
        for name, _options, parts in cases:
            with self.subTest(case=name):
                p = self.dir / f"{name}.yaml"
                for verb in ("check", "run"):
                    r = results[verb, p]
                    self.assert_clean_exit(r, (2,))
                    errors = error_lines(r.err)
                    self.assertEqual(len(errors), 1, r.describe())
                    self.assertTrue(errors[0].startswith(f"error: {p}:7:"), r.describe())
                    for part in parts:
                        self.assertIn(part, errors[0])
                    self.assertFalse((self.dir / f"out_{name}").exists())

    def test_a_pipeline_named_without_a_folder_runs(self):
        """`cd project && skelpipe run ci.yaml`: the pipeline's folder is the empty path."""
        self.pipeline("bare_name", "{ fail_on: error }")
        r = run(["run", "bare_name.yaml", "--force"], cwd=self.dir)
        self.assert_clean_exit(r, (1,))
        self.assertEqual(sorted(x.name for x in (self.dir / "out_bare_name").glob("*.glb")), ["good.glb"])

    def test_stages_validate_lists_its_options(self):
        r = run(["stages", "validate"])
        self.assert_clean_exit(r, (0,))
        self.assertTrue(r.text.startswith("validate: "), r.text)
        rows = {}
        for line in r.text.splitlines()[1:]:
            m = re.match(r"^  (\S+)\s+(.+?)\s{2,}(\S+)\s{2,}(.*)$", line)
            if m and m[1] != "option":
                rows[m[1]] = (m[2], m[3], m[4])
        # severity and ignore are nested options: the map and list, then their inner keys.
        nested = {"severity", "severity.CHECK_CODE", "ignore", "ignore[].code", "ignore[].path", "ignore[].file"}
        self.assertEqual(set(rows), {"rules", "fail_on"} | set(RULE_KEYS) | nested)
        self.assertEqual(rows["severity"][0], "map")
        self.assertEqual(rows["ignore"][0], "list of maps")
        self.assertEqual(rows["fail_on"][1].strip('"'), "error")
        for choice in ("error", "warning", "info", "never"):
            self.assertIn(choice, rows["fail_on"][2])
        for key, (default, unit) in RULE_KEYS.items():
            with self.subTest(option=key):
                type_, shown, _doc = rows[key]
                if default is not None:
                    self.assertAlmostEqual(float(shown), default)
                else:
                    self.assertIn(shown, ("-", "[]", '""'), "empty by default: not checked")
                if unit:
                    self.assertIn(f"({unit})", type_)

    def test_the_repository_ci_gate_passes_on_the_fixtures(self):
        r = run(["run", "pipeline/ci-validate.yaml", "--force"], cwd=SOURCE_DIR)
        self.assert_clean_exit(r, (0,))
        # The same gate as a one-shot verb, with the rules file the pipeline names.
        rules = re.search(r"^\s+rules:\s*(\S+)\s*$", (SOURCE_DIR / "pipeline" / "ci-validate.yaml").read_text(), re.M)
        self.assertIsNotNone(rules, "pipeline/ci-validate.yaml names a rules file")
        r = run(["validate", "--rules", Path("pipeline") / rules[1], "fixtures"], cwd=SOURCE_DIR)
        self.assert_clean_exit(r, (0,))


class Console(Case):
    """What a person reads: the `validate` stage inside `run` prints its findings as the verb
    does; the text report's note on capped findings counts only what it would list; Fox (a rig in
    centimetres) gets RIG_SIZE_IMPLAUSIBLE, CesiumMan and PAB_Walk do not."""

    FILES = ["CesiumMan/cesium_man.gltf", "Fox/Fox.glb", "PAB_Walk/PAB_Walk.glb"]

    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("console")
        cls.files = [CORPUS_DIR / f for f in cls.FILES]

    @staticmethod
    def finding_lines(text):
        """(file name, rest of the line) of each `FILE: SEVERITY: ...` line, in order."""
        out = []
        for line in text.splitlines():
            m = re.match(r"^(.*?): ((?:error|warning|info): .*\[[A-Z0-9_]+\])$", line)
            if m:
                out.append((Path(m[1]).name, m[2]))
        return out

    def stage_run(self, name, flags=()):
        p = self.dir / f"{name}.yaml"
        p.write_text("version: 1\non_error: continue\nstages:\n  - load: {}\n  - validate: { fail_on: never }\n")
        args = ["run", p, "-j", "1"] + [a for f in self.files for a in ("--input", f)] + list(flags)
        r = run(args, cwd=self.dir)
        self.assert_clean_exit(r, (0,))
        return r

    def verb(self, flags=()):
        r = run(["validate", "-j", "1"] + list(flags) + self.files, cwd=self.dir)
        self.assert_clean_exit(r, (1,))  # CesiumMan's weights are an error
        return r

    def test_the_stage_prints_the_verbs_finding_lines(self):
        """Fox and PAB_Walk: the same lines. CesiumMan has a structural error, after which the verb
        (io::read_and_check) builds no Scene and runs no quality check, while the stage has the
        asset `load` read and checks its quality too: the verb's lines are among the stage's."""
        for flags in ((), ("-v",)):
            with self.subTest(flags=flags):
                expected = self.finding_lines(self.verb(flags).text)
                self.assertTrue(any("ACCESSOR_WEIGHTS_NON_NORMALIZED" in rest for _f, rest in expected))
                got = self.finding_lines(self.stage_run("console" + "".join(flags), flags).err)
                for name in ("Fox.glb", "PAB_Walk.glb"):
                    self.assertEqual(sorted(x for x in got if x[0] == name),
                                     sorted(x for x in expected if x[0] == name))
                cesium = [x for x in expected if x[0] == "cesium_man.gltf"]
                self.assertTrue(cesium)
                self.assertEqual([x for x in cesium if x not in got], [])
                self.assertEqual(any(rest.startswith("info: ") for _f, rest in got), bool(flags),
                                 "infos with -v only")

    def test_quiet_prints_only_error_findings(self):
        got = self.finding_lines(self.stage_run("quiet", ("-q",)).err)
        expected = [x for x in self.finding_lines(self.verb().text) if x[1].startswith("error: ")]
        self.assertTrue(expected)
        self.assertEqual(sorted(got), sorted(expected))

    def test_fox_alone_is_an_implausible_size_in_centimetres(self):
        rep = self.validate_json(self.files, (1,))
        by_name = {Path(f["file"]).name: f["findings"] for f in rep["files"]}
        fox = [f for f in by_name["Fox.glb"] if f["code"] == "RIG_SIZE_IMPLAUSIBLE"]
        self.assertEqual(len(fox), 1, by_name["Fox.glb"])
        self.assertEqual((fox[0]["severity"], fox[0]["path"]), ("warning", "skins"))
        m = re.search(r"the rig is ([0-9.]+) units tall", fox[0]["message"])
        self.assertIsNotNone(m, fox[0]["message"])
        self.assertGreater(float(m[1]), 20, "Fox stands tens of units tall")
        self.assertIn("likely in centimetres", fox[0]["message"])
        for name in ("cesium_man.gltf", "PAB_Walk.glb"):
            self.assertNotIn("RIG_SIZE_IMPLAUSIBLE", self.codes_of(by_name[name]), name)

    def test_the_note_counts_only_listed_severities(self):
        """Per file, the JSON's counts minus its listed findings are the capped ones; the text's
        note says how many of them it would list: errors and warnings, infos too under -v."""
        files = sorted(str(p) for p in corpus_assets().values())
        rep = self.validate_json(files, (0, 1))
        plain, verbose = self.verb_text(files, ()), self.verb_text(files, ("-v",))
        seen_infos_only = 0
        for f in rep["files"]:
            listed = collections.Counter(x["severity"] for x in f["findings"])
            capped = {s: f[s + "s"] - listed[s] for s in ("error", "warning", "info")}
            self.assertEqual(sum(capped.values()), f["suppressed"], f["file"])
            with self.subTest(file=f["file"]):
                self.assertEqual(plain.get(f["file"], 0), capped["error"] + capped["warning"])
                self.assertEqual(verbose.get(f["file"], 0), f["suppressed"])
            seen_infos_only += capped["info"] > 0 and capped["error"] + capped["warning"] == 0
        self.assertGreater(seen_infos_only, 0, "a corpus file whose capped findings are all infos")

    def verb_text(self, files, flags):
        r = run(["validate"] + list(flags) + files, cwd=self.dir)
        self.assert_clean_exit(r, (0, 1))
        notes = {}
        for line in r.text.splitlines():
            m = re.match(r"^(.*): note: (\d+) more findings of the same codes not shown$", line)
            if m:
                notes[m[1]] = int(m[2])
        return notes


def corpus_assets():
    """{asset name: its main file}, from the corpus manifest."""
    manifest = json.loads((CORPUS_DIR / "manifest.json").read_text())
    return {a["name"]: (CORPUS_DIR / a["name"] / a["main_file"]) for a in manifest["assets"]}


def bad_inspect(path):
    r = run(["inspect", path], timeout=60)
    return r.rc == 0, r.err


# ------------------------------------------------------------------------------------------------

# The classes in two shards of about equal cost (a sanitizer build spends ~0.4 s of CPU starting
# each run): a full run is two processes, one per shard, so that two cores share the work.
SHARDS = [["BadFiles", "Rules", "Corpus", "StructureAgainstKhronos", "Catalogue"],
          ["Reports", "RulesFileErrors", "Stage", "ExitCodes", "Console"]]


def run_shards(argv):
    """Runs each shard in its own process; prints their output and the summed closing line."""
    procs = []
    for i in range(len(SHARDS)):
        env = dict(os.environ, SKELPIPE_VALIDATE_SHARD=str(i))
        procs.append(subprocess.Popen([sys.executable, os.path.abspath(__file__)] + argv, env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
    passed = failed = 0
    ok = True
    for i, proc in enumerate(procs):
        out, _ = proc.communicate()
        lines = out.rstrip("\n").splitlines()
        print(f"--- shard {i}: {', '.join(SHARDS[i])}")
        print("\n".join(lines[:-1]))
        m = re.fullmatch(r"(\d+) passed, (\d+) failed", lines[-1] if lines else "")
        if not m:
            print(f"shard {i} did not finish (exit {proc.returncode}): {lines[-1:] or 'no output'}")
            failed += 1
            ok = False
            continue
        passed += int(m[1])
        failed += int(m[2])
        ok = ok and proc.returncode == 0
    harness.print_summary(passed, failed)
    return 0 if ok and not failed else 1


def main():
    global TMP
    if not os.access(BIN, os.X_OK):
        print(f"skelpipe binary not found or not executable: {BIN} (set SKELPIPE_BIN)")
        print("0 passed, 1 failed")
        return 1
    args = sys.argv[1:]
    shard = os.environ.get("SKELPIPE_VALIDATE_SHARD")
    selects = [a for a in args if not a.startswith("-")] or "-k" in args
    if shard is None and not selects and min(2, os.cpu_count() or 1) > 1:
        listed = sorted(n for s in SHARDS for n in s)
        defined = sorted(n for n, v in globals().items() if isinstance(v, type) and issubclass(v, Case) and v is not Case)
        if listed != defined:
            print(f"SHARDS lists {listed}, the file defines {defined}")
            print("0 passed, 1 failed")
            return 1
        return run_shards(args)
    start = time.monotonic()
    TMP = tempfile.mkdtemp(prefix="skelpipe-validate-")
    try:
        argv = [sys.argv[0]] + args
        verbosity = 2 if "-v" in argv else 1
        if shard is not None:
            suite = unittest.TestSuite(unittest.defaultTestLoader.loadTestsFromTestCase(globals()[name])
                                       for name in SHARDS[int(shard)])
            result = unittest.TextTestRunner(stream=sys.stdout, verbosity=verbosity).run(suite)
        else:
            result = unittest.main(argv=argv, exit=False, verbosity=verbosity).result
    finally:
        harness.remove_tmp(TMP)
    passed, failed = harness.tally(result)
    skipped = len(result.skipped)
    print(f"{time.monotonic() - start:.1f} s; {skipped} skipped", file=sys.stderr)
    harness.print_summary(passed, failed)
    return 1 if failed or skipped or result.testsRun == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
