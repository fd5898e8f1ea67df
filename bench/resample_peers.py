#!/usr/bin/python3
"""skelpipe `resample` / `reduce` against the peer tools, side by side in one run (issue 4).

Not a test: it prints tables. Peers: gltfpack (Debian package `gltfpack`) and glTF-Transform
(`@gltf-transform/cli` in bench/tools, `npm ci` there). The error of every output is measured
here, with the independent glTF sampler of tests/acceptance/gltf_reference.py, against the
original file at each of the original's key times and the midpoints between them; joints are
matched by name (gltfpack may renumber nodes).

    /usr/bin/python3 bench/resample_peers.py speed [--runs 5] [--stress DIR] [--thp] [--grouped]
        whole-process wall time (median), peak RSS and error of
          skelpipe resample --fps 30 | gltfpack -af 30 -noq -kn -km -ke | gltf-transform resample
        on CMU_01_01 and the stress clip (100 joints, 60 s at 120 Hz, made by
        ../shared/bench/gen_stress.py --only stress if DIR/stress.glb is missing), then
        skelpipe reduce on the stress clip against gltf-transform resample's keys and error.
    /usr/bin/python3 bench/resample_peers.py compactness
        on PAB_Man, CMU_01_01, Fox and Boxing_Toes: gltf-transform resample (its default
        tolerance), its max world joint error E; then skelpipe reduce --tolerance-m E; keys kept
        and errors of both.
    /usr/bin/python3 bench/resample_peers.py all      (both)

Environment: SKELPIPE_BIN (default build/src/skelpipe), SKELPIPE_CORPUS_DIR (../shared/corpus).
"""

import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.path.dirname(HERE)
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "acceptance"))
import gltf_reference as R  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
GLTFPACK = shutil.which("gltfpack") or "/usr/bin/gltfpack"
GLTF_TRANSFORM = os.path.join(HERE, "tools", "node_modules", ".bin", "gltf-transform")
GEN_STRESS = os.path.join(SOURCE_DIR, "..", "shared", "bench", "gen_stress.py")
SHELL_M = 0.03


THP_ENV = dict(os.environ, GLIBC_TUNABLES="glibc.malloc.hugetlb=1")


def timed(argv, env=None):
    """(wall seconds, peak RSS in MB, exit code) of one whole process. The peak RSS comes from
    /usr/bin/time, a small parent: rusage of a child forked from this Python process would count
    the Python process's own pages, inherited until exec."""
    t0 = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-f", "%M"] + argv, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, env=env)
    wall = time.perf_counter() - t0
    err = p.stderr.decode(errors="replace")
    if p.returncode != 0:
        raise RuntimeError(f"`{' '.join(argv)}` exit {p.returncode}: {err[-500:]}")
    rss_kb = float(err.strip().splitlines()[-1])
    return wall, rss_kb / 1024.0, p.returncode


def count_keys(path):
    """Keyframes (sampler input counts) of every plain node channel, per file."""
    g = R.Gltf(path)
    total = 0
    for ai in range(len(g.animations)):
        seen = set()
        for ch in g.channels(ai, pointer=False):
            if ch.node is None or ch.path not in ("translation", "rotation", "scale", "weights"):
                continue
            sid = id(ch.sampler)
            if sid in seen:
                continue
            seen.add(sid)
            total += g.json["accessors"][ch.sampler["input"]]["count"]
    return total


def joint_error(original, candidate, animations=None, fps=None):
    """Max world error of the skins' joints of `candidate` against `original` (matched by name),
    at every key time of the original and the midpoints (or, with `fps`, at i / fps and the end:
    the frames of a resampled clip), over all animations (matched by index).
    Returns dict(pos_m, shell_m, rot_deg, end_rot_deg, inner_rot_deg)."""
    ga, gb = R.Gltf(original), R.Gltf(candidate)
    names_b = {n.get("name"): i for i, n in enumerate(gb.nodes)}
    joints = []
    for s in ga.skins:
        for j in s["joints"]:
            name = ga.nodes[j].get("name")
            if name in names_b and (j, names_b[name]) not in joints:
                joints.append((j, names_b[name]))
    out = dict(pos_m=0.0, shell_m=0.0, rot_deg=0.0, end_rot_deg=0.0, inner_rot_deg=0.0)
    for ai in range(len(ga.animations)) if animations is None else animations:
        keys = ga.key_times(ai, "plain")
        if keys.size == 0:
            continue
        times = R.keys_with_midpoints(keys) if fps is None else R.fps_times(float(keys.max()), fps)
        bi = ai
        pa = ga.pose(ai, times, [a for a, _ in joints], pointer=False)
        pb = gb.pose(bi, times, [b for _, b in joints], pointer=False)
        for a, b in joints:
            wa, wb = pa[a]["world_matrix"], pb[b]["world_matrix"]
            d = np.linalg.norm(wa[:, :3, 3] - wb[:, :3, 3], axis=-1)
            out["pos_m"] = max(out["pos_m"], float(d.max()))
            e = d
            for k in range(3):
                def pt(w):
                    ax = w[:, :3, k]
                    n = np.linalg.norm(ax, axis=-1, keepdims=True)
                    return w[:, :3, 3] + ax * (SHELL_M / np.where(n > 0, n, 1))
                e = np.maximum(e, np.linalg.norm(pt(wa) - pt(wb), axis=-1))
            out["shell_m"] = max(out["shell_m"], float(e.max()))
            r = np.degrees(R.qangle(pa[a]["world_rotation"], pb[b]["world_rotation"]))
            out["rot_deg"] = max(out["rot_deg"], float(r.max()))
            out["end_rot_deg"] = max(out["end_rot_deg"], float(r[-1]))
            out["inner_rot_deg"] = max(out["inner_rot_deg"], float(r[:-1].max()) if r.size > 1 else 0.0)
    return out


