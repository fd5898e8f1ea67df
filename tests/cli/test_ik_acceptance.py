#!/usr/bin/python3
"""Issue 13's acceptance of the `ik` stage, measured with the independent sampler
(tests/acceptance/gltf_reference.py), never with the stage's own figures.

1. Foot locking. tests/tools/skate_clip.py makes each walk skate as a retarget does (the root's
   horizontal path 15% shorter about its first key): PAB_Walk, CMU_01_01 (1.5-4.5 s: a hop and
   the landing the body rolls forward over) and Fox's Walk (an in-place walk, made to travel first by
   skate_clip.py --travel: that is its clean walk). The clean clip is the same tool with factor 0
   (checked: the skate moves the root's horizontal path by exactly the factor and nothing else).
   `skelpipe ik SKATED OUT --lock FOOT:UPLEG --lock FOOT:UPLEG` (each rig's own joint names), then:
     - contacts of the CLEAN clip, found here (per foot: horizontal speed over +-50 ms below
       0.02 H/s and height above the foot's lowest point below 0.03 H for at least 3 frames; H
       the rig's size, skeleton_height) make
       the skated input slide by more than 10 mm (the precondition: the skate is real), and the
       output by at most 1 mm (at every key time and midpoint inside each contact: the largest
       horizontal distance from the foot's position at the contact's first frame);
     - joints outside the locked chains keep their local TRS, and those that are not below a
       chain their world position (to float32 rounding);
     - away from the foot's contacts and blend windows the foot's chain and everything below it
       moves by at most 1 mm: the contacts are the stage's, found here on the skated input by
       kin/contacts.h's documented rule (automatic thresholds, hysteresis, 0.1 s at least; the
       thresholds must be those the verb prints), each widened by 0.1 s (the default blend_s) on
       both sides; at least 15% of the foot-frames must be checked. 30% is out of reach on these
       clips: with the automatic thresholds (PAB: 0.68-0.75 m/s and 0.0915 m, left above 1.5x)
       the feet stand 56-76% of the frames, and the blend windows take 3 frames (30 Hz) or 12
       (CMU, 120 Hz) more each side; 28% (PAB, 23 of 82), 18% (CMU, 131 of 722) and 39% (Fox,
       14 of 36) remain;
     - bone lengths (parent-child world distances) are unchanged;
     - the maximum local angular speed (between consecutive key times) rises by at most 10%,
       over the skin's joints (the issue's measure) and over each locked chain's joints against
       the same chain's in the input.
   Lengths are in metres for PAB and CMU; Fox is in its own units (its rig is 121 units across),
   so every length there is scaled by H / 2.53 (PAB's H in metres).
2. Reach (`skelpipe run` of a YAML pipeline, on the clean PAB_Walk): the left hand reaching for its
   own pose at another time converges to 0.1 mm at every frame of the window; a target 10 m above
   the shoulder ends at the closest point (the arm stretched towards it: distance = |target -
   chain root| - the chain's length) and `run --report` holds the warning IK_UNREACHABLE with its
   path, time and the distance in its message.
3. Limits (`limits:` in the YAML), checked with scipy's Rotation.as_euler in the named sequence
   (upper case: intrinsic, as math/euler.h and KINEMATICS.md say), never left in the output: a
   knee range that the input keeps but the unlimited locking breaks, and a knee bend range (LeftLeg
   Z in [-60, -20] deg) narrower than the input's (-77..-9 deg), so that frames no contact is
   solved at must be projected too.

Environment as the other Python tests (SKELPIPE_BIN, SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR).
Ends with "N passed, M failed".
"""

import json
import os
import re
import subprocess
import sys
import unittest

import numpy as np
from scipy.spatial.transform import Rotation

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True
SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "acceptance"))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "support"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
SKATE = os.path.join(SOURCE_DIR, "tests", "tools", "skate_clip.py")
TMP = None

SKATE_FACTOR = 0.15
PAB_SIZE_M = 2.5333     # PAB_Walk's skeleton_height in metres: the size a "mm" is scaled from
CONTACT_SPEED = 0.02    # x H per second
CONTACT_HEIGHT = 0.03   # x H above the foot's lowest point
CONTACT_FRAMES = 3
SPEED_WINDOW_S = 0.05
BLEND_S = 0.1           # the stage's default blend_s
MM = 1e-3
SLIDE_BEFORE_MIN = 10 * MM
SLIDE_AFTER_MAX = 1 * MM
STILL_MAX = 1 * MM
AWAY_SHARE_MIN = 0.15  # of the foot-frames: what the stage's contacts leave on these walks (see the docstring)
SPEED_RISE_MAX = 1.10
F32_REL = 4 * 2.0 ** -23


