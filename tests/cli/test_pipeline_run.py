#!/usr/bin/python3
"""Acceptance test of issue 3: `skelpipe check` / `run` / `stages` on pipeline files.

  * Broken pipelines (tests/pipeline/broken/*.yaml): `check` and `run` each exit 2 with exactly
    one `error:` line that starts with FILE:LINE:COL of the fault (positions written below, read
    off the files), before any input is read and without writing anything. Bad --set / --shard.
  * A batch of 200 generated clips (../shared/bench/gen_stress.py --only batch) with one truncated:
    exit 1, 199 outputs, the bad file named on stderr and in the report, no temporary file left;
    `on_error: stop` stops early.
  * SIGINT midway: exit 130, every output that exists loads, no temporary file left.
  * --shard I/3: slices disjoint and covering (dry run and real runs); re-running skips up-to-date
    outputs, --force reruns, touching the pipeline or an input makes outputs stale.
  * pipeline/default.yaml runs from the repository (output redirected with --output); every example
    pipeline passes `check`; `skelpipe stages [NAME]`; --dry-run writes nothing.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_pipeline_run.py [-v] [-k PATTERN]

Environment: SKELPIPE_BIN (default /work/main/build/src/skelpipe), SKELPIPE_SOURCE_DIR (default: two
folders up from this script), SKELPIPE_CORPUS_DIR (default: SOURCE_DIR/../shared/corpus),
SKELPIPE_KEEP_TMP=1 (keep the temporary folder and print it).
The last line printed is "N passed, M failed"; the exit code is non-zero when M > 0.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402

HERE = Path(__file__).resolve().parent
SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent)).resolve()
BIN = Path(os.environ.get("SKELPIPE_BIN", "/work/main/build/src/skelpipe"))
CORPUS_DIR = Path(os.environ.get("SKELPIPE_CORPUS_DIR", SOURCE_DIR.parent / "shared" / "corpus"))
BROKEN_DIR = SOURCE_DIR / "tests" / "pipeline" / "broken"

BATCH_COUNT = 200
TMP = None          # the temporary folder, set in main()
CLIPS = None        # TMP/gen/batch: the generated clips (never modified; tests copy them)
STAGES = set()      # stages the binary registers

from harness import error_lines, temporaries  # noqa: E402


# ------------------------------------------------------------------------------------------------
# Helpers

def run(args, cwd=None, timeout=300):
    """Runs skelpipe with `args`; returns the CompletedProcess (text stdout/stderr)."""
    return subprocess.run([str(BIN)] + [str(a) for a in args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


def outputs(folder, pattern="*.glb"):
    return sorted(p.name for p in Path(folder).glob(pattern)) if Path(folder).is_dir() else []


def out_entries(folder):
    """What an output folder holds besides the up-to-date records (.skelpipe-state/), sorted."""
    if not Path(folder).is_dir():
        return []
    return sorted(x for x in os.listdir(folder) if x != ".skelpipe-state")


def backdate(path, seconds=60):
    t = time.time() - seconds
    os.utime(path, (t, t))


def fresh_dir(name):
    return harness.fresh_dir(TMP, name)


def copy_clips(dest):
    """Copies the generated clips into dest/clips (made a minute old) and returns that folder."""
    clips = Path(dest) / "clips"
    shutil.copytree(CLIPS, clips)
    for f in clips.iterdir():
        backdate(f)
    return clips


def write_pipeline(folder, on_error="continue", inputs='["clips/*.glb"]', output="out/{stem}.glb",
                   name="p.yaml", extra_stages=""):
    p = Path(folder) / name
    p.write_text("version: 1\n"
                 f"inputs: {inputs}\n"
                 f'output: "{output}"\n'
                 f"on_error: {on_error}\n"
                 "stages:\n"
                 "  - load: {}\n"
                 "  - passthrough: {}\n"
                 f"{extra_stages}"
                 "  - write: {}\n")
    backdate(p)
    return p


UP_TO_DATE_MARK = "  # up to date: would be skipped"


def dry_run_listing(stdout, skipped=None):
    """`input -> output` lines of a dry run, as (input, output) pairs; with skipped=True only the
    files it calls up to date, with skipped=False only those it would run."""
    pairs = []
    for line in stdout.splitlines():
        if " -> " in line:
            is_skipped = line.endswith(UP_TO_DATE_MARK)
            if is_skipped:
                line = line[:-len(UP_TO_DATE_MARK)]
            if skipped is None or skipped == is_skipped:
                a, b = line.split(" -> ", 1)
                pairs.append((a.strip(), b.strip()))
    return pairs


def summary_line(stderr):
    """The run's last line: "N files: A ok, B failed, C skipped ..."."""
    lines = [x for x in stderr.splitlines() if " file" in x and " ok, " in x]
    return lines[-1] if lines else None


def arm_tree(root, names):
    """Copies of the arm fixture at root/NAME for each name (folders made), a minute old."""
    for name in names:
        path = Path(root) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(SOURCE_DIR / "fixtures" / "two_bone_arm.gltf", path)
        backdate(path)


def inspect_ok(path):
    r = run(["inspect", path], timeout=60)
    return r.returncode == 0, r.stderr


# ------------------------------------------------------------------------------------------------
# Broken pipeline files: (file, line, col, substrings the message must hold, stage it needs).
# LINE:COL is where the fault is in the file (1-based), read off the file itself.

BROKEN = [
    ("unknown_stage.yaml", 7, 5, ["unknown stage 'passthru'", "did you mean 'passthrough'"], None),
    ("unknown_option.yaml", 7, 26, ["unknown option 'interpolaton'", "did you mean 'interpolation'"],
     "resample"),
    ("option_of_stage_without_options.yaml", 8, 7, ["unknown option 'verbose'", "no options"], None),
    ("wrong_type.yaml", 8, 12, ["option 'fps'", "expected a number", "thirty"], "resample"),
    ("out_of_range.yaml", 7, 22, ["option 'fps'", "must be > 0", "got 0"], "resample"),
    ("bad_on_error.yaml", 5, 11, ["on_error", "stop or continue"], None),
    ("bad_overwrite.yaml", 5, 12, ["overwrite", "true or false"], None),
    ("missing_version.yaml", 2, 1, ["version"], None),
    ("wrong_version.yaml", 2, 10, ["`version` must be 1"], None),
    ("unknown_key.yaml", 4, 1, ["unknown key `ouptut`", "did you mean `output`"], None),
    ("duplicate_key.yaml", 8, 1, ["output"], None),
    ("stages_not_a_list.yaml", 6, 3, ["`stages` must be a non-empty list"], None),
    ("first_stage_not_load.yaml", 6, 5, ["first stage must be `load`"], None),
    ("write_without_output.yaml", 7, 5, ["output"], None),
    ("output_bad_extension.yaml", 4, 9, [".glb or .gltf", "out/{stem}.fbx"], None),
    ("input_matches_nothing.yaml", 3, 9, ["inputs", "clips/**/*.glb", "no file matches"], None),
    ("invalid_yaml.yaml", 8, 4, ["invalid YAML"], None),
    ("unknown_placeholder.yaml", 4, 9, ["unknown placeholder {stemm}"], None),
    ("outputs_collide.yaml", 6, 9, ["both map to", "two_bone_arm.gltf", "step.gltf"], None),
    ("output_is_input.yaml", 4, 9, ["two_bone_arm.gltf (input ", "never replaces a file it reads"], None),
    ("stage_options_not_a_mapping.yaml", 7, 18, ["options of stage 'passthrough' must be a mapping"],
     None),
]


