#!/usr/bin/python3
"""Acceptance: `skelpipe sample` against the independent reference in gltf_reference.py.

For every asset of the corpus with animations: `skelpipe sample FILE --animation all --keys`
(and, for skinned assets, `--fps 30`, `--fps 7` and `--times ...` with times outside the key range)
must give
  - the sample times: every key time of the animation (union over its channels' inputs) plus the
    midpoints between consecutive ones (--keys); i/N for i = 0..floor(duration*N) plus the end when
    it is not on the grid, duration = the animation's last key time (--fps); the given times
    (--times); to 1e-6 s;
  - per skin joint and time, world_position and local_translation to 1e-5 x skeleton height
    (diagonal of the bounding box of the skin's joints in the rest pose; 1 if zero),
    world_rotation and local_rotation to 1e-5 rad (q ~ -q), local_scale to 1e-6 (relative to
    max(1, |s|)), rotations unit to 1e-4; in the --keys runs (with --world-matrix) also
    world_matrix, column-major, to 1e-6 (translation column x skeleton height, the rest
    relative to max(1, |entry|)); without the flag no world_matrix;
  - for a file without skins: one `warning: ... no skins ...` line, and the same series for the
    nodes the animations target (top-level and per-animation "nodes"), in node order.
The ReferenceSelfTest cases check the reference itself against hand-derived values and scipy.

Run by ctest as `/usr/bin/python3 test_sample_vs_reference.py`; environment: SKELPIPE_BIN,
SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR. Ends with the line "N passed, M failed".
"""

import base64
import concurrent.futures
import json
import math
import os
import re
import struct
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "support"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402

SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.environ.get("SKELPIPE_CORPUS_DIR") or os.path.join(SOURCE_DIR, "..", "shared",
                                                                "corpus")
CORPUS = os.path.abspath(CORPUS)

POS_TOL = 1e-5        # x skeleton height
ROT_TOL = 1e-5        # radians
SCALE_TOL = 1e-6      # x max(1, |s|)
UNIT_TOL = 1e-4       # | |q| - 1 |
TIME_TOL = 1e-6       # seconds
# What an animation's time range is. "zero" (the wording, the default): the clip runs
# from 0 to its last key time; duration = last key time; --fps N gives i/N for
# i = 0..floor(duration*N) plus the end when it is not on the grid. "start" (skelpipe's --help):
# the clip runs from its first to its last key time; duration = last - first; --fps gives
# start + i/N up to the end, plus the end. In both, an end within TIME_TOL of the grid is on it.
CLIP_CONVENTION = os.environ.get("SKELPIPE_CLIP_CONVENTION", "zero")
DURATION_MEANING = {"zero": "the last key time", "start": "last minus first key time"}
if CLIP_CONVENTION not in DURATION_MEANING:
    raise SystemExit(f"SKELPIPE_CLIP_CONVENTION must be zero or start, not {CLIP_CONVENTION!r}")
FPS_VALUES = (30, 7)
MAX_LINES = 12        # detail lines per failure message
RUN_TIMEOUT = 300

FIELDS = ("world_position", "world_rotation", "local_rotation", "local_translation",
          "local_scale")
WIDTH = {"world_position": 3, "world_rotation": 4, "local_rotation": 4, "local_translation": 3,
         "local_scale": 3, "world_matrix": 16}
# Runs with --world-matrix (the --keys runs) must also give world_matrix: the reference's world
# matrix, 16 numbers column-major; its translation column to POS_TOL x skeleton height, the other
# entries to MATRIX_TOL x max(1, |entry|). Runs without it must not have the field (opt-in).
MATRIX_TOL = 1e-6

# --------------------------------------------------------------------------------------------
# corpus
# --------------------------------------------------------------------------------------------


def corpus_assets():
    """[(name, path)] of the corpus' main files, or raises with a clear message."""
    manifest = os.path.join(CORPUS, "manifest.json")
    if not os.path.isfile(manifest):
        raise RuntimeError(f"corpus manifest not found: {manifest} (SKELPIPE_CORPUS_DIR={CORPUS})")
    with open(manifest) as f:
        m = json.load(f)
    out = []
    for a in m["assets"]:
        p = os.path.join(CORPUS, a["name"], a["main_file"])
        out.append((a["name"], p))
    if not out:
        raise RuntimeError(f"corpus manifest {manifest} lists no assets")
    return out


try:
    ASSETS = corpus_assets()
    CORPUS_ERROR = None
except Exception as e:  # reported as a failing test, never a skip
    ASSETS = []
    CORPUS_ERROR = str(e)

INVALID_ASSETS = {"UnassignedSkeleton"}  # deliberately broken: skelpipe may reject it


def safe_name(s):
    return re.sub(r"\W", "_", s)


_docs = {}


def gltf(path):
    if path not in _docs:
        _docs[path] = R.Gltf(path)
    return _docs[path]


# --------------------------------------------------------------------------------------------
# running skelpipe (all runs start in parallel when the module is set up)
# --------------------------------------------------------------------------------------------

SELECTED = set()  # ids of the tests being run (filled by main)
TMP = tempfile.TemporaryDirectory(prefix="skelpipe_sample_")
_pool = concurrent.futures.ThreadPoolExecutor(max_workers=max(2, min(8, os.cpu_count() or 2)))
_runs = {}


