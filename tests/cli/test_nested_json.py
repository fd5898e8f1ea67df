#!/usr/bin/python3
"""Acceptance test of issue 11: JSON nested 10^5 and 10^6 levels deep ([[[[...]]]]) through every
verb that reads a glTF file.

Each document is valid JSON and would be a valid glTF but for its depth: `{"asset": ..., "extras":
[[[...]]]}`. It is written as a .gltf and as the JSON chunk of a .glb, and each file goes through
inspect, sample, validate, copy, resample, reduce, run (a pipeline load -> resample -> write) and
check (which reads the inputs' JSON only). `rotation` reads no file. Every run must:

  * exit 1 (a data error), killed by no signal, with no sanitizer report;
  * say it in one error line, naming the file, the depth found and where the text passes the
    bound (io/json_text.h: 128 levels), as INVALID_JSON for validate;
  * stay within a memory bound. Plain build: the child runs under RLIMIT_AS (ADDRESS_SPACE_BYTES),
    and its peak RSS (os.wait4) must stay under PLAIN_RSS_BYTES. A sanitizer build reserves
    terabytes of address space for its shadow memory, so there only the peak RSS is bounded
    (SANITIZED_RSS_BYTES, twice what a run takes): a DOM of 10^6 nested arrays would take far more.

The YAML side too: a pipeline file (check, run) or a rules file (validate --rules) nested 10^5 deep
is a configuration error, exit 2, in one line that says it is nested too deep (yaml-cpp's own
text for it is "bad file").

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_nested_json.py [-k PATTERN]

Environment as tests/cli/test_bad_input.py (SKELPIPE_BIN, SKELPIPE_SANITIZED, SKELPIPE_KEEP_TMP).
The last line printed is "N passed, M failed".
"""

import os
import struct
import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
sys.path.insert(0, str(HERE))
import harness  # noqa: E402
import test_bad_input as bad  # noqa: E402  (its runner: fork, exec, wait4 for the child's rusage)

MB = 1024 * 1024
MAX_DEPTH = 128                       # io/json_text.h kMaxJsonDepth
DEPTHS = (100_000, 1_000_000)
ADDRESS_SPACE_BYTES = 512 * MB        # plain build: RLIMIT_AS of the child
PLAIN_RSS_BYTES = 64 * MB             # plain build: the text is at most 2 MB; nothing is built from it
SANITIZED_RSS_BYTES = 160 * MB        # ASan: ~80 MB of shadow memory and runtime; no DOM of the text

HEAD = b'{"asset": {"version": "2.0"}, "extras": '
# The first bracket past the bound: HEAD's `{` is level 1, so the extras' bracket k is level k + 1.
BOUND_COLUMN = len(HEAD) + MAX_DEPTH

TMP = None  # set by run_program()


def nested_text(depth):
    """The document with `depth` levels of arrays in its extras: depth + 1 levels in all."""
    return HEAD + b"[" * depth + b"]" * depth + b"}"


def glb_of(text):
    """A GLB 2.0 (section 4.4) whose only chunk is `text` as its JSON chunk, space-padded."""
    text = text + b" " * (-len(text) % 4)
    return struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text)) + struct.pack("<II", len(text), 0x4E4F534A) + text


PIPELINE = """version: 1
inputs: ["{input}"]
output: "out/{{stem}}_30fps.glb"
stages:
  - load: {{}}
  - resample: {{fps: 30}}
  - write: {{}}
"""

# verb -> argv builder; paths relative to the case folder's parent (the runs' working directory).
VERBS = {
    "inspect": lambda d, f: ["inspect", f"{d}/{f}"],
    "sample": lambda d, f: ["sample", f"{d}/{f}", "--keys", "--out", f"{d}/out/samples.json"],
    "validate": lambda d, f: ["validate", f"{d}/{f}"],
    "copy": lambda d, f: ["copy", f"{d}/{f}", f"{d}/out/copy.glb"],
    "resample": lambda d, f: ["resample", f"{d}/{f}", f"{d}/out/resampled.glb", "--fps", "30"],
    "reduce": lambda d, f: ["reduce", f"{d}/{f}", f"{d}/out/reduced.glb"],
    "run": lambda d, f: ["run", f"{d}/pipe.yaml"],
    "check": lambda d, f: ["check", f"{d}/pipe.yaml"],
}


