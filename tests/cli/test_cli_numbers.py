#!/usr/bin/python3
"""Acceptance test 3 of issue 10: every number from a user is checked, in one place.

Every numeric flag of every verb (found in the verbs' own --help: options and positionals whose
type is a number type) is fed each of PROBES: 0, -1, nan, inf, 1e308 and a word. Each run must
either

  * be refused: exit 2, exactly one line on stderr, starting "error: VERB: " and naming the flag
    as typed (`--fps`, `-j`, `value 1` for rotation's VALUES), no crash, no sanitizer report; or
  * succeed (exit 0) where the table below says the value is valid for that flag, and why
    (`-j 0` is one job per core, `--start 0` is the clip's start, ...).

The table must cover exactly the numeric flags --help lists, so a new numeric flag fails this test
until it is added here with its valid values. Also: the count `sample` is asked for is bounded
before anything is allocated (`--fps` on a long clip), `skelpipe help [VERB]`, and a did-you-mean
for a mistyped verb.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_cli_numbers.py [-k PATTERN]

Environment: SKELPIPE_BIN (default /work/main/build/src/skelpipe), SKELPIPE_SOURCE_DIR (default: two
folders up from this script), SKELPIPE_KEEP_TMP=1 (keep the temporary folder and print it).
The last line printed is "N passed, M failed"; the exit code is non-zero when M > 0.
"""

import base64
import json
import os
import re
import struct
import subprocess
import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
import harness  # noqa: E402

SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent)).resolve()
BIN = Path(os.environ.get("SKELPIPE_BIN", "/work/main/build/src/skelpipe"))
ARM = SOURCE_DIR / "fixtures" / "two_bone_arm.gltf"

PROBES = ["0", "-1", "nan", "inf", "1e308", "thirty"]
# The type names --help shows for numbers: skelpipe's own (src/cli/numbers.h, the stage verbs'
# NUM / INT / N1,N2,..., --shard's I/N) and CLI11's defaults for numeric variables, so a flag
# added without skelpipe's number helpers is listed too.
NUMERIC_TYPES = {"NUM", "INT", "N1,N2,...", "I/N", "FLOAT", "UINT", "DOUBLE", "NUMBER"}
SANITIZER_MARKERS = ("AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer",
                     "runtime error:")

TMP = None  # set in main()


def out_path(name):
    return str(Path(TMP) / name)


def pipeline_file():
    """A pipeline reading the arm fixture and writing into TMP (inputs and output absolute)."""
    path = Path(TMP) / "arm.yaml"
    if not path.exists():
        path.write_text("version: 1\n"
                        f"inputs: [{json.dumps(str(ARM))}]\n"
                        f"output: {json.dumps(str(Path(TMP) / 'run_out' / '{stem}.glb'))}\n"
                        "stages:\n  - load: {}\n  - write: {}\n")
    return str(path)