class Case:
    def __init__(self, name, path, animation, locks, skate_args):
        self.name, self.path, self.animation = name, path, animation
        self.locks = locks            # [(effector, chain_root)] by name
        self.skate_args = skate_args


CASES = [
    Case("PAB_Walk", "PAB_Walk/PAB_Walk.glb", "walk",
         [("LeftFoot", "LeftUpLeg"), ("RightFoot", "RightUpLeg")], []),
    Case("CMU_01_01", "CMU_01_01/CMU_01_01.glb", "01_01_hops",
         [("LeftFoot", "LeftUpLeg"), ("RightFoot", "RightUpLeg")],
         ["--start-s", "1.5", "--end-s", "4.5"]),
    Case("Fox", "Fox/Fox.glb", "Walk",
         [("b_LeftFoot02_018", "b_LeftLeg01_015"), ("b_RightFoot02_022", "b_RightLeg01_019")],
         ["--animation", "Walk", "--travel", "b_LeftFoot02_018,b_RightFoot02_022"]),
]


def run(args, **kw):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600, **kw)


def skate(src, out, factor, extra):
    p = run([sys.executable, SKATE, src, out, "--factor", str(factor)] + extra)
    if p.returncode != 0:
        raise AssertionError(f"skate_clip failed on {src}: {p.stderr}")
    return json.loads(p.stdout.splitlines()[-1])


def node_by_name(g, name):
    found = [i for i, n in enumerate(g.nodes) if n.get("name") == name]
    if len(found) != 1:
        raise AssertionError(f"{g.path}: {len(found)} nodes named {name!r}")
    return found[0]


def anim_by_name(g, name):
    return [a.get("name") for a in g.animations].index(name)


def chain_between(g, effector, root):
    """Nodes from `root` down to `effector`."""
    c = g.chain(effector)
    if root not in c:
        raise AssertionError(f"{root} is not an ancestor of {effector}")
    return c[c.index(root):]


def below(g, nodes):
    """Every node whose chain passes through one of `nodes` (the nodes themselves included)."""
    s = set(nodes)
    return {i for i in range(len(g.nodes)) if s.intersection(g.chain(i))}


def horizontal(p):
    return p[..., [0, 2]]


def contacts(times, world, size, speed_max=None, height_max=None, min_frames=None):
    """[(first, last)] frame intervals where the foot's horizontal speed is below speed_max x
    size per second and its height above its lowest point below height_max x size, for at
    least min_frames frames (defaults: CONTACT_SPEED, CONTACT_HEIGHT, CONTACT_FRAMES). The speed is a central difference over +-SPEED_WINDOW_S (at least
    one frame; clamped at the ends), so that mocap jitter at 120 Hz does not read as motion."""
    n = len(times)
    m = max(1, int(round(SPEED_WINDOW_S / float(np.median(np.diff(times))))))
    hi, lo = np.minimum(np.arange(n) + m, n - 1), np.maximum(np.arange(n) - m, 0)
    h = horizontal(world)
    speed = np.linalg.norm(h[hi] - h[lo], axis=1) / (times[hi] - times[lo])
    height = world[:, 1] - world[:, 1].min()
    speed_max = CONTACT_SPEED if speed_max is None else speed_max
    height_max = CONTACT_HEIGHT if height_max is None else height_max
    min_frames = CONTACT_FRAMES if min_frames is None else min_frames
    on = (speed < speed_max * size) & (height < height_max * size)
    out, k = [], 0
    while k < len(on):
        if on[k]:
            e = k
            while e + 1 < len(on) and on[e + 1]:
                e += 1
            if e - k + 1 >= min_frames:
                out.append((k, e))
            k = e + 1
        else:
            k += 1
    return out