class Run:
    def __init__(self, argv, rc, stdout, stderr, doc, seconds, error=None):
        self.argv, self.rc, self.stdout, self.stderr = argv, rc, stdout, stderr
        self.doc, self.seconds, self.error = doc, seconds, error

    def describe(self):
        return (f"`{' '.join(self.argv)}` exit {self.rc}, stderr: {self.stderr.strip()[:800]!r}"
                + (f", {self.error}" if self.error else ""))


def _run_sample(key, args):
    out = os.path.join(TMP.name, safe_name("_".join(key)) + ".json")
    argv = [BIN, "sample"] + args + ["--out", out]
    t0 = time.time()
    if not os.path.isfile(BIN):
        return Run(argv, None, "", "", None, 0.0, f"skelpipe executable not found: {BIN}")
    try:
        p = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT)
    except subprocess.TimeoutExpired:
        return Run(argv, None, "", "", None, time.time() - t0, f"timed out after {RUN_TIMEOUT} s")
    except OSError as e:
        return Run(argv, None, "", "", None, time.time() - t0, f"cannot run skelpipe: {e}")
    doc, err = None, None
    if p.returncode == 0:
        try:
            with open(out) as f:
                doc = json.load(f)
        except Exception as e:
            err = f"cannot read the output JSON {out}: {e}"
        try:
            os.remove(out)
        except OSError:
            pass
    return Run(argv, p.returncode, p.stdout, p.stderr, doc, time.time() - t0, err)


def sample_run(key, args):
    if key not in _runs:
        _runs[key] = _pool.submit(_run_sample, key, args)
    return _runs[key]


# --------------------------------------------------------------------------------------------
# checking one animation entry
# --------------------------------------------------------------------------------------------


def node_label(g, n):
    name = g.nodes[n].get("name")
    return f"node {n} '{name}'" if name is not None else f"node {n}"


def anim_label(g, ai):
    name = g.animations[ai].get("name")
    return f"animation {ai} '{name}'" if name is not None else f"animation {ai}"


def interpretations(g, ai):
    """(label, key-time set, apply KHR_animation_pointer node channels). An animation with
    KHR_animation_pointer channels (an extension skelpipe is not required to implement) may
    match any of them; every other animation only the first."""
    has_pointer = any(ch.pointer is not None for ch in g.channels(ai))
    first = [("glTF", "all", True)]
    if not has_pointer:
        return first
    return [("KHR_animation_pointer applied", "all", True),
            ("pointer channels ignored, times from every channel", "all", False),
            ("pointer channels ignored, times from non-pointer channels", "plain", False),
            ("node pointers applied, times from node channels", "nodes", True)]


def clip_range(keys):
    """(clip start, clip end, duration) of an animation with the given key times, per
    CLIP_CONVENTION."""
    if not keys.size:
        return 0.0, 0.0, 0.0
    first, last = float(keys.min()), float(keys.max())
    if CLIP_CONVENTION == "start":
        return first, last, last - first
    return 0.0, last, last


def expected_times(g, ai, which, mode, given=None):
    """(duration, [alternatives of the expected times]) of one animation."""
    keys = g.key_times(ai, which)
    start, end, duration = clip_range(keys)
    if mode == "keys":
        return duration, [R.keys_with_midpoints(keys)]
    if mode.startswith("fps"):
        return duration, [start + R.fps_times(end - start, float(mode[3:]))]
    given = np.asarray(given, dtype=np.float64)
    # reported as requested, or clamped to the clip (skelpipe's --help says "clamped to the clip")
    return duration, [given, np.clip(given, start, end)]


def compare_times(got, exp, increasing):
    """None if equal to TIME_TOL, else a description. increasing: the times must also increase
    by more than TIME_TOL from one to the next."""
    got = np.asarray(got, dtype=np.float64)
    if increasing and got.ndim == 1 and got.size >= 2:
        close = np.nonzero(np.diff(got) < TIME_TOL)[0]
        if close.size:
            i = int(close[0])
            return (f"times {i} and {i + 1} are {got[i]!r} and {got[i + 1]!r}: not increasing "
                    f"by more than {TIME_TOL:g} s ({close.size} such pairs; e.g. a grid point "
                    f"and the clip end that lies within {TIME_TOL:g} s of it)")
    if got.shape != exp.shape:
        extra = ""
        if got.size and exp.size:
            n = min(got.size, exp.size)
            d = np.nonzero(np.abs(got[:n] - exp[:n]) > TIME_TOL)[0]
            if d.size:
                i = int(d[0])
                extra = (f"; first difference at index {i}: got {got[i]!r}, expected {exp[i]!r}"
                         f" (neighbours expected {exp[max(0, i - 2):i + 3].tolist()})")
        return (f"{got.size} times, expected {exp.size} (got first/last "
                f"{got[:3].tolist()}...{got[-3:].tolist()}, expected {exp[:3].tolist()}..."
                f"{exp[-3:].tolist()}){extra}")
    if got.size == 0:
        return None
    d = np.abs(got - exp)
    if d.max() > TIME_TOL:
        i = int(np.argmax(d > TIME_TOL))
        return (f"time {i} is {got[i]!r}, expected {exp[i]!r} "
                f"({int((d > TIME_TOL).sum())} of {got.size} differ)")
    return None