# (verb, flag as --help lists it) -> how to run it with value V, and the probe values that are
# valid for it (the run must succeed), each with the reason.
FLAGS = {
    ("sample", "--fps"): {
        "argv": lambda v: ["sample", ARM, "--fps", v, "--out", out_path("s.json")],
        "valid": {}},
    ("sample", "--times"): {
        "argv": lambda v: ["sample", ARM, "--times", v, "--out", out_path("s.json")],
        "valid": {"0": "the clip's start", "-1": "times are clamped to [0, end]"}},
    ("run", "--jobs"): {
        "argv": lambda v: ["run", pipeline_file(), "--force", "-j", v],
        "flag": "-j",  # typed as the short alias: the error must say -j
        "valid": {"0": "one job per core"}},
    ("run", "--shard"): {
        "argv": lambda v: ["run", pipeline_file(), "--force", "--shard", v],
        "valid": {}},
    ("validate", "--jobs"): {
        "argv": lambda v: ["validate", ARM, "--jobs", v],
        "valid": {"0": "one job per core"}},
    ("rotation", "VALUES"): {
        "argv": lambda v: ["rotation", "rotvec", v, "0", "0"],
        "flag": "value 1",
        "valid": {"0": "the identity", "-1": "one radian about -x"}},
    ("resample", "--fps"): {
        "argv": lambda v: ["resample", ARM, out_path("r.glb"), "--fps", v],
        "valid": {}},
    ("resample", "--times"): {
        "argv": lambda v: ["resample", ARM, out_path("r.glb"), "--times", v],
        "valid": {"0": "a key at the clip's start (the end is always added)"}},
    ("resample", "--start"): {
        "argv": lambda v: ["resample", ARM, out_path("r.glb"), "--start", v],
        "valid": {"0": "the clip's start, the default"}},
    ("resample", "--end"): {
        "argv": lambda v: ["resample", ARM, out_path("r.glb"), "--end", v],
        "valid": {"0": "a clip cut to its first instant (end >= start holds)"}},
    ("resample", "--shell-m"): {
        "argv": lambda v: ["resample", ARM, out_path("r.glb"), "--fps", "30", "--measure-error", "--shell-m", v],
        "valid": {"0": "no shell points, joint positions only"}},
    ("reduce", "--tolerance-of-height"): {
        "argv": lambda v: ["reduce", ARM, out_path("d.glb"), "--tolerance-of-height", v],
        "valid": {}},
    ("reduce", "--tolerance-m"): {
        "argv": lambda v: ["reduce", ARM, out_path("d.glb"), "--tolerance-m", v],
        "valid": {}},
    ("reduce", "--shell-m"): {
        "argv": lambda v: ["reduce", ARM, out_path("d.glb"), "--shell-m", v],
        "valid": {"0": "no shell points, joint positions only"}},
    ("reduce", "--max-gap-s"): {
        "argv": lambda v: ["reduce", ARM, out_path("d.glb"), "--max-gap-s", v],
        "valid": {"0": "no cap on the gap between kept keys"}},
    ("ik", "--fps"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--fps", v],
        "valid": {"0": "the key times of the channels that move the chain"}},
    ("ik", "--blend-s"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--blend-s", v],
        "valid": {"0": "no easing in and out of contacts"}},
    ("ik", "--solver.max-iterations"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--solver.max-iterations", v],
        "valid": {}},
    ("ik", "--solver.tolerance-m"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--solver.tolerance-m", v],
        "valid": {}},
    ("ik", "--solver.max-step-deg"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--solver.max-step-deg", v],
        "valid": {}},
    ("ik", "--max-speed-mps"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--max-speed-mps", v],
        "valid": {}},
    ("ik", "--max-height-m"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--max-height-m", v],
        "valid": {}},
    ("ik", "--min-duration-s"): {
        "argv": lambda v: ["ik", ARM, out_path("k.glb"), "--lock", "hand:shoulder", "--min-duration-s", v],
        "valid": {"0": "no contact is too short"}},
    ("reduce", "--weights-tolerance"): {
        "argv": lambda v: ["reduce", ARM, out_path("d.glb"), "--weights-tolerance", v],
        "valid": {}},
    ("reduce", "--tolerance-vertex-m"): {
        "argv": lambda v: ["reduce", ARM, out_path("d.glb"), "--tolerance-vertex-m", v],
        "valid": {"0": "no vertex tolerance (and the arm has no mesh: the joint tolerance applies)"}},
    ("report", "--frames"): {
        "argv": lambda v: ["report", ARM, "-o", out_path("r.html"), "--frames", v],
        "valid": {"0": "a page without contact sheets"}},
}


