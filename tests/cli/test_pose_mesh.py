#!/usr/bin/python3
"""The `pose_mesh` stage against skinning written here in numpy (issue 14, acceptances 1 and 2).

The reference: joint world matrices from the independent sampler tests/acceptance/gltf_reference.py,
JOINTS_n / WEIGHTS_n / POSITION / NORMAL / indices / inverseBindMatrices decoded by its accessor
code (sparse, strides, normalized and KHR_mesh_quantization integers), and glTF's skinning written
below from the specification (glTF 2.0 3.7.3.3): joint matrix = world(joint) x inverse bind matrix,
the vertex the weighted sum of the joint matrices applied to it (weights as stored), the skinned
node's own transform ignored; normals by the inverse transpose (times the sign of its determinant:
the normal of the posed triangle), strips and fans by 3.7.2.1.

- Acceptance 1: every skinned corpus asset, at the start, middle and end of every animation and at
  rest (the nodes' own TRS), written as OBJ and compared vertex by vertex with numpy: within 1e-5 of
  the mesh's size (the diagonal of the posed vertices' bounding box); the worst figure per asset is
  printed. Triangles: the file's faces in order are the glTF triangles (copied vertices included),
  with their winding; normals within 1e-6.
- Acceptance 2: OBJ, PLY, OFF and STL of two assets read by readers written here (text for OBJ and
  OFF, struct for binary PLY and STL): same vertex count in OBJ/PLY/OFF, 3 per triangle in STL, and
  the positions (1e-9 relative in the ASCII formats' 10 digits, float32 in the binary ones).
- `skinning: dqs` equals LBS where every vertex has one influence (CesiumMan with its weights made
  single), and elsewhere stays within a bound derived below from each vertex's per-influence
  positions and its weights' sum.
- Refusals through `skelpipe check` / `run`: several poses without {time}; an output that would
  replace a file the input reads (exit 1, the file named and untouched, nothing written); an asset
  without a skinned mesh (POSE_MESH_NO_SKINNED_MESH, exit 0); every_n_frames' file count.
"""

import base64
import json
import os
import pathlib
import shutil
import struct
import subprocess
import sys
import unittest

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
sys.path.insert(0, str(HERE.parent / "acceptance"))
import harness  # noqa: E402
import gltf_reference as R  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN", "")
CORPUS = pathlib.Path(os.environ.get("SKELPIPE_CORPUS_DIR", HERE.parent.parent.parent / "shared" / "corpus"))
TMP = None
SIZE_TOLERANCE = 1e-5   # of the mesh's bounding-box diagonal (acceptance 1)
NORMAL_TOLERANCE = 1e-6


def run(args, cwd=None):
    return subprocess.run([BIN] + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=600)


def corpus_assets():
    m = json.loads((CORPUS / "manifest.json").read_text())
    return [(a["name"], CORPUS / a["name"] / a["main_file"]) for a in m["assets"]]


def skinned_nodes(g):
    return [i for i, n in enumerate(g.nodes) if "mesh" in n and "skin" in n]


# ---- glTF skinning in numpy --------------------------------------------------------------------


def triangles_of(indices, mode):
    """glTF 2.0 3.7.2.1: lists, strips (v_i, v_{i+1+i%2}, v_{i+2-i%2}), fans (v_{i+1}, v_{i+2}, v_0);
    triangles that repeat a vertex are left out."""
    n = len(indices)
    if mode == 4:
        t = [indices[i:i + 3] for i in range(0, n - 2, 3)]
    elif mode == 5:
        t = [(indices[i], indices[i + 1 + i % 2], indices[i + 2 - i % 2]) for i in range(n - 2)]
    elif mode == 6:
        t = [(indices[i + 1], indices[i + 2], indices[0]) for i in range(n - 2)]
    else:
        t = []
    t = np.array(t, dtype=np.int64).reshape(-1, 3)
    keep = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
    return t[keep]


