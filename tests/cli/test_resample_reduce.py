#!/usr/bin/python3
"""Acceptance for `skelpipe resample` and `skelpipe reduce` (issue 4), against an independent
sampler (tests/acceptance/gltf_reference.py, written from the glTF spec, not from skelpipe).

For every corpus asset:
  resample --fps 30 (.glb) and --fps 7 (.gltf): sampling the output at its own key times equals
      sampling the input there: world positions of every node to 1e-6 x skeleton height, world
      rotations to 1e-5 rad (q ~ -q), morph weights to 1e-6; the output is LINEAR, neighbouring
      rotation keys share a hemisphere, keys lie on the i / fps grid, and the last key time is
      the input's;
  reduce --tolerance-m 1e-4: the world-space error against the input, measured here at every
      key time and midpoint of the input (every node's position and three points 3 cm along its
      axes), is <= 1e-4 m; morph weights within 1e-4; no track gains keys (LINEAR input);
  figures (issue 10, item 2): the max error `reduce` prints, and the one `resample
      --measure-error` prints at 30 fps, equal an independent dense measurement of the whole clip
      (>= 1 kHz and >= 16 points per segment, just before every STEP key too) within 1% or 1e-9 m
      (or 3e-8 of the rig's size: float32 noise),
      and reduce's is <= the tolerance there (CUBICSPLINE and STEP included);
  every output: no Khronos validator error/warning code the input did not have
      (tests/tools/validate.mjs), and mesh, skin and image data decode identically.
Plus: each option broken alone is a usage error (exit 2); `keep` leaves STEP channels STEP;
`skelpipe check` accepts pipeline/batch-resample.yaml and pipeline/cleanup.yaml, and `run` of
cleanup.yaml on one asset meets the bound.

Run by ctest as `/usr/bin/python3 test_resample_reduce.py`; environment: SKELPIPE_BIN,
SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR, SKELPIPE_TOOLS_DIR. `-k TEXT` selects tests. Ends with
"N passed, M failed"; exits non-zero on any failure (a missing corpus, binary or validator too).
"""

import concurrent.futures
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "acceptance"))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "support"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402
from harness import serious_codes  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
TOOLS = os.path.abspath(os.environ.get("SKELPIPE_TOOLS_DIR")
                        or os.path.join(SOURCE_DIR, "tests", "tools"))
INVALID_ASSETS = {"UnassignedSkeleton"}  # broken on purpose: may be rejected (exit 1)
RATES = ((30, "glb"), (7, "gltf"))
MEASURED_RATE = 30  # resampled with --measure-error: its figures are checked (issue 10, item 2)
# The dense independent measurement: per segment between neighbouring key times (of input and
# output), at least DENSE_PER_SEGMENT points and at least DENSE_HZ per second, plus a point just
# before each key when the input has STEP samplers.
DENSE_PER_SEGMENT = 16
DENSE_HZ = 1000
DENSE_CHUNK = 2048  # times per reference pose call (memory: times x nodes x 4 x 4 doubles)
FIGURE_REL = 0.01   # figures equal the dense measurement within 1% ...
FIGURE_ABS = 1e-9   # ... or 1e-9 m, or FIGURE_ABS_OF_SIZE x the rig's size: float32 storage
FIGURE_ABS_OF_SIZE = 3e-8  # rounds world positions by up to ~6e-8 of their size (Fox: 121 units)
TOLERANCE_M = 1e-4
WEIGHTS_TOLERANCE = 1e-4
SHELL_M = 0.03
POS_REL = 1e-6      # of skeleton height
ROT_RAD = 1e-5
WEIGHT_ABS = 1e-6
# The bound is checked with a second implementation of the same float64 forward kinematics: it
# may round the last bits differently.
BOUND_SLACK = 1e-9
RUN_TIMEOUT = 600
TMP = tempfile.TemporaryDirectory(prefix="skelpipe_resample_reduce_")


def safe_name(s):
    return re.sub(r"\W", "_", s)


