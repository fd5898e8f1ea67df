#!/usr/bin/python3
"""Every fenced block of docs/*.md is run or checked, so the tutorials cannot rot (issue 15,
acceptance 2).

The rules, by the block's info string (docs/README.md states them for readers too):
  ```sh          run, in the order of the page, by `bash -euo pipefail`, in one scratch folder per
                 page that is a copy of the repository (fixtures/, pipeline/, docs/, scripts/,
                 tests/ without node_modules, and build/src/skelpipe: a link to the build's
                 binary, SKELPIPE_BIN), so the commands read as typed at the root of a checkout.
                 As in one terminal, a block starts where the one before ended: in its folder,
                 with its exported variables. PATH starts with build/src, then /usr/bin (Debian's
                 python3, with numpy and scipy). A block that exits non-zero fails the page.
  ```python      run by /usr/bin/python3 at the same place, in the same order.
  ```text        output shown, not run: what the nearest run block above it prints (stdout and
  ```console     stderr together). Each of its lines must be a line of that output (in any order,
                 trailing spaces ignored); `...` in a line stands for any text (a folder, a
                 timing), and a line that is only `...` stands for lines not shown.
  ```yaml        must parse (python3-yaml). In ci-gate.md, the GitLab job (a job with `script`)
                 and the GitHub Actions workflow (`jobs:`) are checked and run, see CiGate below.
  ```sh file=P   a copy of the repository's file P, byte for byte (not run: the scripts the
  ```yaml file=P cluster tests submit). SKELPIPE_UPDATE_DOCS=1 rewrites these copies from P.
  ```sh slurm    commands for a real Slurm cluster, not run here. The rule: every command line of
                 such a block (comments dropped, `\\` continuations joined, spaces collapsed)
                 appears as written in pipeline/slurm-resample.sh (its usage comment) or in
                 tests/cluster/test_slurm.py, which must exist and submit that script to a real
                 single-node Slurm.
Any other info string, or none, fails with the page's file:line, and so does a fence left open.
Relative links and images of the pages must exist.

Also: docs/make-images.sh, run on the scratch folder of docs/cleanup-mocap.md, makes every PNG of
docs/images/ (the committed ones are what it made: same size, fewer than 0.5% of the pixels
differ), under 300 KB in all.

Run by ctest as `/usr/bin/python3 test_docs.py`; environment: SKELPIPE_BIN, SKELPIPE_CORPUS_DIR,
SKELPIPE_SOURCE_DIR. `-k TEXT` selects tests. Ends with "N passed, M failed".
Also:
  test_docs.py --run docs/PAGE.md --workdir DIR   runs one page's blocks in DIR (made anew) and
                                                  keeps it (docs/make-images.sh uses this)
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.path.abspath(os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE)))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "support"))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "cli"))
import harness  # noqa: E402

BIN = os.path.abspath(os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe"))
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR") or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
DOCS = os.path.join(SOURCE_DIR, "docs")
PYTHON = "/usr/bin/python3"
TMP = None  # set by harness.run_module_in_tmp
BLOCK_TIMEOUT = 300

# The walk the tutorials use. Until fixtures/PAB_Walk/PAB_Walk.glb is in the repository, the
# scratch copies get the corpus's file (the same bytes) at that path.
PAB_WALK_FIXTURE = os.path.join("fixtures", "PAB_Walk", "PAB_Walk.glb")
PAB_WALK_ASSET = "PAB_Walk"
# The CI jobs run on a good asset set and on one with the corpus's deliberately broken file.
BROKEN_ASSET = ("UnassignedSkeleton", 1)  # corpus asset, and the JUnit failures it makes
# What a scratch copy of the repository holds (besides build/src/skelpipe).
COPIED = ("fixtures", "pipeline", "docs", "scripts", "tests")
NOT_COPIED = shutil.ignore_patterns("node_modules", "__pycache__", "*.pyc")

SLURM_SCRIPT = os.path.join("pipeline", "slurm-resample.sh")
SLURM_TEST = os.path.join("tests", "cluster", "test_slurm.py")
K8S_JOB = os.path.join("pipeline", "k8s-resample-job.yaml")
IMAGES = os.path.join(DOCS, "images")
IMAGES_MAX_BYTES = 300 * 1024
IMAGE_DIFF_MAX = 0.005

RUN = {"sh", "python"}
OUTPUT = {"text", "console"}


class DocError(Exception):
    pass


# --------------------------------------------------------------------------------------------
# reading a page
# --------------------------------------------------------------------------------------------


class Block:
    def __init__(self, page, line, info, text):
        self.page, self.line, self.info, self.text = page, line, info, text
        words = info.split()
        self.lang = words[0] if words else ""
        self.file = None
        self.slurm = False
        rest = words[1:]
        if rest and self.lang in ("sh", "yaml") and len(rest) == 1 and rest[0].startswith("file="):
            self.file = rest[0][len("file="):]
        elif rest == ["slurm"] and self.lang == "sh":
            self.slurm = True
        elif rest or self.lang not in RUN | OUTPUT | {"yaml"}:
            raise DocError(f"{self.where}: code block with info string {info!r}: use sh, python, text, "
                           f"console, yaml, `sh slurm`, or `sh|yaml file=PATH` (tests/docs/test_docs.py)")

    @property
    def where(self):
        return f"{os.path.relpath(self.page, SOURCE_DIR)}:{self.line}"


FENCE = re.compile(r"^( {0,3})(`{3,}|~{3,})(.*)$")


def read_page(page):
    """(blocks, errors) of a Markdown page: every fenced code block, with its opening line."""
    blocks, errors = [], []
    lines = open(page, encoding="utf-8").read().split("\n")
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence, info = len(m.group(1)), m.group(2), m.group(3).strip()
        start, body = i + 1, []
        i += 1
        while i < len(lines):
            c = FENCE.match(lines[i])
            if c and c.group(2)[0] == fence[0] and len(c.group(2)) >= len(fence) and not c.group(3).strip():
                break
            body.append(lines[i][indent:] if lines[i][:indent].strip() == "" else lines[i])
            i += 1
        if i == len(lines):
            errors.append(f"{os.path.relpath(page, SOURCE_DIR)}:{start}: code block never closed")
            break
        i += 1
        try:
            blocks.append(Block(page, start, info, "\n".join(body) + "\n"))
        except DocError as e:
            errors.append(str(e))
    return blocks, errors


def pages():
    return sorted(os.path.join(DOCS, f) for f in os.listdir(DOCS) if f.endswith(".md"))


def output_mismatches(expected, actual):
    """The lines of `expected` (an output block) that no line of `actual` matches."""
    lines = [a.rstrip() for a in actual.splitlines()]
    used, missing = set(), []
    for e in expected.splitlines():
        e = e.rstrip()
        if not e.strip() or e.strip() == "...":
            continue
        rx = re.compile("^" + ".*".join(re.escape(p) for p in e.split("...")) + "$")
        hit = next((k for k, a in enumerate(lines) if k not in used and rx.match(a)), None)
        if hit is None:
            missing.append(e)
        else:
            used.add(hit)
    return missing


# --------------------------------------------------------------------------------------------
# running a page
# --------------------------------------------------------------------------------------------


def make_checkout(work):
    """`work`, made anew: the parts of the repository the docs use, and build/src/skelpipe."""
    if os.path.exists(work):
        shutil.rmtree(work)
    os.makedirs(work)
    for part in COPIED:
        shutil.copytree(os.path.join(SOURCE_DIR, part), os.path.join(work, part), ignore=NOT_COPIED,
                        symlinks=True)
    walk = os.path.join(work, PAB_WALK_FIXTURE)
    if not os.path.exists(walk):
        os.makedirs(os.path.dirname(walk), exist_ok=True)
        shutil.copyfile(pab_walk(), walk)
    os.makedirs(os.path.join(work, "build", "src"))
    if not os.path.isfile(BIN):
        raise DocError(f"skelpipe not found: {BIN} (SKELPIPE_BIN)")
    os.symlink(BIN, os.path.join(work, "build", "src", "skelpipe"))


def pab_walk():
    """The walk: the repository's fixture, else the corpus's copy of it."""
    if os.path.isfile(os.path.join(SOURCE_DIR, PAB_WALK_FIXTURE)):
        return os.path.join(SOURCE_DIR, PAB_WALK_FIXTURE)
    try:
        return harness.corpus_main_file(CORPUS, PAB_WALK_ASSET)
    except (OSError, AssertionError) as e:
        raise DocError(f"{PAB_WALK_FIXTURE} is not in the repository and the corpus has no "
                       f"{PAB_WALK_ASSET} ({e}; SKELPIPE_CORPUS_DIR)")


def start_env(work):
    env = {k: v for k, v in os.environ.items() if not k.startswith("SKELPIPE_")}
    env["PATH"] = os.pathsep.join([os.path.join(work, "build", "src"), "/usr/bin", "/bin", env.get("PATH", "")])
    env["PWD"] = work
    return env


# Runs one sh block as if typed into the terminal that ran the blocks before it, and leaves the
# folder and the exported variables it ends with for the next one.
SH_WRAPPER = """set -euo pipefail
cd "$1"
source "$2"
pwd > "$3"
env -0 > "$4"
"""


class PageRun:
    """One page's blocks run in order in `work` (a scratch checkout); `failures` lists what went
    wrong, each naming the page's file:line."""

    def __init__(self, page, work):
        self.page, self.work = page, work
        self.blocks, self.failures = read_page(page)
        self.yaml = []        # (block, parsed document)
        self.outputs = {}     # run block -> its output
        self.slurm = []       # ```sh slurm blocks
        if self.failures:
            return
        make_checkout(work)
        self.scratch = work + ".blocks"
        harness.fresh_dir(os.path.dirname(self.scratch), os.path.basename(self.scratch))
        cwd, env, last = work, start_env(work), None
        for n, b in enumerate(self.blocks):
            if b.file is not None:
                self.check_copy(b)
            elif b.slurm:
                self.slurm.append(b)  # Cluster checks them
            elif b.lang == "yaml":
                self.parse_yaml(b)
            elif b.lang in OUTPUT:
                if last is None:
                    self.failures.append(f"{b.where}: output block with no run block (sh, python) above it")
                    continue
                missing = output_mismatches(b.text, self.outputs[last])
                if missing:
                    self.failures.append(f"{b.where}: output of the block at line {last.line} lacks "
                                         f"{len(missing)} line(s) shown here:\n    " + "\n    ".join(missing[:10])
                                         + "\n  it printed:\n    " + "\n    ".join(self.outputs[last].splitlines()[:60]))
            else:
                ok, out, cwd, env = self.run_block(n, b, cwd, env)
                self.outputs[b], last = out, b
                if not ok:
                    self.failures.append(out)
                    break  # later blocks depend on this one

    def run_block(self, n, b, cwd, env):
        code = os.path.join(self.scratch, f"block{n:02d}_line{b.line}.{b.lang}")
        with open(code, "w") as f:
            f.write(b.text)
        if b.lang == "python":
            argv = [PYTHON, code]
        else:
            state = os.path.join(self.scratch, f"block{n:02d}")
            with open(state + ".wrapper.sh", "w") as f:
                f.write(SH_WRAPPER)
            argv = ["bash", state + ".wrapper.sh", cwd, code, state + ".cwd", state + ".env"]
        try:
            p = subprocess.run(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, timeout=BLOCK_TIMEOUT)
        except subprocess.TimeoutExpired:
            return False, f"{b.where}: {b.lang} block still running after {BLOCK_TIMEOUT} s", cwd, env
        if p.returncode != 0:
            return False, (f"{b.where}: {b.lang} block exited {p.returncode}:\n    "
                           + "\n    ".join(p.stdout.splitlines()[-40:])), cwd, env
        if b.lang == "sh":
            cwd = open(state + ".cwd").read().strip()
            env = dict(kv.split("=", 1) for kv in open(state + ".env").read().split("\0") if "=" in kv)
            for k in ("_", "SHLVL", "OLDPWD"):
                env.pop(k, None)
        return True, p.stdout, cwd, env

    def check_copy(self, b):
        path = os.path.join(SOURCE_DIR, b.file)
        if not os.path.isfile(path):
            self.failures.append(f"{b.where}: shows {b.file}, which does not exist")
        elif open(path, encoding="utf-8").read() != b.text:
            self.failures.append(f"{b.where}: differs from {b.file} (SKELPIPE_UPDATE_DOCS=1 "
                                 f"/usr/bin/python3 tests/docs/test_docs.py rewrites the copy)")
        if b.lang == "yaml":
            self.parse_yaml(b)

    def parse_yaml(self, b):
        try:
            import yaml
        except ImportError:
            self.failures.append(f"{b.where}: python3-yaml is needed to check yaml blocks "
                                 f"(apt-get install python3-yaml)")
            return
        try:
            self.yaml.append((b, yaml.safe_load(b.text)))
        except yaml.YAMLError as e:
            self.failures.append(f"{b.where}: yaml does not parse: {e}")


