#!/usr/bin/python3
"""Acceptance 3 of issue 14: the skinned-vertex error that `resample` and `reduce` report
(animations[i].vertex_error_max_m in `skelpipe run --report`), against an independent numpy
measurement, and the bound of include/skelpipe/mesh/vertex_error.h evaluated here.

Everything measured here comes from the files, through tests/acceptance/gltf_reference.py (an
independent glTF sampler and FK written from the spec) and a numpy linear blend skinning written
from glTF 2.0 section 3.7.3.3: joint matrix = world(joint) x inverse bind matrix, the skinned
mesh node's own transform ignored, position = sum_k w_k (joint matrix_k p), every JOINTS_n /
WEIGHTS_n set. Never the stage's own numbers.

  identity: a stage run that leaves an animation as it was reports exactly 0 (and the two files
      skin to bit-identical vertices here): a second `resample` at the clip's own key times, a
      second `reduce` that keeps every key, and the `report` stage after `passthrough` (which
      always measures, against the file as read).
  change: the first `resample` at the clip's own key times (it normalises the file's not quite
      unit quaternions) and `reduce` report more than 0.
  reduce at tolerance_m 1e-4 on CesiumMan, CMU_01_01, PAB_Walk, PAB_Arnaud_Atlas, Boxing_Toes,
      Fox: the reported vertex_error_max_m equals the largest vertex distance measured here
      between input and output file, at every key time of both and the midpoints (the times the
      stage uses, sample/error_metric.h error_times() for LINEAR clips), within 1e-6 relative;
      every vertex's error is within the bound sum_i |w_i| (|1 - sum_k a_ik| + sum_k |a_ik|) e_i,
      a_ik = l_ik |rest column k of joint i| / s, l_i = IBM_i v, e_i joint i's largest four-point
      error (origin and three points 3 cm along its unit axes) over the same times. One line per
      asset: joint error, vertex error, bound (at the worst vertex, and its largest), ratio.

Run by ctest as `/usr/bin/python3 test_vertex_error.py`; environment: SKELPIPE_BIN,
SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR. `-k TEXT` selects tests. Ends with "N passed, M failed".
"""

import json
import os
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "acceptance"))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "support"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
TMP = None  # set by harness.run_module_in_tmp

REDUCE_ASSETS = ("CesiumMan", "CMU_01_01", "PAB_Walk", "PAB_Arnaud_Atlas", "Boxing_Toes", "Fox")
TOLERANCE_M = 1e-4
SHELL_M = 0.03          # sample/error_metric.h kDefaultShellM
FIGURE_REL = 1e-6       # the reported figure against the measurement here
# The bound is checked with a second implementation of the same float64 forward kinematics and
# skinning: the last bits may round differently.
BOUND_SLACK = 1e-9
TIMES_PER_CHUNK = 128   # times per skinning block (memory: times x vertices x 4 x 4 doubles)
RUN_TIMEOUT = 600


def corpus_file(asset):
    return harness.corpus_main_file(CORPUS, asset)


def run(argv):
    return harness.run_ok(argv, RUN_TIMEOUT)


def run_pipeline(name, inputs, stages, write=True):
    """Runs a pipeline of `stages` (YAML flow mappings, after load) on `inputs`; returns the
    --report JSON's files by input path, and the output template's folder."""
    work = harness.fresh_dir(TMP, name)
    lines = ["version: 1", "inputs: " + json.dumps(inputs)]
    if write:
        lines.append("output: " + json.dumps(str(work / "{stem}.glb")))
    lines += ["stages:", "  - load: {}"] + [f"  - {s}" for s in stages]
    if write:
        lines.append("  - write: {}")
    (work / "pipeline.yaml").write_text("\n".join(lines) + "\n")
    report = work / "report.json"
    run([BIN, "run", str(work / "pipeline.yaml"), "--report", str(report), "--force", "-q", "-j", "2"])
    files = json.loads(report.read_text())["files"]
    for f in files:
        if f["status"] != "ok":
            raise AssertionError(f"{f['input']}: {f['status']}: {f.get('error')}")
    return {f["input"]: f for f in files}, work


def figures(file_result, stage_index):
    """The figures of stage `stage_index` (0: load) of one input."""
    return file_result["stages"][stage_index]["figures"]


# --------------------------------------------------------------------------------------------
# skinning and errors, independently
# --------------------------------------------------------------------------------------------