def animated_nodes(g):
    """The nodes `sample` reports for a file without skins (README): those a channel of any
    animation targets (translation, rotation, scale, weights; KHR_animation_pointer channels not
    counted), in node order."""
    nodes = set()
    for ai in range(len(g.animations)):
        for ch in g.channels(ai, pointer=False):
            if ch.node is not None and ch.path in ("translation", "rotation", "scale", "weights"):
                nodes.add(ch.node)
    return sorted(nodes)


def matrix_error(got, ref_wm, height):
    """Per time: the largest error of a column-major world matrix against the reference's (N,4,4)
    ones, translation entries over `height`, the others relative to max(1, |entry|)."""
    ref = np.transpose(ref_wm, (0, 2, 1)).reshape(-1, 16)  # column-major
    scale = np.maximum(1.0, np.abs(ref))
    scale[:, 12:15] = height
    return np.max(np.abs(got - ref) / scale, axis=1)


def check_poses(asset, g, ai, got_anim, times, pointer, world_matrix=False):
    """List of failure lines for the joint values (or, in a file without skins, the animated
    nodes' values) of one animation entry."""
    errs = []
    lab = f"{asset} {anim_label(g, ai)}"
    skins = got_anim.get("skins")
    if not isinstance(skins, list) or len(skins) != len(g.skins):
        return [f"{lab}: 'skins' has {len(skins) if isinstance(skins, list) else skins!r} "
                f"entries, the file has {len(g.skins)} skins"]
    groups = [(f"skin {si}", skin["joints"], skins[si].get("joints") if isinstance(skins[si], dict)
               else None, g.skeleton_height(si)) for si, skin in enumerate(g.skins)]
    if not g.skins:
        nodes = animated_nodes(g)
        groups = [("nodes", nodes, got_anim.get("nodes"), 1.0)]
    nt = times.shape[0]
    fields = FIELDS + (("world_matrix",) if world_matrix else ())
    for si, joints, gj, height in groups:
        if not isinstance(gj, list) or len(gj) != len(joints):
            errs.append(f"{lab} {si}: {len(gj) if isinstance(gj, list) else gj!r} entries, "
                        f"expected {len(joints)}")
            continue
        if not world_matrix:
            having = [k for k in range(len(gj)) if isinstance(gj[k], dict) and "world_matrix" in gj[k]]
            if having:
                errs.append(f"{lab} {si}: world_matrix given without --world-matrix "
                            f"({len(having)} entries)")
        ref = g.pose(ai, times, joints, pointer=pointer)
        for field in fields:
            bad = []  # (err, joint position, time index, got, ref)
            nbad = 0
            for k, node in enumerate(joints):
                arr = gj[k].get(field) if isinstance(gj[k], dict) else None
                try:
                    got = np.asarray(arr, dtype=np.float64)
                except (TypeError, ValueError):
                    got = None
                if got is None or got.shape != (nt, WIDTH[field]):
                    errs.append(f"{lab} {si} entry {k} ({node_label(g, node)}): {field} has "
                                f"shape {None if got is None else got.shape}, expected "
                                f"({nt}, {WIDTH[field]})")
                    continue
                r = np.asarray(ref[node][field], dtype=np.float64)
                if field == "world_matrix":
                    err = matrix_error(got, r, height)
                    tol = MATRIX_TOL
                elif field in ("world_rotation", "local_rotation"):
                    err = R.qangle(got, r)
                    tol = ROT_TOL
                    norm_bad = np.abs(np.linalg.norm(got, axis=1) - 1.0) > UNIT_TOL
                    if norm_bad.any():
                        i = int(np.argmax(norm_bad))
                        errs.append(f"{lab} {si} entry {k} ({node_label(g, node)}) "
                                    f"t={times[i]:.9g}: {field} {got[i].tolist()} is not a unit "
                                    f"quaternion (|q| = {np.linalg.norm(got[i]):.9g}; "
                                    f"{int(norm_bad.sum())} times)")
                elif field == "local_scale":
                    err = np.max(np.abs(got - r) / np.maximum(1.0, np.abs(r)), axis=1)
                    tol = SCALE_TOL
                else:
                    err = np.linalg.norm(got - r, axis=1) / height
                    tol = POS_TOL
                err = np.where(np.isfinite(err), err, np.inf)
                over = np.nonzero(err > tol)[0]
                nbad += over.size
                for i in over[np.argsort(-err[over])][:3]:
                    bad.append((float(err[i]), k, int(i), got[i], r[i]))
            if nbad:
                bad.sort(key=lambda b: -b[0])
                unit = ("rad" if "rotation" in field else "" if field == "local_scale"
                        else "(mixed)" if field == "world_matrix" else "x height")
                errs.append(f"{lab} {si}: {field} differs from the reference at {nbad} "
                            f"(joint, time) samples (tolerance {tol:g} {unit}); worst:")
                for e, k, i, gv, rv in bad[:5]:
                    errs.append(f"    joint {k} ({node_label(g, joints[k])}) t={times[i]:.9g}: "
                                f"got {np.round(gv, 9).tolist()} reference "
                                f"{np.round(rv, 9).tolist()} error {e:.3g} {unit}")
    return errs