def rig_height(g):
    """sample/pose.h's skeleton_height, the H of the stage's automatic thresholds: the +Y extent of
    every skin's joints in the rest pose, or the diagonal of their box when the extent is below a
    tenth of it (a flat rig); 1 when that is zero. (gltf_reference's skeleton_height, the size the
    tolerances here scale with, is the diagonal.)"""
    joints = sorted({j for s in g.skins for j in s["joints"]})
    p = g.pose(None, np.zeros(1), joints)
    pts = np.array([p[j]["world_position"][0] for j in joints])
    extent = pts.max(axis=0) - pts.min(axis=0)
    diagonal = float(np.linalg.norm(extent))
    h = float(extent[1]) if extent[1] >= 0.1 * diagonal else diagonal
    return h if h > 0 else 1.0


def stage_contacts(times, world, rig_h):
    """([(first, last)], max_speed, max_height): the contacts the stage finds on its input with
    its automatic thresholds, by kin/contacts.h's documented rule (computed here, not read from
    the stage): speed a central difference of the 3D position over one frame (one-sided at the
    ends), height above the foot's lowest point; thresholds max(0.1 H/s, a quarter of the 90th
    percentile speed, nearest rank) and max(0.05 H, a quarter of the 90th percentile height), H =
    rig_height; a contact starts below both and lasts while neither exceeds 1.5x its threshold;
    kept if it lasts at least 0.1 s."""
    n = len(times)
    hi, lo = np.minimum(np.arange(n) + 1, n - 1), np.maximum(np.arange(n) - 1, 0)
    speed = np.linalg.norm(world[hi] - world[lo], axis=1) / (times[hi] - times[lo])
    height = world[:, 1] - world[:, 1].min()
    rank = lambda v: float(np.sort(v)[int(0.9 * (n - 1) + 0.5)])  # noqa: E731
    v_max, h_max = max(0.1 * rig_h, 0.25 * rank(speed)), max(0.05 * rig_h, 0.25 * rank(height))
    out, first = [], None
    for f in range(n + 1):
        if first is not None and (f == n or speed[f] > 1.5 * v_max or height[f] > 1.5 * h_max):
            if times[f - 1] - times[first] + 1e-9 >= 0.1:
                out.append((first, f - 1))
            first = None
        if f < n and first is None and speed[f] <= v_max and height[f] <= h_max:
            first = f
    return out, v_max, h_max


def printed_thresholds(stdout, animation, effector):
    """(max_speed, max_height) the verb printed for `effector` in animations[animation]."""
    block = re.split(r"^animations\[", stdout, flags=re.M)
    lines = [b for b in block if b.startswith(f"{animation}]")]
    if len(lines) != 1:
        raise AssertionError(f"no animations[{animation}] in the verb's output:\n{stdout}")
    m = re.search(rf"^\s*constraints\[\d+\] {re.escape(effector)}:.*contacts below "
                  rf"([0-9.eE+-]+) m/s and ([0-9.eE+-]+) m$", lines[0], flags=re.M)
    if not m:
        raise AssertionError(f"no thresholds of {effector} in the verb's output:\n{stdout}")
    return float(m.group(1)), float(m.group(2))


def slide(g, anim, node, times, spans):
    """Largest horizontal distance of `node` from its position at each span's first time, over
    the key times and midpoints of the span; the max over spans."""
    worst = 0.0
    for t0, t1 in spans:
        ts = R.keys_with_midpoints(times[(times >= t0) & (times <= t1)])
        p = horizontal(g.pose(anim, ts, [node])[node]["world_position"])
        worst = max(worst, float(np.linalg.norm(p - p[0], axis=1).max()))
    return worst


def angular_speeds(g, anim, times, nodes):
    """{node: max over consecutive key times of the local rotation's angle / dt}."""
    pose = g.pose(anim, times, nodes)
    dt = np.diff(times)
    return {j: float((R.qangle(pose[j]["local_rotation"][:-1], pose[j]["local_rotation"][1:]) / dt).max())
            for j in nodes}


def pop_time(g, anim, times, node):
    """The start of the key interval where `node`'s local rotation turns fastest."""
    q = g.pose(anim, times, [node])[node]["local_rotation"]
    return float(times[int(np.argmax(R.qangle(q[:-1], q[1:]) / np.diff(times)))])