def corpus_assets():
    manifest = os.path.join(CORPUS, "manifest.json")
    with open(manifest) as f:
        m = json.load(f)
    return [(a["name"], os.path.join(CORPUS, a["name"], a["main_file"])) for a in m["assets"]]


try:
    ASSETS = corpus_assets()
    CORPUS_ERROR = None if ASSETS else "the corpus manifest lists no assets"
except Exception as e:  # reported by CorpusPresent
    ASSETS = []
    CORPUS_ERROR = f"cannot read the corpus manifest in {CORPUS}: {e}"


class Run:
    def __init__(self, argv, rc=None, stdout="", stderr="", error=None):
        self.argv, self.rc, self.stdout, self.stderr, self.error = argv, rc, stdout, stderr, error

    def describe(self):
        return (f"`{' '.join(self.argv)}` exit {self.rc}, stderr: {self.stderr.strip()[:800]!r}"
                + (f", {self.error}" if self.error else ""))

    def rejected(self):
        first = (self.stderr.strip().splitlines() or [""])[0]
        return self.rc == 1 and first.startswith("error: ")


def run(argv, cwd=None):
    if not os.path.isfile(BIN):
        return Run(argv, error=f"skelpipe executable not found: {BIN}")
    try:
        p = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=cwd)
    except subprocess.TimeoutExpired:
        return Run(argv, error=f"timed out after {RUN_TIMEOUT} s")
    except OSError as e:
        return Run(argv, error=f"cannot run: {e}")
    return Run(argv, p.returncode, p.stdout, p.stderr)


# --------------------------------------------------------------------------------------------
# the skelpipe runs, all started at once
# --------------------------------------------------------------------------------------------


class AssetRuns:
    def __init__(self, asset, path):
        self.asset, self.path = asset, path
        work = os.path.join(TMP.name, safe_name(asset))
        os.makedirs(work, exist_ok=True)
        stem = os.path.splitext(os.path.basename(path))[0]
        self.resampled = {}  # fps -> (Run, out path)
        for fps, fmt in RATES:
            d = os.path.join(work, f"fps{fps}")
            os.makedirs(d, exist_ok=True)
            out = os.path.join(d, f"{stem}.{fmt}")
            extra = ["--measure-error"] if fps == MEASURED_RATE else []
            self.resampled[fps] = (run([BIN, "resample", path, out, "--fps", str(fps)] + extra), out)
        out = os.path.join(work, f"{stem}_reduced.glb")
        self.reduced = (run([BIN, "reduce", path, out, "--tolerance-m", repr(TOLERANCE_M)]), out)
        # With CUBICSPLINE samplers, also reduced with --keep-cubic (they stay CUBICSPLINE).
        self.reduced_cubic = None
        if has_cubic_spline(path):
            out = os.path.join(work, f"{stem}_reduced_cubic.glb")
            self.reduced_cubic = (run([BIN, "reduce", path, out, "--tolerance-m", repr(TOLERANCE_M),
                                       "--keep-cubic"]), out)

    def reductions(self):
        """(run, output, keep_cubic) of each reduce run."""
        out = [(*self.reduced, False)]
        if self.reduced_cubic:
            out.append((*self.reduced_cubic, True))
        return out

    def outputs(self):
        files = [out for r, out in self.resampled.values() if r.rc == 0 and os.path.isfile(out)]
        for r, out, _ in self.reductions():
            if r.rc == 0 and os.path.isfile(out):
                files.append(out)
        return files


def has_cubic_spline(path):
    try:
        g = R.Gltf(path)
    except Exception:  # an invalid asset: its runs are checked for a clear refusal instead
        return False
    return any(s.get("interpolation") == "CUBICSPLINE"
               for a in g.json.get("animations", []) for s in a.get("samplers", []))


_pool = concurrent.futures.ThreadPoolExecutor(max_workers=max(2, min(8, os.cpu_count() or 2)))
_futures = {}
_lock = threading.Lock()
SELECTED = set()


def asset_runs(asset, path):
    with _lock:
        if asset not in _futures:
            _futures[asset] = _pool.submit(AssetRuns, asset, path)
    return _futures[asset].result()


