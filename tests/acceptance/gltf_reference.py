"""Independent glTF 2.0 reader, animation sampler and forward kinematics in Python + numpy.

Written from the glTF 2.0 specification (sections 3.6 Buffers/Accessors, 3.7 Nodes, 3.8 Skins,
3.11 Animations, Appendix C Interpolation), not from skelpipe's code, so that the acceptance
tests compare skelpipe against a second implementation. Everything is float64.

Conventions (shared/KINEMATICS.md): quaternions are stored (x, y, z, w), Hamilton product;
local transform L = T * R * S or the node's matrix; W(node) = W(parent) * L(node), roots are the
nodes without a parent. The world rotation of a node is the quaternion product of the local
rotations along its chain (a matrix node contributes the rotation of its polar decomposition),
not the normalised world matrix.

Used as a library by the acceptance tests, and as a small command line for debugging:

    /usr/bin/python3 gltf_reference.py sample FILE [--animation all|INDEX|NAME]
                                       (--keys | --fps N | --times T1,T2,...) [--out F]
    /usr/bin/python3 gltf_reference.py accessor FILE INDEX

`sample` writes the same "skelpipe-samples/1" JSON as `skelpipe sample`.
"""

from __future__ import annotations

import base64
import json
import math
import os
import struct
import sys
import urllib.parse

import numpy as np

# --------------------------------------------------------------------------------------------
# Accessors
# --------------------------------------------------------------------------------------------

COMPONENT_DTYPES = {
    5120: np.dtype("<i1"),  # BYTE
    5121: np.dtype("<u1"),  # UNSIGNED_BYTE
    5122: np.dtype("<i2"),  # SHORT
    5123: np.dtype("<u2"),  # UNSIGNED_SHORT
    5125: np.dtype("<u4"),  # UNSIGNED_INT
    5126: np.dtype("<f4"),  # FLOAT
}
# type -> (columns, rows); a vector is one column
TYPE_SHAPES = {
    "SCALAR": (1, 1),
    "VEC2": (1, 2),
    "VEC3": (1, 3),
    "VEC4": (1, 4),
    "MAT2": (2, 2),
    "MAT3": (3, 3),
    "MAT4": (4, 4),
}

GLB_MAGIC = 0x46546C67
GLB_CHUNK_JSON = 0x4E4F534A
GLB_CHUNK_BIN = 0x004E4942


class GltfError(Exception):
    """Malformed or unsupported input, with the JSON path of the offending object."""

    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}")
        self.gltf_path = path


def _element_layout(acc_type: str, component_type: int):
    """(element byte size, column stride, columns, rows) with the spec's column padding:
    each matrix column starts on a 4-byte boundary (MAT2 of 1-byte, MAT3 of 1- and 2-byte
    components are padded)."""
    if acc_type not in TYPE_SHAPES:
        raise ValueError(f"unknown accessor type {acc_type!r}")
    if component_type not in COMPONENT_DTYPES:
        raise ValueError(f"unknown componentType {component_type}")
    cols, rows = TYPE_SHAPES[acc_type]
    csize = COMPONENT_DTYPES[component_type].itemsize
    col_bytes = rows * csize
    if cols > 1:
        col_stride = (col_bytes + 3) // 4 * 4
    else:
        col_stride = col_bytes
    return cols * col_stride, col_stride, cols, rows


def normalize_integers(raw: np.ndarray, component_type: int) -> np.ndarray:
    """glTF 2.0 3.11 / KHR_mesh_quantization: normalized integer -> float."""
    x = raw.astype(np.float64)
    if component_type == 5120:
        return np.maximum(x / 127.0, -1.0)
    if component_type == 5121:
        return x / 255.0
    if component_type == 5122:
        return np.maximum(x / 32767.0, -1.0)
    if component_type == 5123:
        return x / 65535.0
    if component_type == 5125:  # not allowed by the spec; decode the obvious way
        return x / 4294967295.0
    return x


def _decode_data_uri(uri: str) -> bytes:
    header, sep, payload = uri.partition(",")
    if not sep:
        raise ValueError("data URI without ','")
    if header.endswith(";base64"):
        return base64.b64decode(payload)
    return urllib.parse.unquote_to_bytes(payload)