def check_animation(asset, g, ai, got_anim, mode, given=None):
    """(failure lines, note). Tries the interpretations of the animation in order."""
    lab = f"{asset} {anim_label(g, ai)}"
    head = []
    if got_anim.get("index") != ai:
        head.append(f"{lab}: index is {got_anim.get('index')!r}")
    name = g.animations[ai].get("name")
    if name is not None and got_anim.get("name") != name:
        head.append(f"{lab}: name is {got_anim.get('name')!r}, expected {name!r}")
    got_times = got_anim.get("times")
    if not isinstance(got_times, list):
        return head + [f"{lab}: 'times' is {type(got_times).__name__}, expected a list"], None
    results = []
    for label, which, pointer in interpretations(g, ai):
        errs = []
        duration, alternatives = expected_times(g, ai, which, mode, given)
        keys = g.key_times(ai, which)
        gd = got_anim.get("duration")
        if not isinstance(gd, (int, float)) or abs(gd - duration) > TIME_TOL:
            errs.append(f"{lab}: duration is {gd!r}, expected {duration!r} "
                        f"({DURATION_MEANING[CLIP_CONVENTION]})")
        for field, value in (("start", float(keys.min()) if keys.size else 0.0),
                             ("end", float(keys.max()) if keys.size else 0.0)):
            if field in got_anim and (not isinstance(got_anim[field], (int, float))
                                      or abs(got_anim[field] - value) > TIME_TOL):
                errs.append(f"{lab}: {field} is {got_anim[field]!r}, expected the "
                            f"{'first' if field == 'start' else 'last'} key time {value!r}")
        terr = None
        for exp in alternatives:
            terr = compare_times(got_times, exp, increasing=(mode != "times"))
            if not terr:
                break
        if terr:
            errs.append(f"{lab} --{mode}: times differ: {terr}")
            times = np.asarray(got_times, dtype=np.float64)  # still check values where given
        elif mode == "times":
            times = alternatives[0]  # the requested times: clamping must not change the pose
        else:
            times = exp  # exact key times: no rounding of printed times near STEP keys
        if times.ndim == 1 and times.size:
            errs += check_poses(asset, g, ai, got_anim, times, pointer, world_matrix=(mode == "keys"))
        results.append((label, errs))
        if not errs:
            note = None if label == results[0][0] else f"{lab}: matches '{label}'"
            return head, note
    first_errs = results[0][1]
    if len(results) > 1:
        first_errs = first_errs + [f"{lab}: also tried: " + "; ".join(
            f"'{lb}' ({len(e)} problems)" for lb, e in results[1:])]
    return head + first_errs, None


def check_document(asset, g, doc, mode, given=None):
    errs, notes = [], []
    if doc.get("format") != "skelpipe-samples/1":
        errs.append(f"{asset}: format is {doc.get('format')!r}")
    skins = doc.get("skins")
    if not isinstance(skins, list) or len(skins) != len(g.skins):
        errs.append(f"{asset}: top-level 'skins' has "
                    f"{len(skins) if isinstance(skins, list) else skins!r} entries, expected "
                    f"{len(g.skins)}")
    else:
        for si, (gs, s) in enumerate(zip(skins, g.skins)):
            if gs.get("index") != si:
                errs.append(f"{asset} skin {si}: index {gs.get('index')!r}")
            if s.get("name") is not None and gs.get("name") != s.get("name"):
                errs.append(f"{asset} skin {si}: name {gs.get('name')!r}, expected {s.get('name')!r}")
            gj = gs.get("joints", [])
            nodes = [j.get("node") for j in gj]
            if nodes != s["joints"]:
                errs.append(f"{asset} skin {si}: joint nodes {nodes}, expected {s['joints']}")
            else:
                for j, n in zip(gj, nodes):
                    nm = g.nodes[n].get("name")
                    if nm is not None and j.get("name") != nm:
                        errs.append(f"{asset} skin {si} {node_label(g, n)}: name {j.get('name')!r}")
    if not g.skins:  # README: the animated nodes instead of skin joints
        want = [{"node": n, "name": g.nodes[n].get("name", "")} for n in animated_nodes(g)]
        if doc.get("nodes") != want:
            errs.append(f"{asset} (no skins): 'nodes' is {doc.get('nodes')!r}, expected {want!r}")
    elif "nodes" in doc:
        errs.append(f"{asset}: 'nodes' given although the file has skins")
    anims = doc.get("animations")
    if not isinstance(anims, list) or len(anims) != len(g.animations):
        errs.append(f"{asset}: 'animations' has "
                    f"{len(anims) if isinstance(anims, list) else anims!r} entries, expected "
                    f"{len(g.animations)} (--animation all)")
        return errs, notes
    for ai, a in enumerate(anims):
        e, note = check_animation(asset, g, ai, a, mode, given)
        errs += e
        if note:
            notes.append(note)
    return errs, notes