def command_lines(text):
    """The commands of a shell snippet: comments dropped, continuations joined, spaces collapsed."""
    joined = re.sub(r"\\\n", " ", text)
    out = []
    for line in joined.splitlines():
        line = line.split(" #")[0] if not line.lstrip().startswith("#") else ""
        line = " ".join(line.split())
        if line:
            out.append(line)
    return out


def slurm_block_errors(b):
    """The rule for ```sh slurm blocks (see the top of this file)."""
    test = os.path.join(SOURCE_DIR, SLURM_TEST)
    script = os.path.join(SOURCE_DIR, SLURM_SCRIPT)
    errs = []
    if not os.path.isfile(test):
        return [f"{b.where}: a slurm block, but {SLURM_TEST} (the test that runs them) does not exist"]
    test_text = open(test, encoding="utf-8").read()
    if os.path.basename(SLURM_SCRIPT) not in test_text:
        errs.append(f"{b.where}: {SLURM_TEST} does not submit {SLURM_SCRIPT}")
    known = " ".join(test_text.split())
    if os.path.isfile(script):
        known += "\n" + "\n".join(" ".join(l.lstrip("#").split()) for l in open(script, encoding="utf-8"))
    for c in command_lines(b.text):
        if c not in known:
            errs.append(f"{b.where}: `{c}` is neither in {SLURM_SCRIPT}'s usage nor in {SLURM_TEST}")
    return errs