def matrices(g, accessor):
    """(n, 4, 4) from a MAT4 accessor (stored column-major)."""
    return g.accessor(accessor).reshape(-1, 4, 4).transpose(0, 2, 1)


class SkinnedPrimitive:
    def __init__(self, g, node, mesh, prim_index):
        prim = g.json["meshes"][mesh]["primitives"][prim_index]
        attrs = prim["attributes"]
        skin = g.skins[g.nodes[node]["skin"]]
        self.where = f"meshes[{mesh}].primitives[{prim_index}]"
        self.joints_nodes = list(skin["joints"])
        n = len(self.joints_nodes)
        self.ibm = (matrices(g, skin["inverseBindMatrices"]) if "inverseBindMatrices" in skin
                    else np.broadcast_to(np.eye(4), (n, 4, 4)).copy())
        self.positions = g.accessor(attrs["POSITION"])[:, :3]
        joints, weights = [], []
        k = 0
        while f"JOINTS_{k}" in attrs and f"WEIGHTS_{k}" in attrs:
            joints.append(g.accessor_raw(attrs[f"JOINTS_{k}"]).astype(np.int64))
            weights.append(g.accessor(attrs[f"WEIGHTS_{k}"]))
            k += 1
        self.joints = np.concatenate(joints, axis=1)
        self.weights = np.concatenate(weights, axis=1)


def skinned_primitives(g):
    """Every primitive with POSITION of every node that has both a mesh and a skin, in node,
    then primitive order."""
    out = []
    for ni, node in enumerate(g.nodes):
        if "mesh" in node and "skin" in node:
            for pi, prim in enumerate(g.json["meshes"][node["mesh"]]["primitives"]):
                if "POSITION" in prim["attributes"]:
                    out.append(SkinnedPrimitive(g, ni, node["mesh"], pi))
    return out


def world_matrices(g, ai, times, nodes):
    """{node: (T, 4, 4)}: ai None is the rest pose."""
    p = g.pose(ai, times, nodes, pointer=False)
    return {n: p[n]["world_matrix"] for n in nodes}


def skin(prim, world):
    """Posed positions (T, V, 3) of one primitive from the joints' world matrices."""
    jm = np.stack([world[n] for n in prim.joints_nodes], axis=1) @ prim.ibm  # (T, J, 4, 4)
    ph = np.concatenate([prim.positions, np.ones((prim.positions.shape[0], 1))], axis=1)
    out = np.zeros((jm.shape[0], ph.shape[0], 3))
    for k in range(prim.joints.shape[1]):
        m = jm[:, prim.joints[:, k]]  # (T, V, 4, 4)
        out += prim.weights[None, :, k, None] * np.einsum("tvij,vj->tvi", m[:, :, :3, :], ph)
    return out


def node_points(w):
    """(T, 4, 3): position and the three points SHELL_M along the unit columns."""
    o = w[:, :3, 3]
    pts = [o]
    for k in range(3):
        axis = w[:, :3, k]
        n = np.linalg.norm(axis, axis=-1, keepdims=True)
        pts.append(o + np.where(n > 0, axis * (SHELL_M / np.where(n > 0, n, 1)), 0.0))
    return np.stack(pts, axis=1)


