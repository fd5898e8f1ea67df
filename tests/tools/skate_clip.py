#!/usr/bin/python3
"""Makes a walk skate the way a retarget does (issue 13, acceptance 1): the root's horizontal path
is shortened by a factor about its first key, as if a character with shorter legs walked the
original's path, so that planted feet slide.

    /usr/bin/python3 skate_clip.py IN.gltf|IN.glb OUT.gltf|OUT.glb [--factor 0.15]
        [--animation all|INDEX|NAME] [--root NODE] [--start-s T0] [--end-s T1]
        [--travel FOOT,FOOT]

The root is the topmost joint of the (first) skin whose translation the animation keys (the
nodes nearest the scene root; ties are an error, --root NODE picks one by index or name). Its
translation keys t_k become t_0 + A (t_k - t_0), with A = M^-1 (I - f H) M: M the linear part of
the root's parent's world transform (so "horizontal" is the world's, +Y up, whatever frame and
units the root's translation is in), H the projection onto the world's horizontal plane, f the
factor. The up component is untouched; CUBICSPLINE tangents get A without the offset. Nothing
else changes: the new keys go into a new accessor that only the root's sampler points to (a
sampler shared with another channel is copied first).

--start-s T0 / --end-s T1 cut the animation(s) to [T0, T1] seconds (key times unchanged): every
channel keeps its keys inside (new input and output accessors; a channel with no key inside keeps
its key nearest to T0). Keeps a long clip's test short, or skips a clip's opening T-pose.

--travel FOOT,FOOT first makes an in-place walk travel (Fox walks on a treadmill: its root only
sways): at each root key the root moves horizontally so that the lower of the named joints keeps
its horizontal world position from the previous key. That is the clean walk; --factor then makes it
skate like the others (--factor 0: the clean walk alone).

The output is one file: .glb (every buffer in its BIN chunk) or .gltf (one embedded data: buffer).
Reads glTF with tests/acceptance/gltf_reference.py. Prints a JSON line with what it did (root node,
animations, keys, the horizontal length of the root's path before and after).
"""

import argparse
import base64
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "acceptance"))
sys.path.insert(0, HERE)
import gltf_reference as R  # noqa: E402
from turn_joint_frames import GlbBuilder  # noqa: E402

UP = np.array([0.0, 1.0, 0.0])
FLOAT = 5126


class SkateError(Exception):
    pass


def add_float_accessor(b, values, acc_type, with_bounds=False):
    """A new tightly packed float32 accessor of `values` (count, components) in builder `b`."""
    values = np.asarray(values, dtype=np.float64)
    view = b.add_view(values.astype("<f4").tobytes())
    acc = {"bufferView": view, "componentType": FLOAT, "count": int(values.shape[0]),
           "type": acc_type}
    if with_bounds:  # animation sampler inputs need min / max (glTF 2.0, 3.11)
        f32 = values.astype(np.float32).astype(np.float64)
        acc["min"] = [float(x) for x in f32.min(axis=0)]
        acc["max"] = [float(x) for x in f32.max(axis=0)]
    b.doc["accessors"].append(acc)
    return len(b.doc["accessors"]) - 1


def animation_indices(g, which):
    n = len(g.animations)
    if which == "all":
        return list(range(n))
    if which.isdigit() and int(which) < n:
        return [int(which)]
    found = [i for i, a in enumerate(g.animations) if a.get("name") == which]
    if not found:
        names = [a.get("name") for a in g.animations]
        raise SkateError(f"no animation {which!r} (animations: {names})")
    return found


def node_index(g, ref):
    if ref.isdigit() and int(ref) < len(g.nodes):
        return int(ref)
    found = [i for i, n in enumerate(g.nodes) if n.get("name") == ref]
    if len(found) != 1:
        raise SkateError(f"node {ref!r}: {len(found)} nodes have that name")
    return found[0]