def update_copies():
    """SKELPIPE_UPDATE_DOCS=1: rewrites every ```sh|yaml file=P block from P."""
    for page in pages():
        text = open(page, encoding="utf-8").read()
        blocks, _ = read_page(page)
        lines = text.split("\n")
        for b in sorted((b for b in blocks if b.file), key=lambda b: -b.line):
            n = len(b.text.split("\n")) - 1
            new = open(os.path.join(SOURCE_DIR, b.file), encoding="utf-8").read()
            lines[b.line:b.line + n] = new.rstrip("\n").split("\n")
        new_text = "\n".join(lines)
        if new_text != text:
            with open(page, "w", encoding="utf-8") as f:
                f.write(new_text)
            print(f"updated {os.path.relpath(page, SOURCE_DIR)}")


# --------------------------------------------------------------------------------------------
# the runs, once per page
# --------------------------------------------------------------------------------------------


class Runs:
    _done = {}

    @classmethod
    def page(cls, name):
        if name not in cls._done:
            page = os.path.join(DOCS, name)
            cls._done[name] = PageRun(page, os.path.join(TMP, os.path.splitext(name)[0]))
        return cls._done[name]


def page_test(name):
    def test(self):
        r = Runs.page(name)
        if r.failures:
            self.fail("\n" + "\n".join(r.failures))
    test.__doc__ = f"every block of docs/{name} runs, and shows what it prints"
    return test