_validation = None


def validation():
    """{abs path: report} for every input and output, one validator run (cached)."""
    global _validation
    with _lock:
        if isinstance(_validation, Exception):
            raise _validation
        if _validation is not None:
            return _validation
    files = []
    for asset, path in ASSETS:
        if not os.path.isfile(path):
            continue
        if SELECTED and not any(safe_name(asset) in t for t in SELECTED):
            continue
        files.append(path)
        files += asset_runs(asset, path).outputs()
    try:
        result = harness.run_validator(files, TOOLS)
    except Exception as e:
        result = RuntimeError(str(e))
    with _lock:
        _validation = result
    if isinstance(result, Exception):
        raise result
    return result


# --------------------------------------------------------------------------------------------
# measurements with the independent reference
# --------------------------------------------------------------------------------------------


def height(g):
    hs = [g.skeleton_height(i) for i in range(len(g.skins))]
    return max(hs) if hs else 1.0


def node_channels(g, ai):
    """{(node, path): sampler JSON} of the plain (non-pointer) node channels of animation ai."""
    out = {}
    for ch in g.channels(ai, pointer=False):
        if ch.node is not None and ch.path in ("translation", "rotation", "scale", "weights"):
            out[(ch.node, ch.path)] = ch.sampler
    return out


def sample_weights(g, sampler, times):
    keys = g.accessor(sampler["input"])[:, 0]
    vals = g.accessor(sampler["output"])
    interp = sampler.get("interpolation", "LINEAR")
    m = keys.shape[0]
    per_key = vals.shape[0] // (3 * m if interp == "CUBICSPLINE" else m)
    v = vals.reshape(-1, per_key)
    return R.sample_sampler(keys, v, interp, times, rotation=False)


def world(g, ai, times):
    return g.pose(ai, times, list(range(len(g.nodes))), pointer=False)


def shell_error(pa, pb):
    """Per (time) largest distance between the node's 4 points in two poses."""
    wa, wb = pa["world_matrix"], pb["world_matrix"]
    err = np.linalg.norm(wa[:, :3, 3] - wb[:, :3, 3], axis=-1)
    for k in range(3):
        def point(w):
            axis = w[:, :3, k]
            n = np.linalg.norm(axis, axis=-1, keepdims=True)
            return w[:, :3, 3] + np.where(n > 0, axis * (SHELL_M / np.where(n > 0, n, 1)), 0.0)
        err = np.maximum(err, np.linalg.norm(point(wa) - point(wb), axis=-1))
    return err


def dense_times(gin, gout, ai):
    """The independent dense measurement's times for animation ai of input and output."""
    keys = np.unique(np.concatenate([gin.key_times(ai, "plain"), gout.key_times(ai, "plain")]))
    if keys.shape[0] < 2:
        return keys
    step = any(s.get("interpolation") == "STEP" for s in gin.json["animations"][ai]["samplers"])
    parts = [keys]
    for a, b in zip(keys[:-1], keys[1:]):
        n = max(DENSE_PER_SEGMENT, int(np.ceil((b - a) * DENSE_HZ)))
        parts.append(a + (b - a) * np.arange(1, n) / n)
        if step:
            parts.append(np.array([b - 1e-6 * (b - a)]))
    return np.unique(np.concatenate(parts))


def dense_error(gin, gout, ai):
    """(max world error over every node and dense time, its time) of output against input."""
    times = dense_times(gin, gout, ai)
    worst, at = 0.0, None
    for i in range(0, times.shape[0], DENSE_CHUNK):
        t = times[i:i + DENSE_CHUNK]
        pin, pout = world(gin, ai, t), world(gout, ai, t)
        for n in pin:
            e = shell_error(pin[n], pout[n])
            if e.max() > worst:
                worst, at = float(e.max()), float(t[int(e.argmax())])
    return worst, at, times


def printed_errors(stdout):
    """{animation index: max error} from a reduce or resample summary."""
    return {int(m.group(1)): float(m.group(2))
            for m in re.finditer(r"^animations\[(\d+)\] .*?max error ([0-9.e+-]+) m", stdout, re.M)}