def find_root(g, anim, root_ref=None):
    """The skin's topmost joint whose translation `anim` keys (or --root), and its channel."""
    chans = {ch.node: ch for ch in g.channels(anim) if ch.path == "translation"}
    if root_ref is not None:
        root = node_index(g, root_ref)
        if root not in chans:
            raise SkateError(f"animations[{anim}]: node {root} has no translation channel")
        return root, chans[root]
    if not g.skins:
        raise SkateError("the asset has no skin")
    joints = [j for j in g.skins[0]["joints"] if j in chans]
    if not joints:
        raise SkateError(f"animations[{anim}]: no joint of skins[0] has a translation channel")
    depth = {j: len(g.chain(j)) for j in joints}
    top = min(depth.values())
    tops = [j for j in joints if depth[j] == top]
    if len(tops) > 1:
        raise SkateError(f"animations[{anim}]: joints {tops} are all topmost with a translation "
                         f"channel; pick one with --root")
    return tops[0], chans[tops[0]]


def parent_linear(g, anim, root):
    """3x3 linear part of the root's parent's world transform (identity for a scene root). The
    parent chain must not be animated: "horizontal" would change over time."""
    if root not in g.parent:
        return np.eye(3)
    animated = {ch.node for ch in g.channels(anim) if ch.path in ("translation", "rotation", "scale")}
    chain = g.chain(g.parent[root])
    moving = [n for n in chain if n in animated]
    if moving:
        raise SkateError(f"animations[{anim}]: the root's ancestors {moving} are animated")
    m = g.pose(None, np.zeros(1), [chain[-1]])[chain[-1]]["world_matrix"][0]
    return m[:3, :3]


def travel_offsets(g, anim, times, feet, lin):
    """Horizontal world shifts s_k (k over `times`) that keep the lower foot planted between
    consecutive keys, and the same in the root's parent frame."""
    pose = g.pose(anim, times, feet)
    pos = np.stack([pose[f]["world_position"] for f in feet])  # (feet, keys, 3)
    shift = np.zeros((len(times), 3))
    for k in range(1, len(times)):
        low = int(np.argmin(pos[:, k, 1]))
        step = pos[low, k] - pos[low, k - 1]
        step -= step.dot(UP) * UP
        shift[k] = shift[k - 1] - step
    return shift, shift @ np.linalg.inv(lin).T


def horizontal_length(world_points):
    d = np.diff(world_points, axis=0)
    d -= np.outer(d @ UP, UP)
    return float(np.linalg.norm(d, axis=1).sum())


def own_sampler(b, anim, channel):
    """The channel's sampler index, copied first when another channel shares it."""
    a = b.doc["animations"][anim]
    s = a["channels"][channel]["sampler"]
    if sum(1 for c in a["channels"] if c["sampler"] == s) > 1:
        a["samplers"].append(dict(a["samplers"][s]))
        s = len(a["samplers"]) - 1
        a["channels"][channel]["sampler"] = s
    return s


def cut(g, b, anim, start_s, end_s):
    """Every sampler of animation `anim` keeps its keys inside [start_s, end_s]."""
    for s in b.doc["animations"][anim]["samplers"]:
        keys = g.accessor(s["input"])[:, 0]
        keep = np.flatnonzero((keys >= start_s - 1e-9) & (keys <= end_s + 1e-9))
        if keep.shape[0] == keys.shape[0]:
            continue
        if keep.shape[0] == 0:
            keep = np.array([int(np.argmin(np.abs(keys - start_s)))])
        out = g.accessor(s["output"])
        per = out.shape[0] // keys.shape[0]  # 3 for CUBICSPLINE
        rows = (keep[:, None] * per + np.arange(per)[None, :]).reshape(-1)
        acc_type = g.json["accessors"][s["output"]]["type"]
        s["input"] = add_float_accessor(b, keys[keep, None], "SCALAR", with_bounds=True)
        s["output"] = add_float_accessor(b, out[rows], acc_type)