def assert_refused(test, name, file, content, verb, code, tmp):
    """Writes `content` as tmp/name/file (and a pipeline over it), runs `verb` on it and asserts the
    refusal: exit 1, no signal, no sanitizer report, bounded memory, nothing written, one error
    line naming the file (for validate: one error finding with `code`). Returns that line."""
    folder = Path(tmp) / name
    (folder / "out").mkdir(parents=True)
    (folder / file).write_bytes(content)
    (folder / "pipe.yaml").write_text(PIPELINE.format(input=file))
    r = bad.run_skelpipe(VERBS[verb](name, file), tmp,
                         address_space_bytes=None if bad.SANITIZED else ADDRESS_SPACE_BYTES)
    info = "\n" + r.describe()
    print(f"  {name}: exit {r.returncode}, signal {r.signaled}, max RSS {r.max_rss_bytes / MB:.1f} MB, "
          f"{r.seconds:.2f} s", flush=True)

    test.assertFalse(r.timed_out, "no hang" + info)
    test.assertEqual(r.signaled, 0, "no crash (killed by a signal)" + info)
    for marker in bad.SANITIZER_MARKERS:
        test.assertNotIn(marker, r.stderr, "no sanitizer report" + info)
    bound = SANITIZED_RSS_BYTES if bad.SANITIZED else PLAIN_RSS_BYTES
    test.assertLessEqual(r.max_rss_bytes, bound, f"peak RSS within {bound / MB:.0f} MB" + info)
    test.assertEqual(r.returncode, 1, "exit 1: a data error" + info)
    test.assertEqual(sorted(p.name for p in (folder / "out").iterdir()), [], "nothing written" + info)

    path = f"{name}/{file}"
    if verb == "validate":  # findings on stdout, one per line; nothing on stderr
        test.assertEqual(r.stderr, "", info)
        lines = [l for l in r.stdout.splitlines() if ": error: " in l]
        test.assertEqual(len(lines), 1, "one error finding" + info)
        test.assertTrue(lines[0].startswith(path + ": error: "), "it names the file" + info)
        test.assertTrue(lines[0].endswith(f"[{code}]"), f"code {code}" + info)
        return lines[0]
    lines = harness.error_lines(r.stderr)
    test.assertEqual(len(lines), 1, "one error line" + info)
    test.assertTrue(lines[0].startswith(f"error: {path}: "), "the error names the file" + info)
    if verb == "run":  # then the run's summary
        test.assertIn("1 file: 0 ok, 1 failed", r.stderr, info)
    else:
        test.assertEqual(r.stderr.splitlines(), lines, "stderr is that one line" + info)
    return lines[0]


class NestedJson(unittest.TestCase):
    maxDiff = None

    def check_verb(self, depth, ext, verb):
        text = nested_text(depth)
        line = assert_refused(self, f"{depth}_{ext}_{verb}", f"deep.{ext}", text if ext == "gltf" else glb_of(text),
                              verb, "INVALID_JSON", TMP)
        self.assertIn(f"invalid JSON: line 1, column {BOUND_COLUMN}: arrays and objects nested {depth + 1} deep; "
                      f"skelpipe reads at most {MAX_DEPTH} levels", line, "the depth found and where")


def make_test(depth, ext, verb):
    def test(self):
        self.check_verb(depth, ext, verb)
    test.__doc__ = f"{depth} levels, .{ext}, {verb}"
    return test


for _depth in DEPTHS:
    for _ext in ("gltf", "glb"):
        for _verb in VERBS:
            setattr(NestedJson, f"test_{_verb}_{_ext}_{_depth}", make_test(_depth, _ext, _verb))


class NestedYaml(unittest.TestCase):
    """A pipeline or rules file nested 10^5 levels deep: yaml-cpp stops at its own depth limit
    (a guard against this very input) with the text "bad file"; skelpipe says what it is. A
    configuration error: exit 2, one line naming the file and position."""

    def run_deep(self, name, verb_args, file_text):
        folder = Path(TMP) / name
        folder.mkdir(parents=True)
        (folder / "arm.gltf").write_bytes(bad.BASE_FIXTURE.read_bytes())
        (folder / "deep.yaml").write_text(file_text)
        r = bad.run_skelpipe([a.replace("{d}", name) for a in verb_args], TMP,
                             address_space_bytes=None if bad.SANITIZED else ADDRESS_SPACE_BYTES)
        info = "\n" + r.describe()
        self.assertEqual(r.signaled, 0, "no crash" + info)
        self.assertEqual(r.returncode, 2, "exit 2: a configuration error" + info)
        lines = harness.error_lines(r.stderr)
        self.assertEqual(len(lines), 1, info)
        self.assertRegex(lines[0], rf"^error: {name}/deep\.yaml:\d+:\d+: invalid YAML: nested at least \d+ "
                                   r"levels deep, past the YAML reader's limit", info)

    def test_pipeline_file(self):
        text = "version: 1\ninputs: [arm.gltf]\nstages:\n  - load: " + "[" * 100_000 + "]" * 100_000 + "\n"
        for verb in ("check", "run"):
            with self.subTest(verb=verb):
                self.run_deep(f"yaml_pipeline_{verb}", [verb, "{d}/deep.yaml"], text)

    def test_rules_file(self):
        text = "thresholds: " + "[" * 100_000 + "]" * 100_000 + "\n"
        self.run_deep("yaml_rules", ["validate", "--rules", "{d}/deep.yaml", "{d}/arm.gltf"], text)


def run_program(module, prefix):
    """The main() of this program and of test_glb_every_verb.py: runs `module`'s tests with
    module.TMP a fresh temporary folder; returns the exit code."""
    if not os.access(bad.BIN, os.X_OK):
        print(f"skelpipe binary not found or not executable: {bad.BIN} (set SKELPIPE_BIN)")
        harness.print_summary(0, 1)
        return 1
    print(f"binary {bad.BIN} ({'sanitized' if bad.SANITIZED else 'plain'} build)", flush=True)
    return harness.run_module_in_tmp(module, sys.argv, prefix)


if __name__ == "__main__":
    sys.exit(run_program(sys.modules[__name__], "skelpipe_nested_json_"))