def figure_errors(gin, gout, printed, label):
    """The printed figure of each animation against the dense measurement."""
    errs = []
    for ai in range(len(gin.animations)):
        if not node_channels(gin, ai):
            continue
        truth, at, _ = dense_error(gin, gout, ai)
        if ai not in printed:
            errs.append(f"{label}: animation {ai}: no max error printed")
            continue
        slack = max(FIGURE_ABS, FIGURE_ABS_OF_SIZE * height(gin), FIGURE_REL * truth)
        if abs(printed[ai] - truth) > slack:
            errs.append(f"{label}: animation {ai}: printed max error {printed[ai]:.6g} m, the dense "
                        f"measurement {truth:.6g} m (at t={at!r})")
    return errs


def compare_data(gin, gout):
    """Mesh, skin and image data of two documents: the list of differences."""
    errs = []
    a_items, b_items = R.data_accessors(gin), R.data_accessors(gout)
    if set(a_items) != set(b_items):
        errs.append(f"data accessors differ: {sorted(set(a_items) ^ set(b_items))[:5]}")
    for p in sorted(set(a_items) & set(b_items)):
        acc_a = gin.json["accessors"][a_items[p]]
        acc_b = gout.json["accessors"][b_items[p]]
        for k in ("type", "componentType", "count", "normalized"):
            if acc_a.get(k) != acc_b.get(k):
                errs.append(f"{p}: accessor {k} {acc_a.get(k)!r} became {acc_b.get(k)!r}")
        ra, rb = gin.accessor_raw(a_items[p]), gout.accessor_raw(b_items[p])
        if ra.dtype != rb.dtype or ra.shape != rb.shape or ra.tobytes() != rb.tobytes():
            errs.append(f"{p}: stored values differ")
    ia, ib = gin.json.get("images", []), gout.json.get("images", [])
    if len(ia) != len(ib):
        errs.append(f"{len(ia)} images became {len(ib)}")
    for i in range(min(len(ia), len(ib))):
        if gin.image_bytes(i) != gout.image_bytes(i):
            errs.append(f"/images/{i}: bytes differ")
    # Accessor indices may be renumbered (animation accessors are rewritten); everything else of
    # these is copied as it was.
    for key in ("nodes", "materials", "textures", "samplers", "scenes", "cameras", "extensionsUsed"):
        if gin.json.get(key) != gout.json.get(key):
            errs.append(f"/{key} changed")
    return errs


# --------------------------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------------------------


class CorpusPresent(unittest.TestCase):
    def test_corpus_present(self):
        self.assertIsNone(CORPUS_ERROR, CORPUS_ERROR)
        missing = [p for _, p in ASSETS if not os.path.isfile(p)]
        self.assertFalse(missing, f"corpus files missing: {missing}")

    def test_executable_present(self):
        self.assertTrue(os.path.isfile(BIN) and os.access(BIN, os.X_OK),
                        f"skelpipe executable not found: {BIN}")

    def test_validator_present(self):
        try:
            validation()
        except RuntimeError as e:
            self.fail(str(e))


