#!/usr/bin/python3
"""skelpipe `validate` against the Khronos glTF-Validator, side by side in one run (issue 5).

Not a test: it prints a table. Whole process each time (start-up included), median of --runs
runs, interleaved so that both tools see the same machine load; peak RSS from /usr/bin/time.

    /usr/bin/python3 bench/validate_peers.py [--runs 5] [--stress DIR] [--jobs N]

Inputs: the main file of every asset of ../shared/corpus in one process (the Khronos validator
in one Node process through tests/tools/validate.mjs, skelpipe in one `skelpipe validate` call,
-j 1 and -j N), CMU_01_01 alone, and the stress clip (100 joints, 60 s at 120 Hz, 20 MB; made by
../shared/bench/gen_stress.py --only stress into DIR when missing). Both tools' verdicts are
printed too (errors / warnings per run), since being fast by checking less would be no win.

Environment: SKELPIPE_BIN (default build/src/skelpipe), SKELPIPE_CORPUS_DIR (../shared/corpus).
The Khronos validator comes from tests/tools (`npm ci` there; scripts/install-deps.sh does it).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.path.dirname(HERE)
BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
VALIDATE_MJS = os.path.join(SOURCE_DIR, "tests", "tools", "validate.mjs")
GEN_STRESS = os.path.join(SOURCE_DIR, "..", "shared", "bench", "gen_stress.py")


def timed(argv):
    """(wall seconds, peak RSS MB, stdout) of one whole process. Exit 0 and 1 are both verdicts
    (1: some file has an error); anything else is a failure of the tool."""
    t0 = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-f", "%M"] + argv, capture_output=True)
    wall = time.perf_counter() - t0
    err = p.stderr.decode(errors="replace")
    if p.returncode not in (0, 1):
        raise RuntimeError(f"`{' '.join(argv)}` exit {p.returncode}: {err[-500:]}")
    return wall, float(err.strip().splitlines()[-1]) / 1024.0, p.stdout.decode(errors="replace")


def corpus_files():
    manifest = json.load(open(os.path.join(CORPUS, "manifest.json")))
    return [os.path.join(CORPUS, a["name"], a["main_file"]) for a in manifest["assets"]]


def khronos_verdict(stdout):
    errors = warnings = 0
    for line in stdout.splitlines():
        if line.strip():
            r = json.loads(line)
            errors += r.get("errors", 0) + (1 if "fatal" in r else 0)
            warnings += r.get("warnings", 0)
    return errors, warnings


def skelpipe_verdict(stdout):
    s = json.loads(stdout)["summary"]
    return s["errors"], s["warnings"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--stress", default=os.path.join(tempfile.gettempdir(), "bench-data"))
    args = ap.parse_args()

    stress = os.path.join(args.stress, "stress.glb")
    if not os.path.isfile(stress):
        os.makedirs(args.stress, exist_ok=True)
        subprocess.run(["/usr/bin/python3", GEN_STRESS, "--out", args.stress, "--only", "stress"],
                       check=True, stdout=subprocess.DEVNULL)
    inputs = [
        ("corpus (28 files)", corpus_files()),
        ("CMU_01_01 (3.5 MB)", [os.path.join(CORPUS, "CMU_01_01", "CMU_01_01.glb")]),
        (f"stress ({os.path.getsize(stress) / 1e6:.0f} MB)", [stress]),
    ]
    tools = [
        ("Khronos glTF-Validator", lambda files: ["node", VALIDATE_MJS] + files, khronos_verdict),
        ("skelpipe validate -j 1", lambda files: [BIN, "validate", "--format", "json", "-j", "1"] + files,
         skelpipe_verdict),
        (f"skelpipe validate -j {args.jobs}",
         lambda files: [BIN, "validate", "--format", "json", "-j", str(args.jobs)] + files,
         skelpipe_verdict),
    ]
    print(f"## validate: whole process, median of {args.runs} runs (interleaved)")
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")
    print("| input | tool | wall median (s) | min (s) | peak RSS (MB) | errors | warnings | speed-up |")
    print("|---|---|---|---|---|---|---|---|")
    for label, files in inputs:
        walls = {name: [] for name, _, _ in tools}
        rss = {name: 0.0 for name, _, _ in tools}
        verdicts = {}
        for _ in range(args.runs):
            for name, command, verdict in tools:
                if name.endswith(f"-j {args.jobs}") and len(files) == 1:
                    continue  # one file: -j changes nothing
                wall, mb, out = timed(command(files))
                walls[name].append(wall)
                rss[name] = max(rss[name], mb)
                verdicts[name] = verdict(out)
        reference = statistics.median(walls[tools[0][0]])
        for name, _, _ in tools:
            if not walls[name]:
                continue
            med = statistics.median(walls[name])
            e, w = verdicts[name]
            print(f"| {label} | {name} | {med:.3f} | {min(walls[name]):.3f} | {rss[name]:.0f} | "
                  f"{e} | {w} | {reference / med:.1f}x |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