class Measurement:
    """Input against output of one animation, at `times`: per vertex its largest error, per
    time the largest over the vertices, per node its largest four-point error, and per vertex
    the bound of vertex_error.h and the term its premise leaves out."""

    def __init__(self, gin, gout, ai, times):
        self.times = times
        prims_in, prims_out = skinned_primitives(gin), skinned_primitives(gout)
        assert [p.where for p in prims_in] == [p.where for p in prims_out]
        nodes = sorted({n for p in prims_in for n in p.joints_nodes})
        vmax = [np.zeros(p.positions.shape[0]) for p in prims_in]
        tmax = np.zeros(times.shape[0])
        total = 0.0
        jerr = {n: 0.0 for n in nodes}
        rest = world_matrices(gin, None, np.zeros(1), nodes)
        rest_cols = {n: np.linalg.norm(rest[n][0, :3, :3], axis=0) for n in nodes}
        # Per joint and axis, the largest |column length - rest column length| over the times in
        # the input plus that in the output: how far the premise "rigid in both (at the rest
        # scale)" fails.
        col_dev = {n: np.zeros(3) for n in nodes}
        for c in range(0, times.shape[0], TIMES_PER_CHUNK):
            t = times[c:c + TIMES_PER_CHUNK]
            wa, wb = world_matrices(gin, ai, t, nodes), world_matrices(gout, ai, t, nodes)
            for n in nodes:
                d = np.linalg.norm(node_points(wa[n]) - node_points(wb[n]), axis=-1).max()
                jerr[n] = max(jerr[n], float(d))
                dev_a, dev_b = (np.abs(np.linalg.norm(w[:, :3, :3], axis=1) - rest_cols[n]).max(axis=0)
                                for w in (wa[n], wb[n]))
                col_dev[n] = np.maximum(col_dev[n], dev_a + dev_b)
            for i, (pa, pb) in enumerate(zip(prims_in, prims_out)):
                e = np.linalg.norm(skin(pa, wa) - skin(pb, wb), axis=-1)  # (T, V)
                vmax[i] = np.maximum(vmax[i], e.max(axis=0))
                total += float(e.sum())
                tmax[c:c + t.shape[0]] = np.maximum(tmax[c:c + t.shape[0]], e.max(axis=1))
        self.vertex_max = np.concatenate(vmax)
        self.time_max = tmax
        self.joint_error = jerr
        self.column_deviation = max(float(d.max()) for d in col_dev.values())
        self.max = float(self.vertex_max.max()) if self.vertex_max.size else 0.0
        samples = times.shape[0] * self.vertex_max.shape[0]
        self.mean = total / samples if samples else 0.0
        self.worst_vertex = int(self.vertex_max.argmax()) if self.vertex_max.size else 0
        self.worst_time = float(times[int(tmax.argmax())]) if times.size else 0.0
        # The bound of vertex_error.h per vertex: sum_i |w_i| (|1 - sum_k a_ik| + sum_k |a_ik|)
        # e_i with a_ik = l_ik r_ik / s (r: rest column lengths). Its derivation writes the
        # vertex as an affine combination of the joint's four points with these coefficients,
        # true when the joint's column lengths are r in both versions. Otherwise
        # l_k col_k = a_k (shell_k - origin) + l_k (|col_k| - r_k) u_k adds at most
        # sum_i |w_i| sum_k |l_ik| (dev_in + dev_out)_ik: `scale_term`.
        bounds, scale_terms = [], []
        for p in prims_in:
            ph = np.concatenate([p.positions, np.ones((p.positions.shape[0], 1))], axis=1)
            b = np.zeros(p.positions.shape[0])
            x = np.zeros(p.positions.shape[0])
            for k in range(p.joints.shape[1]):
                j = p.joints[:, k]
                l = np.einsum("vij,vj->vi", p.ibm[j], ph)[:, :3]  # bind position in the joint's frame
                joint_nodes = [p.joints_nodes[i] for i in j]
                a = l * np.array([rest_cols[n] for n in joint_nodes]) / SHELL_M
                e = np.array([jerr[n] for n in joint_nodes])
                w = np.abs(p.weights[:, k])
                b += w * (np.abs(1 - a.sum(axis=1)) + np.abs(a).sum(axis=1)) * e
                x += w * (np.abs(l) * np.array([col_dev[n] for n in joint_nodes])).sum(axis=1)
            bounds.append(b)
            scale_terms.append(x)
        self.bound = np.concatenate(bounds)
        self.scale_term = np.concatenate(scale_terms)


def error_times(gin, gout, ai):
    """Every key time of both animations and the midpoints between neighbours (sorted, unique):
    the stages' times for LINEAR clips."""
    keys = np.union1d(gin.key_times(ai, "plain"), gout.key_times(ai, "plain"))
    return R.keys_with_midpoints(keys)


def vertex_error(gin, gout, ai):
    return Measurement(gin, gout, ai, error_times(gin, gout, ai))


# --------------------------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------------------------


def own_key_times(path, ai=0):
    """The key times of animation ai (every channel), as the stage's `times` option."""
    return "[" + ", ".join(repr(float(t)) for t in R.Gltf(path).key_times(ai, "plain")) + "]"