# --------------------------------------------------------------------------------------------
# Quaternions (x, y, z, w), vectorised over leading axes
# --------------------------------------------------------------------------------------------


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a*b of (..., 4) arrays stored (x, y, z, w)."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def qconj(q: np.ndarray) -> np.ndarray:
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def qnormalize(q: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    n = np.where(n == 0.0, 1.0, n)
    return q / n


def qangle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle (radians, in [0, pi]) between the rotations a and b, treating q and -q as
    the same rotation and ignoring the quaternions' norms."""
    a = qnormalize(np.asarray(a, dtype=np.float64))
    b = qnormalize(np.asarray(b, dtype=np.float64))
    rel = qmul(qconj(a), b)
    return 2.0 * np.arctan2(np.linalg.norm(rel[..., :3], axis=-1), np.abs(rel[..., 3]))


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternion (normalised first) -> (..., 3, 3) rotation matrix."""
    q = qnormalize(q)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - z * w)
    m[..., 0, 2] = 2 * (x * z + y * w)
    m[..., 1, 0] = 2 * (x * y + z * w)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - x * w)
    m[..., 2, 0] = 2 * (x * z - y * w)
    m[..., 2, 1] = 2 * (y * z + x * w)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """3x3 rotation matrix -> unit quaternion (x, y, z, w), Shepperd's method."""
    r = np.asarray(r, dtype=np.float64)
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    cands = [tr, r[0, 0], r[1, 1], r[2, 2]]
    k = int(np.argmax(cands))
    if k == 0:
        s = math.sqrt(max(tr + 1.0, 0.0)) * 2
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    elif k == 1:
        s = math.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 0.0)) * 2
        q = [0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s]
    elif k == 2:
        s = math.sqrt(max(1.0 + r[1, 1] - r[0, 0] - r[2, 2], 0.0)) * 2
        q = [(r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s]
    else:
        s = math.sqrt(max(1.0 + r[2, 2] - r[0, 0] - r[1, 1], 0.0)) * 2
        q = [(r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s, (r[1, 0] - r[0, 1]) / s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def decompose_matrix(m: np.ndarray):
    """Column-major-decoded 4x4 matrix -> (translation, rotation quaternion, scale).
    Scale = column norms (the x scale takes the sign when det < 0); rotation = polar factor."""
    t = m[:3, 3].copy()
    a = m[:3, :3]
    s = np.linalg.norm(a, axis=0)
    if np.linalg.det(a) < 0:
        s[0] = -s[0]
    safe = np.where(s == 0.0, 1.0, s)
    r = a / safe
    # re-orthonormalise (polar decomposition) before trusting it
    u, _, vt = np.linalg.svd(r)
    r = u @ vt
    if np.linalg.det(r) < 0:  # only with a zero scale
        u[:, -1] = -u[:, -1]
        r = u @ vt
    return t, matrix_to_quat(r), s


def trs_matrices(t: np.ndarray, q: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(N,3),(N,4),(N,3) -> (N,4,4) = T * R * S."""
    n = t.shape[0]
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = quat_to_matrix(q) * s[:, None, :]
    m[:, :3, 3] = t
    m[:, 3, 3] = 1.0
    return m


# --------------------------------------------------------------------------------------------
# Interpolation (glTF 2.0 Appendix C)
# --------------------------------------------------------------------------------------------


def slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Vectorised shortest-arc slerp of unit quaternions (N,4), u (N,)."""
    d = np.sum(q0 * q1, axis=-1)
    q1 = np.where((d < 0.0)[:, None], -q1, q1)
    # angle between the 4D vectors, robust near 0
    theta = 2.0 * np.arctan2(np.linalg.norm(q0 - q1, axis=-1), np.linalg.norm(q0 + q1, axis=-1))
    sin_t = np.sin(theta)
    small = sin_t < 1e-12
    safe = np.where(small, 1.0, sin_t)
    w0 = np.where(small, 1.0 - u, np.sin((1.0 - u) * theta) / safe)
    w1 = np.where(small, u, np.sin(u * theta) / safe)
    return qnormalize(w0[:, None] * q0 + w1[:, None] * q1)


def sample_sampler(keys: np.ndarray, values: np.ndarray, interpolation: str, times: np.ndarray,
                   rotation: bool) -> np.ndarray:
    """Evaluate one animation sampler at `times`.

    keys (m,), values (m, c) for STEP/LINEAR or (3m, c) stored per key as (in-tangent a,
    value v, out-tangent b) for CUBICSPLINE. Clamped to the end values outside [keys[0], keys[-1]].
    For rotations the LINEAR case slerps (shortest arc) between normalised keys, and every
    result is normalised."""
    keys = np.asarray(keys, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64)
    m = keys.shape[0]
    if m == 0:
        raise ValueError("sampler without keys")
    if interpolation == "CUBICSPLINE":
        if values.shape[0] != 3 * m:
            raise ValueError(f"CUBICSPLINE output has {values.shape[0]} elements, expected {3 * m}")
        a = values[0::3]
        v = values[1::3]
        b = values[2::3]
    else:
        if values.shape[0] != m:
            raise ValueError(f"output has {values.shape[0]} elements, expected {m}")
        v = values
    if rotation and interpolation != "CUBICSPLINE":
        v = qnormalize(v)
    if m == 1:
        out = np.repeat(v[:1], times.shape[0], axis=0)
        return qnormalize(out) if rotation else out

    if interpolation == "STEP":
        k = np.clip(np.searchsorted(keys, times, side="right") - 1, 0, m - 1)
        out = v[k]
        return qnormalize(out) if rotation else out

    k = np.clip(np.searchsorted(keys, times, side="right") - 1, 0, m - 2)
    t0 = keys[k]
    t1 = keys[k + 1]
    td = t1 - t0
    u = np.clip((times - t0) / td, 0.0, 1.0)

    if interpolation == "LINEAR":
        if rotation:
            return slerp(v[k], v[k + 1], u)
        return v[k] * (1.0 - u)[:, None] + v[k + 1] * u[:, None]

    if interpolation == "CUBICSPLINE":
        u2 = u * u
        u3 = u2 * u
        h00 = 2 * u3 - 3 * u2 + 1
        h10 = u3 - 2 * u2 + u
        h01 = -2 * u3 + 3 * u2
        h11 = u3 - u2
        out = (h00[:, None] * v[k] + (td * h10)[:, None] * b[k] + h01[:, None] * v[k + 1]
               + (td * h11)[:, None] * a[k + 1])
        return qnormalize(out) if rotation else out

    raise ValueError(f"unknown interpolation {interpolation!r}")


# --------------------------------------------------------------------------------------------
# The document
# --------------------------------------------------------------------------------------------


class Channel:
    __slots__ = ("index", "node", "path", "sampler", "pointer")

    def __init__(self, index, node, path, sampler, pointer=None):
        self.index = index
        self.node = node  # int or None
        self.path = path  # translation / rotation / scale / weights / pointer / other
        self.sampler = sampler
        self.pointer = pointer  # KHR_animation_pointer JSON pointer, when path == "pointer"


class Gltf:
    """One glTF 2.0 asset (.gltf with external or data: buffers, or .glb)."""

    def __init__(self, path: str):
        self.path = os.path.abspath(path)
        self.dir = os.path.dirname(self.path)
        with open(self.path, "rb") as f:
            data = f.read()
        self.glb_bin = None
        self.is_glb = data[:4] == b"glTF"
        if self.is_glb:
            self.json = self._parse_glb(data)
        else:
            self.json = json.loads(data.decode("utf-8"))
        self._buffers = {}
        self._accessor_cache = {}
        nodes = self.json.get("nodes", [])
        self.parent = {}
        for i, n in enumerate(nodes):
            for c in n.get("children", []):
                if c in self.parent:
                    raise GltfError(f"/nodes/{i}/children", f"node {c} has two parents")
                self.parent[c] = i
        self.roots = [i for i in range(len(nodes)) if i not in self.parent]

    # ---- containers ------------------------------------------------------------------------
    def _parse_glb(self, data: bytes):
        if len(data) < 20:
            raise GltfError("", "GLB shorter than its header")
        magic, version, length = struct.unpack_from("<III", data, 0)
        if magic != GLB_MAGIC:
            raise GltfError("", "bad GLB magic")
        if version != 2:
            raise GltfError("", f"GLB version {version}")
        if length > len(data):
            raise GltfError("", f"GLB length {length} > file size {len(data)}")
        off = 12
        doc = None
        chunk_index = 0
        while off + 8 <= length:
            clen, ctype = struct.unpack_from("<II", data, off)
            body = data[off + 8: off + 8 + clen]
            if len(body) != clen:
                raise GltfError("", "truncated GLB chunk")
            if chunk_index == 0:
                if ctype != GLB_CHUNK_JSON:
                    raise GltfError("", "first GLB chunk is not JSON")
                doc = json.loads(body.decode("utf-8"))
            elif chunk_index == 1 and ctype == GLB_CHUNK_BIN:
                self.glb_bin = body
            off += 8 + clen
            chunk_index += 1
        if doc is None:
            raise GltfError("", "GLB without JSON chunk")
        return doc

    def resource_bytes(self, uri: str) -> bytes:
        if uri.startswith("data:"):
            return _decode_data_uri(uri)
        with open(os.path.join(self.dir, urllib.parse.unquote(uri)), "rb") as f:
            return f.read()

    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            b = self.json["buffers"][index]
            if "uri" in b:
                data = self.resource_bytes(b["uri"])
            else:
                if not (self.is_glb and index == 0 and self.glb_bin is not None):
                    raise GltfError(f"/buffers/{index}", "buffer without uri and no GLB BIN chunk")
                data = self.glb_bin
            if len(data) < b["byteLength"]:
                raise GltfError(f"/buffers/{index}",
                                f"byteLength {b['byteLength']} > data size {len(data)}")
            self._buffers[index] = data[: b["byteLength"]]
        return self._buffers[index]

    def buffer_view_bytes(self, index: int) -> bytes:
        bv = self.json["bufferViews"][index]
        buf = self.buffer(bv["buffer"])
        start = bv.get("byteOffset", 0)
        end = start + bv["byteLength"]
        if end > len(buf):
            raise GltfError(f"/bufferViews/{index}", "exceeds its buffer")
        return buf[start:end]

    def image_bytes(self, index: int) -> bytes:
        img = self.json["images"][index]
        if "bufferView" in img:
            return self.buffer_view_bytes(img["bufferView"])
        return self.resource_bytes(img["uri"])

    # ---- accessors -------------------------------------------------------------------------
    def _read_elements(self, bv_index, byte_offset, count, acc_type, ctype, stride_override,
                       where):
        esize, col_stride, cols, rows = _element_layout(acc_type, ctype)
        dt = COMPONENT_DTYPES[ctype]
        data = self.buffer_view_bytes(bv_index)
        stride = stride_override or esize
        if count == 0:
            return np.zeros((0, cols * rows), dtype=dt)
        need = byte_offset + stride * (count - 1) + esize
        if need > len(data):
            raise GltfError(where, f"needs {need} bytes of bufferView {bv_index}, "
                                   f"which has {len(data)}")
        arr = np.ndarray(shape=(count, cols, rows), dtype=dt, buffer=data, offset=byte_offset,
                         strides=(stride, col_stride, dt.itemsize))
        return arr.reshape(count, cols * rows).copy()

    def accessor_raw(self, index: int) -> np.ndarray:
        """(count, components) in the stored component type, sparse substitution applied.
        Matrices are flattened column-major."""
        key = ("raw", index)
        if key in self._accessor_cache:
            return self._accessor_cache[key]
        acc = self.json["accessors"][index]
        where = f"/accessors/{index}"
        ctype = acc["componentType"]
        acc_type = acc["type"]
        count = acc["count"]
        cols, rows = TYPE_SHAPES[acc_type]
        if "bufferView" in acc:
            bv = self.json["bufferViews"][acc["bufferView"]]
            out = self._read_elements(acc["bufferView"], acc.get("byteOffset", 0), count,
                                      acc_type, ctype, bv.get("byteStride"), where)
        else:
            out = np.zeros((count, cols * rows), dtype=COMPONENT_DTYPES[ctype])
        sp = acc.get("sparse")
        if sp:
            n = sp["count"]
            ind = sp["indices"]
            idx = self._read_elements(ind["bufferView"], ind.get("byteOffset", 0), n, "SCALAR",
                                      ind["componentType"], None, where + "/sparse/indices")
            idx = idx[:, 0].astype(np.int64)
            if n and (idx.max() >= count or idx.min() < 0):
                raise GltfError(where + "/sparse/indices", "index out of range")
            val = sp["values"]
            vals = self._read_elements(val["bufferView"], val.get("byteOffset", 0), n, acc_type,
                                       ctype, None, where + "/sparse/values")
            out = out.copy()
            out[idx] = vals
        self._accessor_cache[key] = out
        return out

    def accessor(self, index: int) -> np.ndarray:
        """(count, components) float64; normalized integers decoded per the spec."""
        key = ("f64", index)
        if key in self._accessor_cache:
            return self._accessor_cache[key]
        acc = self.json["accessors"][index]
        raw = self.accessor_raw(index)
        if acc.get("normalized", False):
            out = normalize_integers(raw, acc["componentType"])
        else:
            out = raw.astype(np.float64)
        self._accessor_cache[key] = out
        return out

    # ---- nodes -----------------------------------------------------------------------------
    @property
    def nodes(self):
        return self.json.get("nodes", [])

    @property
    def skins(self):
        return self.json.get("skins", [])

    @property
    def animations(self):
        return self.json.get("animations", [])

    def node_matrix_rest(self, i: int) -> np.ndarray:
        n = self.nodes[i]
        if "matrix" in n:
            return np.array(n["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major
        t, q, s = self.rest_trs(i)
        return trs_matrices(t[None], q[None], s[None])[0]

    def rest_trs(self, i: int):
        """Rest (un-animated) translation, rotation, scale; decomposed from `matrix` if any."""
        n = self.nodes[i]
        if "matrix" in n:
            m = np.array(n["matrix"], dtype=np.float64).reshape(4, 4).T
            return decompose_matrix(m)
        t = np.array(n.get("translation", [0.0, 0.0, 0.0]), dtype=np.float64)
        q = np.array(n.get("rotation", [0.0, 0.0, 0.0, 1.0]), dtype=np.float64)
        s = np.array(n.get("scale", [1.0, 1.0, 1.0]), dtype=np.float64)
        return t, q, s

    def chain(self, i: int):
        """Node indices from the root down to i."""
        out = [i]
        seen = {i}
        while out[-1] in self.parent:
            p = self.parent[out[-1]]
            if p in seen:
                raise GltfError(f"/nodes/{p}", "cycle in the node hierarchy")
            seen.add(p)
            out.append(p)
        return out[::-1]

    # ---- animations ------------------------------------------------------------------------
    def channels(self, anim_index: int, pointer: bool = True):
        """Channels of an animation. With pointer=True, KHR_animation_pointer channels whose
        pointer is /nodes/N/translation|rotation|scale|weights count as channels of node N."""
        anim = self.animations[anim_index]
        out = []
        for ci, c in enumerate(anim.get("channels", [])):
            tgt = c.get("target", {})
            path = tgt.get("path")
            node = tgt.get("node")
            ptr = None
            if path == "pointer":
                ptr = tgt.get("extensions", {}).get("KHR_animation_pointer", {}).get("pointer")
                if pointer and ptr:
                    parts = ptr.split("/")
                    if (len(parts) == 4 and parts[1] == "nodes" and parts[2].isdigit()
                            and parts[3] in ("translation", "rotation", "scale", "weights")):
                        node = int(parts[2])
                        path = parts[3]
            out.append(Channel(ci, node, path, anim["samplers"][c["sampler"]], ptr))
        return out

    def key_times(self, anim_index: int, which: str = "all") -> np.ndarray:
        """Sorted unique key times (float64 of the stored values) of an animation.
        which: "all" = every channel's input; "nodes" = channels that target node TRS/weights
        (KHR_animation_pointer node pointers included); "plain" = channels that are not
        KHR_animation_pointer channels."""
        chans = self.channels(anim_index, pointer=True)
        inputs = set()
        for ch in chans:
            if which == "nodes" and not (ch.node is not None and ch.path in
                                         ("translation", "rotation", "scale", "weights")):
                continue
            if which == "plain" and ch.pointer is not None:
                continue
            inputs.add(ch.sampler["input"])
        if not inputs:
            return np.zeros(0)
        allt = np.concatenate([self.accessor(i)[:, 0] for i in sorted(inputs)])
        return np.unique(allt)

    def sample_locals(self, anim_index, times: np.ndarray, pointer: bool = True):
        """{node: {"translation"|"rotation"|"scale": (N, c)}} for the animated node TRS paths."""
        out = {}
        if anim_index is None:
            return out
        for ch in self.channels(anim_index, pointer=pointer):
            if ch.node is None or ch.path not in ("translation", "rotation", "scale"):
                continue
            smp = ch.sampler
            keys = self.accessor(smp["input"])[:, 0]
            vals = self.accessor(smp["output"])
            interp = smp.get("interpolation", "LINEAR")
            out.setdefault(ch.node, {})[ch.path] = sample_sampler(
                keys, vals, interp, times, rotation=(ch.path == "rotation"))
        return out

    def pose(self, anim_index, times, nodes, pointer: bool = True):
        """Forward kinematics at `times` for the given nodes (and, internally, their ancestors).

        Returns {node: dict(world_matrix (N,4,4), world_position (N,3), world_rotation (N,4),
        local_translation (N,3), local_rotation (N,4), local_scale (N,3))}.
        anim_index None gives the rest pose (the nodes' own TRS / matrix)."""
        times = np.asarray(times, dtype=np.float64)
        nt = times.shape[0]
        animated = self.sample_locals(anim_index, times, pointer=pointer)
        cache = {}

        def local(i):
            t, q, s = self.rest_trs(i)
            a = animated.get(i, {})
            lt = a.get("translation", np.broadcast_to(t, (nt, 3)))
            lq = a.get("rotation", np.broadcast_to(q, (nt, 4)))
            ls = a.get("scale", np.broadcast_to(s, (nt, 3)))
            if "matrix" in self.nodes[i] and not a:
                m = np.broadcast_to(self.node_matrix_rest(i), (nt, 4, 4))
            else:
                m = trs_matrices(np.asarray(lt), np.asarray(lq), np.asarray(ls))
            return m, np.asarray(lt), np.asarray(lq), np.asarray(ls)

        def world(i):
            if i in cache:
                return cache[i]
            m, lt, lq, ls = local(i)
            if i in self.parent:
                pw = world(self.parent[i])
                wm = pw["world_matrix"] @ m
                wq = qmul(pw["world_rotation"], qnormalize(lq))
            else:
                wm = np.array(m)
                wq = qnormalize(np.array(lq))
            r = dict(world_matrix=wm, world_position=wm[:, :3, 3], world_rotation=wq,
                     local_translation=lt, local_rotation=lq, local_scale=ls)
            cache[i] = r
            return r

        for i in nodes:
            self.chain(i)  # cycle check
        return {i: world(i) for i in nodes}

    def skeleton_height(self, skin_index: int) -> float:
        """Diagonal of the bounding box of the skin's joints' world positions in the rest pose
        (nodes' own TRS, no animation); 1 when that is zero."""
        joints = self.skins[skin_index]["joints"]
        p = self.pose(None, np.zeros(1), joints)
        pts = np.array([p[j]["world_position"][0] for j in joints])
        h = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
        return h if h > 0 else 1.0


# --------------------------------------------------------------------------------------------
# Sample times
# --------------------------------------------------------------------------------------------


def keys_with_midpoints(keys: np.ndarray) -> np.ndarray:
    """Every key time plus the midpoint between consecutive ones, sorted, unique."""
    keys = np.unique(np.asarray(keys, dtype=np.float64))
    if keys.shape[0] < 2:
        return keys
    mids = 0.5 * (keys[:-1] + keys[1:])
    return np.unique(np.concatenate([keys, mids]))


def fps_times(duration: float, fps: float, eps: float = 1e-6) -> np.ndarray:
    """i/fps for i = 0..floor(duration*fps), plus the exact end when it is not on the grid.
    A grid point within eps seconds of the end counts as the end ("on the grid")."""
    n = int(math.floor(duration * fps + eps * fps))
    grid = np.arange(n + 1, dtype=np.float64) / fps
    if duration - grid[-1] > eps:
        grid = np.append(grid, duration)
    return grid


# --------------------------------------------------------------------------------------------
# Reference "skelpipe-samples/1" document (for debugging)
# --------------------------------------------------------------------------------------------


def sample_document(g: Gltf, animation="all", keys=False, fps=None, times=None,
                    pointer=True) -> dict:
    anims = range(len(g.animations))
    if animation != "all":
        if isinstance(animation, int) or str(animation).isdigit():
            anims = [int(animation)]
        else:
            anims = [i for i, a in enumerate(g.animations) if a.get("name") == animation]
    doc = {
        "format": "skelpipe-samples/1",
        "source": g.path,
        "skins": [{"index": si, "name": s.get("name"),
                   "joints": [{"node": j, "name": g.nodes[j].get("name")} for j in s["joints"]]}
                  for si, s in enumerate(g.skins)],
        "animations": [],
    }
    for ai in anims:
        kt = g.key_times(ai, "all" if pointer else "plain")
        duration = float(kt.max()) if kt.size else 0.0
        if keys:
            ts = keys_with_midpoints(kt)
        elif fps is not None:
            ts = fps_times(duration, fps)
        else:
            ts = np.asarray(times, dtype=np.float64)
        entry = {"index": ai, "name": g.animations[ai].get("name"), "duration": duration,
                 "times": ts.tolist(), "skins": []}
        for s in g.skins:
            p = g.pose(ai, ts, s["joints"], pointer=pointer)
            entry["skins"].append({"joints": [
                {k: np.asarray(p[j][k]).tolist() for k in
                 ("world_position", "world_rotation", "local_rotation", "local_translation",
                  "local_scale")} for j in s["joints"]]})
        doc["animations"].append(entry)
    return doc


def data_accessors(g):
    """{JSON path: accessor index} of the mesh and skin data a copy must keep."""
    items = {}
    for mi, mesh in enumerate(g.json.get("meshes", [])):
        for pi, prim in enumerate(mesh.get("primitives", [])):
            base = f"/meshes/{mi}/primitives/{pi}"
            for attr, acc in prim.get("attributes", {}).items():
                items[f"{base}/attributes/{attr}"] = acc
            if "indices" in prim:
                items[f"{base}/indices"] = prim["indices"]
            for ti, tgt in enumerate(prim.get("targets", [])):
                for attr, acc in tgt.items():
                    items[f"{base}/targets/{ti}/{attr}"] = acc
    for si, skin in enumerate(g.json.get("skins", [])):
        if "inverseBindMatrices" in skin:
            items[f"/skins/{si}/inverseBindMatrices"] = skin["inverseBindMatrices"]
    return items


def _main(argv):
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    sp = sub.add_parser("sample")
    sp.add_argument("file")
    sp.add_argument("--animation", default="all")
    grp = sp.add_mutually_exclusive_group(required=True)
    grp.add_argument("--keys", action="store_true")
    grp.add_argument("--fps", type=float)
    grp.add_argument("--times")
    sp.add_argument("--out")
    sp.add_argument("--no-pointer", action="store_true",
                    help="ignore KHR_animation_pointer channels")
    ac = sub.add_parser("accessor")
    ac.add_argument("file")
    ac.add_argument("index", type=int)
    a = ap.parse_args(argv)
    g = Gltf(a.file)
    if a.cmd == "accessor":
        np.set_printoptions(threshold=50, linewidth=120)
        print(g.json["accessors"][a.index])
        print(g.accessor(a.index))
        return 0
    times = [float(x) for x in a.times.split(",")] if a.times else None
    doc = sample_document(g, a.animation, keys=a.keys, fps=a.fps, times=times,
                          pointer=not a.no_pointer)
    text = json.dumps(doc)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
