"""The README's two quick-start commands share one checkout: command 1 (scripts/run-default.sh)
must leave build/ so that command 2 (scripts/test.sh) runs the whole optimised suite.

Issue 10, item 6: command 1 used to configure build/ with SKELPIPE_BUILD_TESTS=OFF; command 2
reused the cache, ctest printed `No tests were found!!!` and passed. This program runs command 1
for real on the checkout whose build/ is running it (registered only for that layout, RUN_SERIAL,
by tests/CMakeLists.txt), then checks that build/ still holds every test and every option of
scripts/build-options.sh, and that test.sh makes an empty ctest fail.

Command 1 is cheap here: build/ is configured with the same options and up to date, so it
reconfigures, builds nothing and runs the default pipeline into out/.
"""
import os
import re
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402

SOURCE = Path(os.environ["SKELPIPE_SOURCE_DIR"]).resolve()
BUILD = SOURCE / "build"


def ctest_count():
    """How many tests ctest finds in build/ (ctest -N, which builds and runs nothing)."""
    p = subprocess.run(["ctest", "--test-dir", str(BUILD), "-N"], capture_output=True, text=True,
                       timeout=300)
    m = re.search(r"Total Tests: (\d+)", p.stdout)
    return int(m.group(1)) if m else 0


def cache_value(name):
    text = (BUILD / "CMakeCache.txt").read_text()
    m = re.search(rf"^{re.escape(name)}:[A-Z]+=(.*)$", text, re.M)
    return m.group(1) if m else None


def script_options(array):
    """The -DNAME=VALUE options of an array in scripts/build-options.sh, as bash expands them."""
    p = subprocess.run(["bash", "-c", f'source scripts/build-options.sh; printf "%s\\n" "${{{array}[@]}}"'],
                       cwd=SOURCE, capture_output=True, text=True, check=True)
    return dict(line[2:].split("=", 1) for line in p.stdout.splitlines() if line.startswith("-D"))


class QuickStartSequence(unittest.TestCase):
    def test_command_1_then_2_runs_the_optimised_tests(self):
        before = ctest_count()
        self.assertGreater(before, 100, "build/ holds the suite that is running this test")
        p = subprocess.run(["bash", "scripts/run-default.sh"], cwd=SOURCE, capture_output=True,
                           text=True, timeout=3000)
        self.assertEqual(p.returncode, 0, p.stderr[-2000:])
        # What it leaves (tests/acceptance/test_default_pipeline.py checks what these hold).
        out = SOURCE / "out"
        for name in ("PAB_Walk_skating.glb", "PAB_Walk_skating_walk.npz", "PAB_Walk_skating.html",
                     "PAB_Walk_skating_walk.png", "run-report.json"):
            self.assertTrue((out / name).is_file(), f"command 1 writes out/{name}")
            self.assertIn(f"out/{name}", p.stdout + p.stderr, "command 1 says where it wrote it")
        self.assertEqual((out / "PAB_Walk_skating.glb").read_bytes()[:4], b"glTF")
        # What command 2 finds next: the same configuration, every test still there.
        self.assertEqual(ctest_count(), before)
        for name, value in script_options("skelpipe_optimised_options").items():
            self.assertEqual(cache_value(name), value, f"build/ has {name} as scripts/build-options.sh says")
        self.assertEqual(cache_value("SKELPIPE_BUILD_TESTS"), "ON")

    def test_every_option_is_explicit_in_both_builds(self):
        for array in ("skelpipe_optimised_options", "skelpipe_sanitized_options"):
            options = script_options(array)
            for name in ("CMAKE_BUILD_TYPE", "CMAKE_CXX_FLAGS", "SKELPIPE_BUILD_TESTS",
                         "SKELPIPE_BUILD_BENCH", "SKELPIPE_SANITIZE", "SKELPIPE_WERROR"):
                self.assertIn(name, options, f"{array} sets {name}")

    def test_an_empty_test_list_fails_the_test_command(self):
        # `No tests were found!!!` passed before: every ctest run of test.sh must refuse it.
        runs = [line for line in (SOURCE / "scripts" / "test.sh").read_text().splitlines()
                if "ctest --test-dir" in line]
        self.assertEqual(len(runs), 2, "test.sh runs ctest twice (optimised, sanitized)")
        for line in runs:
            self.assertIn("--no-tests=error", line)
        # ... and the flag does that on this machine's ctest.
        empty = Path(self.tmp) / "empty-build"
        empty.mkdir()
        (empty / "CTestTestfile.cmake").write_text("# no tests\n")
        p = subprocess.run(["ctest", "--test-dir", str(empty), "--no-tests=error"],
                           capture_output=True, text=True)
        self.assertNotEqual(p.returncode, 0, p.stdout)

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="skelpipe-quickstart-")

    def tearDown(self):
        harness.remove_tmp(self.tmp)


if __name__ == "__main__":
    sys.exit(harness.run_module(sys.modules[__name__], sys.argv))