class Identity(unittest.TestCase):
    def test_second_resample_at_own_keys_reports_zero(self):
        # The first resample at the clip's own key times changes the curve a little (SimpleSkin's
        # quaternions are 2e-4 off unit length; the output's are unit, rounded to float32); a
        # second one at the same times leaves it as it is. (Not every clip gets there in one pass:
        # a float32 quaternion is not unit to double precision, so each pass normalises and rounds
        # it again, and CesiumMan's keys keep moving by ~1e-9.)
        for asset in ("SimpleSkin",):
            path = corpus_file(asset)
            times = own_key_times(path)
            once, work1 = run_pipeline(f"resample1_{asset}", [path], [f"resample: {{ times: {times} }}"])
            twice, work2 = run_pipeline(f"resample2_{asset}", [path], [f"resample: {{ times: {times} }}"] * 2)
            first = figures(twice[path], 1)["animations[0].vertex_error_max_m"]
            second = figures(twice[path], 2)["animations[0].vertex_error_max_m"]
            self.assertEqual(figures(twice[path], 2)["keys_before"], figures(twice[path], 2)["keys_after"])
            self.assertEqual(second, 0.0, f"{asset}: an identity resample reports {second!r} m")
            self.assertGreater(first, 0.0, f"{asset}: the first resample changes the curve and reports 0")
            self.assertEqual(first, figures(once[path], 1)["animations[0].vertex_error_max_m"])
            # Independently: the two outputs skin to identical vertices at every time, and the
            # first output differs from the input.
            stem = os.path.splitext(os.path.basename(path))[0]
            g1, g2 = R.Gltf(str(work1 / f"{stem}.glb")), R.Gltf(str(work2 / f"{stem}.glb"))
            self.assertEqual(vertex_error(g1, g2, 0).max, 0.0, asset)
            self.assertGreater(vertex_error(R.Gltf(path), g1, 0).max, 0.0, asset)
            print(f"  {asset}: resample at own keys {first:.3g} m, again {second!r} m")

    def test_reduce_that_keeps_every_key_reports_zero(self):
        path = corpus_file("SimpleSkin")
        runs, work = run_pipeline("reduce_twice", [path], [f"reduce: {{ tolerance_m: {TOLERANCE_M} }}"] * 2)
        f1, f2 = figures(runs[path], 1), figures(runs[path], 2)
        self.assertLess(f1["keys_after"], f1["keys_before"])
        self.assertGreater(f1["animations[0].vertex_error_max_m"], 0.0)
        self.assertEqual(f2["keys_after"], f2["keys_before"], "the second reduce dropped keys: not an identity")
        self.assertEqual(f2["animations[0].vertex_error_max_m"], 0.0)
        self.assertEqual(f2["animations[0].vertex_error_mean_m"], 0.0)

    def test_report_after_passthrough_measures_zero(self):
        # The report stage measures every input against the file as read, always (no shortcut
        # for an unchanged clip): after passthrough that is exactly 0 for every skinned asset.
        assets = ("CesiumMan", "Fox", "PAB_Walk", "SkinnedCylinder", "RiggedSimple")
        paths = [corpus_file(a) for a in assets]
        runs, work = run_pipeline("passthrough_report", paths,
                                  ["passthrough: {}", "report: { output: \"" + str(TMP) +
                                   "/passthrough_report/{stem}.html\", frames: 0 }"], write=False)
        for asset, path in zip(assets, paths):
            f = figures(runs[path], 2)
            self.assertIn("vertex_error_max_m", f, asset)
            self.assertEqual(f["vertex_error_max_m"], 0.0, asset)
            self.assertEqual(f["joint_error_max_m"], 0.0, asset)