# --------------------------------------------------------------------------------------------
# the CI jobs of ci-gate.md, run as the CI servers would (setup aside)
# --------------------------------------------------------------------------------------------


def junit_output(commands):
    """The file that a `skelpipe validate ... --format junit -o FILE` among `commands` writes."""
    for c in commands:
        argv = shlex.split(c)
        if argv[:2] == ["skelpipe", "validate"] and "junit" in argv:
            for flag in ("-o", "--output"):
                if flag in argv:
                    return argv[argv.index(flag) + 1]
    return None


def junit_failures(path):
    """(testcases, failed testcases, the suites' `failures` attribute) of a JUnit XML file."""
    root = ET.parse(path).getroot()
    cases = root.findall(".//testcase")
    failed = [c for c in cases if c.find("failure") is not None or c.find("error") is not None]
    return len(cases), len(failed), int(root.get("failures", "-1"))


def asset_sets():
    """(name, files, expected exit code is 0, JUnit failures): the good set, and the good set
    plus the corpus's broken file."""
    good = [pab_walk(), os.path.join(SOURCE_DIR, "fixtures", "two_bone_arm.gltf")]
    broken = harness.corpus_main_file(CORPUS, BROKEN_ASSET[0])
    return [("good", good, True, 0), ("broken", good + [broken], False, BROKEN_ASSET[1])]