class FootLocking(unittest.TestCase):
    made = {}

    @classmethod
    def setUpClass(cls):
        for c in CASES:
            src = os.path.join(CORPUS, c.path)
            clean = os.path.join(TMP, c.name + "_clean.glb")
            skated = os.path.join(TMP, c.name + "_skated.glb")
            out = os.path.join(TMP, c.name + "_locked.glb")
            skate(src, clean, 0.0, c.skate_args)
            info = skate(src, skated, SKATE_FACTOR, c.skate_args)
            cmd = [BIN, "ik", skated, out]
            for eff, root in c.locks:
                cmd += ["--lock", f"{eff}:{root}"]
            p = run(cmd)
            if p.returncode != 0:
                raise AssertionError(f"{c.name}: skelpipe ik failed ({p.returncode}): {p.stderr}")
            g0, g1, g2 = R.Gltf(clean), R.Gltf(skated), R.Gltf(out)
            anim = anim_by_name(g1, c.animation)
            times = g1.key_times(anim)
            size = g1.skeleton_height(0)
            unit = 1.0 if c.name != "Fox" else size / PAB_SIZE_M
            feet = []
            for eff, root in c.locks:
                e, r = node_by_name(g1, eff), node_by_name(g1, root)
                world = g0.pose(anim, times, [e])[e]["world_position"]
                spans = [(times[a], times[b]) for a, b in contacts(times, world, size)]
                feet.append(dict(name=eff, node=e, chain=chain_between(g1, e, r), spans=spans))
            cls.made[c.name] = dict(clean=g0, skated=g1, out=g2, anim=anim, times=times,
                                    size=size, unit=unit, feet=feet, info=info, stderr=p.stderr,
                                    stdout=p.stdout, rig_height=rig_height(g1))

    def test_the_skate_shortens_the_root_path_and_changes_nothing_else(self):
        for name, m in self.made.items():
            with self.subTest(clip=name):
                g0, g1, anim = m["clean"], m["skated"], m["anim"]
                root = m["info"]["animations"][0]["root"]
                ts = R.keys_with_midpoints(m["times"])
                a, b = g0.pose(anim, ts, [root]), g1.pose(anim, ts, [root])
                p0, p1 = a[root]["world_position"], b[root]["world_position"]
                d0, d1 = p0 - p0[0], p1 - p1[0]
                tol = 1e-5 * m["size"]  # float32 keys
                self.assertLessEqual(float(np.abs(horizontal(d1) - (1 - SKATE_FACTOR) * horizontal(d0)).max()), tol)
                self.assertLessEqual(float(np.abs(d1[:, 1] - d0[:, 1]).max()), tol)
                self.assertGreater(float(np.linalg.norm(horizontal(d0), axis=1).max()), 0.2 * m["size"])
                joints = [j for j in g0.skins[0]["joints"] if j != root]
                a, b = g0.pose(anim, ts, joints), g1.pose(anim, ts, joints)
                for j in joints:
                    for k in ("local_translation", "local_rotation", "local_scale"):
                        self.assertTrue(np.array_equal(a[j][k], b[j][k]), f"node {j} {k}")

    def test_clean_contacts_found_and_the_skated_input_slides(self):
        for name, m in self.made.items():
            with self.subTest(clip=name):
                for f in m["feet"]:
                    self.assertGreaterEqual(len(f["spans"]), 1, f"{f['name']}: no contact in the clean clip")
                    before = slide(m["skated"], m["anim"], f["node"], m["times"], f["spans"])
                    clean = slide(m["clean"], m["anim"], f["node"], m["times"], f["spans"])
                    print(f"\n  {name} {f['name']}: contacts {[(round(a, 3), round(b, 3)) for a, b in f['spans']]}"
                          f" slide clean {clean / m['unit'] * 1e3:.3f} mm, skated {before / m['unit'] * 1e3:.1f} mm")
                    self.assertGreater(before, SLIDE_BEFORE_MIN * m["unit"], f["name"])

    def test_locked_feet_slide_at_most_1_mm(self):
        for name, m in self.made.items():
            with self.subTest(clip=name):
                for f in m["feet"]:
                    after = slide(m["out"], m["anim"], f["node"], m["times"], f["spans"])
                    print(f"\n  {name} {f['name']}: slide after {after / m['unit'] * 1e3:.4f} mm")
                    self.assertLessEqual(after, SLIDE_AFTER_MAX * m["unit"], f["name"])

    def test_joints_outside_the_chains_do_not_move(self):
        for name, m in self.made.items():
            with self.subTest(clip=name):
                g1, g2, anim = m["skated"], m["out"], m["anim"]
                joints = g1.skins[0]["joints"]
                chains = {j for f in m["feet"] for j in f["chain"]}
                outside = [j for j in joints if j not in chains]
                ts = R.keys_with_midpoints(m["times"])
                a, b = g1.pose(anim, ts, joints), g2.pose(anim, ts, joints)
                for j in outside:
                    for k in ("local_translation", "local_scale"):
                        d = float(np.abs(a[j][k] - b[j][k]).max())
                        scale = max(1.0, float(np.abs(a[j][k]).max()))
                        self.assertLessEqual(d, F32_REL * scale, f"node {j} {k}")
                    self.assertLessEqual(float(R.qangle(a[j]["local_rotation"], b[j]["local_rotation"]).max()),
                                         1e-6, f"node {j} rotation")
                not_below = [j for j in outside if j not in below(g1, chains)]
                self.assertGreater(len(not_below), 0)
                worst = max(float(np.abs(a[j]["world_position"] - b[j]["world_position"]).max()) for j in not_below)
                self.assertLessEqual(worst, 1e-6 * m["size"])

    def test_away_from_contacts_nothing_moves(self):
        for name, m in self.made.items():
            with self.subTest(clip=name):
                g1, g2, anim, times = m["skated"], m["out"], m["anim"], m["times"]
                worst, checked, total = 0.0, 0, 0
                for f in m["feet"]:
                    world = g1.pose(anim, times, [f["node"]])[f["node"]]["world_position"]
                    spans, v_max, h_max = stage_contacts(times, world, m["rig_height"])
                    said = printed_thresholds(m["stdout"], anim, f["name"])
                    self.assertAlmostEqual(v_max, said[0], delta=5e-3 * said[0], msg=f["name"])
                    self.assertAlmostEqual(h_max, said[1], delta=5e-3 * said[1], msg=f["name"])
                    near = np.zeros(len(times), dtype=bool)
                    for a, b in spans:
                        near |= (times >= times[a] - BLEND_S - 1e-6) & (times <= times[b] + BLEND_S + 1e-6)
                    away = times[~near]
                    total += len(times)
                    if away.shape[0] == 0:
                        continue
                    nodes = sorted(below(g1, f["chain"]))
                    a, b = g1.pose(anim, away, nodes), g2.pose(anim, away, nodes)
                    for j in nodes:
                        d = float(np.linalg.norm(a[j]["world_position"] - b[j]["world_position"], axis=1).max())
                        worst = max(worst, d)
                    checked += away.shape[0]
                print(f"\n  {name}: {checked} of {total} foot-frames ({100 * checked / total:.0f}%) away from "
                      f"contacts and blend windows, largest move {worst / m['unit'] * 1e3:.4f} mm")
                self.assertGreaterEqual(checked, AWAY_SHARE_MIN * total)
                self.assertLessEqual(worst, STILL_MAX * m["unit"])

    def test_bone_lengths_are_unchanged(self):
        for name, m in self.made.items():
            with self.subTest(clip=name):
                g1, g2, anim = m["skated"], m["out"], m["anim"]
                joints = [j for j in g1.skins[0]["joints"] if g1.parent.get(j) in g1.skins[0]["joints"]]
                ts = R.keys_with_midpoints(m["times"])
                nodes = sorted(set(joints) | {g1.parent[j] for j in joints})
                a, b = g1.pose(anim, ts, nodes), g2.pose(anim, ts, nodes)
                worst = 0.0
                for j in joints:
                    p = g1.parent[j]
                    la = np.linalg.norm(a[j]["world_position"] - a[p]["world_position"], axis=1)
                    lb = np.linalg.norm(b[j]["world_position"] - b[p]["world_position"], axis=1)
                    worst = max(worst, float(np.abs(la - lb).max()))
                self.assertLessEqual(worst, 1e-6 * m["size"])

    def test_no_new_pop(self):
        """The largest local angular speed rises by at most 10%: over the skin (the issue's measure)
        and over each locked chain against the same chain in the input (a leg's pop hides under a
        faster arm in the skin's maximum)."""
        for name, m in self.made.items():
            with self.subTest(clip=name):
                g1, g2 = m["skated"], m["out"]
                joints = g1.skins[0]["joints"]
                a = angular_speeds(g1, m["anim"], m["times"], joints)
                b = angular_speeds(g2, m["anim"], m["times"], joints)
                print(f"\n  {name}: max angular speed {max(a.values()):.2f} -> {max(b.values()):.2f} rad/s")
                self.assertLessEqual(max(b.values()), SPEED_RISE_MAX * max(a.values()))
                for f in m["feet"]:
                    ca, cb = max(a[j] for j in f["chain"]), max(b[j] for j in f["chain"])
                    j = max(f["chain"], key=lambda j: b[j])
                    t = pop_time(g2, m["anim"], m["times"], j)
                    print(f"  {f['name']} chain: {ca:.2f} -> {cb:.2f} rad/s, x{cb / ca:.3f} "
                          f"({g1.nodes[j].get('name')} at t={t:.3f} s)")
                    with self.subTest(chain=f["name"]):
                        self.assertLessEqual(cb, SPEED_RISE_MAX * ca,
                                             f"{f['name']} chain {ca:.2f} -> {cb:.2f} rad/s "
                                             f"({g1.nodes[j].get('name')} at t={t:.3f} s)")


