"""What the Python test programs share: the summary line ctest reads, and the Khronos validator.

Each program under tests/cli and tests/acceptance ends with the line `N passed, M failed`: ctest
goes by the exit code, people and test_validate.py (which runs itself in shards) by that line.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time
import unittest


# What skelpipe's temporary output files have in their names (io/atomic_file.cc).
TEMP_MARK = ".skelpipe-tmp"


def temporaries(folder):
    """Every leftover temporary file below `folder` (hidden files included)."""
    found = []
    for root, _dirs, files in os.walk(folder):
        found += [os.path.join(root, f) for f in files if TEMP_MARK in f]
    return found


def fresh_dir(parent, name):
    """parent/name, emptied (made anew) for one test."""
    d = pathlib.Path(parent) / name
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    return d


def remove_tmp(tmp):
    """Removes a program's temporary folder, or with SKELPIPE_KEEP_TMP=1 keeps it and says where."""
    if os.environ.get("SKELPIPE_KEEP_TMP") == "1":
        print(f"kept {tmp}", file=sys.stderr)
    else:
        shutil.rmtree(tmp, ignore_errors=True)


def error_lines(stderr):
    """The `error: ...` lines of a skelpipe run's stderr (text)."""
    return [line for line in stderr.splitlines() if line.startswith("error:")]


def corpus_main_file(corpus_dir, asset):
    """The main file of `asset` as the corpus's manifest.json names it."""
    with open(os.path.join(corpus_dir, "manifest.json")) as f:
        for a in json.load(f)["assets"]:
            if a["name"] == asset:
                return os.path.join(corpus_dir, asset, a["main_file"])
    raise AssertionError(f"{asset} is not in {corpus_dir}/manifest.json")


def run_ok(argv, timeout):
    """Runs `argv` (argv[0]: an executable file); its CompletedProcess, or AssertionError naming
    the command, its exit code and stderr when it is missing or exits non-zero."""
    if not os.path.isfile(argv[0]):
        raise AssertionError(f"executable not found: {argv[0]}")
    p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise AssertionError(f"`{' '.join(map(str, argv))}` exit {p.returncode}: {p.stderr.strip()[:1500]}")
    return p


def iter_tests(suite):
    """Every test case of a (nested) unittest suite."""
    for t in suite:
        if isinstance(t, unittest.TestSuite):
            yield from iter_tests(t)
        else:
            yield t


def tally(result):
    """(passed, failed) of a unittest result. A test with several failing subtests, or a failing
    setUpClass, counts once; skipped tests count as neither."""
    failed_ids = {getattr(t, "test_case", t).id() for t, _ in result.failures + result.errors}
    failed_ids |= {t.id() for t in result.unexpectedSuccesses}
    failed = len(failed_ids)
    passed = max(0, result.testsRun - failed - len(result.skipped) - len(result.expectedFailures))
    return passed, failed


def print_summary(passed, failed, note=""):
    """The last line of every test program: `N passed, M failed` (and an optional note)."""
    sys.stdout.flush()
    print(f"{passed} passed, {failed} failed{note}", flush=True)


def run_module(module, argv, selected=None):
    """Runs the tests of `module`, or those whose name contains one of `-k PATTERN` (repeatable),
    first adding their ids to `selected` (for programs that prepare only what will run). Prints
    the time and the summary; returns the exit code (0: something ran and nothing failed)."""
    t0 = time.time()
    patterns = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "-k"]
    loader = unittest.TestLoader()
    if patterns:
        loader.testNamePatterns = [f"*{p}*" for p in patterns]
    suite = loader.loadTestsFromModule(module)
    if selected is not None:
        selected.update(t.id() for t in iter_tests(suite))
    result = unittest.TextTestRunner(stream=sys.stdout, verbosity=2).run(suite)
    passed, failed = tally(result)
    print(f"total {time.time() - t0:.1f} s")
    print_summary(passed, failed)
    return 0 if failed == 0 and passed > 0 else 1


def run_module_in_tmp(module, argv, prefix):
    """run_module() with `module.TMP` set to a new temporary folder for the run, removed after it
    (kept with SKELPIPE_KEEP_TMP=1)."""
    import tempfile
    module.TMP = tempfile.mkdtemp(prefix=prefix)
    try:
        return run_module(module, argv)
    finally:
        remove_tmp(module.TMP)


def gen_stress_script(source_dir):
    """../shared/bench/gen_stress.py beside the checkout (a clone elsewhere: /work/shared's)."""
    script = pathlib.Path(source_dir).parent / "shared" / "bench" / "gen_stress.py"
    return script if script.exists() else pathlib.Path("/work/shared/bench/gen_stress.py")


def generate_batch(source_dir, out_dir, count):
    """The benchmarks' batch of small clips (gen_stress.py --only batch) in out_dir/batch; its
    folder, after checking it holds `count` clips."""
    subprocess.run(["/usr/bin/python3", str(gen_stress_script(source_dir)), "--out", str(out_dir), "--only", "batch"],
                   check=True, capture_output=True, timeout=600)
    clips = pathlib.Path(out_dir) / "batch"
    n = len(list(clips.glob("*.glb")))
    if n != count:
        raise RuntimeError(f"gen_stress.py made {n} clips, expected {count}")
    return clips


def run_validator(files, tools_dir, timeout=900):
    """The Khronos glTF-Validator (tests/tools/validate.mjs, one Node process) on `files`: a dict
    from each file's absolute path to its report (`codes`: code -> severity, `messages`, or
    `fatal`). Raises RuntimeError when the validator is not installed or leaves a file out."""
    script = os.path.join(tools_dir, "validate.mjs")
    node = shutil.which("node")
    if node is None:
        raise RuntimeError("validator unavailable: `node` is not on PATH")
    if not os.path.isfile(script):
        raise RuntimeError(f"validator unavailable: {script} not found (SKELPIPE_TOOLS_DIR)")
    if not os.path.isdir(os.path.join(tools_dir, "node_modules", "gltf-validator")):
        raise RuntimeError(f"validator unavailable: {tools_dir}/node_modules/gltf-validator is not "
                           f"installed (npm ci in {tools_dir})")
    env = dict(os.environ, NODE_PATH=os.path.join(tools_dir, "node_modules"))
    p = subprocess.run([node, script] + list(files), capture_output=True, text=True, cwd=tools_dir,
                       env=env, timeout=timeout)
    out = {}
    for line in p.stdout.splitlines():
        if line.strip():
            rep = json.loads(line)
            out[os.path.abspath(rep["file"])] = rep
    missing = [f for f in files if os.path.abspath(f) not in out]
    if missing:
        raise RuntimeError(f"validator gave no report for {missing[:3]}... (exit {p.returncode}, "
                           f"stderr {p.stderr[-800:]!r})")
    return out


def serious_codes(report):
    """The codes of a validator report at severity error (0) or warning (1)."""
    return {c for c, sev in report.get("codes", {}).items() if sev <= 1}