def run_job(commands, files, work):
    """Runs a job's commands in a scratch checkout with `files` in assets/, one after the other
    as CI does (the job stops at the first that fails); (exit code, output)."""
    make_checkout(work)
    assets = os.path.join(work, "assets")
    os.makedirs(assets)
    for f in files:
        shutil.copyfile(f, os.path.join(assets, os.path.basename(f)))
    out = []
    for c in commands:
        p = subprocess.run(["bash", "-eo", "pipefail", "-c", c], cwd=work, env=start_env(work), text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=BLOCK_TIMEOUT)
        out.append(f"$ {c}\n{p.stdout}")
        if p.returncode != 0:
            return p.returncode, "".join(out)
    return 0, "".join(out)


def job_is_gitlab(doc):
    return isinstance(doc, dict) and any(isinstance(v, dict) and "script" in v for v in doc.values())


def job_is_github(doc):
    return isinstance(doc, dict) and "jobs" in doc and ("on" in doc or True in doc)


SETUP_STEP = "Build skelpipe"  # the GitHub step that builds skelpipe: setup, not run here


class CiGate(unittest.TestCase):
    """The two CI jobs of ci-gate.md: their structure, then their commands run on a good asset
    set (exit 0, JUnit without failures) and on one with a broken file (exit non-zero, one failed
    test case). Setup (GitLab's before_script, GitHub's step "Build skelpipe") is not run: the
    test's checkout has the build's skelpipe on PATH, as the setup leaves it."""

    def documents(self, kind):
        r = Runs.page("ci-gate.md")
        docs = [(b, d) for b, d in r.yaml if kind(d)]
        self.assertTrue(docs, f"docs/ci-gate.md has no {kind.__name__[7:]} yaml block")
        return docs

    def check_runs(self, where, commands, junit):
        for name, files, ok, failures in asset_sets():
            work = os.path.join(TMP, f"ci_{re.sub(r'[^A-Za-z0-9]', '_', where)}_{name}")
            code, out = run_job(commands, files, work)
            with self.subTest(job=where, assets=name):
                if ok:
                    self.assertEqual(code, 0, f"{where}: the job fails on good assets:\n{out}")
                else:
                    self.assertNotEqual(code, 0, f"{where}: the job passes with a broken asset:\n{out}")
                xml = os.path.join(work, junit)
                self.assertTrue(os.path.isfile(xml), f"{where}: no JUnit file {junit} after the job:\n{out}")
                cases, failed, attr = junit_failures(xml)
                self.assertEqual(cases, len(files), f"{where}: {cases} test cases for {len(files)} files")
                self.assertEqual((failed, attr), (failures, failures), f"{where}: JUnit failures")

    def test_gitlab_job(self):
        for b, doc in self.documents(job_is_gitlab):
            for name, job in doc.items():
                if not (isinstance(job, dict) and "script" in job):
                    continue
                where = f"{b.where} job {name}"
                self.assertIn("before_script", job, f"{where}: no before_script getting skelpipe")
                artifacts = job.get("artifacts", {})
                self.assertEqual(artifacts.get("when"), "always",
                                 f"{where}: artifacts.when must be always, or a failed job keeps no report to download")
                junit = artifacts.get("reports", {}).get("junit")
                self.assertEqual(junit, junit_output(job["script"]),
                                 f"{where}: artifacts.reports.junit is not the file `skelpipe validate -o` writes")
                self.check_runs(where, job["script"], junit)

    def test_github_workflow(self):
        for b, doc in self.documents(job_is_github):
            for name, job in doc["jobs"].items():
                where = f"{b.where} job {name}"
                steps = job["steps"]
                names = [s.get("name") for s in steps]
                self.assertIn(SETUP_STEP, names, f"{where}: no step {SETUP_STEP!r}")
                commands = [s["run"] for s in steps if "run" in s and s.get("name") != SETUP_STEP]
                junit = junit_output([c for cmd in commands for c in command_lines(cmd)])
                self.assertIsNotNone(junit, f"{where}: no `skelpipe validate --format junit -o FILE` step")
                uploads = [s for s in steps if str(s.get("uses", "")).startswith("actions/upload-artifact@")]
                reports = [s for s in steps if re.match(r"(mikepenz/action-junit-report|dorny/test-reporter)@",
                                                        str(s.get("uses", "")))]
                self.assertTrue(uploads and reports, f"{where}: needs an upload-artifact and a JUnit report step")
                for s in uploads + reports:
                    self.assertEqual(s.get("if"), "always()", f"{where}: step {s.get('name')} must run "
                                     "when validation failed (if: always())")
                    w = s.get("with", {})
                    self.assertEqual(w.get("path", w.get("report_paths")), junit,
                                     f"{where}: step {s.get('name')} does not publish {junit}")
                self.check_runs(where, commands, junit)