class PerAsset(unittest.TestCase):
    maxDiff = None

    def runs_or_skip_invalid(self, asset, path, r):
        if r.rc != 0:
            if asset in INVALID_ASSETS and r.rejected():
                return False
            self.fail(f"{asset}: {r.describe()}")
        return True

    def check_resample(self, asset, path):
        runs = asset_runs(asset, path)
        gin = None
        errs = []
        for fps, (r, out) in runs.resampled.items():
            if not self.runs_or_skip_invalid(asset, path, r):
                continue
            gin = gin or R.Gltf(path)
            gout = R.Gltf(out)
            h = height(gin)
            if len(gin.animations) != len(gout.animations):
                errs.append(f"fps {fps}: {len(gin.animations)} animations became "
                            f"{len(gout.animations)}")
                continue
            for ai in range(len(gin.animations)):
                cin, cout = node_channels(gin, ai), node_channels(gout, ai)
                if set(cin) != set(cout):
                    errs.append(f"fps {fps}: animation {ai}: channels {sorted(cin)} became "
                                f"{sorted(cout)}")
                    continue
                if not cin:
                    continue
                times = gout.key_times(ai, "plain")
                end_in = gin.key_times(ai, "plain").max()
                if times.max() != end_in:
                    errs.append(f"fps {fps}: animation {ai}: last key {times.max()!r}, input "
                                f"ends at {end_in!r}")
                pin, pout = world(gin, ai, times), world(gout, ai, times)
                for n in pin:
                    dp = np.linalg.norm(pin[n]["world_position"] - pout[n]["world_position"],
                                        axis=-1)
                    dr = R.qangle(pin[n]["world_rotation"], pout[n]["world_rotation"])
                    if dp.max() > POS_REL * h:
                        i = int(dp.argmax())
                        errs.append(f"fps {fps}: animation {ai} node {n}: world position off by "
                                    f"{dp[i]:.3g} m (> {POS_REL} x height {h:.3g}) at "
                                    f"t={times[i]!r}")
                    if dr.max() > ROT_RAD:
                        i = int(dr.argmax())
                        errs.append(f"fps {fps}: animation {ai} node {n}: world rotation off by "
                                    f"{dr[i]:.3g} rad at t={times[i]!r}")
                for (n, p), s_out in cout.items():
                    s_in = cin[(n, p)]
                    keys = gout.accessor(s_out["input"])[:, 0]
                    resampled = keys.shape[0] > 1
                    if resampled and s_out.get("interpolation", "LINEAR") != "LINEAR":
                        errs.append(f"fps {fps}: animation {ai} node {n} {p}: output "
                                    f"interpolation {s_out.get('interpolation')}")
                    if resampled:
                        grid = (np.arange(keys.shape[0] - 1) / fps).astype(np.float32)
                        if not np.allclose(keys[:-1], grid, rtol=0, atol=1e-6):
                            errs.append(f"fps {fps}: animation {ai} node {n} {p}: keys are not "
                                        f"on the i/{fps} grid: {keys[:4]}...")
                    if p == "rotation" and resampled:
                        q = gout.accessor(s_out["output"])
                        d = np.sum(q[:-1] * q[1:], axis=-1)
                        if d.min() < -1e-6:
                            errs.append(f"fps {fps}: animation {ai} node {n}: neighbouring "
                                        f"rotation keys in opposite hemispheres (dot "
                                        f"{d.min():.3g} at key {int(d.argmin())})")
                    if p == "weights":
                        wi, wo = sample_weights(gin, s_in, times), sample_weights(gout, s_out, times)
                        d = np.abs(wi - wo).max()
                        if d > WEIGHT_ABS:
                            errs.append(f"fps {fps}: animation {ai} node {n}: weights off by {d:.3g}")
            errs += [f"fps {fps}: {e}" for e in compare_data(gin, gout)]
            if fps == MEASURED_RATE:
                errs += figure_errors(gin, gout, printed_errors(r.stdout), f"fps {fps}")
        if errs:
            self.fail(f"\n{asset}:\n  " + "\n  ".join(errs[:20]))

    def check_reduce(self, asset, path):
        errs = []
        for r, out, keep_cubic in asset_runs(asset, path).reductions():
            if not self.runs_or_skip_invalid(asset, path, r):
                return
            flag = " (--keep-cubic)" if keep_cubic else ""
            errs += [e + flag for e in self.reduce_errors(path, out, keep_cubic)]
            errs += figure_errors(R.Gltf(path), R.Gltf(out), printed_errors(r.stdout),
                                  "reduce" + flag)
        if errs:
            self.fail(f"\n{asset}:\n  " + "\n  ".join(errs[:20]))

    def reduce_errors(self, path, out, keep_cubic):
        gin, gout = R.Gltf(path), R.Gltf(out)
        errs = []
        for ai in range(len(gin.animations)):
            cin, cout = node_channels(gin, ai), node_channels(gout, ai)
            if not set(cout) <= set(cin):
                errs.append(f"animation {ai}: new channels {sorted(set(cout) - set(cin))}")
                continue
            if not cin:
                continue
            keys = gin.key_times(ai, "plain")
            worst, at, times = dense_error(gin, gout, ai)
            if worst > TOLERANCE_M * (1 + BOUND_SLACK):
                errs.append(f"animation {ai}: world error {worst:.6g} m > {TOLERANCE_M} at "
                            f"t={at!r} (dense measurement)")
            if gout.key_times(ai, "plain").max() != keys.max():
                errs.append(f"animation {ai}: last key {gout.key_times(ai, 'plain').max()!r}, "
                            f"input ends at {keys.max()!r}")
            for (n, p), s_out in cout.items():
                s_in = cin[(n, p)]
                kin = gin.json["accessors"][s_in["input"]]["count"]
                kout = gout.json["accessors"][s_out["input"]]["count"]
                cubic_in = s_in.get("interpolation", "LINEAR") == "CUBICSPLINE"
                if (not cubic_in or keep_cubic) and kout > kin:
                    errs.append(f"animation {ai} node {n} {p}: {kin} keys became {kout}")
                # One key left (a constant) is LINEAR: glTF wants 2+ keys of a CUBICSPLINE.
                if (cubic_in and keep_cubic and kout > 1
                        and s_out.get("interpolation") != "CUBICSPLINE"):
                    errs.append(f"animation {ai} node {n} {p}: CUBICSPLINE became "
                                f"{s_out.get('interpolation', 'LINEAR')}")
                if p == "weights":
                    d = np.abs(sample_weights(gin, s_in, times) - sample_weights(gout, s_out, times))
                    if d.max() > WEIGHTS_TOLERANCE * (1 + BOUND_SLACK):
                        errs.append(f"animation {ai} node {n}: weights off by {d.max():.3g}")
        return errs + compare_data(gin, gout)

    def check_validator(self, asset, path):
        runs = asset_runs(asset, path)
        try:
            v = validation()
        except RuntimeError as e:
            self.fail(str(e))
        rin = v[os.path.abspath(path)]
        errs = []
        for out in runs.outputs():
            rout = v[os.path.abspath(out)]
            if "fatal" in rout:
                errs.append(f"{out}: the validator cannot read it: {rout['fatal']}")
                continue
            new = sorted(serious_codes(rout) - serious_codes(rin))
            if new:
                msgs = [m for m in rout.get("messages", []) if m["code"] in new][:3]
                errs.append(f"{os.path.basename(os.path.dirname(out))}/{os.path.basename(out)}: "
                            f"new validator codes {new}: " + "; ".join(
                                f"{m['code']} at {m.get('pointer')}: {m['message']}" for m in msgs))
        if errs:
            self.fail(f"\n{asset}:\n  " + "\n  ".join(errs))


