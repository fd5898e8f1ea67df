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
GEN_STRESS = SOURCE_DIR.parent / "shared" / "bench" / "gen_stress.py"
if not GEN_STRESS.exists():
    GEN_STRESS = Path("/work/shared/bench/gen_stress.py")
PYTHON = "/usr/bin/python3"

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


def dry_run_listing(stdout):
    """`input -> output` lines of a dry run, as (input, output) pairs."""
    pairs = []
    for line in stdout.splitlines():
        if " -> " in line:
            a, b = line.split(" -> ", 1)
            pairs.append((a.strip(), b.strip()))
    return pairs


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
            self.skipTest(f"stage '{needs}' is not registered in this build")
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
        self.assertEqual(sorted(os.listdir(d / "out")), want, "only the outputs in out/")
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
        self.assertEqual(rep["counts"]["interrupted"], BATCH_COUNT - 1 - len(outs))
        status = {Path(f["input"]).name: f["status"] for f in rep["files"]}
        self.assertEqual(status["clip_010.glb"], "failed")
        self.assertEqual(status["clip_199.glb"], "interrupted")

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
        self.assertEqual(sorted(os.listdir(d / "out")) if (d / "out").exists() else [], outs)
        for name in outs:
            ok, err = inspect_ok(d / "out" / name)
            self.assertTrue(ok, f"{name} is not a complete file: {err}")
        self.assertIn("interrupted", stderr)
        rep = json.loads(report.read_text())
        self.assertEqual(rep["counts"]["ok"], len(outs))
        self.assertEqual(rep["counts"]["interrupted"], total - len(outs))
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
        self.assertEqual(sorted(os.listdir(d / "out")), outs)
        for name in outs:
            ok, err = inspect_ok(d / "out" / name)
            self.assertTrue(ok, f"{name}: {err}")


class OutputTemplates(unittest.TestCase):
    def test_dir_placeholder_puts_the_output_beside_the_input_however_the_pipeline_is_named(self):
        # proj/pipe/p.yaml names ../clips/a.gltf; {dir}/{stem}_out.glb is proj/clips/a_out.glb,
        # whether the pipeline is given as an absolute path or relative to the working directory.
        proj = fresh_dir("dir_placeholder")
        (proj / "pipe").mkdir()
        (proj / "clips").mkdir()
        shutil.copy(SOURCE_DIR / "fixtures" / "two_bone_arm.gltf", proj / "clips" / "a.gltf")
        p = proj / "pipe" / "p.yaml"
        p.write_text('version: 1\ninputs: ["../clips/a.gltf"]\noutput: "{dir}/{stem}_out.glb"\n'
                     "stages:\n  - load: {}\n  - write: {}\n")
        want = (proj / "clips" / "a_out.glb").resolve()
        for spelling in (str(p), "pipe/p.yaml"):
            with self.subTest(pipeline=spelling):
                r = run(["run", spelling, "--dry-run"], cwd=proj)
                self.assertEqual(r.returncode, 0, r.stderr)
                pairs = dry_run_listing(r.stdout)
                self.assertEqual(len(pairs), 1, r.stdout)
                self.assertEqual((proj / pairs[0][1]).resolve(), want, r.stdout)
        r = run(["run", "pipe/p.yaml"], cwd=proj)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(want.exists(), f"expected {want}; proj holds {sorted(str(x.relative_to(proj)) for x in proj.rglob('*'))}")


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

    def test_4_touching_the_pipeline_or_an_input_makes_outputs_stale(self):
        os.utime(self.pipeline, None)
        rep = self.report("touched.json", [])
        self.assertEqual(rep["counts"]["ok"], BATCH_COUNT, "a newer pipeline file reruns everything")
        self.assertEqual(rep["counts"]["skipped"], 0)

        rep = self.report("settled.json", [])
        self.assertEqual(rep["counts"]["skipped"], BATCH_COUNT, "and afterwards they are up to date")

        one = self.clips / "clip_123.glb"
        os.utime(one, None)
        rep = self.report("one.json", [])
        self.assertEqual(rep["counts"]["ok"], 1)
        self.assertEqual(rep["counts"]["skipped"], BATCH_COUNT - 1)
        ran = [f["input"] for f in rep["files"] if f["status"] == "ok"]
        self.assertEqual(ran, [str(one)])