# --------------------------------------------------------------------------------------------
# the cluster page: the job files shown are the shipped ones
# --------------------------------------------------------------------------------------------


class Cluster(unittest.TestCase):
    def test_shows_both_job_files_verbatim(self):
        blocks, _ = read_page(os.path.join(DOCS, "cluster.md"))
        shown = {b.file for b in blocks if b.file}
        self.assertEqual(shown, {SLURM_SCRIPT, K8S_JOB})
        self.assertTrue(any(b.slurm for b in blocks), "no ```sh slurm block (sbatch, squeue)")

    def test_slurm_blocks_are_what_the_cluster_test_runs(self):
        blocks = [b for page in pages() for b in read_page(page)[0] if b.slurm]
        self.assertTrue(blocks)
        errs = [e for b in blocks for e in slurm_block_errors(b)]
        self.assertEqual(errs, [])


# --------------------------------------------------------------------------------------------
# links and the tutorial's pictures
# --------------------------------------------------------------------------------------------


LINK = re.compile(r"\]\(([^)\s]+)\)")


class Pages(unittest.TestCase):
    def test_relative_links_resolve(self):
        errs = []
        for page in pages() + [os.path.join(SOURCE_DIR, "README.md")]:
            for n, line in enumerate(open(page, encoding="utf-8"), 1):
                for target in LINK.findall(line):
                    if re.match(r"[a-z]+:", target) or target.startswith("#"):
                        continue
                    path = os.path.join(os.path.dirname(page), target.split("#")[0])
                    if not os.path.exists(path):
                        errs.append(f"{os.path.relpath(page, SOURCE_DIR)}:{n}: link to {target}: no such file")
        self.assertEqual(errs, [])

    def test_the_readme_links_the_docs(self):
        self.assertIn("(docs/README.md)", open(os.path.join(SOURCE_DIR, "README.md"), encoding="utf-8").read())

    def test_make_images_makes_the_committed_pictures(self):
        from test_report import decode_png, CHROMIUM, INSTALL_HINT
        if CHROMIUM is None:
            self.fail(INSTALL_HINT)
        run = Runs.page("cleanup-mocap.md")
        self.assertEqual(run.failures, [], "docs/cleanup-mocap.md did not run")
        made = harness.fresh_dir(TMP, "images")
        p = subprocess.run(["bash", os.path.join(DOCS, "make-images.sh"), run.work, str(made)],
                           capture_output=True, text=True, timeout=600)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        committed = sorted(f for f in os.listdir(IMAGES) if f.endswith(".png"))
        self.assertEqual(sorted(os.listdir(made)), committed)
        total = sum(os.path.getsize(os.path.join(IMAGES, f)) for f in committed)
        self.assertLess(total, IMAGES_MAX_BYTES, f"docs/images/ holds {total} bytes")
        for f in committed:
            with self.subTest(image=f):
                a = decode_png(open(os.path.join(IMAGES, f), "rb").read())
                b = decode_png(open(os.path.join(made, f), "rb").read())
                self.assertEqual(a.shape, b.shape, f"{f}: committed {a.shape}, made {b.shape}")
                ink = float((b[..., :3].min(axis=-1) < 200).mean())
                self.assertGreater(ink, 0.01, f"{f}: the picture made is blank")
                differ = float((abs(a[..., :3].astype(int) - b[..., :3]).max(axis=-1) > 16).mean())
                self.assertLess(differ, IMAGE_DIFF_MAX, f"{f}: {differ:.2%} of the pixels differ from what "
                                "docs/make-images.sh makes now: run it and commit docs/images/")
        referenced = set()
        for page in pages():
            referenced |= {os.path.basename(t) for t in LINK.findall(open(page, encoding="utf-8").read())
                           if t.startswith("images/") and t.endswith(".png")}
        self.assertEqual(referenced, set(committed), "every picture is shown, and every one shown exists")