def _add_asset_tests():
    for asset, path in ASSETS:
        for kind in ("resample", "reduce", "validator"):
            def test(self, asset=asset, path=path, kind=kind):
                getattr(self, f"check_{kind}")(asset, path)
            setattr(PerAsset, f"test_{kind}_{safe_name(asset)}", test)


_add_asset_tests()


def fixture(name):
    return os.path.join(SOURCE_DIR, "fixtures", name)


def corpus(asset):
    for a, p in ASSETS:
        if a == asset:
            return p
    raise unittest.SkipTest(f"{asset} not in the corpus")  # CorpusPresent reports the cause


class Options(unittest.TestCase):
    """Each option broken alone: exit 2, one `error:` line naming the option."""

    def expect_usage_error(self, verb, flags, mention):
        out = os.path.join(TMP.name, f"options_{verb}.glb")
        r = run([BIN, verb, fixture("two_bone_arm.gltf"), out] + flags)
        self.assertEqual(r.rc, 2, r.describe())
        self.assertIn(mention, r.stderr, r.describe())
        self.assertFalse(os.path.exists(out), f"{flags}: wrote {out} despite the error")

    def test_resample_rejects_zero_fps(self):
        self.expect_usage_error("resample", ["--fps", "0"], "fps")

    def test_resample_rejects_negative_fps(self):
        self.expect_usage_error("resample", ["--fps", "-30"], "fps")

    def test_resample_rejects_non_number_fps(self):
        self.expect_usage_error("resample", ["--fps", "thirty"], "fps")

    def test_resample_rejects_absurd_fps(self):
        self.expect_usage_error("resample", ["--fps", "1e6"], "fps")

    def test_resample_rejects_unsorted_times(self):
        self.expect_usage_error("resample", ["--times", "0,0.5,0.25"], "times")

    def test_resample_rejects_negative_times(self):
        self.expect_usage_error("resample", ["--times", "-1,0.5"], "times")

    def test_resample_rejects_fps_with_times(self):
        self.expect_usage_error("resample", ["--fps", "30", "--times", "0,0.5"], "times")

    def test_resample_rejects_negative_start(self):
        self.expect_usage_error("resample", ["--start", "-0.5"], "start")

    def test_resample_rejects_end_before_start(self):
        self.expect_usage_error("resample", ["--start", "0.5", "--end", "0.25"], "end")

    def test_resample_rejects_unknown_interpolation(self):
        self.expect_usage_error("resample", ["--interpolation", "cubic"], "interpolation")

    def test_resample_rejects_unknown_flag(self):
        self.expect_usage_error("resample", ["--fsp", "30"], "fsp")

    def test_reduce_rejects_zero_tolerance(self):
        self.expect_usage_error("reduce", ["--tolerance-m", "0"], "--tolerance-m")

    def test_reduce_rejects_negative_tolerance(self):
        self.expect_usage_error("reduce", ["--tolerance-m", "-1e-4"], "--tolerance-m")

    def test_reduce_rejects_negative_shell(self):
        self.expect_usage_error("reduce", ["--shell-m", "-0.03"], "--shell-m")

    def test_reduce_rejects_negative_max_gap(self):
        self.expect_usage_error("reduce", ["--max-gap-s", "-1"], "--max-gap-s")

    def test_reduce_rejects_zero_weights_tolerance(self):
        self.expect_usage_error("reduce", ["--weights-tolerance", "0"], "--weights-tolerance")

    def test_unknown_animation_is_a_data_error(self):
        out = os.path.join(TMP.name, "unknown_animation.glb")
        for verb in ("resample", "reduce"):
            r = run([BIN, verb, fixture("two_bone_arm.gltf"), out, "--animations", "nope"])
            self.assertEqual(r.rc, 1, r.describe())
            self.assertIn("nope", r.stderr, r.describe())

    def test_output_may_not_be_the_input(self):
        for verb in ("resample", "reduce"):
            r = run([BIN, verb, fixture("two_bone_arm.gltf"), fixture("two_bone_arm.gltf")])
            self.assertEqual(r.rc, 2, r.describe())