def median_run(argv, runs):
    walls, rss = [], []
    for _ in range(runs):
        w, m, _ = timed(argv)
        walls.append(w)
        rss.append(m)
    return statistics.median(walls), max(rss), min(walls)


def tool_commands(tool, src, out, fps=30):
    tool = tool.replace(" +THP", "")
    if tool == "skelpipe":
        return [BIN, "resample", src, out, "--fps", str(fps)]
    if tool == "gltfpack":
        return [GLTFPACK, "-i", src, "-o", out, "-af", str(fps), "-noq", "-kn", "-km", "-ke"]
    if tool == "gltf-transform":
        return [GLTF_TRANSFORM, "resample", src, out]
    raise ValueError(tool)


def speed(args, tmp):
    stress_dir = args.stress
    stress = os.path.join(stress_dir, "stress.glb")
    if not os.path.isfile(stress):
        os.makedirs(stress_dir, exist_ok=True)
        subprocess.run(["/usr/bin/python3", GEN_STRESS, "--out", stress_dir, "--only", "stress"],
                       check=True, stdout=subprocess.DEVNULL)
    clips = [("CMU_01_01", os.path.join(CORPUS, "CMU_01_01", "CMU_01_01.glb")), ("stress", stress)]
    print(f"## Speed: resample to 30 fps (whole process, median of {args.runs} runs, "
          f"{'each tool back to back' if args.grouped else 'interleaved'})")
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")
    print("Errors: world-space, every joint, against the original at the original's keys and "
          "midpoints (`between frames`) and at the 30 fps frames i/30 plus the clip's end "
          "(`at frames`, split into the last frame and the others).\n")
    print("| clip | tool | wall median (s) | wall min (s) | peak RSS (MB) | keys out | pos err between frames (m) "
          "| rot err between frames (deg) | pos err at frames (m) | rot err at frames, inside (deg) "
          "| at the last frame (deg) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    # "+THP": the same binary with glibc's malloc asked to use transparent huge pages
    # (GLIBC_TUNABLES=glibc.malloc.hugetlb=1): on VMs where a 4 KiB page fault is expensive, this
    # shows how much of a run is spent faulting in fresh memory. skelpipe's CLI sets up its heap on
    # huge pages itself (tune_memory_for_short_runs(), src/util/process_memory.cc), so for it the rows should match.
    tools = ["skelpipe", "gltfpack", "gltf-transform"] + (["skelpipe +THP", "gltfpack +THP"] if args.thp else [])
    for name, src in clips:
        outs = {t: os.path.join(tmp, f"{name}_{t.replace(' +', '_')}.glb") for t in tools}
        walls = {t: [] for t in tools}
        rss = {t: 0.0 for t in tools}
        # Interleaved, so that load changes hit every tool alike; with --grouped, each tool's runs
        # back to back instead. The difference matters on VMs that hand free memory back to the
        # host (virtio-balloon free page reporting, ~2 s after it is freed): memory a process
        # touches first is then faulted in by the host too (~2 ms/MB here), and interleaved, each
        # run of a fast tool starts after the slow ones have let that happen.
        order = ([(t, r) for t in tools for r in range(args.runs)] if args.grouped
                 else [(t, r) for r in range(args.runs) for t in tools])
        for t, _ in order:
            w, m, _ = timed(tool_commands(t, src, outs[t]), THP_ENV if t.endswith("+THP") else None)
            walls[t].append(w)
            rss[t] = max(rss[t], m)
        errors = {}
        for t in tools:
            key = t.replace(" +THP", "")
            if key not in errors:
                errors[key] = (joint_error(src, outs[t]), joint_error(src, outs[t], fps=30))
            e, f = errors[key]
            print(f"| {name} | {t} | {statistics.median(walls[t]):.3f} | {min(walls[t]):.3f} | "
                  f"{rss[t]:.0f} | {count_keys(outs[t])} | {e['pos_m']:.3g} | {e['rot_deg']:.3g} | "
                  f"{f['pos_m']:.3g} | {f['inner_rot_deg']:.3g} | {f['end_rot_deg']:.3g} |")
        ms = statistics.median(walls["skelpipe"])
        print(f"\n{name}: skelpipe is {statistics.median(walls['gltfpack']) / ms:.2f}x gltfpack's "
              f"speed, {statistics.median(walls['gltf-transform']) / ms:.2f}x glTF-Transform's\n")

    # reduce on the stress clip, against gltf-transform resample (its keys and its error).
    gt_out = os.path.join(tmp, "stress_gltf-transform.glb")
    gt = joint_error(stress, gt_out)
    print("## reduce on the stress clip (100 joints, 60 s at 120 Hz)\n")
    print("| tool | tolerance | wall median (s) | peak RSS (MB) | keys kept | of | max joint pos err (m) | "
          "max shell err (m) |")
    print("|---|---|---|---|---|---|---|---|")
    keys_in = count_keys(stress)
    print(f"| gltf-transform resample | 1e-4 per component | {statistics.median(walls['gltf-transform']):.3f} "
          f"| {rss['gltf-transform']:.0f} | {count_keys(gt_out)} | {keys_in} | {gt['pos_m']:.3g} | {gt['shell_m']:.3g} |")
    for tol in (1e-4, gt["pos_m"]):
        out = os.path.join(tmp, f"stress_reduce_{tol:.3g}.glb")
        argv = [BIN, "reduce", stress, out, "--tolerance-m", repr(tol)]
        med, peak, _ = median_run(argv, args.runs)
        e = joint_error(stress, out)
        print(f"| skelpipe reduce | {tol:.3g} m | {med:.3f} | {peak:.0f} | {count_keys(out)} | {keys_in} | "
              f"{e['pos_m']:.3g} | {e['shell_m']:.3g} |")
    print()


def compactness(args, tmp):
    assets = [("PAB_Man", "PAB_Man.glb"), ("CMU_01_01", "CMU_01_01.glb"), ("Fox", "Fox.glb"),
              ("Boxing_Toes", "Boxing_Toes.glb")]
    print("## Compactness: skelpipe reduce at the error glTF-Transform reached\n")
    print("E = max world-space joint position error of `gltf-transform resample` (default "
          "--tolerance 1e-4) against the original, at the original's keys and midpoints; "
          "skelpipe runs `reduce --tolerance-m E` (which also bounds points 3 cm along each joint's "
          "axes: stricter than E on positions alone).\n")
    print("| asset | keys in | gltf-transform keys | its joint err E (m) | its shell err (m) | "
          "skelpipe keys | skelpipe joint err (m) | skelpipe shell err (m) | skelpipe / gltf-transform |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, main in assets:
        src = os.path.join(CORPUS, name, main)
        gt_out = os.path.join(tmp, f"{name}_gt.glb")
        timed([GLTF_TRANSFORM, "resample", src, gt_out])
        e_gt = joint_error(src, gt_out)
        tol = e_gt["pos_m"]
        sp_out = os.path.join(tmp, f"{name}_sp.glb")
        timed([BIN, "reduce", src, sp_out, "--tolerance-m", repr(max(tol, 1e-9))])
        e_sp = joint_error(src, sp_out)
        kin, kgt, ksp = count_keys(src), count_keys(gt_out), count_keys(sp_out)
        print(f"| {name} | {kin} | {kgt} | {tol:.3g} | {e_gt['shell_m']:.3g} | {ksp} | "
              f"{e_sp['pos_m']:.3g} | {e_sp['shell_m']:.3g} | {ksp / kgt:.2f} |")
    print()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=["speed", "compactness", "all"])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--thp", action="store_true",
                    help="also time skelpipe and gltfpack with malloc on transparent huge pages")
    ap.add_argument("--grouped", action="store_true",
                    help="run each tool's runs back to back instead of interleaving the tools")
    ap.add_argument("--stress", default=os.path.join(tempfile.gettempdir(), "bench-data"))
    args = ap.parse_args()
    for tool in (BIN, GLTFPACK, GLTF_TRANSFORM):
        if not os.path.isfile(tool):
            sys.exit(f"missing: {tool}")
    with tempfile.TemporaryDirectory(prefix="skelpipe_peers_") as tmp:
        if args.what in ("compactness", "all"):
            compactness(args, tmp)
        if args.what in ("speed", "all"):
            speed(args, tmp)


if __name__ == "__main__":
    main()