class Docs(unittest.TestCase):
    def test_there_are_the_four_tutorials_and_an_index(self):
        names = {os.path.basename(p) for p in pages()}
        self.assertLessEqual({"README.md", "cleanup-mocap.md", "ci-gate.md", "cluster.md", "smpl-amass.md"}, names)

    def test_the_block_rules_catch_what_they_should(self):
        """The checker itself: an unknown info string, a block without one, a wrong output line."""
        page = os.path.join(harness.fresh_dir(TMP, "rules"), "page.md")
        with open(page, "w") as f:
            f.write("x\n```bash\necho a\n```\n```\nplain\n```\n```sh\necho one; echo 'took 1.5 s'\n```\n"
                    "```text\none\ntook ... s\n```\n```text\ntwo\n```\n```sh\n")
        blocks, errors = read_page(page)
        self.assertEqual([e.split(": ")[0] for e in errors],
                         [f"{os.path.relpath(page, SOURCE_DIR)}:{n}" for n in (2, 5, 18)])
        self.assertEqual(output_mismatches("one\ntook ... s\n...\n", "one\ntook 1.5 s\n"), [])
        self.assertEqual(output_mismatches("two\n", "one\ntook 1.5 s\n"), ["two"])
        self.assertEqual(output_mismatches("one\none\n", "one\n"), ["one"])


for _name in sorted(os.path.basename(p) for p in pages()):
    setattr(Docs, "test_page_" + re.sub(r"\W", "_", os.path.splitext(_name)[0]), page_test(_name))


def main(argv):
    if os.environ.get("SKELPIPE_UPDATE_DOCS") == "1":
        update_copies()
    if argv[:1] == ["--run"]:
        page, work = os.path.abspath(argv[1]), os.path.abspath(argv[argv.index("--workdir") + 1])
        r = PageRun(page, work)
        print("\n".join(r.failures) or f"{os.path.relpath(page, SOURCE_DIR)}: every block ran, in {work}")
        return 1 if r.failures else 0
    return harness.run_module_in_tmp(sys.modules[__name__], argv, "skelpipe_docs_")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