class Behaviour(unittest.TestCase):
    def test_keep_leaves_step_channels_step(self):
        src = fixture("step.gltf")
        for mode, expected in (("keep", "STEP"), ("linear", "LINEAR")):
            out = os.path.join(TMP.name, f"step_{mode}.glb")
            r = run([BIN, "resample", src, out, "--fps", "10", "--interpolation", mode])
            self.assertEqual(r.rc, 0, r.describe())
            gin, gout = R.Gltf(src), R.Gltf(out)
            for ai in range(len(gin.animations)):
                cin, cout = node_channels(gin, ai), node_channels(gout, ai)
                for key, s in cin.items():
                    if (s.get("interpolation") == "STEP"
                            and gin.json["accessors"][s["input"]]["count"] > 1):
                        self.assertEqual(cout[key].get("interpolation", "LINEAR"), expected,
                                         f"{mode}: {key}")

    def test_times_and_range(self):
        src = fixture("two_bone_arm.gltf")
        out = os.path.join(TMP.name, "arm_times.glb")
        g = R.Gltf(src)
        end = float(g.key_times(0, "plain").max())
        r = run([BIN, "resample", src, out, "--times", f"0,{end / 3},{end / 2}"])
        self.assertEqual(r.rc, 0, r.describe())
        keys = R.Gltf(out).key_times(0, "plain")
        expected = np.array([0, end / 3, end / 2, end], dtype=np.float32).astype(np.float64)
        np.testing.assert_array_equal(keys, expected)

    def test_keep_cubic_keeps_fewer_keys_than_flattening(self):
        src = corpus("PAB_Walk_CubicSpline")
        keys = {}
        for flags in ((), ("--keep-cubic",)):
            out = os.path.join(TMP.name, f"pab_cubic{len(flags)}.glb")
            r = run([BIN, "reduce", src, out, "--tolerance-m", repr(TOLERANCE_M), *flags])
            self.assertEqual(r.rc, 0, r.describe())
            g = R.Gltf(out)
            keys[flags] = sum(g.json["accessors"][s["input"]]["count"]
                              for a in g.json["animations"] for s in a["samplers"])
            kinds = {s.get("interpolation", "LINEAR")
                     for a in g.json["animations"] for s in a["samplers"]
                     if g.json["accessors"][s["input"]]["count"] > 1}
            self.assertEqual(kinds, {"CUBICSPLINE"} if flags else {"LINEAR"}, flags)
        # The bound of both is check_reduce's; here, what keeping the curve buys.
        self.assertLess(keys[("--keep-cubic",)], 0.6 * keys[()], keys)

    def test_reduce_reports_figures(self):
        out = os.path.join(TMP.name, "arm_reduced.glb")
        r = run([BIN, "reduce", fixture("two_bone_arm.gltf"), out, "--tolerance-m", "1e-3"])
        self.assertEqual(r.rc, 0, r.describe())
        self.assertRegex(r.stdout, r"keys \(.*%\), max error [0-9.e+-]+ m \([0-9.e+-]+ of height")