def skate(g, factor=0.15, which="all", root_ref=None, start_s=None, end_s=None, travel=None):
    """The new document's builder and a summary per animation."""
    if not 0.0 <= factor < 1.0:
        raise SkateError(f"--factor must be in [0, 1), got {factor}")
    b = GlbBuilder(g)
    b.doc.setdefault("accessors", [])
    summary = []
    for anim in animation_indices(g, which):
        if start_s is not None or end_s is not None:
            cut(g, b, anim, -np.inf if start_s is None else start_s,
                np.inf if end_s is None else end_s)
        root, ch = find_root(g, anim, root_ref)
        s = own_sampler(b, anim, ch.index)
        smp = b.doc["animations"][anim]["samplers"][s]
        keys, vals = sampler_arrays(g, b, smp)
        cubic = smp.get("interpolation", "LINEAR") == "CUBICSPLINE"
        per = 3 if cubic else 1
        v = vals.reshape(keys.shape[0], per, 3)
        lin = parent_linear(g, anim, root)
        world_before = v[:, per // 2] @ lin.T
        if travel:
            feet = [node_index(g, f) for f in travel]
            _, local_shift = travel_offsets(g, anim, keys, feet, lin)
            v[:, per // 2] += local_shift
        horizontal = np.eye(3) - np.outer(UP, UP)
        a = np.linalg.inv(lin) @ (np.eye(3) - factor * horizontal) @ lin
        t0 = v[0, per // 2].copy()
        new = v.copy()
        new[:, per // 2] = t0 + (v[:, per // 2] - t0) @ a.T
        if cubic:
            new[:, 0] = v[:, 0] @ a.T
            new[:, 2] = v[:, 2] @ a.T
        smp["output"] = add_float_accessor(b, new.reshape(-1, 3), "VEC3")
        summary.append({"animation": anim, "root": root, "root_name": g.nodes[root].get("name"),
                        "keys": int(keys.shape[0]),
                        "path_before": horizontal_length(world_before),
                        "path_after": horizontal_length(new[:, per // 2] @ lin.T)})
    return b, summary


def sampler_arrays(g, b, smp):
    """(keys, values) of a sampler of the builder's document: accessors the builder added are
    read back from its BIN, the input's own ones through gltf_reference."""
    def read(index):
        if index < len(g.json.get("accessors", [])):
            return g.accessor(index)
        acc = b.doc["accessors"][index]
        bv = b.doc["bufferViews"][acc["bufferView"]]
        comps = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc["type"]]
        raw = np.frombuffer(bytes(b.bin[bv["byteOffset"]: bv["byteOffset"] + bv["byteLength"]]),
                            dtype="<f4")
        return raw.astype(np.float64).reshape(-1, comps)
    return read(smp["input"])[:, 0], np.array(read(smp["output"]))


def gltf_bytes(b):
    """The builder's document as .gltf JSON with one embedded buffer."""
    doc = b.doc
    if b.bin:
        doc["buffers"] = [{"byteLength": len(b.bin), "uri": "data:application/octet-stream;base64,"
                           + base64.b64encode(bytes(b.bin)).decode("ascii")}]
    else:
        doc.pop("buffers", None)
    return json.dumps(doc, separators=(",", ":")).encode("utf-8")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--factor", type=float, default=0.15,
                    help="shorten the root's horizontal path by this fraction (default 0.15)")
    ap.add_argument("--animation", default="all", help="all (default), an index or a name")
    ap.add_argument("--root", help="the root joint (node index or name) instead of the topmost one")
    ap.add_argument("--start-s", type=float, help="drop the keys before this time (seconds)")
    ap.add_argument("--end-s", type=float, help="drop the keys after this time (seconds)")
    ap.add_argument("--travel", help="FOOT,FOOT: make an in-place walk travel first (see above)")
    a = ap.parse_args(argv)
    if os.path.abspath(a.input) == os.path.abspath(a.output):
        print("skate_clip: the output would replace the input", file=sys.stderr)
        return 2
    try:
        g = R.Gltf(a.input)
        b, summary = skate(g, a.factor, a.animation, a.root, a.start_s, a.end_s,
                           a.travel.split(",") if a.travel else None)
    except (SkateError, R.GltfError) as e:
        print(f"skate_clip: {a.input}: {e}", file=sys.stderr)
        return 1
    data = b.glb() if a.output.lower().endswith(".glb") else gltf_bytes(b)
    tmp = a.output + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, a.output)
    print(json.dumps({"input": a.input, "output": a.output, "factor": a.factor,
                      "animations": summary}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