def clamp_times(g):
    """Times for --times: before the first key (when there is room), inside, at the end and past
    the end, all >= 0, sorted and unique, over every animation."""
    keys = np.concatenate([g.key_times(ai) for ai in range(len(g.animations))] or [np.zeros(1)])
    k0, k1 = float(keys.min()), float(keys.max())
    ts = {0.0, k0 * 0.5, k0 + (k1 - k0) * 0.3337, k0 + (k1 - k0) * 0.71, k1, k1 + 0.25}
    return sorted(ts)


# --------------------------------------------------------------------------------------------
# tests against skelpipe
# --------------------------------------------------------------------------------------------


class SampleVsReference(unittest.TestCase):
    maxDiff = None

    def fail_lines(self, lines):
        if len(lines) > MAX_LINES * 3:
            lines = lines[:MAX_LINES * 3] + [f"... and {len(lines) - MAX_LINES * 3} more lines"]
        self.fail("\n" + "\n".join(lines))

    def run_and_check(self, asset, path, mode, args, given=None):
        g = gltf(path)
        run = sample_run((asset, mode), [path, "--animation", "all"] + args).result()
        if asset in INVALID_ASSETS and run.rc == 1:
            first = (run.stderr.strip().splitlines() or [""])[0]
            self.assertTrue(first.startswith("error: "),
                            f"{asset}: rejected (exit 1) but stderr does not start with "
                            f"'error: ': {run.stderr!r}")
            print(f"note: {asset} --{mode}: rejected as expected possible: {first}")
            return
        if run.rc != 0 or run.doc is None:
            self.fail(f"{asset} --{mode}: sample failed: {run.describe()}")
        errs, notes = check_document(asset, g, run.doc, mode, given)
        said = [ln for ln in run.stderr.splitlines() if ln.startswith("warning: ") and "no skins" in ln]
        if not g.skins and len(said) != 1:
            errs.append(f"{asset}: no skins, but stderr has {len(said)} 'no skins' warnings: "
                        f"{run.stderr.strip()[:400]!r}")
        if g.skins and said:
            errs.append(f"{asset}: has skins, but stderr says {said[0]!r}")
        for n in notes:
            print(f"note: {n}")
        if errs:
            self.fail_lines(errs)


class CorpusPresent(unittest.TestCase):
    def test_corpus_present(self):
        if CORPUS_ERROR:
            self.fail(CORPUS_ERROR)
        missing = [p for _, p in ASSETS if not os.path.isfile(p)]
        self.assertFalse(missing, f"corpus files missing: {missing}")

    def test_executable_present(self):
        self.assertTrue(os.path.isfile(BIN) and os.access(BIN, os.X_OK),
                        f"skelpipe executable not found or not executable: {BIN} "
                        f"(set SKELPIPE_BIN)")


PLANNED = {}  # test method name -> (asset, path, mode, skelpipe arguments, given times)


def _make_test(name, asset, path, mode, args, given=None):
    PLANNED[name] = (asset, path, mode, args, given)

    def test(self):
        self.run_and_check(asset, path, mode, args, given)
    setattr(SampleVsReference, name, test)


for _asset, _path in ASSETS:
    if not os.path.isfile(_path):
        continue
    try:
        _g = gltf(_path)
    except Exception:  # the reference must read every corpus file: fail loudly
        def _broken(self, _a=_asset, _p=_path):
            R.Gltf(_p)
        setattr(SampleVsReference, f"test_{safe_name(_asset)}_reference_reads", _broken)
        continue
    if not _g.animations:
        continue
    _make_test(f"test_{safe_name(_asset)}_keys", _asset, _path, "keys", ["--keys", "--world-matrix"])
    if _g.skins:
        for _fps in FPS_VALUES:
            _make_test(f"test_{safe_name(_asset)}_fps{_fps}", _asset, _path, f"fps{_fps}",
                       ["--fps", str(_fps)])
        _ts = clamp_times(_g)
        _make_test(f"test_{safe_name(_asset)}_times", _asset, _path, "times",
                   ["--times", ",".join(repr(t) for t in _ts)], _ts)


def setUpModule():
    """Start the skelpipe runs of the selected tests now, in parallel, largest files first;
    each test waits for its own."""
    todo = [v for k, v in PLANNED.items()
            if not SELECTED or f"{__name__}.SampleVsReference.{k}" in SELECTED]
    todo.sort(key=lambda v: -os.path.getsize(v[1]))
    for asset, path, mode, args, _ in todo:
        sample_run((asset, mode), [path, "--animation", "all"] + args)


# --------------------------------------------------------------------------------------------
# the reference itself
# --------------------------------------------------------------------------------------------


def asset_path(name):
    for a, p in ASSETS:
        if a == name:
            return p
    raise AssertionError(f"asset {name} not in the corpus manifest ({CORPUS})")


def axis_angle_quat(axis, angle):
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    return np.append(axis * math.sin(angle / 2), math.cos(angle / 2))