class Primitive:
    def __init__(self, g, mesh, p):
        src = g.json["meshes"][mesh]["primitives"][p]
        at = src["attributes"]
        self.positions = g.accessor(at["POSITION"])
        self.normals = g.accessor(at["NORMAL"]) if "NORMAL" in at else None
        joints, weights = [], []
        k = 0
        while f"JOINTS_{k}" in at:
            joints.append(g.accessor(at[f"JOINTS_{k}"]).astype(np.int64))
            weights.append(g.accessor(at[f"WEIGHTS_{k}"]))
            k += 1
        v = len(self.positions)
        self.joints = np.concatenate(joints, axis=1) if joints else np.zeros((v, 0), dtype=np.int64)
        self.weights = np.concatenate(weights, axis=1) if weights else np.zeros((v, 0))
        indices = g.accessor(src["indices"])[:, 0].astype(np.int64) if "indices" in src else np.arange(v)
        self.triangles = triangles_of(list(indices), src.get("mode", 4))


class SkinnedMesh:
    """Every skinned node's primitives (those with POSITION), in node and file order."""

    def __init__(self, g):
        self.g = g
        self.parts = []  # (skin index, [Primitive])
        for n in skinned_nodes(g):
            node = g.nodes[n]
            prims = [Primitive(g, node["mesh"], p) for p, src in enumerate(g.json["meshes"][node["mesh"]]["primitives"])
                     if "POSITION" in src["attributes"]]
            self.parts.append((node["skin"], prims))
        self.vertex_count = sum(len(p.positions) for _, ps in self.parts for p in ps)
        self.has_normals = all(p.normals is not None for _, ps in self.parts for p in ps)
        tris, base = [], 0
        for _, ps in self.parts:
            for p in ps:
                tris.append(p.triangles + base)
                base += len(p.positions)
        self.triangles = np.concatenate(tris) if tris else np.zeros((0, 3), dtype=np.int64)

    def joint_matrices(self, skin, anim, times, pointer=True):
        """(T, J, 4, 4): world(joint) x inverse bind matrix; anim None: the rest pose."""
        s = self.g.skins[skin]
        joints = s["joints"]
        if "inverseBindMatrices" in s:
            ibm = self.g.accessor(s["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major
        else:
            ibm = np.broadcast_to(np.eye(4), (len(joints), 4, 4))
        pose = self.g.pose(anim, np.asarray(times, dtype=np.float64), joints, pointer=pointer)
        world = np.stack([pose[j]["world_matrix"] for j in joints], axis=1)  # (T, J, 4, 4)
        return world @ ibm[None]

    def pose(self, anim, times, pointer=True):
        """[(positions (V, 3), normals (V, 3) or None, (V, 4))] per time: LBS, and for the DQS bound
        (test_dqs_stays_within_its_bound_of_lbs) LBS with the weights renormalised (columns 0-2) and
        the spread of the vertex's per-influence positions (column 3)."""
        out = []
        mats = [self.joint_matrices(skin, anim, times, pointer) for skin, _ in self.parts]
        for t in range(len(times)):
            pos, nrm, spread = [], [], []
            for (skin, prims), per_time in zip(self.parts, mats):
                jm = per_time[t]
                for p in prims:
                    blend = np.einsum("vk,vkij->vij", p.weights, jm[p.joints])  # sum_k w_k J_k
                    h = np.concatenate([p.positions, np.ones((len(p.positions), 1))], axis=1)
                    pos.append(np.einsum("vij,vj->vi", blend, h)[:, :3])
                    each = np.einsum("vkij,vj->vki", jm[p.joints], h)[:, :, :3]  # J_k p for every slot
                    used = p.weights > 0
                    d = np.linalg.norm(each[:, :, None, :] - each[:, None, :, :], axis=3)
                    d[~(used[:, :, None] & used[:, None, :])] = 0
                    far = d.max(axis=(1, 2)) if d.size else np.zeros(len(p.positions))
                    total = p.weights.sum(axis=1)
                    renormalised = pos[-1] / np.where(total != 0, total, 1.0)[:, None]
                    spread.append(np.concatenate([renormalised, far[:, None]], axis=1))
                    if p.normals is not None:
                        a = blend[:, :3, :3]
                        det = np.linalg.det(a)
                        ok = np.abs(det) > 1e-300
                        n = np.zeros_like(p.normals)
                        inv_t = np.linalg.inv(a[ok]).transpose(0, 2, 1)
                        n[ok] = np.einsum("vij,vj->vi", inv_t, p.normals[ok]) * np.sign(det[ok])[:, None]
                        length = np.linalg.norm(n, axis=1)
                        n[length > 0] /= length[length > 0, None]
                        nrm.append(n)
            out.append((np.concatenate(pos), np.concatenate(nrm) if self.has_normals else None, np.concatenate(spread)))
        return out


def size_of(positions):
    d = float(np.linalg.norm(positions.max(axis=0) - positions.min(axis=0)))
    return d if d > 0 else 1.0


# ---- independent mesh file readers -------------------------------------------------------------


def read_obj(data):
    v, vn, f = [], [], []
    for line in data.decode().splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "v":
            v.append([float(x) for x in w[1:4]])
        elif w[0] == "vn":
            vn.append([float(x) for x in w[1:4]])
        elif w[0] == "f":
            f.append([int(c.split("/")[0]) - 1 for c in w[1:]])
    return np.array(v), (np.array(vn) if vn else None), np.array(f, dtype=np.int64).reshape(-1, 3)


def read_off(data):
    words = [w for line in data.decode().splitlines() if not line.startswith("#") for w in line.split()]
    assert words[0] == "OFF", words[:3]
    nv, nf = int(words[1]), int(words[2])
    at = 4
    v = np.array(words[at:at + 3 * nv], dtype=np.float64).reshape(nv, 3)
    at += 3 * nv
    f = []
    for _ in range(nf):
        k = int(words[at])
        f.append([int(x) for x in words[at + 1:at + 1 + k]])
        at += 1 + k
    return v, None, np.array(f, dtype=np.int64).reshape(-1, 3)


PLY_TYPES = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h", "ushort": "H",
             "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I", "float": "f", "float32": "f",
             "double": "d", "float64": "d"}


def read_ply(data):
    """Binary little-endian PLY: {element: [dict per record]} plus the header's property names."""
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert header[0] == "ply" and header[1] == "format binary_little_endian 1.0", header[:2]
    elements = []
    for line in header:
        w = line.split()
        if w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property":
            elements[-1][2].append(("list", w[2], w[3], w[4]) if w[1] == "list" else (w[1], w[2]))
    at, out = end, {}
    for name, count, props in elements:
        rows = []
        for _ in range(count):
            row = {}
            for p in props:
                if p[0] == "list":
                    (k,) = struct.unpack_from("<" + PLY_TYPES[p[1]], data, at)
                    at += struct.calcsize(PLY_TYPES[p[1]])
                    fmt = "<%d%s" % (k, PLY_TYPES[p[2]])
                    row[p[3]] = list(struct.unpack_from(fmt, data, at))
                    at += struct.calcsize(fmt)
                else:
                    fmt = "<" + PLY_TYPES[p[0]]
                    (row[p[1]],) = struct.unpack_from(fmt, data, at)
                    at += struct.calcsize(fmt)
            rows.append(row)
        out[name] = (rows, props)
    assert at == len(data), f"{len(data) - at} bytes after the last element"
    return out


def ply_mesh(data):
    els = read_ply(data)
    verts, props = els["vertex"]
    names = [p[1] for p in props]
    v = np.array([[r["x"], r["y"], r["z"]] for r in verts])
    vn = np.array([[r["nx"], r["ny"], r["nz"]] for r in verts]) if "nx" in names else None
    f = np.array([r["vertex_indices"] for r in els["face"][0]], dtype=np.int64).reshape(-1, 3)
    return v, vn, f, [p[0] for p in props]


def read_stl(data):
    """Binary STL: 80-byte header, uint32 count, then per facet normal + 3 corners (float32) and a
    uint16 attribute. Returns the corners (F, 3, 3)."""
    (count,) = struct.unpack_from("<I", data, 80)
    assert len(data) == 84 + 50 * count, (len(data), count)
    corners = np.array([struct.unpack_from("<12f", data, 84 + 50 * i)[3:] for i in range(count)]).reshape(count, 3, 3)
    return corners


# ---- comparisons -------------------------------------------------------------------------------


def compare(case, mesh, file_v, file_vn, file_f, want_pos, want_nrm, label):
    """Relative error (of the mesh's size) of the file's vertices against numpy; asserts the
    vertex count, the originals' positions, the faces in triangle order and the normals."""
    n = mesh.vertex_count
    case.assertGreaterEqual(len(file_v), n, label)
    size = size_of(want_pos)
    err = float(np.abs(file_v[:n] - want_pos).max()) / size
    case.assertLessEqual(err, SIZE_TOLERANCE, f"{label}: worst vertex {err:.3g} of the size {size:.4g}")
    # Face i of the file is the i-th glTF triangle: the same corner positions in the same order,
    # whether it uses the originals or copies of them (appended after the originals).
    case.assertEqual(len(file_f), len(mesh.triangles), label)
    if len(file_f):
        corner_err = float(np.abs(file_v[file_f] - want_pos[mesh.triangles]).max()) / size
        case.assertLessEqual(corner_err, SIZE_TOLERANCE, f"{label}: faces are not the glTF triangles in order")
    if want_nrm is not None and file_vn is not None:
        nerr = float(np.abs(file_vn[:n] - want_nrm).max())
        case.assertLessEqual(nerr, NORMAL_TOLERANCE, f"{label}: worst normal component {nerr:.3g}")
    return err


def pipeline(d, asset, stages):
    (d / "p.yaml").write_text("version: 1\ninputs: [" + json.dumps(str(asset)) + "]\nstages:\n  - load: {}\n" +
                              "".join(f"  - pose_mesh: {s}\n" for s in stages))
    return run(["run", d / "p.yaml", "--report", d / "r.json"], cwd=d)


def animation_times(g, a):
    keys = g.key_times(a)
    start, end = float(keys.min()), float(keys.max())
    return [start, (start + end) / 2, end]


class Acceptance1SkinningMatchesNumpy(unittest.TestCase):
    worst = {}

    @classmethod
    def setUpClass(cls):
        cls.assets = [(name, path) for name, path in corpus_assets() if skinned_nodes(R.Gltf(str(path)))]

    def test_corpus_has_the_skinned_assets(self):
        names = {n for n, _ in self.assets}
        for want in ("CesiumMan", "RiggedSimple", "SimpleSkin", "Fox", "Fox_gltfpack", "PAB_Man", "PAB_Walk",
                     "PAB_Walk_CubicSpline", "PAB_Arnaud_Atlas", "CMU_01_01", "CMU_01_01_gltfpack", "Boxing_Toes",
                     "SkinnedCylinder", "SkinnedCylinder_CubicSpline", "AnimationPointer", "QuadSkin"):
            self.assertIn(want, names)

    def test_every_skinned_asset_at_rest_and_three_times_per_animation(self):
        lines = []
        for name, path in self.assets:
            with self.subTest(asset=name):
                g = R.Gltf(str(path))
                mesh = SkinnedMesh(g)
                d = harness.fresh_dir(TMP, "acc1_" + name)
                stages = ['{ rest: true, output: "out/rest/{stem}.obj" }']
                for a in range(len(g.animations)):
                    times = ", ".join(repr(t) for t in animation_times(g, a))
                    stages.append(f'{{ animations: ["{a}"], times: [{times}], output: "out/a{a}/{{stem}}_{{time}}.obj" }}')
                r = pipeline(d, path, stages)
                self.assertEqual(r.returncode, 0, r.stderr)
                stem = path.stem
                worst, where, normals = 0.0, "", 0.0
                rest_file = read_obj((d / "out" / "rest" / f"{stem}.obj").read_bytes())
                (want, want_n, _), = mesh.pose(None, [0.0])
                e = compare(self, mesh, *rest_file, want, want_n, f"{name} rest")
                worst, where = max((worst, where), (e, "rest"))
                for a in range(len(g.animations)):
                    times = animation_times(g, a)
                    files = [read_obj((d / "out" / f"a{a}" / f"{stem}_{t:.3f}.obj").read_bytes()) for t in times]
                    has_pointer = any(ch.pointer is not None for ch in g.channels(a))
                    # KHR_animation_pointer node channels may or may not be applied (test_sample_vs_reference
                    # allows both); the interpretation that fits is the one measured.
                    best = None
                    for pointer in ((True, False) if has_pointer else (True,)):
                        posed = mesh.pose(a, times, pointer=pointer)
                        errs = [float(np.abs(f[0][:mesh.vertex_count] - p[0]).max()) / size_of(p[0])
                                for f, p in zip(files, posed)]
                        if best is None or max(errs) < best[0]:
                            best = (max(errs), pointer, posed)
                    for t, f, (want, want_n, _) in zip(times, files, best[2]):
                        e = compare(self, mesh, *f, want, want_n, f"{name} animations[{a}] t={t:.4f}")
                        worst, where = max((worst, where), (e, f"animations[{a}] t={t:.3f}"))
                        if want_n is not None:
                            normals = max(normals, float(np.abs(f[1][:mesh.vertex_count] - want_n).max()))
                dup = max(len(read_obj((d / "out" / "rest" / f"{stem}.obj").read_bytes())[0]) - mesh.vertex_count, 0)
                lines.append(f"  {name:28s} {mesh.vertex_count:5d} vertices {len(mesh.triangles):5d} triangles "
                             f"{len(g.animations)} animations: worst {worst:.2e} of the size ({where})"
                             + (f", normals {normals:.1e}" if mesh.has_normals else ", no normals")
                             + (f", {dup} vertices copied" if dup else ""))
        print("\nacceptance 1, pose_mesh (OBJ) against numpy LBS, worst vertex error / bounding-box diagonal:")
        print("\n".join(lines))


class Acceptance2Formats(unittest.TestCase):
    def test_every_format_reads_back_with_an_independent_reader(self):
        for name, main in (("CesiumMan", "cesium_man.gltf"), ("Fox", "Fox.glb")):
            with self.subTest(asset=name):
                path = CORPUS / name / main
                g = R.Gltf(str(path))
                mesh = SkinnedMesh(g)
                t = animation_times(g, 0)[1]
                d = harness.fresh_dir(TMP, "acc2_" + name)
                r = pipeline(d, path, [f'{{ animations: ["0"], times: [{t!r}], format: {f}, '
                                       f'output: "out/{{stem}}.{{format}}" }}' for f in ("obj", "ply", "off", "stl")])
                self.assertEqual(r.returncode, 0, r.stderr)
                (want, want_n, _), = mesh.pose(0, [t])
                stem = path.stem
                obj = read_obj((d / "out" / f"{stem}.obj").read_bytes())
                off = read_off((d / "out" / f"{stem}.off").read_bytes())
                pv, pvn, pf, ptypes = ply_mesh((d / "out" / f"{stem}.ply").read_bytes())
                self.assertEqual(set(ptypes), {"float"})
                corners = read_stl((d / "out" / f"{stem}.stl").read_bytes())
                n = mesh.vertex_count
                scale = float(np.abs(want).max())
                for label, (v, vn, f), rel in (("obj", obj, 1e-9), ("off", off, 1e-9), ("ply", (pv, pvn, pf), 2e-7)):
                    self.assertEqual(len(v), len(obj[0]), label)  # the same vertices, copies included
                    compare(self, mesh, v, vn, f, want, want_n, f"{name} {label}")
                    # ASCII: 10 significant digits; PLY: float32.
                    self.assertLessEqual(float(np.abs(v[:n] - want).max()), rel * scale, label)
                    np.testing.assert_array_equal(f, obj[2], label)
                self.assertEqual(pvn is not None, mesh.has_normals)
                self.assertEqual(len(corners), len(mesh.triangles))
                self.assertLessEqual(float(np.abs(corners - want[mesh.triangles]).max()), 2e-7 * scale, "stl")


def single_influence_copy(src, dst):
    """CesiumMan (embedded buffers) with each vertex's weight moved onto its largest influence:
    WEIGHTS_0 points to a new buffer of FLOAT weights (1, 0, 0, 0) in the joint slot it had."""
    doc = json.loads(src.read_text())
    g = R.Gltf(str(src))
    for mesh in doc["meshes"]:
        for p in mesh["primitives"]:
            w = g.accessor(p["attributes"]["WEIGHTS_0"])
            one = np.zeros_like(w, dtype=np.float32)
            one[np.arange(len(w)), w.argmax(axis=1)] = 1
            data = one.tobytes()
            doc["buffers"].append({"byteLength": len(data),
                                   "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()})
            doc["bufferViews"].append({"buffer": len(doc["buffers"]) - 1, "byteLength": len(data)})
            doc["accessors"].append({"bufferView": len(doc["bufferViews"]) - 1, "componentType": 5126,
                                     "count": len(w), "type": "VEC4"})
            p["attributes"]["WEIGHTS_0"] = len(doc["accessors"]) - 1
    dst.write_text(json.dumps(doc))


class DualQuaternions(unittest.TestCase):
    def test_dqs_equals_lbs_where_every_vertex_has_one_influence(self):
        d = harness.fresh_dir(TMP, "dqs_single")
        single_influence_copy(CORPUS / "CesiumMan" / "cesium_man.gltf", d / "single.gltf")
        g = R.Gltf(str(d / "single.gltf"))
        mesh = SkinnedMesh(g)
        times = animation_times(g, 0)
        ts = ", ".join(repr(t) for t in times)
        r = pipeline(d, d / "single.gltf", [f'{{ times: [{ts}], skinning: lbs, output: "lbs/{{stem}}_{{time}}.obj" }}',
                                            f'{{ times: [{ts}], skinning: dqs, output: "dqs/{{stem}}_{{time}}.obj" }}'])
        self.assertEqual(r.returncode, 0, r.stderr)
        worst = 0.0
        for t, (want, want_n, _) in zip(times, mesh.pose(0, times)):
            lbs = read_obj((d / "lbs" / f"single_{t:.3f}.obj").read_bytes())
            dqs = read_obj((d / "dqs" / f"single_{t:.3f}.obj").read_bytes())
            compare(self, mesh, *dqs, want, want_n, f"dqs t={t}")
            diff = float(np.abs(dqs[0] - lbs[0]).max()) / size_of(want)
            self.assertLessEqual(diff, 1e-9, f"t={t}: DQS and LBS differ by {diff:.3g} of the size")
            self.assertLessEqual(float(np.abs(dqs[1] - lbs[1]).max()), 1e-9)
            worst = max(worst, diff)
        print(f"\n  single-influence CesiumMan: |dqs - lbs| <= {worst:.1e} of the size")

    # The bound: with weights w_k summing to s, both blend the positions p_k = J_k p the vertex would
    # have on each of its joints alone: LBS is s m, m = sum (w_k / s) p_k on their convex hull; DQS
    # renormalises the weights and moves along the screw motions between them (by less than half a
    # turn), so it stays within the spread max |p_k - p_l| of m (asserted, + the file's 1e-5 of the
    # size). Hence |DQS - LBS| <= max_kl |p_k - p_l| + |1 - s| |m|.
    def test_dqs_stays_within_its_bound_of_lbs(self):
        lines = []
        for name, main in (("CesiumMan", "cesium_man.gltf"), ("Fox", "Fox.glb"), ("SkinnedCylinder", "03_skinned_cylinder.gltf"),
                           ("RiggedSimple", "rigged_simple.gltf"), ("PAB_Walk", "PAB_Walk.glb")):
            with self.subTest(asset=name):
                path = CORPUS / name / main
                g = R.Gltf(str(path))
                mesh = SkinnedMesh(g)
                times = animation_times(g, 0)
                ts = ", ".join(repr(t) for t in times)
                d = harness.fresh_dir(TMP, "dqs_" + name)
                r = pipeline(d, path, [f'{{ animations: ["0"], times: [{ts}], skinning: dqs, output: "dqs/{{stem}}_{{time}}.obj" }}'])
                self.assertEqual(r.returncode, 0, r.stderr)
                worst_ratio, moved = 0.0, 0.0
                for t, (want, _, extra) in zip(times, mesh.pose(0, times)):
                    v = read_obj((d / "dqs" / f"{path.stem}_{t:.3f}.obj").read_bytes())[0][:mesh.vertex_count]
                    size = size_of(want)
                    renormalised, spread = extra[:, :3], extra[:, 3]
                    gap = np.linalg.norm(v - renormalised, axis=1)
                    over = gap - spread - SIZE_TOLERANCE * size
                    self.assertLessEqual(float(over.max()), 0.0,
                                         f"t={t}: vertex {int(over.argmax())} is {gap[over.argmax()]:.3g} from LBS "
                                         f"of its renormalised weights, its influences spread {spread[over.argmax()]:.3g}")
                    wide = spread > 1e-9 * size
                    if wide.any():
                        worst_ratio = max(worst_ratio, float((gap[wide] / spread[wide]).max()))
                    moved = max(moved, float(np.linalg.norm(v - want, axis=1).max()) / size)
                lines.append(f"  {name:16s} max |dqs - lbs| {moved:.2e} of the size; |dqs - lbs renormalised| at most "
                             f"{worst_ratio:.2f} of the vertex's spread")
                if name == "SkinnedCylinder":
                    self.assertGreater(moved, 1e-4, "DQS should differ from LBS on the twisting cylinder")
        print("\n  DQS against numpy LBS:\n" + "\n".join(lines))


class StageBehaviour(unittest.TestCase):
    def test_several_poses_without_time_are_refused_at_check(self):
        d = harness.fresh_dir(TMP, "no_time")
        asset = CORPUS / "Fox" / "Fox.glb"
        for opts in ("times: [0.0, 0.5]", "times: [0.5], rest: true", "every_n_frames: 5"):
            with self.subTest(options=opts):
                (d / "p.yaml").write_text(f'version: 1\ninputs: ["{asset}"]\nstages:\n  - load: {{}}\n'
                                          f'  - pose_mesh: {{ {opts}, output: "{{stem}}.obj" }}\n')
                r = run(["check", d / "p.yaml"])
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertIn("put {time} in it", r.stderr)
                self.assertIn("output", r.stderr)
        # One pose needs no {time}.
        (d / "p.yaml").write_text(f'version: 1\ninputs: ["{asset}"]\nstages:\n  - load: {{}}\n'
                                  f'  - pose_mesh: {{ times: [0.5], output: "{{stem}}.obj" }}\n')
        self.assertEqual(run(["check", d / "p.yaml"]).returncode, 0)

    def test_an_output_that_would_replace_a_file_the_input_reads_is_refused(self):
        # SimpleSkin with its buffer in an external file that the rest pose's name would replace.
        d = harness.fresh_dir(TMP, "replace")
        doc = json.loads((CORPUS / "SimpleSkin" / "simple_skin.gltf").read_text())
        for b in doc["buffers"]:
            self.assertTrue(b["uri"].startswith("data:"))
        data = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
        (d / "skin_rest_rest.obj").write_bytes(data)
        doc["buffers"][0]["uri"] = "skin_rest_rest.obj"
        (d / "skin.gltf").write_text(json.dumps(doc))
        r = pipeline(d, d / "skin.gltf", ['{ rest: true, times: [0.5, 1.0], output: "{stem}_{animation}_{time}.obj" }'])
        self.assertEqual(r.returncode, 1, r.stderr)
        errors = harness.error_lines(r.stderr)
        self.assertTrue(errors, r.stderr)
        self.assertIn("skin_rest_rest.obj", r.stderr)
        self.assertEqual((d / "skin_rest_rest.obj").read_bytes(), data, "the input's buffer was touched")
        self.assertEqual(sorted(p.name for p in d.iterdir()), ["p.yaml", "r.json", "skin.gltf", "skin_rest_rest.obj"],
                         "no mesh file may be written when one is refused")
        self.assertEqual(harness.temporaries(d), [])

    def test_an_asset_without_a_skinned_mesh_warns_and_writes_nothing(self):
        d = harness.fresh_dir(TMP, "no_skin")
        r = pipeline(d, CORPUS / "BoxAnimated" / "box_animated.gltf",
                     ['{ rest: true, times: [0.5], output: "out/{stem}_{time}.obj" }'])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("POSE_MESH_NO_SKINNED_MESH", r.stderr)
        self.assertFalse((d / "out").exists())
        rep = json.loads((d / "r.json").read_text())
        stage = [s for s in rep["files"][0]["stages"] if s["stage"] == "pose_mesh"][0]
        self.assertEqual([w["code"] for w in stage["warnings"]], ["POSE_MESH_NO_SKINNED_MESH"])

    def test_time_takes_as_many_decimals_as_keep_the_times_apart(self):
        d = harness.fresh_dir(TMP, "digits")
        r = pipeline(d, CORPUS / "Fox" / "Fox.glb",
                     ['{ times: [0.1001, 0.1002, 0.5], animations: [Walk], output: "out/{stem}_{time}.obj" }'])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(p.name for p in (d / "out").iterdir()),
                         ["Fox_0.1001.obj", "Fox_0.1002.obj", "Fox_0.5000.obj"])
        d = harness.fresh_dir(TMP, "digits3")
        r = pipeline(d, CORPUS / "Fox" / "Fox.glb", ['{ times: [0.1, 0.25], animations: [Walk], output: "out/{stem}_{time}.obj" }'])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(p.name for p in (d / "out").iterdir()), ["Fox_0.100.obj", "Fox_0.250.obj"])

    def test_dqs_calls_a_zero_scale_joint_singular(self):
        d = harness.fresh_dir(TMP, "singular")
        r = pipeline(d, CORPUS / "UnassignedSkeleton" / "unassigned-skeleton.gltf",
                     ['{ rest: true, skinning: dqs, output: "out/{stem}_{time}.obj" }'])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("is singular", r.stderr)
        self.assertNotIn("mirrors", r.stderr)

    def test_every_n_frames_writes_every_nth_key_time(self):
        d = harness.fresh_dir(TMP, "every_n")
        path = CORPUS / "CesiumMan" / "cesium_man.gltf"
        g = R.Gltf(str(path))
        keys = g.key_times(0)
        self.assertEqual(len(keys), 49)
        r = pipeline(d, path, ['{ every_n_frames: 10, output: "out/{stem}_{time}.obj" }'])
        self.assertEqual(r.returncode, 0, r.stderr)
        picked = keys[::10]
        self.assertEqual(sorted(p.name for p in (d / "out").iterdir()), sorted(f"cesium_man_{t:.3f}.obj" for t in picked))
        mesh = SkinnedMesh(g)
        for t, (want, want_n, _) in zip(picked, mesh.pose(0, picked)):
            compare(self, mesh, *read_obj((d / "out" / f"cesium_man_{t:.3f}.obj").read_bytes()), want, want_n, f"t={t}")
        rep = json.loads((d / "r.json").read_text())
        stage = [s for s in rep["files"][0]["stages"] if s["stage"] == "pose_mesh"][0]
        self.assertEqual(stage["figures"]["animations[0].meshes_written"], len(picked))
        self.assertEqual(stage["figures"]["animations[0].vertices"], mesh.vertex_count)
        self.assertEqual(stage["figures"]["animations[0].triangles"], len(mesh.triangles))


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_pose_mesh_"))