def broken_copy_dir():
    """The broken files are checked on copies: TMP/src/tests/pipeline/broken, with the two fixtures
    they name at TMP/src/fixtures, so a run that wrongly went ahead cannot touch the repository."""
    return Path(TMP) / "src" / "tests" / "pipeline" / "broken"


class BrokenPipelines(unittest.TestCase):
    def test_there_are_at_least_twelve_distinct_broken_files_each_with_a_case(self):
        files = sorted(p.name for p in BROKEN_DIR.glob("*.yaml"))
        self.assertGreaterEqual(len(files), 12)
        self.assertEqual(files, sorted(c[0] for c in BROKEN), "every broken file has a case below")
        texts = [(BROKEN_DIR / f).read_text() for f in files]
        self.assertEqual(len(set(texts)), len(texts), "no two broken files are the same")

    def check_case(self, name, line, col, parts, needs):
        if needs and needs not in STAGES:
            self.fail(f"stage '{needs}' is not registered in this build")
        folder = broken_copy_dir()
        path = folder / name
        self.assertTrue(path.exists(), path)
        fixtures = Path(TMP) / "src" / "fixtures"
        before = {f.name: f.read_bytes() for f in fixtures.iterdir()}
        for verb in ("check", "run"):
            with self.subTest(verb=verb):
                r = run([verb, path], cwd=folder)
                self.assertEqual(r.returncode, 2, f"{verb} {name}: exit {r.returncode}\n{r.stderr}")
                errors = error_lines(r.stderr)
                self.assertEqual(len(errors), 1, f"{verb} {name}: stderr:\n{r.stderr}")
                prefix = f"error: {path}:{line}:{col}: "
                self.assertTrue(errors[0].startswith(prefix),
                                f"{verb} {name}: expected to start with {prefix!r}:\n  {errors[0]}")
                for part in parts:
                    self.assertIn(part, errors[0], f"{verb} {name}")
                self.assertEqual(r.stdout, "", f"{verb} {name}: nothing on stdout on error")
                # Nothing was written: no output folder, fixtures untouched, no temporary.
                self.assertFalse((folder / "out").exists(), f"{verb} {name} wrote out/")
                self.assertFalse((folder / "elsewhere").exists(), f"{verb} {name} wrote elsewhere/")
                self.assertEqual(temporaries(Path(TMP) / "src"), [])
                after = {f.name: f.read_bytes() for f in fixtures.iterdir()}
                self.assertEqual(before, after, f"{verb} {name} changed the inputs")


def _add_broken_case(case):
    name = case[0]

    def test(self):
        self.check_case(*case)

    test.__name__ = "test_" + name[:-len(".yaml")]
    test.__doc__ = f"{name} -> {case[1]}:{case[2]}"
    setattr(BrokenPipelines, test.__name__, test)


for _case in BROKEN:
    _add_broken_case(_case)