class ReferenceSelfTest(unittest.TestCase):
    """Checks of gltf_reference.py that do not need skelpipe."""

    def close_q(self, got, exp, tol, what):
        a = float(R.qangle(np.asarray(got), np.asarray(exp)))
        self.assertLess(a, tol, f"{what}: got {np.asarray(got).tolist()}, expected "
                                f"{np.asarray(exp).tolist()} (angle {a:.3g})")

    def test_normalized_integers(self):
        f = R.normalize_integers
        np.testing.assert_array_equal(f(np.array([-128, -127, 0, 127]), 5120), [-1, -1, 0, 1])
        np.testing.assert_array_equal(f(np.array([0, 255]), 5121), [0, 1])
        np.testing.assert_array_equal(f(np.array([-32768, -32767, 32767]), 5122), [-1, -1, 1])
        np.testing.assert_array_equal(f(np.array([0, 65535]), 5123), [0, 1])
        self.assertEqual(float(f(np.array([16384]), 5122)[0]), 16384 / 32767)

    def test_synthetic_layouts(self):
        """byteStride, byteOffset, MAT3 of UNSIGNED_BYTE with column padding, sparse without a
        bufferView, normalized BYTE, in a .gltf with a data: URI buffer and a second external
        buffer file."""
        # bufferView 0: 2 x VEC3 float, stride 16, accessor byteOffset 4
        bv0 = bytearray(36)
        struct.pack_into("<3f", bv0, 4, 1.0, 2.0, 3.0)
        struct.pack_into("<3f", bv0, 20, 4.0, 5.0, 6.0)
        # bufferView 1: 2 x MAT3 ubyte, columns padded to 4 bytes -> 12 bytes per element
        bv1 = bytes([1, 2, 3, 0, 4, 5, 6, 0, 7, 8, 9, 0, 10, 11, 12, 0, 13, 14, 15, 0, 16, 17,
                     18, 0])
        # bufferView 2: sparse indices (ushort 1, 3) + values (VEC2 byte, normalized)
        bv2 = struct.pack("<HH", 1, 3) + struct.pack("<4b", 127, -128, -64, 64)
        buf0 = bytes(bv0) + bv1
        buf1 = bv2
        with tempfile.TemporaryDirectory() as d:
            with open(os.path.join(d, "extra buf.bin"), "wb") as f:
                f.write(buf1)
            doc = {
                "asset": {"version": "2.0"},
                "buffers": [{"byteLength": len(buf0), "uri": "data:application/octet-stream;base64,"
                             + base64.b64encode(buf0).decode()},
                            {"byteLength": len(buf1), "uri": "extra%20buf.bin"}],
                "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36, "byteStride": 16},
                                {"buffer": 0, "byteOffset": 36, "byteLength": 24},
                                {"buffer": 1, "byteOffset": 0, "byteLength": 4},
                                {"buffer": 1, "byteOffset": 4, "byteLength": 4}],
                "accessors": [
                    {"bufferView": 0, "byteOffset": 4, "componentType": 5126, "count": 2,
                     "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5121, "count": 2, "type": "MAT3"},
                    {"componentType": 5120, "normalized": True, "count": 4, "type": "VEC2",
                     "sparse": {"count": 2,
                                "indices": {"bufferView": 2, "componentType": 5123},
                                "values": {"bufferView": 3}}},
                ],
            }
            p = os.path.join(d, "synthetic.gltf")
            with open(p, "w") as f:
                json.dump(doc, f)
            g = R.Gltf(p)
            np.testing.assert_array_equal(g.accessor(0), [[1, 2, 3], [4, 5, 6]])
            np.testing.assert_array_equal(g.accessor_raw(1), [[1, 2, 3, 4, 5, 6, 7, 8, 9],
                                                              [10, 11, 12, 13, 14, 15, 16, 17, 18]])
            np.testing.assert_allclose(g.accessor(2), [[0, 0], [1, -1], [0, 0],
                                                       [-64 / 127, 64 / 127]], rtol=0, atol=0)

    def test_box_animated_by_hand(self):
        g = R.Gltf(asset_path("BoxAnimated"))
        t = np.array([0.0, 0.625, 1.25, 1.875, 2.5, 3.0, 10.0])
        loc = g.sample_locals(0, t)
        # translation of node 0: keys (0, 1.25, 2.5, 3.70833) values y = 0, 2.52, 2.52, 0
        y = loc[0]["translation"][:, 1]
        end = float(g.key_times(0)[-1])
        exp_y = [0.0, 1.26, 2.52, 2.52, 2.52, 2.52 * (end - 3.0) / (end - 2.5), 0.0]
        np.testing.assert_allclose(y, exp_y, atol=1e-6)
        # rotation of node 2: keys 1.25 -> identity (stored (0,0,0,-1)), 2.5 -> (1,0,0,4.5e-11):
        # dot < 0, so the shortest arc goes through +90 deg about x at 1.875
        q = loc[2]["rotation"]
        self.close_q(q[0], [0, 0, 0, 1], 1e-12, "before the first key (clamped)")
        self.close_q(q[3], axis_angle_quat([1, 0, 0], math.pi / 2), 1e-7, "slerp midpoint")
        self.close_q(q[6], [1, 0, 0, 0], 1e-7, "after the last key (clamped)")

    def test_interpolation_test_by_hand(self):
        g = R.Gltf(asset_path("InterpolationTest"))
        by_name = {a["name"]: i for i, a in enumerate(g.animations)}

        def sample(name, t):
            ai = by_name[name]
            ch = g.channels(ai)[0]
            return g.sample_locals(ai, np.asarray(t, dtype=np.float64))[ch.node][ch.path]

        keys = g.key_times(by_name["Step Scale"])  # 1/24, 10/24, 21/24, 30/24, 40/24
        s = sample("Step Scale", [0.0, keys[0], (keys[0] + keys[1]) / 2, keys[1],
                                  np.nextafter(keys[1], 0), 5.0])
        np.testing.assert_allclose(s[:, 0], [1, 1, 1, 0.5, 1, 1])
        # LINEAR rotation: identity -> -45 deg about z between 0 and 10/24
        k = g.key_times(by_name["Linear Rotation"])
        q = sample("Linear Rotation", [(k[0] + k[1]) / 2, k[0] + (k[1] - k[0]) * 0.25])
        self.close_q(q[0], axis_angle_quat([0, 0, 1], -math.pi / 8), 1e-6, "linear rotation mid")
        self.close_q(q[1], axis_angle_quat([0, 0, 1], -math.pi / 16), 1e-6,
                     "linear rotation quarter")
        # CUBICSPLINE translation with zero tangents: p(u) = h00 v_k + h01 v_k+1
        k = g.key_times(by_name["CubicSpline Translation"])
        p = sample("CubicSpline Translation", [(k[0] + k[1]) / 2, k[0] + 0.25 * (k[1] - k[0])])
        np.testing.assert_allclose(p[0, 1], (6.640117 + 10) / 2, atol=1e-5)
        np.testing.assert_allclose(p[1, 1], 0.84375 * 6.640117 + 0.15625 * 10, atol=1e-5)
        # STEP translation at a key takes that key
        k = g.key_times(by_name["Step Translation"])
        p = sample("Step Translation", k)
        np.testing.assert_allclose(p[:, 1], [6.665226, 10, 6, 10, 6], atol=1e-5)

    def test_cubicspline_at_keys_returns_values(self):
        n = 0
        for asset, path in ASSETS:
            g = gltf(path)
            for ai in range(len(g.animations)):
                for ch in g.channels(ai):
                    smp = ch.sampler
                    if smp.get("interpolation") != "CUBICSPLINE":
                        continue
                    keys = g.accessor(smp["input"])[:, 0]
                    vals = g.accessor(smp["output"])[1::3]
                    rot = ch.path == "rotation"
                    got = R.sample_sampler(keys, g.accessor(smp["output"]), "CUBICSPLINE", keys,
                                           rot)
                    exp = R.qnormalize(vals) if rot else vals
                    np.testing.assert_allclose(got, exp, atol=1e-12,
                                               err_msg=f"{asset} {anim_label(g, ai)} channel "
                                                       f"{ch.index}")
                    n += 1
        self.assertGreater(n, 100)

    def test_linear_rotation_matches_scipy_slerp(self):
        from scipy.spatial.transform import Rotation, Slerp
        rng = np.random.default_rng(1)
        for asset in ("Fox", "Fox_gltfpack", "CesiumMan", "PAB_Walk", "CMU_01_01_gltfpack"):
            g = gltf(asset_path(asset))
            for ai in range(len(g.animations)):
                for ch in g.channels(ai):
                    smp = ch.sampler
                    if ch.path != "rotation" or smp.get("interpolation", "LINEAR") != "LINEAR":
                        continue
                    keys = g.accessor(smp["input"])[:, 0]
                    vals = g.accessor(smp["output"])
                    if keys.size < 2:
                        continue
                    t = np.sort(np.concatenate([rng.uniform(keys[0], keys[-1], 50), keys,
                                                (keys[1:] + keys[:-1]) / 2]))
                    ref = Slerp(keys, Rotation.from_quat(vals))(t).as_quat()
                    got = R.sample_sampler(keys, vals, "LINEAR", t, True)
                    a = R.qangle(got, ref)
                    self.assertLess(a.max(), 1e-9, f"{asset} {anim_label(g, ai)} channel "
                                                   f"{ch.index}: slerp differs from scipy at "
                                                   f"t={t[a.argmax()]}")

    def test_quantized_rotations_near_unit(self):
        for asset in ("Fox_gltfpack", "CMU_01_01_gltfpack"):
            g = gltf(asset_path(asset))
            n = 0
            for ai in range(len(g.animations)):
                for ch in g.channels(ai):
                    if ch.path != "rotation":
                        continue
                    acc = g.json["accessors"][ch.sampler["output"]]
                    if not acc.get("normalized"):
                        continue
                    self.assertEqual(acc["componentType"], 5122)
                    q = g.accessor(ch.sampler["output"])
                    norms = np.linalg.norm(q, axis=1)
                    self.assertLess(np.abs(norms - 1).max(), 1e-4,
                                    f"{asset} channel {ch.index}: norms {norms.min()}..{norms.max()}")
                    # decode the first element by hand from the bytes
                    bv = g.json["bufferViews"][acc["bufferView"]]
                    raw = g.buffer(bv["buffer"])
                    off = bv.get("byteOffset", 0) + acc.get("byteOffset", 0)
                    c = struct.unpack_from("<4h", raw, off)
                    np.testing.assert_array_equal(q[0], [max(x / 32767, -1) for x in c])
                    n += 1
            self.assertGreater(n, 10, asset)

    def test_sparse_morph_cube_by_hand(self):
        g = R.Gltf(asset_path("SparseMorphCube"))
        sparse = [i for i, a in enumerate(g.json["accessors"]) if "sparse" in a]
        self.assertTrue(sparse)
        for i in sparse:
            acc = g.json["accessors"][i]
            sp = acc["sparse"]
            base = (np.zeros((acc["count"], 3)) if "bufferView" not in acc else None)
            if base is None:
                bv = g.json["bufferViews"][acc["bufferView"]]
                raw = g.buffer(bv["buffer"])
                stride = bv.get("byteStride", 12)
                off = bv.get("byteOffset", 0) + acc.get("byteOffset", 0)
                base = np.array([struct.unpack_from("<3f", raw, off + k * stride)
                                 for k in range(acc["count"])])
            ib = g.json["bufferViews"][sp["indices"]["bufferView"]]
            fmt = {5121: "B", 5123: "H", 5125: "I"}[sp["indices"]["componentType"]]
            raw = g.buffer(ib["buffer"])
            off = ib.get("byteOffset", 0) + sp["indices"].get("byteOffset", 0)
            idx = struct.unpack_from(f"<{sp['count']}{fmt}", raw, off)
            vb = g.json["bufferViews"][sp["values"]["bufferView"]]
            raw = g.buffer(vb["buffer"])
            off = vb.get("byteOffset", 0) + sp["values"].get("byteOffset", 0)
            vals = np.array(struct.unpack_from(f"<{3 * sp['count']}f", raw, off)).reshape(-1, 3)
            base[list(idx)] = vals
            np.testing.assert_array_equal(g.accessor(i), base)
            self.assertTrue(np.any(g.accessor(i) != 0))

    def test_matrix_nodes_and_fk(self):
        # RiggedSimple: Z_UP (matrix) -> Armature (matrix) -> Bone (matrix, joint) -> Bone.001
        g = R.Gltf(asset_path("RiggedSimple"))
        m = [np.array(g.nodes[i]["matrix"]).reshape(4, 4).T for i in (0, 1, 3)]
        w3 = m[0] @ m[1] @ m[2]
        p = g.pose(None, np.zeros(1), [3, 4])
        np.testing.assert_allclose(p[3]["world_matrix"][0], w3, atol=1e-12)
        n4 = g.nodes[4]
        l4 = np.eye(4)
        l4[:3, :3] = R.quat_to_matrix(np.array(n4["rotation"]))
        l4[:3, 3] = n4["translation"]
        np.testing.assert_allclose(p[4]["world_matrix"][0], w3 @ l4, atol=1e-12)
        # world rotation = product of local rotations (matrix nodes decomposed)
        q = R.qmul(R.qmul(R.qmul(R.decompose_matrix(m[0])[1], R.decompose_matrix(m[1])[1]),
                          R.decompose_matrix(m[2])[1]), R.qnormalize(np.array(n4["rotation"])))
        self.close_q(p[4]["world_rotation"][0], q, 1e-12, "RiggedSimple world rotation")
        # QuadSkin: an ancestor with scale 100 in its matrix
        g = R.Gltf(asset_path("QuadSkin"))
        t, q, s = R.decompose_matrix(np.array(g.nodes[1]["matrix"]).reshape(4, 4).T)
        np.testing.assert_allclose(s, [100, 100, 100], rtol=1e-9)
        self.close_q(q, axis_angle_quat([1, 0, 0], -math.pi / 2), 1e-6, "QuadSkin Armature")
        # SimpleSkin: joint 2 stays at (0, 1, 0), its world rotation is its local rotation
        g = R.Gltf(asset_path("SimpleSkin"))
        t = R.keys_with_midpoints(g.key_times(0))
        p = g.pose(0, t, [1, 2])
        np.testing.assert_allclose(p[2]["world_position"], np.tile([0, 1, 0], (t.size, 1)),
                                   atol=1e-12)
        self.assertLess(R.qangle(p[2]["world_rotation"], p[2]["local_rotation"]).max(), 1e-12)

    def test_time_grids(self):
        np.testing.assert_allclose(R.keys_with_midpoints(np.array([0.0, 1.0, 3.0, 1.0])),
                                   [0, 0.5, 1, 2, 3])
        np.testing.assert_allclose(R.fps_times(1.0, 4), [0, 0.25, 0.5, 0.75, 1.0])
        np.testing.assert_allclose(R.fps_times(1.1, 4), [0, 0.25, 0.5, 0.75, 1.0, 1.1])
        np.testing.assert_allclose(R.fps_times(float(np.float32(17 / 24)), 24),
                                   np.arange(18) / 24)
        np.testing.assert_allclose(R.fps_times(0.0, 30), [0.0])


# --------------------------------------------------------------------------------------------


def main(argv):
    """Runs every test, or those whose name contains one of `-k PATTERN` (repeatable)."""
    return harness.run_module(sys.modules[__name__], argv, SELECTED)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