class Pipelines(unittest.TestCase):
    def test_pipelines_check(self):
        for name in ("batch-resample.yaml", "cleanup.yaml"):
            r = run([BIN, "check", os.path.join(SOURCE_DIR, "pipeline", name)])
            self.assertEqual(r.rc, 0, r.describe())

    def test_cleanup_meets_the_bound(self):
        src = corpus("Fox")
        work = os.path.join(TMP.name, "cleanup")
        os.makedirs(work, exist_ok=True)
        r = run([BIN, "run", os.path.join(SOURCE_DIR, "pipeline", "cleanup.yaml"), "--input", src,
                 "--output", os.path.join(work, "{stem}.glb"), "-q", "--force"])
        self.assertEqual(r.rc, 0, r.describe())
        self.assertTrue(os.path.isfile(os.path.join(work, "Fox.glb")))


def main():
    argv = sys.argv[1:]
    patterns = []
    while "-k" in argv:
        i = argv.index("-k")
        patterns.append(argv[i + 1])
        del argv[i:i + 2]
    loader = unittest.TestLoader()
    suite = unittest.TestSuite()
    for case in (CorpusPresent, PerAsset, Options, Behaviour, Pipelines):
        for t in loader.loadTestsFromTestCase(case):
            if not patterns or any(p in t.id() for p in patterns):
                suite.addTest(t)
                SELECTED.add(t.id())
    # Start every selected asset's runs now, largest files first, so they overlap.
    todo = [(a, p) for a, p in ASSETS if os.path.isfile(p)
            and (not patterns or any(safe_name(a) in t for t in SELECTED))]
    todo.sort(key=lambda ap: -os.path.getsize(ap[1]))
    for a, p in todo:
        with _lock:
            if a not in _futures:
                _futures[a] = _pool.submit(AssetRuns, a, p)
    if not patterns:
        SELECTED.clear()
    result = unittest.TextTestRunner(verbosity=1).run(suite)
    passed, failed = harness.tally(result)
    harness.print_summary(passed, failed)
    _pool.shutdown(wait=False)
    return 1 if failed or result.testsRun == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