class BadCommandLine(unittest.TestCase):
    """--set and --shard errors: exit 2, one `error:` line naming the flag, nothing written."""

    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("cmdline")
        shutil.copy(SOURCE_DIR / "fixtures" / "two_bone_arm.gltf", cls.dir / "arm.gltf")
        cls.pipeline = write_pipeline(cls.dir, inputs='["arm.gltf"]')

    def expect_usage_error(self, args, parts, verbs=("check", "run")):
        for verb in verbs:
            with self.subTest(verb=verb):
                r = run([verb, self.pipeline] + args, cwd=self.dir)
                self.assertEqual(r.returncode, 2, f"{verb} {args}: exit {r.returncode}\n{r.stderr}")
                errors = error_lines(r.stderr)
                self.assertEqual(len(errors), 1, f"{verb} {args}: stderr:\n{r.stderr}")
                for part in parts:
                    self.assertIn(part, errors[0])
                self.assertFalse((self.dir / "out").exists(), f"{verb} {args} wrote out/")

    def test_set_without_stage_dot_option_equals_value_is_refused(self):
        self.expect_usage_error(["--set", "passthrough"], ["--set passthrough", "STAGE.OPTION=VALUE"])

    def test_set_without_a_value_separator_is_refused(self):
        self.expect_usage_error(["--set", "fps=30"], ["--set fps=30", "STAGE.OPTION=VALUE"])

    def test_set_for_a_stage_not_in_the_pipeline_is_refused(self):
        self.expect_usage_error(["--set", "resample.fps=30"], ["--set resample.fps", "no stage 'resample'"])

    def test_set_of_an_unknown_option_is_refused(self):
        self.expect_usage_error(["--set", "passthrough.verbose=1"],
                                ["--set passthrough.verbose", "unknown option 'verbose'"])

    def test_set_of_a_value_out_of_range_is_refused_at_the_flag(self):
        p = write_pipeline(self.dir, inputs='["arm.gltf"]', name="r.yaml",
                           extra_stages="  - resample: { fps: 30 }\n")
        r = run(["check", p, "--set", "resample.fps=0"], cwd=self.dir)
        self.assertEqual(r.returncode, 2, r.stderr)
        errors = error_lines(r.stderr)
        self.assertEqual(len(errors), 1, r.stderr)
        self.assertTrue(errors[0].startswith("error: --set resample.fps: "), errors[0])
        self.assertIn("must be > 0", errors[0])
        ok = run(["check", p, "--set", "resample.fps=24"], cwd=self.dir)
        self.assertEqual(ok.returncode, 0, ok.stderr)

    def test_shard_out_of_range_is_refused(self):
        self.expect_usage_error(["--shard", "3/3"], ["--shard 3/3"], verbs=("run",))

    def test_shard_that_is_not_i_over_n_is_refused(self):
        self.expect_usage_error(["--shard", "1"], ["--shard 1"], verbs=("run",))

    def test_output_flag_with_an_unknown_placeholder_is_refused(self):
        self.expect_usage_error(["--output", "o_placeholder/{stemm}.glb"], ["--output", "{stemm}"],
                                verbs=("run",))
        self.assertFalse((self.dir / "o_placeholder").exists())

    def test_output_flag_with_a_bad_extension_is_refused_before_any_input_is_read(self):
        # The file's `output` is checked for .glb/.gltf before the run; --output must be too (a
        # config error, exit 2), not a failure of every file in the `write` stage (exit 1).
        self.expect_usage_error(["--output", "o_extension/{stem}.fbx"], ["--output", ".glb or .gltf"],
                                verbs=("run",))
        self.assertFalse((self.dir / "o_extension").exists())

    def test_input_flag_matching_nothing_is_refused(self):
        self.expect_usage_error(["--input", "nowhere/*.glb"], ["--input", "nowhere/*.glb"], verbs=("run",))

    def test_check_accepts_a_pipeline_whose_inputs_come_from_the_command_line(self):
        # load_pipeline allows a file without `inputs` (run --input supplies them), so `check`,
        # which has no --input, must not call such a file broken.
        p = self.dir / "no_inputs.yaml"
        p.write_text('version: 1\noutput: "out/{stem}.glb"\nstages:\n  - load: {}\n  - write: {}\n')
        r = run(["check", p], cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        ran = run(["run", p, "--input", "arm.gltf", "--dry-run"], cwd=self.dir)
        self.assertEqual(ran.returncode, 0, ran.stderr)
        self.assertEqual(dry_run_listing(ran.stdout), [(str(self.dir / "arm.gltf"), str(self.dir / "out" / "arm.glb"))])

    def test_the_good_pipeline_itself_passes_check(self):
        r = run(["check", self.pipeline], cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("ok", r.stdout)
        self.assertFalse((self.dir / "out").exists())


# ------------------------------------------------------------------------------------------------
# Batches of the 200 generated clips

BAD_INDEX = 57


class Batch(unittest.TestCase):
    def test_one_corrupt_clip_of_200_fails_alone_under_on_error_continue(self):
        d = fresh_dir("batch_continue")
        clips = copy_clips(d)
        bad = clips / f"clip_{BAD_INDEX:03d}.glb"
        size = bad.stat().st_size
        with open(bad, "r+b") as f:
            f.truncate(size // 2)
        backdate(bad)
        p = write_pipeline(d, on_error="continue")
        report = d / "r.json"
        r = run(["run", p, "-j", "2", "--report", report], cwd=d)
        self.assertEqual(r.returncode, 1, r.stderr[-3000:])

        # 199 outputs: every clip but the bad one; nothing half-written anywhere.
        outs = outputs(d / "out")
        want = sorted(f"clip_{i:03d}.glb" for i in range(BATCH_COUNT) if i != BAD_INDEX)
        self.assertEqual(outs, want)
        # Only the outputs in out/, and the up-to-date records in out/.skelpipe-state/.
        self.assertEqual(out_entries(d / "out"), want, "only the outputs in out/")
        self.assertEqual(sorted(os.listdir(d / "out" / ".skelpipe-state")), [w + ".json" for w in want])
        self.assertEqual(temporaries(d), [])

        # stderr: one error line naming the bad file; a final "failed:" list naming it.
        errors = error_lines(r.stderr)
        self.assertEqual(len(errors), 1, "\n".join(errors))
        self.assertIn(str(bad), errors[0])
        lines = r.stderr.splitlines()
        self.assertIn("failed:", lines)
        failed_list = lines[lines.index("failed:") + 1:]
        self.assertEqual([x.strip() for x in failed_list], [str(bad)])
        self.assertTrue(any(f"{BATCH_COUNT} files: {BATCH_COUNT - 1} ok, 1 failed" in x for x in lines),
                        r.stderr[-500:])

        # The report: every input with its status, stage timings and key counts.
        rep = json.loads(report.read_text())
        self.assertEqual(rep["counts"]["total"], BATCH_COUNT)
        self.assertEqual(rep["counts"]["ok"], BATCH_COUNT - 1)
        self.assertEqual(rep["counts"]["failed"], 1)
        self.assertEqual(rep["jobs"], 2)
        files = rep["files"]
        self.assertEqual(len(files), BATCH_COUNT)
        self.assertEqual([f["input"] for f in files], sorted(str(c) for c in clips.glob("*.glb")))
        for f in files:
            if f["input"] == str(bad):
                self.assertEqual(f["status"], "failed")
                self.assertIn("clip_057.glb", f.get("error", ""))
                self.assertIn("load", f["error"])
                continue
            self.assertEqual(f["status"], "ok", f)
            self.assertNotIn("error", f)
            self.assertEqual(f["output"], str(d / "out" / (Path(f["input"]).stem + ".glb")))
            self.assertEqual([s["stage"] for s in f["stages"]], ["load", "passthrough", "write"])
            for s in f["stages"]:
                self.assertGreaterEqual(s["seconds"], 0)
            self.assertGreater(f["seconds"], 0)
            self.assertGreaterEqual(len(f["animations"]), 1)
            for a in f["animations"]:
                self.assertGreater(a["keys_before"], 0)
                self.assertEqual(a["keys_before"], a["keys_after"])
            keys = sum(a["keys_before"] for a in f["animations"])
            self.assertEqual(f["stages"][1]["figures"]["keys"], keys)
            self.assertEqual(f["stages"][2]["figures"]["bytes_written"],
                             os.path.getsize(f["output"]))

        # The outputs are complete files.
        for name in (want[0], want[100], want[-1]):
            ok, err = inspect_ok(d / "out" / name)
            self.assertTrue(ok, f"{name}: {err}")

    def test_a_corrupt_clip_stops_the_batch_under_on_error_stop(self):
        d = fresh_dir("batch_stop")
        clips = copy_clips(d)
        bad = clips / "clip_010.glb"
        with open(bad, "r+b") as f:
            f.truncate(1000)
        backdate(bad)
        p = write_pipeline(d, on_error="stop")
        report = d / "r.json"
        r = run(["run", p, "-j", "2", "--report", report], cwd=d)
        self.assertEqual(r.returncode, 1, r.stderr[-3000:])
        outs = outputs(d / "out")
        # Ten clips come before the bad one; the other worker may finish the one it holds.
        self.assertGreaterEqual(len(outs), 9)
        self.assertLessEqual(len(outs), 13, outs)
        self.assertNotIn("clip_010.glb", outs)
        self.assertEqual(temporaries(d), [])
        errors = error_lines(r.stderr)
        self.assertEqual(len(errors), 1, r.stderr[-2000:])
        self.assertIn(str(bad), errors[0])
        rep = json.loads(report.read_text())
        self.assertEqual(rep["counts"]["failed"], 1)
        self.assertEqual(rep["counts"]["ok"], len(outs))
        # Files never started after the failure are "not started" (they were "interrupted").
        self.assertEqual(rep["counts"]["not_started"], BATCH_COUNT - 1 - len(outs))
        status = {Path(f["input"]).name: f["status"] for f in rep["files"]}
        self.assertEqual(status["clip_010.glb"], "failed")
        self.assertEqual(status["clip_199.glb"], "not started")
        self.assertIn("not started (stopped after a failure)", summary_line(r.stderr))

    def test_sigint_midway_exits_130_leaving_only_complete_outputs(self):
        d = fresh_dir("sigint")
        clips = copy_clips(d)
        # Big clips first (sorted before clip_*) so that the run is surely still going at 0.3 s.
        cmu = CORPUS_DIR / "CMU_01_01" / "CMU_01_01.glb"
        if cmu.exists():
            for i in range(8):
                shutil.copy(cmu, clips / f"big_{i:02d}.glb")
                backdate(clips / f"big_{i:02d}.glb")
        total = len(list(clips.glob("*.glb")))
        p = write_pipeline(d, on_error="continue")
        report = d / "r.json"
        proc = subprocess.Popen([str(BIN), "run", str(p), "-j", "1", "--force", "--report", str(report)],
                                cwd=d, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        start = time.monotonic()
        # Wait for the run to be under way (its first output), and at least 0.3 s.
        while time.monotonic() - start < 20 and proc.poll() is None and not outputs(d / "out"):
            time.sleep(0.01)
        while time.monotonic() - start < 0.3:
            time.sleep(0.01)
        still_running = proc.poll() is None
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
        self.assertTrue(still_running, "the run ended before SIGINT; make the inputs bigger")
        self.assertEqual(proc.returncode, 130, stderr[-2000:])
        outs = outputs(d / "out")
        self.assertLess(len(outs), total, "SIGINT stopped the run early")
        self.assertEqual(temporaries(d), [])
        self.assertEqual(out_entries(d / "out"), outs)
        for name in outs:
            ok, err = inspect_ok(d / "out" / name)
            self.assertTrue(ok, f"{name} is not a complete file: {err}")
        self.assertIn("interrupted", stderr)
        rep = json.loads(report.read_text())
        self.assertEqual(rep["counts"]["ok"], len(outs))
        self.assertEqual(rep["counts"]["not_started"], total - len(outs))
        self.assertEqual(rep["counts"]["failed"], 0)

    def test_sigint_with_two_workers_leaves_only_complete_outputs(self):
        d = fresh_dir("sigint2")
        copy_clips(d)
        p = write_pipeline(d, on_error="continue")
        proc = subprocess.Popen([str(BIN), "run", str(p), "-j", "2", "--force"], cwd=d,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        start = time.monotonic()
        while time.monotonic() - start < 30 and proc.poll() is None and len(outputs(d / "out")) < 10:
            time.sleep(0.005)
        still_running = proc.poll() is None
        proc.send_signal(signal.SIGINT)
        _stdout, stderr = proc.communicate(timeout=120)
        self.assertTrue(still_running, "the run ended before SIGINT")
        self.assertEqual(proc.returncode, 130, stderr[-2000:])
        outs = outputs(d / "out")
        self.assertLess(len(outs), BATCH_COUNT)
        self.assertEqual(temporaries(d), [])
        self.assertEqual(out_entries(d / "out"), outs)
        for name in outs:
            ok, err = inspect_ok(d / "out" / name)
            self.assertTrue(ok, f"{name}: {err}")


    def big_run(self, name):
        """A run over copies of the 3.5 MB CMU clip (resampled at 480 Hz and reduced: about half a
        second of CPU each), -j 1, with its stderr read line by line. Returns (folder, process,
        report path)."""
        cmu = CORPUS_DIR / "CMU_01_01" / "CMU_01_01.glb"
        if not cmu.exists():
            self.fail(f"{cmu} is missing (the corpus: SKELPIPE_CORPUS_DIR)")
        d = fresh_dir(name)
        (d / "clips").mkdir()
        for i in range(6):
            shutil.copy(cmu, d / "clips" / f"big_{i}.glb")
        p = write_pipeline(d, inputs='["clips/*.glb"]',
                           extra_stages="  - resample: { fps: 480 }\n  - reduce: {}\n")
        report = d / "r.json"
        proc = subprocess.Popen([str(BIN), "run", str(p), "-j", "1", "--report", str(report)], cwd=d,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        return d, proc, report

    def wait_for_line(self, proc, part):
        """Reads proc's stderr until a line holding `part`; returns the lines read."""
        lines = []
        for line in proc.stderr:
            lines.append(line)
            if part in line:
                return lines
        self.fail(f"no line with {part!r} before the run ended:\n{''.join(lines)}")

    def test_sigint_finishes_the_file_in_flight_and_starts_no_other(self):
        # After big_0's progress line big_1 is under way (about a second of work); SIGINT a few
        # tenths of a second later lands in it. big_1 must be finished and written (it used to be
        # dropped as "interrupted"); the files after the one in flight are not started.
        d, proc, report = self.big_run("sigint_in_flight")
        head = self.wait_for_line(proc, "big_0.glb -> ")
        time.sleep(0.3)  # not a measurement: only so that big_1 has surely begun
        proc.send_signal(signal.SIGINT)
        _out, rest = proc.communicate(timeout=120)
        stderr = "".join(head) + rest
        self.assertEqual(proc.returncode, 130, stderr[-2000:])
        rep = json.loads(report.read_text())
        status = [f["status"] for f in rep["files"]]
        done = status.count("ok")
        self.assertGreaterEqual(done, 2, f"the file in flight was not finished: {status}")
        self.assertLess(done, 6, "SIGINT stopped the run early")
        self.assertEqual(status, ["ok"] * done + ["not started"] * (6 - done))
        self.assertEqual(outputs(d / "out"), [f"big_{i}.glb" for i in range(done)])
        for name in outputs(d / "out"):
            ok, err = inspect_ok(d / "out" / name)
            self.assertTrue(ok, f"{name}: {err}")
        self.assertEqual(temporaries(d), [])
        self.assertIn("finishing the files in flight", stderr)
        self.assertIn(f"6 files: {done} ok, 0 failed, 0 skipped, {6 - done} not started (interrupted)",
                      summary_line(stderr))

    def test_a_second_sigint_aborts_at_once_leaving_no_temporary(self):
        d, proc, report = self.big_run("sigint_twice")
        head = self.wait_for_line(proc, "big_0.glb -> ")
        time.sleep(0.1)  # as above: big_1 has begun
        proc.send_signal(signal.SIGINT)
        head += self.wait_for_line(proc, "finishing the files in flight")
        # Temporaries as a write cut short would leave them: this process's (".NAME.skelpipe-tmp-
        # HOST-PID-N", io/atomic_file.h) must go, another process's (a concurrent shard's, on this
        # host or on another with the same PID) must stay.
        host = socket.gethostname().replace("-", "_").replace("/", "_")
        ours = [d / "out" / f".big_1.glb.skelpipe-tmp-{host}-{proc.pid}-7",
                d / "out" / ".skelpipe-state" / f".big_1.glb.json.skelpipe-tmp-{host}-{proc.pid}-8"]
        theirs = [d / "out" / f".big_9.glb.skelpipe-tmp-{host}-{proc.pid + 100000}-0",
                  d / "out" / f".big_8.glb.skelpipe-tmp-{host}x-{proc.pid}-0"]
        for f in ours + theirs:
            f.write_bytes(b"partial")
        proc.send_signal(signal.SIGINT)
        _out, rest = proc.communicate(timeout=60)
        stderr = "".join(head) + rest
        self.assertEqual(proc.returncode, 130, stderr[-2000:])
        self.assertIn("aborted", stderr)
        # Aborted, not finished: no report, no summary line; big_1 never got its output.
        self.assertFalse(report.exists(), "an aborted run writes no report")
        self.assertIsNone(summary_line(stderr), stderr)
        self.assertEqual(outputs(d / "out"), ["big_0.glb"])
        self.assertEqual(sorted(temporaries(d)), sorted(str(f) for f in theirs),
                         "this run's temporaries removed, no other's")
        for f in theirs:
            f.unlink()
        self.assertEqual(out_entries(d / "out"), ["big_0.glb"])
        self.assertEqual(os.listdir(d / "out" / ".skelpipe-state"), ["big_0.glb.json"])
        ok, err = inspect_ok(d / "out" / "big_0.glb")
        self.assertTrue(ok, err)


class OutputTemplates(unittest.TestCase):
    def test_dir_is_the_inputs_folder_below_its_base_however_the_pipeline_is_named(self):
        # proj/pipe/p.yaml names the folder ../clips; out/{dir}/{stem}.glb mirrors the tree below
        # it (proj/pipe/out/walk/deep/a.glb), whether the pipeline is given as an absolute path or
        # relative to the working directory. (Before issue 10 {dir} was the input's absolute
        # folder, so the same template wrote beside the inputs: changed on purpose.)
        proj = fresh_dir("dir_placeholder")
        arm_tree(proj, ["clips/walk/deep/a.gltf", "clips/b.gltf"])
        (proj / "pipe").mkdir()
        p = proj / "pipe" / "p.yaml"
        p.write_text('version: 1\ninputs: ["../clips"]\noutput: "out/{dir}/{stem}.glb"\n'
                     "stages:\n  - load: {}\n  - write: {}\n")
        want = sorted([(proj / "clips" / "b.gltf").resolve(), (proj / "pipe" / "out" / "b.glb").resolve(),
                       (proj / "clips" / "walk" / "deep" / "a.gltf").resolve(),
                       (proj / "pipe" / "out" / "walk" / "deep" / "a.glb").resolve()])
        for spelling in (str(p), "pipe/p.yaml"):
            with self.subTest(pipeline=spelling):
                r = run(["run", spelling, "--dry-run"], cwd=proj)
                self.assertEqual(r.returncode, 0, r.stderr)
                got = sorted((proj / x).resolve() for pair in dry_run_listing(r.stdout) for x in pair)
                self.assertEqual(got, want, r.stdout)
        r = run(["run", "pipe/p.yaml"], cwd=proj)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("pipe/out/b.glb", "pipe/out/walk/deep/a.glb"):
            ok, err = inspect_ok(proj / name)
            self.assertTrue(ok, f"{name}: {err}")

    def test_dir_mirrors_a_tree_so_equal_stems_in_two_folders_do_not_collide(self):
        d = fresh_dir("dir_mirror")
        arm_tree(d, ["tree/a/x.gltf", "tree/b/x.gltf", "tree/b/c/y.gltf"])
        flat = write_pipeline(d, inputs='["tree/**/*.gltf"]', output="flat/{stem}.glb", name="flat.yaml")
        r = run(["check", flat], cwd=d)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("both map to", r.stderr)
        tree = write_pipeline(d, inputs='["tree/**/*.gltf"]', output="out/{dir}/{stem}.glb", name="tree.yaml")
        r = run(["run", tree], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        got = sorted(str(x.relative_to(d / "out")) for x in (d / "out").rglob("*.glb"))
        self.assertEqual(got, ["a/x.glb", "b/c/y.glb", "b/x.glb"])
        # With --input, the base is the glob's fixed prefix as typed: tree/b/.
        r = run(["run", tree, "--input", "tree/b/**/*.gltf", "--output", "o2/{dir}/{stem}.glb"], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        got = sorted(str(x.relative_to(d / "o2")) for x in (d / "o2").rglob("*.glb"))
        self.assertEqual(got, ["c/y.glb", "x.glb"])

    def test_ext_completes_the_name_keeping_each_inputs_format(self):
        d = fresh_dir("ext_placeholder")
        arm_tree(d, ["clips/a.gltf"])
        shutil.copy(CORPUS_DIR / "QuadSkin" / "quad_skin.glb", d / "clips" / "q.glb")
        p = write_pipeline(d, inputs='["clips"]', output="out/{stem}.{ext}")
        r = run(["check", p], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run(["run", p, "--output", "flag/{stem}.{ext}"], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run(["run", p], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        for out in ("out", "flag"):
            self.assertEqual(outputs(d / out, "*.gl*"), ["a.gltf", "q.glb"])
            self.assertTrue((d / out / "q.glb").read_bytes().startswith(b"glTF"), "a .glb stays binary")
            json.loads((d / out / "a.gltf").read_text())  # a .gltf stays JSON
        bad = write_pipeline(d, inputs='["clips"]', output="out/{stem}{ext}", name="bad.yaml")
        r = run(["check", bad], cwd=d)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn(".{ext}", r.stderr)


class ShardsAndSkipping(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = fresh_dir("shards")
        cls.clips = copy_clips(cls.dir)
        cls.pipeline = write_pipeline(cls.dir)
        cls.all_inputs = sorted(str(c) for c in cls.clips.glob("*.glb"))

    def run_ok(self, args, expect=0):
        r = run(["run", self.pipeline, "-j", "2"] + args, cwd=self.dir)
        self.assertEqual(r.returncode, expect, r.stderr[-3000:])
        return r

    def report(self, name, args):
        path = self.dir / name
        self.run_ok(args + ["--report", path])
        return json.loads(path.read_text())

    def mtimes(self):
        return {p.name: p.stat().st_mtime_ns for p in (self.dir / "out").glob("*.glb")}

    def test_1_dry_run_shards_are_disjoint_cover_the_inputs_and_write_nothing(self):
        slices = []
        for i in range(3):
            r = self.run_ok(["--shard", f"{i}/3", "--dry-run"])
            pairs = dry_run_listing(r.stdout)
            self.assertTrue(pairs, r.stdout)
            for a, b in pairs:
                self.assertEqual(b, str(self.dir / "out" / (Path(a).stem + ".glb")))
            slices.append([a for a, _ in pairs])
        union = [x for s in slices for x in s]
        self.assertEqual(sorted(union), self.all_inputs, "the three slices cover the inputs")
        self.assertEqual(len(set(union)), len(union), "no input is in two slices")
        self.assertEqual([len(s) for s in slices], [67, 67, 66])
        self.assertFalse((self.dir / "out").exists(), "a dry run writes nothing")
        self.__class__.dry_slices = slices

    def test_2_real_shards_write_exactly_their_slices(self):
        done = []
        for i in range(3):
            rep = self.report(f"shard{i}.json", ["--shard", f"{i}/3"])
            ran = [f["input"] for f in rep["files"]]
            self.assertTrue(all(f["status"] == "ok" for f in rep["files"]))
            if hasattr(self, "dry_slices"):
                self.assertEqual(ran, self.dry_slices[i], "the run does what the dry run listed")
            done.append(ran)
        union = [x for s in done for x in s]
        self.assertEqual(sorted(union), self.all_inputs)
        self.assertEqual(len(set(union)), len(union))
        self.assertEqual(outputs(self.dir / "out"), sorted(Path(x).stem + ".glb" for x in self.all_inputs))
        self.assertEqual(temporaries(self.dir), [])

    def test_2b_shards_running_at_once_into_one_folder_leave_every_record_whole(self):
        # Three shard processes at once (a Slurm array on one node), two workers each, all writing
        # out/ and out/.skelpipe-state/: afterwards a plain run finds every output up to date.
        d = fresh_dir("shards_at_once")
        copy_clips(d)
        p = write_pipeline(d)
        procs = [subprocess.Popen([str(BIN), "run", str(p), "-j", "2", "-q", "--shard", f"{i}/3"], cwd=d,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(3)]
        for proc in procs:
            _out, err = proc.communicate(timeout=300)
            self.assertEqual(proc.returncode, 0, err[-2000:])
        records = sorted(os.listdir(d / "out" / ".skelpipe-state"))
        self.assertEqual(records, [n + ".json" for n in outputs(d / "out")])
        self.assertEqual(len(records), BATCH_COUNT)
        for name in records:
            json.loads((d / "out" / ".skelpipe-state" / name).read_text())  # whole JSON each
        report = d / "r.json"
        r = run(["run", p, "-j", "2", "--report", report], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        self.assertEqual(json.loads(report.read_text())["counts"]["skipped"], BATCH_COUNT)
        self.assertEqual(temporaries(d), [])

    def test_3_rerun_skips_up_to_date_outputs_and_force_reruns(self):
        before = self.mtimes()
        self.assertEqual(len(before), BATCH_COUNT)
        rep = self.report("again.json", [])
        self.assertEqual(rep["counts"]["skipped"], BATCH_COUNT)
        self.assertTrue(all(f["status"] == "skipped" for f in rep["files"]))
        self.assertEqual(self.mtimes(), before, "skipped outputs are not rewritten")

        rep = self.report("force.json", ["--force"])
        self.assertEqual(rep["counts"]["ok"], BATCH_COUNT)
        after = self.mtimes()
        self.assertTrue(all(after[k] != before[k] for k in before), "--force rewrites every output")

    def test_4_a_changed_pipeline_or_input_makes_outputs_stale_a_touched_one_does_not(self):
        # Up to date is decided by content: a newer file time alone (a checkout, a copy) reruns
        # nothing; a changed byte reruns what it made.
        os.utime(self.pipeline, None)
        os.utime(self.clips / "clip_005.glb", None)
        rep = self.report("touched.json", [])
        self.assertEqual(rep["counts"]["skipped"], BATCH_COUNT, "touching changes nothing")

        with open(self.pipeline, "a") as f:
            f.write("# edited\n")
        backdate(self.pipeline)
        rep = self.report("edited.json", [])
        self.assertEqual(rep["counts"]["ok"], BATCH_COUNT, "an edited pipeline file reruns everything")

        rep = self.report("settled.json", [])
        self.assertEqual(rep["counts"]["skipped"], BATCH_COUNT, "and afterwards they are up to date")

        one = self.clips / "clip_123.glb"
        shutil.copy(self.clips / "clip_124.glb", one)  # other bytes, older than its output
        backdate(one, 3600)
        rep = self.report("one.json", [])
        self.assertEqual(rep["counts"]["ok"], 1)
        self.assertEqual(rep["counts"]["skipped"], BATCH_COUNT - 1)
        ran = [f["input"] for f in rep["files"] if f["status"] == "ok"]
        self.assertEqual(ran, [str(one)])


class UpToDate(unittest.TestCase):
    """The record beside the outputs: option values after --set, buffers, rules files."""

    def test_set_values_are_part_of_up_to_date(self):
        # --set no longer forces a rerun of everything: a run under the same --set is up to date,
        # a run without it (the file's 30 fps again) is not.
        d = fresh_dir("set_rerun")
        arm_tree(d, ["clips/arm.gltf"])
        p = write_pipeline(d, inputs='["clips/*.gltf"]', extra_stages="  - resample: {fps: 30}\n")
        out = d / "out" / "arm.glb"

        def keys():
            with open(out, "rb") as f:
                data = f.read()
            length = int.from_bytes(data[12:16], "little")
            doc = json.loads(data[20:20 + length])
            return doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]["count"]

        counts = {}
        for args, status in (([], "ok"), ([], "skipped"), (["--set", "resample.fps=10"], "ok"),
                             (["--set", "resample.fps=10"], "skipped"), ([], "ok")):
            report = d / "report.json"
            r = run(["run", p, "--report", report] + args, cwd=d)
            self.assertEqual(r.returncode, 0, r.stderr[-3000:])
            files = json.loads(report.read_text())["files"]
            self.assertEqual([f["status"] for f in files], [status], args)
            counts.setdefault(tuple(args), keys())
        self.assertEqual(counts[()], 31, "30 fps over the arm's 1 s")
        self.assertEqual(counts[("--set", "resample.fps=10")], 11)
        self.assertEqual(keys(), 31, "the last run, without --set, rewrote the 30 fps output")

    def test_a_changed_buffer_or_rules_file_reruns_and_a_tightened_rule_fails(self):
        # SkinnedCylinder: a .gltf with its .bin. Validate with a rules file, then (1) nothing
        # changed: skipped; (2) one byte of the .bin changed: rerun; (3) the rules file tightened
        # below the clip's length: rerun, and the file fails (it silently passed before).
        src = CORPUS_DIR / "SkinnedCylinder"
        if not src.exists():
            self.fail(f"{src} is missing (the corpus: SKELPIPE_CORPUS_DIR)")
        d = fresh_dir("bin_and_rules")
        shutil.copytree(src, d / "clips")
        for f in (d / "clips").iterdir():
            os.chmod(f, 0o644)
            backdate(f)
        rules = d / "rules.yaml"
        rules.write_text("version: 1\nmax_duration_s: 1000\n")
        backdate(rules)
        p = write_pipeline(d, inputs='["clips"]', extra_stages="  - validate: { rules: rules.yaml }\n")

        def statuses(expect=0):
            report = d / "report.json"
            r = run(["run", p, "--report", report], cwd=d)
            self.assertEqual(r.returncode, expect, r.stderr[-3000:])
            return [f["status"] for f in json.loads(report.read_text())["files"]], r.stderr

        self.assertEqual(statuses()[0], ["ok"])
        self.assertEqual(statuses()[0], ["skipped"], "nothing changed")
        for f in list((d / "clips").iterdir()) + [rules, p]:
            os.utime(f, None)
        self.assertEqual(statuses()[0], ["skipped"], "only file times changed")

        bin_file = d / "clips" / "03_skinned_cylinder.bin"
        data = bytearray(bin_file.read_bytes())
        data[-4] ^= 0x01  # same size; the lowest mantissa bit of the last float
        bin_file.write_bytes(bytes(data))
        backdate(bin_file, 3600)
        self.assertEqual(statuses()[0], ["ok"], "a changed .bin reruns")

        rules.write_text("version: 1\nmax_duration_s: 0.01\n")
        backdate(rules, 3600)
        got, stderr = statuses(expect=1)
        self.assertEqual(got, ["failed"], "a tightened rules file reruns and fails")
        self.assertIn("ANIMATION_TOO_LONG", stderr)

    def test_dry_run_writes_nothing_and_lists_the_files_up_to_date(self):
        d = fresh_dir("dry_run_skips")
        arm_tree(d, ["clips/a.gltf", "clips/b.gltf", "clips/c.gltf"])
        p = write_pipeline(d, inputs='["clips"]')
        first = run(["run", p], cwd=d)
        self.assertEqual(first.returncode, 0, first.stderr)
        with open(d / "clips" / "b.gltf", "a") as f:
            f.write("\n")
        backdate(d / "clips" / "b.gltf")
        before = {str(x): x.stat().st_mtime_ns for x in d.rglob("*")}
        r = run(["run", p, "--dry-run", "--report", d / "r.json"], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual([Path(a).name for a, _ in dry_run_listing(r.stdout, skipped=True)], ["a.gltf", "c.gltf"])
        self.assertEqual([Path(a).name for a, _ in dry_run_listing(r.stdout, skipped=False)], ["b.gltf"])
        self.assertIn("3 files: 1 would run, 2 up to date; nothing written", r.stderr)
        self.assertFalse((d / "r.json").exists(), "a dry run writes no report")
        after = {str(x): x.stat().st_mtime_ns for x in d.rglob("*")}
        self.assertEqual(after, before, "a dry run writes nothing: no output, no record")

    def test_quiet_still_prints_the_summary_line(self):
        d = fresh_dir("quiet")
        arm_tree(d, ["clips/a.gltf", "clips/b.gltf"])
        p = write_pipeline(d, inputs='["clips"]')
        r = run(["run", p, "-q"], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stderr.splitlines()
        self.assertEqual(len(lines), 1, r.stderr)
        self.assertTrue(lines[0].startswith("2 files: 2 ok, 0 failed, 0 skipped in "), lines[0])


class InputLists(unittest.TestCase):
    """Overlapping entries, non-glTF files in folders and globs, patterns finding no glTF."""

    @classmethod
    def setUpClass(cls):
        # tree/a.gltf tree/sub/b.gltf, beside them what a real asset folder holds.
        cls.dir = fresh_dir("input_lists")
        arm_tree(cls.dir, ["tree/a.gltf", "tree/sub/b.gltf"])
        for name in ("tree/LICENSE.md", "tree/MANIFEST.md", "tree/sub/b.bin", "tree/sub/tex.png"):
            (cls.dir / name).write_text("not glTF\n")

    def dry(self, args):
        r = run(["run", write_pipeline(self.dir, inputs='["tree"]')] + args + ["--dry-run"], cwd=self.dir)
        return r, sorted(str(Path(a).relative_to(self.dir)) for a, _ in dry_run_listing(r.stdout))

    def test_overlapping_inputs_are_listed_once(self):
        for inputs in ('["tree", "tree/*.gltf"]', '["tree/a.gltf", "tree"]', '["tree/**/*.gltf", "tree/sub"]'):
            with self.subTest(inputs=inputs):
                p = write_pipeline(self.dir, inputs=inputs, name="overlap.yaml")
                r = run(["check", p], cwd=self.dir)
                self.assertEqual(r.returncode, 0, r.stderr)
                r = run(["run", p, "--dry-run"], cwd=self.dir)
                self.assertEqual(r.returncode, 0, r.stderr)
                listed = sorted(str(Path(a).relative_to(self.dir)) for a, _ in dry_run_listing(r.stdout))
                self.assertEqual(listed, ["tree/a.gltf", "tree/sub/b.gltf"])

    def test_folders_and_globs_take_only_gltf_files(self):
        for entry in ("tree/*", "tree/**", "tree"):
            with self.subTest(input=entry):
                r, listed = self.dry(["--input", entry])
                self.assertEqual(r.returncode, 0, r.stderr)
                want = ["tree/a.gltf"] if entry == "tree/*" else ["tree/a.gltf", "tree/sub/b.gltf"]
                self.assertEqual(listed, want)
        v = run(["validate", "tree/**"], cwd=self.dir)
        self.assertEqual(v.returncode, 0, v.stdout + v.stderr)
        self.assertNotIn("LICENSE", v.stdout + v.stderr)
        self.assertNotIn("b.bin", v.stdout + v.stderr)

    def test_a_pattern_finding_no_gltf_file_is_an_error_naming_it(self):
        for verb in ("run", "validate"):
            with self.subTest(verb=verb):
                args = ["validate", "tree/*.md"] if verb == "validate" else \
                    ["run", write_pipeline(self.dir, inputs='["tree"]'), "--input", "tree/*.md"]
                r = run(args, cwd=self.dir)
                self.assertEqual(r.returncode, 2, r.stderr)
                errors = error_lines(r.stderr)
                self.assertEqual(len(errors), 1, r.stderr)
                self.assertIn('"tree/*.md"', errors[0])
                self.assertIn("no .gltf or .glb file", errors[0])


# ------------------------------------------------------------------------------------------------
# ------------------------------------------------------------------------------------------------
# The repository's own pipelines and the stages verb

class RepositoryPipelines(unittest.TestCase):
    def test_default_pipeline_runs_from_the_repository(self):
        out = fresh_dir("default")
        # The .npz and the report follow --output ({output_dir}): nothing lands in the checkout.
        r = run(["run", "pipeline/default.yaml", "--output", f"{out}/{{stem}}.glb"], cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(error_lines(r.stderr), [])
        self.assertEqual(out_entries(out), ["PAB_Walk_skating.glb", "PAB_Walk_skating.html",
                                            "PAB_Walk_skating_walk.npz", "PAB_Walk_skating_walk.png"])
        ok, err = inspect_ok(out / "PAB_Walk_skating.glb")
        self.assertTrue(ok, err)
        self.assertEqual(temporaries(out), [])

    def test_default_pipeline_dry_run_lists_and_writes_nothing(self):
        out = Path(TMP) / "default_dry"
        r = run(["run", "pipeline/default.yaml", "--output", f"{out}/{{stem}}.glb", "--dry-run"],
                cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(dry_run_listing(r.stdout),
                         [("fixtures/PAB_Walk/PAB_Walk_skating.glb", f"{out}/PAB_Walk_skating.glb")])
        self.assertFalse(out.exists())

    def test_default_pipeline_dry_run_without_output_leaves_the_repository_alone(self):
        target = SOURCE_DIR / "out" / "PAB_Walk_skating.glb"
        before = target.stat().st_mtime_ns if target.exists() else None
        r = run(["run", "pipeline/default.yaml", "--dry-run", "--force"], cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(dry_run_listing(r.stdout), [("fixtures/PAB_Walk/PAB_Walk_skating.glb", "out/PAB_Walk_skating.glb")])
        after = target.stat().st_mtime_ns if target.exists() else None
        self.assertEqual(before, after)

    def test_every_example_pipeline_passes_check(self):
        # k8s-resample-job.yaml is a Kubernetes manifest, not a pipeline (tests/cluster runs it).
        files = sorted(f for f in (SOURCE_DIR / "pipeline").glob("*.yaml") if f.name != "k8s-resample-job.yaml")
        self.assertIn(SOURCE_DIR / "pipeline" / "default.yaml", files)
        for f in files:
            with self.subTest(pipeline=f.name):
                r = run(["check", f.relative_to(SOURCE_DIR)], cwd=SOURCE_DIR)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertIn(": ok", r.stdout)


    def test_cleanup_pipeline_runs_as_written_and_writes_a_valid_clip(self):
        out = fresh_dir("cleanup")
        report = Path(TMP) / "cleanup-report.json"
        r = run(["run", "pipeline/cleanup.yaml", "--output", f"{out}/{{stem}}.glb", "--report", report],
                cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(outputs(out), ["two_bone_arm.glb"])
        ok, err = inspect_ok(out / "two_bone_arm.glb")
        self.assertTrue(ok, err)
        stages = [s["stage"] for s in json.loads(report.read_text())["files"][0]["stages"]]
        self.assertEqual(stages, ["load", "validate", "resample", "reduce", "write"])

    def test_batch_resample_pipeline_runs_as_written_over_the_fixtures(self):
        out = fresh_dir("batch_resample")
        r = run(["run", "pipeline/batch-resample.yaml", "--output", f"{out}/{{stem}}.glb", "-j", "2"],
                cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        fixtures = sorted(p.stem + ".glb" for p in (SOURCE_DIR / "fixtures").rglob("*.gl[tb]*"))
        self.assertIn("PAB_Walk.glb", fixtures)  # fixtures/PAB_Walk/: the folder is searched below
        self.assertEqual(outputs(out), fixtures)
        for name in fixtures:
            with self.subTest(output=name):
                ok, err = inspect_ok(out / name)
                self.assertTrue(ok, err)
        self.assertEqual(temporaries(out), [])

    def test_ci_validate_pipeline_passes_the_fixtures_and_writes_nothing(self):
        report = Path(TMP) / "ci-validate-report.json"
        before = sorted(p.name for p in (SOURCE_DIR / "fixtures").iterdir())
        r = run(["run", "pipeline/ci-validate.yaml", "--report", report, "--force"], cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        files = json.loads(report.read_text())["files"]
        fixtures = sorted(p.name for p in (SOURCE_DIR / "fixtures").rglob("*.gl[tb]*"))
        self.assertIn("PAB_Walk_skating.glb", fixtures)  # the default pipeline's input passes the gate
        self.assertEqual(sorted(Path(f["input"]).name for f in files), fixtures)
        for f in files:
            with self.subTest(file=f["input"]):
                self.assertEqual(f["status"], "ok")
                figures = next(s["figures"] for s in f["stages"] if s["stage"] == "validate")
                self.assertEqual(figures["errors"], 0, f)
        self.assertEqual(sorted(p.name for p in (SOURCE_DIR / "fixtures").iterdir()), before)

    def test_ci_validate_pipeline_fails_an_asset_the_khronos_validator_rejects(self):
        bad = CORPUS_DIR / "CesiumMan" / "cesium_man.gltf"
        good = SOURCE_DIR / "fixtures" / "two_bone_arm.gltf"
        r = run(["run", "pipeline/ci-validate.yaml", "--input", bad, "--input", good], cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 1, r.stderr)
        errors = error_lines(r.stderr)
        self.assertTrue(any("cesium_man.gltf" in e and "ACCESSOR_WEIGHTS_NON_NORMALIZED" in e
                            for e in errors), r.stderr)
        self.assertFalse(any("two_bone_arm" in e for e in errors), r.stderr)


class StagesVerb(unittest.TestCase):
    def test_stages_lists_every_stage_with_a_summary(self):
        r = run(["stages"])
        self.assertEqual(r.returncode, 0, r.stderr)
        names = [line.split()[0] for line in r.stdout.splitlines() if line.startswith("  ")]
        for name in ("load", "passthrough", "write"):
            self.assertIn(name, names)
        for line in r.stdout.splitlines():
            if line.startswith("  "):
                self.assertGreater(len(line.split()), 1, f"no summary: {line!r}")

    def test_stages_write_shows_its_options(self):
        r = run(["stages", "write"])
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        self.assertTrue(lines[0].startswith("write: "), r.stdout)
        self.assertTrue("(no options)" in r.stdout or any(l.split()[:2] == ["option", "type"] for l in lines if l.strip()),
                        r.stdout)

    def test_stages_resample_shows_each_option_with_its_default(self):
        r = run(["stages", "resample"])
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = {line.split()[0]: line for line in r.stdout.splitlines()[3:] if line.strip()}
        self.assertIn("fps", rows)
        self.assertIn("30", rows["fps"].split())
        self.assertIn("Hz", rows["fps"])
        self.assertIn("every stage also takes `id: NAME`", r.stdout, "the common key is documented too")

    def test_stages_of_an_unknown_name_suggests_one(self):
        r = run(["stages", "writ"])
        self.assertEqual(r.returncode, 2)
        errors = error_lines(r.stderr)
        self.assertEqual(len(errors), 1, r.stderr)
        self.assertIn("did you mean 'write'", errors[0])


# ------------------------------------------------------------------------------------------------

def prepare():
    global TMP, CLIPS, STAGES
    TMP = tempfile.mkdtemp(prefix="skelpipe-pipeline-run-")
    # The broken files and the fixtures they name, copied (see broken_copy_dir).
    shutil.copytree(BROKEN_DIR, broken_copy_dir())
    (Path(TMP) / "src" / "fixtures").mkdir(parents=True)
    for f in ("two_bone_arm.gltf", "step.gltf"):
        shutil.copy(SOURCE_DIR / "fixtures" / f, Path(TMP) / "src" / "fixtures" / f)
    # 200 small clips: 30 joints, 5 s at 30 fps.
    t0 = time.monotonic()
    CLIPS = harness.generate_batch(SOURCE_DIR, Path(TMP) / "gen", BATCH_COUNT)
    print(f"generated {BATCH_COUNT} clips in {time.monotonic() - t0:.1f} s", file=sys.stderr)
    r = run(["stages"])
    STAGES = {line.split()[0] for line in r.stdout.splitlines() if line.startswith("  ")}


def main():
    if not BIN.exists():
        print(f"skelpipe binary not found: {BIN} (set SKELPIPE_BIN)")
        print("0 passed, 1 failed")
        return 1
    start = time.monotonic()
    prepare()
    try:
        argv = [sys.argv[0]] + sys.argv[1:]
        program = unittest.main(argv=argv, exit=False, verbosity=2 if "-v" in argv else 1)
        result = program.result
    finally:
        harness.remove_tmp(TMP)
    passed, failed = harness.tally(result)
    skipped = len(result.skipped)
    print(f"{time.monotonic() - start:.1f} s; {skipped} skipped", file=sys.stderr)
    harness.print_summary(passed, failed)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