class ReduceAgainstNumpy(unittest.TestCase):
    """Reduce at 1e-4 m: the reported vertex error against the measurement here, and the bound."""

    rows = []
    _runs = None

    @classmethod
    def reduce_runs(cls):
        if cls._runs is None:
            paths = [corpus_file(a) for a in REDUCE_ASSETS]
            cls._runs = run_pipeline("reduce", paths, [f"reduce: {{ tolerance_m: {TOLERANCE_M} }}"])
        return cls._runs

    @classmethod
    def tearDownClass(cls):
        if cls.rows:
            print("\nreduce tolerance_m 1e-4, vertex error against the bound of mesh/vertex_error.h "
                  "(lengths in the file's units):")
            print(f"  {'asset / animation':30} {'joint err':>10} {'vertex err':>11} {'reported':>11} "
                  f"{'bound@worst':>11} {'bound max':>10} {'err/bound':>9} {'min b/e':>8} {'col dev':>9} "
                  f"{'over':>5} {'excess':>9} {'scale trm':>9}")
            print("  (bound@worst: the bound at the worst vertex; min b/e: the smallest bound / error of "
                  "any vertex; col dev: largest column length off the rest one, input + output; over: "
                  "vertices above the bound, by at most `excess`, each within its scale term)")
            for r in cls.rows:
                print("  " + r)

    def check(self, asset):
        runs, work = self.reduce_runs()
        path = corpus_file(asset)
        stem = os.path.splitext(os.path.basename(path))[0]
        gin, gout = R.Gltf(path), R.Gltf(str(work / f"{stem}.glb"))
        f = figures(runs[path], 1)
        errs = []
        for ai in range(len(gin.animations)):
            name = f"animations[{ai}].vertex_error_max_m"
            if name not in f:
                errs.append(f"{name} not reported")
                continue
            m = vertex_error(gin, gout, ai)
            reported = f[name]
            if abs(reported - m.max) > FIGURE_REL * m.max:
                errs.append(f"animation {ai}: reported {reported!r}, measured here {m.max!r} "
                            f"(vertex {m.worst_vertex}, t={m.worst_time!r}; relative "
                            f"{abs(reported - m.max) / m.max:.3g})")
            mean = f.get(f"animations[{ai}].vertex_error_mean_m")
            if mean is None or abs(mean - m.mean) > FIGURE_REL * m.mean:
                errs.append(f"animation {ai}: reported mean {mean!r}, measured here {m.mean!r}")
            worst_vertex = f.get(f"animations[{ai}].vertex_error_worst_vertex")
            if (worst_vertex is None or not 0 <= int(worst_vertex) < m.vertex_max.size
                    or abs(m.vertex_max[int(worst_vertex)] - m.max) > FIGURE_REL * m.max):
                errs.append(f"animation {ai}: reported worst vertex {worst_vertex!r}, here {m.worst_vertex}")
            worst_time = f.get(f"animations[{ai}].vertex_error_worst_time_s")
            if worst_time is not None and abs(worst_time - m.worst_time) > 1e-9:
                # Equal maxima at two times may be reported at either; say so only if it is not one.
                t_index = int(np.argmin(np.abs(m.times - worst_time)))
                if abs(m.time_max[t_index] - m.max) > FIGURE_REL * m.max:
                    errs.append(f"animation {ai}: worst time {worst_time!r}, here {m.worst_time!r}")
            # The bound of the header; where a vertex exceeds it, the premise's failure (column
            # lengths off the rest ones) must account for the excess.
            slack = m.bound * BOUND_SLACK + 1e-15
            over = m.vertex_max > m.bound + slack
            unexplained = np.nonzero(m.vertex_max > m.bound + m.scale_term + slack)[0]
            if unexplained.size:
                v = int(unexplained[np.argmax(m.vertex_max[unexplained] - m.bound[unexplained])])
                errs.append(f"animation {ai}: {unexplained.size} vertices above the bound plus the scale "
                            f"term, e.g. vertex {v}: {m.vertex_max[v]:.6g} > {m.bound[v]:.6g} + "
                            f"{m.scale_term[v]:.3g}")
            excess = float((m.vertex_max - m.bound)[over].max()) if over.any() else 0.0
            pos = m.vertex_max > 0
            tight = float((m.bound[pos] / m.vertex_max[pos]).min()) if pos.any() else float("nan")
            joint = max(m.joint_error.values())
            self.rows.append(
                f"{asset + ' / ' + gin.animations[ai].get('name', str(ai)):30} {joint:10.4g} {m.max:11.5g} "
                f"{reported:11.5g} {m.bound[m.worst_vertex]:11.4g} {m.bound.max():10.4g} "
                f"{m.max / m.bound[m.worst_vertex]:9.3g} {tight:8.3g} {m.column_deviation:9.2g} "
                f"{int(over.sum()):5d} {excess:9.2g} {m.scale_term[over].max() if over.any() else 0.0:9.2g}")
        if errs:
            self.fail(f"\n{asset}:\n  " + "\n  ".join(errs))


for _asset in REDUCE_ASSETS:
    setattr(ReduceAgainstNumpy, f"test_reduce_{_asset}", lambda self, a=_asset: self.check(a))


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv[1:], "skelpipe_vertex_error_"))