def run(args, timeout=120):
    return subprocess.run([str(BIN)] + [str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL, cwd=TMP)


def describe(p):
    return f"\n$ skelpipe {' '.join(map(str, p.args[1:]))}\n  exit {p.returncode}\n  " \
           f"stdout: {p.stdout[:400]!r}\n  stderr: {p.stderr[:1500]!r}"


def verbs():
    """The verbs `skelpipe --help` lists."""
    p = run(["--help"])
    assert p.returncode == 0, describe(p)
    text = p.stdout.split("Subcommands:", 1)[1]
    return [m.group(1) for m in re.finditer(r"(?m)^  (\w+)\s", text)]


def numeric_flags(verb):
    """The options and positionals of `skelpipe VERB --help` whose type is a number type, by the
    name the help lists first for them with a long name preferred ("--jobs" for "-j,--jobs")."""
    p = run([verb, "--help"])
    assert p.returncode == 0, describe(p)
    found = set()
    for line in p.stdout.splitlines():
        m = re.match(r"^  (\S+)(?: (\S+))?", line)
        if not m or not m.group(2):
            continue
        names, type_name = m.group(1), m.group(2)
        if type_name.split(":")[0] not in NUMERIC_TYPES:
            continue
        long_names = [n for n in names.split(",") if n.startswith("--")]
        found.add(long_names[0] if long_names else names.split(",")[0])
    return found


class Numbers(unittest.TestCase):
    maxDiff = None

    def test_the_table_covers_every_numeric_flag_help_lists(self):
        listed = {(verb, flag) for verb in verbs() for flag in numeric_flags(verb)}
        self.assertEqual(listed, set(FLAGS),
                         "numeric flags in --help (left) vs this test's table (right)")
        # The table itself is not empty per verb where numbers exist: these must be found.
        for must in [("sample", "--fps"), ("run", "--jobs"), ("rotation", "VALUES"),
                     ("reduce", "--tolerance-m")]:
            self.assertIn(must, listed)

    def check(self, key, value):
        spec = FLAGS[key]
        verb = key[0]
        flag = spec.get("flag", key[1])
        argv = spec["argv"](value)
        if "flag" in spec and flag.startswith("-"):
            argv = [flag if a == key[1] else a for a in argv]
        p = run(argv)
        info = describe(p)
        self.assertGreaterEqual(p.returncode, 0, "no crash (killed by a signal)" + info)
        for marker in SANITIZER_MARKERS:
            self.assertNotIn(marker, p.stderr, "no sanitizer report" + info)
        if value in spec["valid"]:
            self.assertEqual(p.returncode, 0,
                             f"{value} is valid for {flag}: {spec['valid'][value]}" + info)
            self.assertNotIn("error:", p.stderr, info)
            return
        self.assertEqual(p.returncode, 2, "a bad number is a usage error" + info)
        lines = p.stderr.splitlines()
        self.assertEqual(len(lines), 1, "exactly one line on stderr" + info)
        self.assertTrue(lines[0].startswith(f"error: {verb}: "), "error: VERB: ..." + info)
        self.assertRegex(lines[0], rf"(^|[\s:]){re.escape(flag)}[: ]", "names the flag as typed" + info)
        self.assertIn(value, lines[0], "quotes the value" + info)
        self.assertNotIn("option '", lines[0], "no stage-option naming for a flag" + info)
        self.assertNotIn("not in range", lines[0], "no CLI11 range text" + info)

    # --- counts asked for are bounded before anything is allocated

    def test_sample_fps_on_a_long_clip_is_refused_before_allocating(self):
        # The arm fixture with its last key moved to t = 1000 s: --fps 1000 asks for 1e6 times x
        # 3 joints, more than sample's bound; the refusal comes before any allocation (the run is
        # fast and small: 3e6 samples would take about 2 GB).
        doc = json.loads(ARM.read_text())
        uri = doc["buffers"][0]["uri"]
        data = bytearray(base64.b64decode(uri.split(",", 1)[1]))
        acc = doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]
        view = doc["bufferViews"][acc["bufferView"]]
        last = view.get("byteOffset", 0) + acc.get("byteOffset", 0) + 4 * (acc["count"] - 1)
        struct.pack_into("<f", data, last, 1000.0)
        acc["max"] = [1000.0]
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + \
            base64.b64encode(bytes(data)).decode()
        long_clip = Path(TMP) / "long_clip.gltf"
        long_clip.write_text(json.dumps(doc))
        p = run(["sample", long_clip, "--fps", "1000", "--out", out_path("long.json")])
        info = describe(p)
        self.assertEqual(p.returncode, 2, info)
        lines = p.stderr.splitlines()
        self.assertEqual(len(lines), 1, info)
        self.assertIn("--fps", lines[0], info)
        self.assertIn("limit", lines[0], info)
        self.assertFalse(Path(out_path("long.json")).exists(), info)
        # The bound is the run's, over every animation sampled: two copies of the clip at 200 Hz
        # are 2 x 200,002 times x 3 joints = 1.2e6 samples, although one alone is 6e5.
        doc["animations"].append(json.loads(json.dumps(doc["animations"][0])))
        doc["animations"][1]["name"] = "again"
        two = Path(TMP) / "long_clip_twice.gltf"
        two.write_text(json.dumps(doc))
        p = run(["sample", two, "--fps", "200", "--out", out_path("two.json")])
        info = describe(p)
        self.assertEqual(p.returncode, 2, info)
        self.assertIn("2 animations", p.stderr, info)
        self.assertFalse(Path(out_path("two.json")).exists(), info)
        # Within the bound the same file samples fine.
        p = run(["sample", long_clip, "--fps", "0.5", "--out", out_path("long.json")])
        self.assertEqual(p.returncode, 0, describe(p))
        self.assertEqual(len(json.loads(Path(out_path("long.json")).read_text())
                             ["animations"][0]["times"]), 501)

    def test_sample_fps_1e9_is_refused(self):
        p = run(["sample", ARM, "--fps", "1e9"])
        self.assertEqual(p.returncode, 2, describe(p))
        self.assertEqual(p.stderr.splitlines(), ["error: sample: --fps: must be > 0, <= 100000, got 1e9"])

    # --- help and verbs

    def test_help_lists_the_verbs(self):
        p = run(["help"])
        self.assertEqual(p.returncode, 0, describe(p))
        self.assertEqual(p.stdout, run(["--help"]).stdout)
        self.assertIn("inspect", p.stdout)

    def test_help_verb_is_verb_help(self):
        for verb in verbs():
            with self.subTest(verb=verb):
                p = run(["help", verb])
                self.assertEqual(p.returncode, 0, describe(p))
                self.assertEqual(p.stdout, run([verb, "--help"]).stdout)
                self.assertRegex(p.stdout, rf"(?m)^Usage: \S*skelpipe {verb} ", describe(p))

    def test_a_mistyped_verb_gets_a_suggestion(self):
        for word, hint in [("inspct", "inspect"), ("smaple", "sample"), ("reduec", "reduce")]:
            for argv in ([word, str(ARM)], ["help", word]):
                with self.subTest(argv=argv):
                    p = run(argv)
                    self.assertEqual(p.returncode, 2, describe(p))
                    lines = p.stderr.splitlines()
                    self.assertEqual(len(lines), 1, describe(p))
                    self.assertIn(f"unknown verb '{word}'", lines[0])
                    self.assertIn(f"did you mean '{hint}'?", lines[0])

    def test_an_unrelated_word_gets_the_list_of_verbs(self):
        p = run(["xyzzy"])
        self.assertEqual(p.returncode, 2, describe(p))
        self.assertNotIn("did you mean", p.stderr)
        for verb in ("run", "inspect", "rotation"):
            self.assertIn(verb, p.stderr)

    def test_cli11_errors_are_one_line(self):
        for argv in (["sample"], ["sample", ARM, "--fps", "30", "--keys"], ["inspect", ARM, "--bogus"], []):
            with self.subTest(argv=argv):
                p = run(argv)
                self.assertEqual(p.returncode, 2, describe(p))
                self.assertEqual(len(p.stderr.splitlines()), 1, describe(p))
                self.assertTrue(p.stderr.startswith("error: "), describe(p))


def _add_probe_tests():
    for key in FLAGS:
        for value in PROBES:
            name = f"test_{key[0]}_{key[1].strip('-').replace('-', '_')}_{value}"
            name = re.sub(r"[^0-9A-Za-z_]", "_", name)
            setattr(Numbers, name, lambda self, key=key, value=value: self.check(key, value))


_add_probe_tests()


def main():
    if not os.access(BIN, os.X_OK):
        print(f"skelpipe binary not found or not executable: {BIN} (set SKELPIPE_BIN)")
        harness.print_summary(0, 1)
        return 1
    return harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_numbers_")


if __name__ == "__main__":
    sys.exit(main())