# ---------------------------------------------------------------------------------------------
# Acceptance 2 and 3: `skelpipe run` of a pipeline
# ---------------------------------------------------------------------------------------------

def write_pipeline(path, source, output, ik_yaml):
    with open(path, "w") as f:
        f.write(f"version: 1\ninputs: [{json.dumps(source)}]\noutput: {json.dumps(output)}\nstages:\n")
        f.write("  - load: {}\n")
        f.write("  - ik:\n" + "".join("      " + line + "\n" for line in ik_yaml.splitlines()))
        f.write("  - write: {}\n")


def run_pipeline(name, source, ik_yaml):
    cfg = os.path.join(TMP, name + ".yaml")
    out = os.path.join(TMP, name + ".glb")
    report = os.path.join(TMP, name + ".report.json")
    write_pipeline(cfg, source, out, ik_yaml)
    p = run([BIN, "run", cfg, "--report", report])
    if p.returncode != 0:
        raise AssertionError(f"{name}: skelpipe run failed ({p.returncode}): {p.stderr}")
    with open(report) as f:
        return R.Gltf(out), json.load(f), p


def stage_warnings(report):
    found = []
    for f in report.get("files", []):
        for s in f.get("stages", []):
            found += s.get("warnings", [])
    return found


class Reach(unittest.TestCase):
    def setUp(self):
        self.src = os.path.join(CORPUS, "PAB_Walk", "PAB_Walk.glb")
        self.g = R.Gltf(self.src)
        self.anim = 0
        self.times = self.g.key_times(0)
        self.hand = node_by_name(self.g, "Lefthand")
        self.shoulder = node_by_name(self.g, "LeftShoulder")

    def test_a_pose_from_another_frame_is_reached_to_0_1_mm(self):
        t_pose = float(self.times[10])
        t0, t1 = float(self.times[14]), float(self.times[20])
        ik = ("constraints:\n"
              "  - reach:\n"
              "      effector: Lefthand\n"
              "      chain_root: LeftShoulder\n"
              f"      target: {{ joint: Lefthand, time_s: {t_pose!r} }}\n"
              f"      frames: [[{t0!r}, {t1!r}]]\n")
        out, _, _ = run_pipeline("reach_ok", self.src, ik)
        target = self.g.pose(0, np.array([t_pose]), [self.hand])[self.hand]["world_position"][0]
        inside = self.times[(self.times >= t0) & (self.times <= t1)]
        self.assertGreaterEqual(inside.shape[0], 5)
        before = self.g.pose(0, inside, [self.hand])[self.hand]["world_position"]
        after = out.pose(0, inside, [self.hand])[self.hand]["world_position"]
        d0 = np.linalg.norm(before - target, axis=1)
        d1 = np.linalg.norm(after - target, axis=1)
        print(f"\n  reach: distance before {d0.min() * 1e3:.1f}-{d0.max() * 1e3:.1f} mm, after max {d1.max() * 1e3:.4f} mm")
        self.assertGreater(float(d0.min()), 10 * MM, "the target must not be where the hand already is")
        self.assertLessEqual(float(d1.max()), 0.1 * MM)

    def test_an_unreachable_target_ends_at_the_closest_point_and_is_reported(self):
        t0, t1 = float(self.times[5]), float(self.times[8])
        rest = self.g.pose(0, np.array([t0]), [self.shoulder])[self.shoulder]["world_position"][0]
        target = rest + np.array([0.0, 10.0, 0.0])
        ik = ("constraints:\n"
              "  - reach:\n"
              "      effector: Lefthand\n"
              "      chain_root: LeftShoulder\n"
              f"      target: {{ position: [{target[0]!r}, {target[1]!r}, {target[2]!r}] }}\n"
              f"      frames: [[{t0!r}, {t1!r}]]\n")
        out, report, proc = run_pipeline("reach_far", self.src, ik)
        inside = self.times[(self.times >= t0) & (self.times <= t1)]
        chain = chain_between(self.g, self.hand, self.shoulder)
        pose = out.pose(0, inside, chain)
        length = sum(np.linalg.norm(pose[c]["world_position"][0] - pose[p]["world_position"][0])
                     for p, c in zip(chain[:-1], chain[1:]))
        hand = pose[self.hand]["world_position"]
        root = pose[self.shoulder]["world_position"]
        got = np.linalg.norm(hand - target, axis=1)
        closest = np.linalg.norm(root - target, axis=1) - length
        print(f"\n  unreachable: {got.max():.5f} m left, closest possible {closest.max():.5f} m")
        self.assertTrue(np.all(np.abs(got - closest) <= 1 * MM), (got, closest))
        self.assertIn("IK_UNREACHABLE", proc.stdout + proc.stderr, "`run` prints the warning")
        warns = [w for w in stage_warnings(report) if isinstance(w, dict) and w.get("code") == "IK_UNREACHABLE"]
        self.assertGreaterEqual(len(warns), 1, f"no IK_UNREACHABLE warning as data (code, path, time_s, "
                                               f"message) in the report: {stage_warnings(report)}")
        w = warns[0]
        self.assertIn("animations[0]", w.get("path", ""))
        self.assertIsNotNone(w.get("time_s"))
        self.assertGreaterEqual(w["time_s"], t0 - 1e-6)
        self.assertLessEqual(w["time_s"], t1 + 1e-6)
        self.assertIn("Lefthand", w.get("message", ""))
        m = re.search(r"([0-9.]+(?:[eE][-+]?[0-9]+)?)\s*(mm|cm|m)\b", w.get("message", ""))
        self.assertIsNotNone(m, w)
        said = float(m.group(1)) * {"mm": 1e-3, "cm": 1e-2, "m": 1.0}[m.group(2)]
        self.assertAlmostEqual(said, float(got.max()), delta=0.02 * float(got.max()), msg=w)