class SetOverridesRerun(unittest.TestCase):
    def test_an_up_to_date_output_is_rewritten_under_set(self):
        # The up-to-date check looks at file times; a --set changes the output without touching
        # a file, so under --set every file runs (else a 10 fps request would keep 30 fps files).
        d = fresh_dir("set_rerun")
        (d / "clips").mkdir()
        shutil.copy(SOURCE_DIR / "fixtures" / "two_bone_arm.gltf", d / "clips" / "arm.gltf")
        backdate(d / "clips" / "arm.gltf")
        p = write_pipeline(d, inputs='["clips/*.gltf"]', extra_stages="  - resample: {fps: 30}\n")
        out = d / "out" / "arm.glb"

        def keys():
            with open(out, "rb") as f:
                data = f.read()
            length = int.from_bytes(data[12:16], "little")
            doc = json.loads(data[20:20 + length])
            return doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]["count"]

        for args, status in (([], "ok"), ([], "skipped"), (["--set", "resample.fps=10"], "ok")):
            report = d / "report.json"
            r = run(["run", p, "--report", report] + args, cwd=d)
            self.assertEqual(r.returncode, 0, r.stderr[-3000:])
            files = json.loads(report.read_text())["files"]
            self.assertEqual([f["status"] for f in files], [status], args)
            if not args:
                at_30 = keys()
        self.assertLess(keys(), at_30, "the 10 fps output replaced the 30 fps one")


# ------------------------------------------------------------------------------------------------
# The repository's own pipelines and the stages verb

class RepositoryPipelines(unittest.TestCase):
    def test_default_pipeline_runs_from_the_repository(self):
        out = fresh_dir("default")
        r = run(["run", "pipeline/default.yaml", "--output", f"{out}/{{stem}}.glb"], cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(error_lines(r.stderr), [])
        self.assertEqual(outputs(out), ["two_bone_arm.glb"])
        ok, err = inspect_ok(out / "two_bone_arm.glb")
        self.assertTrue(ok, err)
        self.assertEqual(temporaries(out), [])

    def test_default_pipeline_dry_run_lists_and_writes_nothing(self):
        out = Path(TMP) / "default_dry"
        r = run(["run", "pipeline/default.yaml", "--output", f"{out}/{{stem}}.glb", "--dry-run"],
                cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(dry_run_listing(r.stdout),
                         [("fixtures/two_bone_arm.gltf", f"{out}/two_bone_arm.glb")])
        self.assertFalse(out.exists())

    def test_default_pipeline_dry_run_without_output_leaves_the_repository_alone(self):
        target = SOURCE_DIR / "out" / "two_bone_arm.glb"
        before = target.stat().st_mtime_ns if target.exists() else None
        r = run(["run", "pipeline/default.yaml", "--dry-run", "--force"], cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(dry_run_listing(r.stdout), [("fixtures/two_bone_arm.gltf", "out/two_bone_arm.glb")])
        after = target.stat().st_mtime_ns if target.exists() else None
        self.assertEqual(before, after)

    def test_every_example_pipeline_passes_check(self):
        files = sorted((SOURCE_DIR / "pipeline").glob("*.yaml"))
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
        fixtures = sorted(p.stem + ".glb" for p in (SOURCE_DIR / "fixtures").glob("*.gltf"))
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
        fixtures = sorted(p.name for p in (SOURCE_DIR / "fixtures").glob("*.gltf"))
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
    subprocess.run([PYTHON, str(GEN_STRESS), "--out", str(Path(TMP) / "gen"), "--only", "batch"],
                   check=True, capture_output=True, timeout=600)
    CLIPS = Path(TMP) / "gen" / "batch"
    n = len(list(CLIPS.glob("*.glb")))
    if n != BATCH_COUNT:
        raise RuntimeError(f"gen_stress.py made {n} clips, expected {BATCH_COUNT}")
    print(f"generated {n} clips in {time.monotonic() - t0:.1f} s", file=sys.stderr)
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