class Limits(unittest.TestCase):
    """A knee range the skated walk keeps everywhere, but that locking the feet without limits
    leaves: with the limits in the YAML, no output frame is outside it."""

    SEQ = "XYZ"  # intrinsic (scipy and math/euler.h: upper case)

    def euler_deg(self, g, anim, times, node):
        q = g.pose(anim, times, [node])[node]["local_rotation"]
        return Rotation.from_quat(R.qnormalize(q)).as_euler(self.SEQ, degrees=True)

    def test_limits_are_never_violated(self):
        src = os.path.join(CORPUS, "PAB_Walk", "PAB_Walk.glb")
        skated = os.path.join(TMP, "limits_skated.glb")
        skate(src, skated, SKATE_FACTOR, [])
        g = R.Gltf(skated)
        knee = node_by_name(g, "LeftLeg")
        times = g.key_times(0)
        lock = ("constraints:\n"
                "  - lock_contacts: { effector: LeftFoot, chain_root: LeftUpLeg }\n"
                "  - lock_contacts: { effector: RightFoot, chain_root: RightUpLeg }\n")
        free, _, _ = run_pipeline("limits_free", skated, lock)
        e_in = self.euler_deg(g, 0, times, knee)
        e_free = self.euler_deg(free, 0, times, knee)
        # The input's range, widened by 0.5 deg, except for the angle locking moves the most
        # beyond it: there the range is the input's own (so the free solution leaves it).
        lo, hi = e_in.min(axis=0) - 0.5, e_in.max(axis=0) + 0.5
        beyond = np.maximum(e_in.min(axis=0) - e_free.min(axis=0), 0) + np.maximum(e_free.max(axis=0) - e_in.max(axis=0), 0)
        axis = int(np.argmax(beyond))
        lo[axis], hi[axis] = e_in[:, axis].min(), e_in[:, axis].max()
        self.assertTrue(np.any((e_free < lo - 1e-3) | (e_free > hi + 1e-3)),
                        f"the unlimited solution stays inside {lo}..{hi}: the limit would not bind")
        self.assertTrue(np.all(np.abs(e_in) < 175), "keep away from the +-180 deg wrap")
        fmt = lambda v: "[" + ", ".join(f"{x:.6f}" for x in v) + "]"  # noqa: E731
        limited, _, _ = run_pipeline(
            "limits_on", skated, lock + "limits:\n"
            f"  - {{ joint: LeftLeg, sequence: {self.SEQ}, min_deg: {fmt(lo)}, max_deg: {fmt(hi)} }}\n")
        e_out = self.euler_deg(limited, 0, times, knee)
        tol = 1e-3  # deg: float32 keys
        bad = np.flatnonzero(np.any((e_out < lo - tol) | (e_out > hi + tol), axis=1))
        print(f"\n  limits: {self.SEQ} axis {axis} [{lo[axis]:.2f}, {hi[axis]:.2f}] deg; free solution "
              f"{e_free[:, axis].min():.2f}..{e_free[:, axis].max():.2f}, limited "
              f"{e_out[:, axis].min():.2f}..{e_out[:, axis].max():.2f}")
        self.assertEqual(bad.tolist(), [], f"frames outside the limits at t={times[bad]}")


    def test_a_knee_range_narrower_than_the_input_holds_at_every_frame(self):
        """LeftLeg bends about its Z only (X and Y are 0 in PAB_Walk) over -77..-9 deg; a limit
        Z in [-60, -20] deg is left by the input on both sides, at frames a contact is solved and
        at frames none is: the output is inside it at every key and midpoint."""
        src = os.path.join(CORPUS, "PAB_Walk", "PAB_Walk.glb")
        skated = os.path.join(TMP, "knee_skated.glb")
        skate(src, skated, SKATE_FACTOR, [])
        g = R.Gltf(skated)
        knee = node_by_name(g, "LeftLeg")
        lo, hi = np.array([-1.0, -1.0, -60.0]), np.array([1.0, 1.0, -20.0])
        e_in = self.euler_deg(g, 0, R.keys_with_midpoints(g.key_times(0)), knee)
        self.assertLess(float(e_in[:, 2].min()), lo[2] - 5, "the input must go below the range")
        self.assertGreater(float(e_in[:, 2].max()), hi[2] + 5, "the input must go above the range")
        self.assertTrue(np.all((e_in[:, :2] >= lo[:2]) & (e_in[:, :2] <= hi[:2])))
        fmt = lambda v: "[" + ", ".join(f"{x:.6f}" for x in v) + "]"  # noqa: E731
        out, _, _ = run_pipeline(
            "knee_limited", skated,
            "constraints:\n"
            "  - lock_contacts: { effector: LeftFoot, chain_root: LeftUpLeg }\n"
            "  - lock_contacts: { effector: RightFoot, chain_root: RightUpLeg }\n"
            "limits:\n"
            f"  - {{ joint: LeftLeg, sequence: {self.SEQ}, min_deg: {fmt(lo)}, max_deg: {fmt(hi)} }}\n")
        ts = R.keys_with_midpoints(out.key_times(0))
        e_out = self.euler_deg(out, 0, ts, knee)
        tol = 1e-3  # deg: float32 keys
        bad = np.flatnonzero(np.any((e_out < lo - tol) | (e_out > hi + tol), axis=1))
        print(f"\n  knee limit Z [{lo[2]:.0f}, {hi[2]:.0f}] deg: input {e_in[:, 2].min():.2f}..{e_in[:, 2].max():.2f}, "
              f"output {e_out[:, 2].min():.2f}..{e_out[:, 2].max():.2f}, {len(bad)} of {len(ts)} times outside")
        self.assertEqual(bad.tolist(), [], f"outside the limit at t={ts[bad]}: Z {e_out[bad, 2]}")


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_ik_"))
