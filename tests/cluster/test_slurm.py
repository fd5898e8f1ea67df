#!/usr/bin/python3
"""Issue 15, "On a real cluster scheduler": the 200-clip batch through a real Slurm and through the
Kubernetes manifest's command, each compared with a local `skelpipe run ... -j 1` byte for byte.

  * Slurm: a one-node cluster of Debian's slurm-wlm 22.05 started here, in a temporary folder (its
    own munged on a private socket and key, slurmctld and slurmd on free ports, state, spool, logs
    and pid files inside the folder; /etc/slurm and /etc/munge are never read or written).
    pipeline/slurm-resample.sh is submitted as it ships (its default --array=0-3) with sbatch and
    waited for; every task exits 0 and the outputs equal the local run's; a resubmitted array
    rewrites nothing (inode and mtime of every file unchanged) and every task's log says its slice
    was skipped. The daemons are stopped whatever happens; a daemon that does not start FAILS the
    test with its logs. The wall time and the per-task times (from the start/end lines the script
    writes to its task logs) are printed.
  * Kubernetes cannot run here: pipeline/k8s-resample-job.yaml is parsed, checked to be an Indexed
    Job whose completions equal the N of its --shard, and the container's command is run locally
    once per index (JOB_COMPLETION_INDEX set, the volume's mount being a local folder); same
    comparison, and a second "apply" skips everything.
  * The job script itself: it fails clearly without a skelpipe, and takes its input and output
    from the environment.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cluster/test_slurm.py [-v]

Environment: SKELPIPE_BIN (default SOURCE_DIR/build/src/skelpipe), SKELPIPE_SOURCE_DIR (default:
two folders up), SKELPIPE_KEEP_TMP=1 (keep the temporary folder and print it).
The last line printed is "N passed, M failed"; the exit code is non-zero when M > 0.
"""

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest
from datetime import datetime
from pathlib import Path

import yaml  # python3-yaml (scripts/install-deps.sh)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402

HERE = Path(__file__).resolve().parent
SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent)).resolve()
BIN = Path(os.environ.get("SKELPIPE_BIN", SOURCE_DIR / "build" / "src" / "skelpipe")).resolve()
SCRIPT = SOURCE_DIR / "pipeline" / "slurm-resample.sh"
MANIFEST = SOURCE_DIR / "pipeline" / "k8s-resample-job.yaml"
PIPELINE = "pipeline/batch-resample.yaml"
BATCH_COUNT = 200
STATE = ".skelpipe-state"

TMP = None   # the temporary folder (main)
CLIPS = None  # TMP/gen/batch: the 200 generated clips
REF = None   # TMP/ref: the local `-j 1` run of them
CLUSTERS = []  # every Cluster made, for the SIGTERM handler


# ------------------------------------------------------------------------------------------------
# Helpers

def clean_env(**extra):
    """This process's environment without any SLURM_*/SBATCH_* variable (a CI job that itself runs
    under Slurm must not leak its job into ours), plus `extra`."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "SBATCH_", "SALLOC_"))}
    env.update({k: str(v) for k, v in extra.items()})
    return env


def tree(folder):
    """Every file below `folder`, relative path -> Path."""
    folder = Path(folder)
    return {str(p.relative_to(folder)): p for p in sorted(folder.rglob("*")) if p.is_file()}


def stamps(folder):
    """relative path -> (inode, mtime_ns, size) of every file below `folder`."""
    return {k: (p.stat().st_ino, p.stat().st_mtime_ns, p.stat().st_size) for k, p in tree(folder).items()}


def record_content(path):
    """An up-to-date record without what depends on where and when it was written (paths, inodes,
    mtimes): what remains says which input bytes, pipeline bytes, options and version made it."""
    rec = json.loads(Path(path).read_text())
    for key in ("inputs", "outputs", "named_files"):
        rec[key] = [{k: v for k, v in f.items() if k not in ("path", "inode", "mtime_ns")} for f in rec[key]]
    rec["pipeline"] = {k: v for k, v in rec["pipeline"].items() if k != "path"}
    return rec


def outputs_differences(ref, out, only=None):
    """How `out` differs from `ref` (empty: the same): the same set of files, outputs equal byte
    for byte, up-to-date records equal but for their paths and stamps. `only`: the output names
    (`clip_007.glb`) to compare, with their records; default every file of `ref`."""
    a, b = tree(ref), tree(out)
    if only is not None:
        keep = set(only) | {f"{STATE}/{n}.json" for n in only}
        a = {k: v for k, v in a.items() if k in keep}
    problems = []
    if sorted(a) != sorted(b):
        problems.append(f"file sets differ: only in reference {sorted(set(a) - set(b))[:5]}, "
                        f"only in {out} {sorted(set(b) - set(a))[:5]}")
    for name in sorted(set(a) & set(b)):
        if name.startswith(STATE + "/"):
            if record_content(a[name]) != record_content(b[name]):
                problems.append(f"record {name} differs")
        elif a[name].read_bytes() != b[name].read_bytes():
            problems.append(f"{name} differs")
    return problems


def file_lines(log):
    """(status, input) of each per-file line of a `skelpipe run` log (`ok  IN -> OUT (t s)`)."""
    found = []
    for line in Path(log).read_text().splitlines():
        m = re.match(r"^(ok|skipped|failed)\s+(\S+) -> ", line)
        if m:
            found.append((m.group(1), m.group(2)))
    return found


def summary(log):
    """The counts of the run's summary line `N files: A ok, B failed, C skipped in ...`."""
    m = re.search(r"^(\d+) files: (\d+) ok, (\d+) failed, (\d+) skipped", Path(log).read_text(), re.M)
    if not m:
        raise AssertionError(f"no summary line in {log}:\n{Path(log).read_text()[-2000:]}")
    return dict(zip(("files", "ok", "failed", "skipped"), map(int, m.groups())))


def free_ports(n):
    """n distinct TCP ports free now (all held open until every one is picked)."""
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def tail(path, n=40):
    p = Path(path)
    if not p.exists():
        return f"--- {p}: (missing)\n"
    return f"--- {p} (last {n} lines):\n" + "\n".join(p.read_text(errors="replace").splitlines()[-n:]) + "\n"


# ------------------------------------------------------------------------------------------------
# A one-node Slurm in a folder

class Cluster:
    """munged + slurmctld + slurmd, all configured and kept in `root`; nothing outside it is
    used but the binaries. start() raises AssertionError with the daemons' logs when the node does
    not come up; stop() always ends every process of this cluster."""

    def __init__(self, root):
        self.root = Path(root)
        self.root.mkdir(parents=True)
        self.root.chmod(0o755)  # as TMP: munged wants the folders above its socket searchable
        self.conf = self.root / "slurm.conf"
        self.socket = self.root / "munge.socket"
        self.node = socket.gethostname().split(".")[0]
        self.procs = {}   # name -> Popen, each in its own session (process group)
        CLUSTERS.append(self)
        self.logs = []

    def env(self, **extra):
        return clean_env(SLURM_CONF=self.conf, **extra)

    def _spawn(self, name, argv):
        out = open(self.root / f"{name}.stdio", "w")
        self.logs.append(self.root / f"{name}.stdio")
        self.procs[name] = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                            env=self.env(), start_new_session=True)
        out.close()

    def start(self):
        r = self.root
        key = r / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o600)
        self._spawn("munged", ["munged", "--foreground", "--force", f"--key-file={key}",  # logs to stdio
                               f"--socket={self.socket}", f"--pid-file={r}/munged.pid",
                               f"--log-file={r}/munged.log", f"--seed-file={r}/munged.seed"])
        self._wait(lambda: self.socket.exists(), 20, "munged did not create its socket")

        for d in ("state", "spool"):
            (r / d).mkdir()
        (r / "plugstack.conf").write_text("")
        user = subprocess.run(["id", "-un"], capture_output=True, text=True, check=True).stdout.strip()
        cpus = len(os.sched_getaffinity(0))
        ctld_port, slurmd_port = free_ports(2)   # a second cluster (another checkout's) cannot clash
        self.conf.write_text(f"""\
ClusterName=skelpipe-test
SlurmctldHost={self.node}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser={user}
SlurmdUser={user}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.socket}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
SwitchType=switch/none
MailProg=/bin/true
PlugStackConfig={r}/plugstack.conf
StateSaveLocation={r}/state
SlurmdSpoolDir={r}/spool
SlurmctldPidFile={r}/slurmctld.pid
SlurmdPidFile={r}/slurmd.pid
SlurmctldLogFile={r}/slurmctld.log
SlurmdLogFile={r}/slurmd.log
ReturnToService=2
NodeName={self.node} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName=batch Nodes={self.node} Default=YES MaxTime=INFINITE State=UP
""")
        self.logs += [r / "slurmctld.log", r / "slurmd.log"]
        self._spawn("slurmctld", ["slurmctld", "-D", "-i", "-f", str(self.conf)])
        self._spawn("slurmd", ["slurmd", "-D", "-f", str(self.conf), "-N", self.node])
        self._wait(lambda: self.node_state() == "idle", 60, f"node {self.node} did not become idle")

    def _wait(self, ready, seconds, what):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            dead = [f"{n} exited with {p.returncode}" for n, p in self.procs.items() if p.poll() is not None]
            if dead:
                raise AssertionError(f"{what}: {', '.join(dead)}\n{self.log_text()}")
            if ready():
                return
            time.sleep(0.25)
        raise AssertionError(f"{what} within {seconds} s\n{self.log_text()}")

    def node_state(self):
        r = self.cmd(["sinfo", "-h", "-N", "-n", self.node, "-o", "%T"], check=False)
        return r.stdout.strip() if r.returncode == 0 else None

    def cmd(self, argv, check=True, timeout=60, **kw):
        r = subprocess.run(argv, capture_output=True, text=True, env=kw.pop("env", self.env()),
                           timeout=timeout, **kw)
        if check and r.returncode != 0:
            raise AssertionError(f"`{' '.join(map(str, argv))}` exit {r.returncode}: {r.stderr}\n{self.log_text()}")
        return r

    def log_text(self):
        return "".join(tail(p) for p in self.logs)

    def _own_pids(self):
        """Every process whose environment names this cluster's slurm.conf (slurmstepd and the
        job's processes, which outlive slurmd when it is killed) outside the daemons' own process
        groups: ours by construction."""
        mark = f"SLURM_CONF={self.conf}".encode()
        daemon_groups = {p.pid for p in self.procs.values()}   # each daemon leads its own group
        pids = []
        for d in Path("/proc").iterdir():
            if d.name.isdigit() and int(d.name) != os.getpid():
                try:
                    pgid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[2])
                    if pgid not in daemon_groups and mark in (d / "environ").read_bytes().split(b"\0"):
                        pids.append(int(d.name))
                except (OSError, ValueError, IndexError):
                    pass
        return pids

    def stop(self):
        """Kills what still runs of a job (SIGKILL: slurmstepd ignores SIGTERM), shuts the
        daemons down (scontrol shutdown, then SIGTERM and SIGKILL to each one's process group),
        then kills whatever still carries this cluster's SLURM_CONF."""
        self._kill(self._own_pids, grace=0, signals=(signal.SIGKILL,))
        if self.procs.get("slurmctld") and self.procs["slurmctld"].poll() is None:
            self.cmd(["scontrol", "shutdown"], check=False, timeout=20)
        for name in ("slurmd", "slurmctld", "munged"):
            if name in self.procs:
                p = self.procs[name]
                self._kill(lambda: [p.pid] if p.poll() is None else [], group=True,
                           grace=0 if name == "munged" else 5)   # munged has no shutdown RPC
        self._kill(self._own_pids)
        left = [n for n, p in self.procs.items() if p.poll() is None] + self._own_pids()
        if left:
            raise AssertionError(f"still running after stop: {left}")

    @staticmethod
    def _kill(pids, group=False, grace=5, signals=(signal.SIGTERM, signal.SIGKILL)):
        """Waits up to `grace` s for the processes `pids()` lists to end, then sends each signal
        in turn, 5 s apart (to their process groups with `group`)."""
        for sig in (None,) + signals:
            for pid in pids() if sig else []:
                try:
                    (os.killpg if group else os.kill)(pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + (grace if sig is None else 5)
            while pids() and time.monotonic() < deadline:
                time.sleep(0.1)
            if not pids():
                return


# ------------------------------------------------------------------------------------------------

def task_logs(folder, job):
    """Array task index -> its log (the script's --output pattern, %A_%a)."""
    return {int(p.stem.rsplit("_", 1)[1]): p for p in Path(folder).glob(f"task-{job}_*.out")}


def task_times(log):
    """(start, end) datetimes of a task from the script's `start ...` / `end ...` lines."""
    text = Path(log).read_text()
    start = re.search(r": start (\S+)$", text, re.M)
    end = re.search(r": end (\S+), exit \d+$", text, re.M)
    if not (start and end):
        raise AssertionError(f"no start/end line in {log}:\n{text[-2000:]}")
    return datetime.fromisoformat(start.group(1)), datetime.fromisoformat(end.group(1))


class SlurmArray(unittest.TestCase):
    """pipeline/slurm-resample.sh submitted, as it ships, to a one-node Slurm started here."""

    @classmethod
    def setUpClass(cls):
        cls.cluster = Cluster(Path(TMP) / "slurm")
        cls.addClassCleanup(cls.cluster.stop)   # runs even when start() fails
        cls.cluster.start()
        cls.out = Path(TMP) / "slurm-out"
        cls.logs = Path(TMP) / "slurm-logs"
        cls.logs.mkdir()

    def submit(self):
        """Submits the array and waits for every task to end (polling scontrol: `sbatch --wait`
        polls at up to 10 s, which would hide the array's time); (job id, wall seconds, {task: log})."""
        t0 = time.monotonic()
        r = self.cluster.cmd(["sbatch", "--parsable", f"--chdir={SOURCE_DIR}",
                              f"--output={self.logs}/task-%A_%a.out", str(SCRIPT),
                              str(CLIPS), f"{self.out}/{{stem}}.glb"], env=self.cluster.env(SKELPIPE=BIN))
        job = r.stdout.strip().split(";")[0]
        deadline = time.monotonic() + 240
        while True:
            shown = self.cluster.cmd(["scontrol", "-o", "show", "job", job]).stdout.splitlines()
            states = [re.search(r"JobState=(\S+)", x).group(1) for x in shown]
            if states and all(s not in ("PENDING", "CONFIGURING", "RUNNING", "COMPLETING") for s in states):
                break
            node = self.cluster.node_state() or ""
            if any(bad in node for bad in ("drain", "down", "fail")):   # slurmd could not run a task
                raise AssertionError(f"node {node} while the array ran:\n{self.cluster.log_text()}")
            if time.monotonic() > deadline:
                queue = self.cluster.cmd(["squeue"], check=False).stdout
                raise AssertionError(f"the array did not finish in 240 s:\n{queue}\n{self.cluster.log_text()}")
            time.sleep(0.2)
        wall = time.monotonic() - t0
        logs = task_logs(self.logs, job)
        self.assertEqual(sorted(logs), [0, 1, 2, 3], "the script's default array is 0-3")
        # Every task COMPLETED with exit 0 (scontrol keeps finished jobs for MinJobAge, 300 s).
        tasks = {int(re.search(r"ArrayTaskId=(\d+)", x).group(1)): x for x in shown}
        self.assertEqual(sorted(tasks), [0, 1, 2, 3])
        for i, line in sorted(tasks.items()):
            self.assertIn("JobState=COMPLETED", line, f"task {i}: {line}\n{tail(logs[i])}")
            self.assertIn("ExitCode=0:0", line, f"task {i}: {line}\n{tail(logs[i])}")
        return job, wall, logs

    def report_times(self, what, wall, logs):
        times = {i: task_times(p) for i, p in logs.items()}
        first = min(s for s, _ in times.values())
        last = max(e for _, e in times.values())
        per_task = ", ".join(f"{i}: {(e - s).total_seconds():.2f} s" for i, (s, e) in sorted(times.items()))
        print(f"\nslurm {what}: wall {wall:.2f} s (sbatch to the last task's end), first start to last end "
              f"{(last - first).total_seconds():.2f} s; per task {per_task}", file=sys.stderr)

    def test_1_array_output_equals_a_local_run_byte_for_byte(self):
        job, wall, logs = self.submit()
        self.report_times("array of 4 on 200 clips", wall, logs)
        ran = []
        for i, log in sorted(logs.items()):
            self.assertEqual(summary(log), {"files": 50, "ok": 50, "failed": 0, "skipped": 0}, tail(log))
            ran += [f for s, f in file_lines(log) if s == "ok"]
        self.assertEqual(sorted(ran), sorted(str(p) for p in CLIPS.glob("*.glb")),
                         "the four slices are disjoint and cover the batch")
        self.assertEqual(outputs_differences(REF, self.out), [])
        self.assertEqual(harness.temporaries(self.out), [])

    def test_2_a_resubmitted_array_rewrites_nothing(self):
        if not self.out.is_dir():
            self.fail("no outputs of test_1 to resubmit over: test_1 failed")
        before = stamps(self.out)
        self.assertEqual(len(before), 2 * BATCH_COUNT, "outputs and their records")
        job, wall, logs = self.submit()
        self.report_times("resubmitted array (all up to date)", wall, logs)
        skipped = []
        for i, log in sorted(logs.items()):
            self.assertEqual(summary(log), {"files": 50, "ok": 0, "failed": 0, "skipped": 50}, tail(log))
            skipped += [f for s, f in file_lines(log) if s == "skipped"]
        self.assertEqual(sorted(skipped), sorted(str(p) for p in CLIPS.glob("*.glb")))
        self.assertEqual(stamps(self.out), before, "no output or record rewritten (inode, mtime)")


# ------------------------------------------------------------------------------------------------

class KubernetesIndexedJob(unittest.TestCase):
    """pipeline/k8s-resample-job.yaml: what Kubernetes would run, run here once per index."""

    @classmethod
    def setUpClass(cls):
        cls.job = yaml.safe_load(MANIFEST.read_text())
        cls.container = cls.job["spec"]["template"]["spec"]["containers"][0]
        cls.argv = cls.container["command"] + cls.container.get("args", [])
        m = re.search(r'--shard "\$JOB_COMPLETION_INDEX/(\d+)"', " ".join(cls.argv))
        cls.shards = int(m.group(1)) if m else None
        # The pod's shared volume is a local folder: pipeline/ copied in, the clips linked.
        cls.data = Path(TMP) / "k8s-volume"
        (cls.data / "pipeline").mkdir(parents=True)
        shutil.copy(SOURCE_DIR / PIPELINE, cls.data / PIPELINE)
        (cls.data / "clips").symlink_to(CLIPS)
        cls.bin = Path(TMP) / "image-bin"   # the image's PATH: skelpipe installed
        cls.bin.mkdir()
        (cls.bin / "skelpipe").symlink_to(BIN)

    def test_1_manifest_is_an_indexed_job_whose_completions_match_the_shard_count(self):
        job, spec = self.job, self.job["spec"]
        self.assertEqual((job["apiVersion"], job["kind"]), ("batch/v1", "Job"))
        self.assertEqual(spec["completionMode"], "Indexed")
        self.assertIsNotNone(self.shards, f"no --shard \"$JOB_COMPLETION_INDEX/N\" in {self.argv}")
        self.assertEqual(spec["completions"], self.shards, "completions == the N of --shard")
        self.assertTrue(1 <= spec["parallelism"] <= spec["completions"])
        self.assertIn(spec["template"]["spec"]["restartPolicy"], ("Never", "OnFailure"))
        self.assertIn(PIPELINE, self.argv[-1])
        mounts = {m["name"]: m["mountPath"] for m in self.container["volumeMounts"]}
        volumes = {v["name"] for v in spec["template"]["spec"]["volumes"]}
        self.assertTrue(set(mounts) <= volumes, "every mount names a volume")
        self.assertIn(self.container["workingDir"], mounts.values(),
                      "the command runs in the shared volume, where pipeline/, clips/ and out/ are")

    def run_every_index(self):
        """The container's command once per index, all at once as pods would; their outputs."""
        env = clean_env(PATH=f"{self.bin}:{os.environ['PATH']}")
        procs = [subprocess.Popen(self.argv, cwd=self.data, env=dict(env, JOB_COMPLETION_INDEX=str(i)),
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                 for i in range(self.job["spec"]["completions"])]
        logs = []
        for i, p in enumerate(procs):
            out, _ = p.communicate(timeout=240)
            self.assertEqual(p.returncode, 0, f"index {i}: {out[-2000:]}")
            logs.append(Path(TMP) / f"k8s-index-{i}-{time.monotonic_ns()}.log")
            logs[-1].write_text(out)
        return logs

    def test_2_every_index_run_locally_equals_a_local_run_and_a_rerun_skips_all(self):
        logs = self.run_every_index()
        self.assertEqual(sum(summary(x)["ok"] for x in logs), BATCH_COUNT)
        out = self.data / "out"
        self.assertEqual(outputs_differences(REF, out), [])
        before = stamps(out)
        logs = self.run_every_index()
        self.assertEqual(sum(summary(x)["skipped"] for x in logs), BATCH_COUNT)
        self.assertEqual(stamps(out), before, "a second apply rewrites nothing")


# ------------------------------------------------------------------------------------------------

class JobScript(unittest.TestCase):
    """pipeline/slurm-resample.sh outside Slurm, with the variables Slurm would set."""

    def test_without_skelpipe_it_fails_naming_what_to_set(self):
        env = clean_env(PATH="/usr/bin:/bin", SLURM_ARRAY_TASK_ID=0, SLURM_ARRAY_TASK_COUNT=4)
        env.pop("SKELPIPE", None)
        r = subprocess.run(["bash", str(SCRIPT)], cwd=SOURCE_DIR, env=env, capture_output=True, text=True,
                           timeout=60)
        self.assertEqual(r.returncode, 127, r.stdout + r.stderr)
        self.assertIn("error: skelpipe not found", r.stderr)
        self.assertIn("SKELPIPE=", r.stderr)
        r = subprocess.run(["bash", str(SCRIPT)], cwd=SOURCE_DIR, capture_output=True, text=True, timeout=60,
                           env=dict(env, SKELPIPE=str(Path(TMP) / "no-such-skelpipe")))
        self.assertEqual(r.returncode, 127, r.stdout + r.stderr)
        self.assertIn("error: skelpipe not found", r.stderr)

    def test_input_and_output_can_come_from_the_environment(self):
        out = Path(TMP) / "env-out"
        r = subprocess.run(["bash", str(SCRIPT)], cwd=SOURCE_DIR, capture_output=True, text=True, timeout=240,
                           env=clean_env(SKELPIPE=BIN, SLURM_ARRAY_TASK_ID=3, SLURM_ARRAY_TASK_COUNT=4,
                                         INPUT=CLIPS, OUTPUT=f"{out}/{{stem}}.glb"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("shard 3/4", r.stdout)
        names = sorted(p.name for p in out.glob("*.glb"))
        self.assertEqual(names, [f"clip_{i:03d}.glb" for i in range(3, BATCH_COUNT, 4)],
                         "shard 3/4: every 4th clip from the 4th")
        self.assertEqual(outputs_differences(REF, out, only=names), [])


# ------------------------------------------------------------------------------------------------

def prepare():
    global CLIPS, REF
    CLIPS = harness.generate_batch(SOURCE_DIR, Path(TMP) / "gen", BATCH_COUNT)
    REF = Path(TMP) / "ref"
    harness.run_ok([str(BIN), "run", str(SOURCE_DIR / PIPELINE), "--input", str(CLIPS),
                    "--output", f"{REF}/{{stem}}.glb", "-j", "1", "-q"], timeout=600)


def on_sigterm(*_):
    """Killed (a timeout, a cancelled CI job): stop the daemons before going; unittest would
    otherwise take the SystemExit for one test's error and carry on."""
    for c in CLUSTERS:
        try:
            c.stop()
        except Exception as e:  # noqa: BLE001 - report and go on stopping the rest
            print(f"stopping the cluster in {c.root}: {e}", file=sys.stderr)
    harness.remove_tmp(TMP)
    os._exit(143)


def main():
    global TMP
    if not BIN.exists():
        print(f"skelpipe binary not found: {BIN} (set SKELPIPE_BIN)")
        harness.print_summary(0, 1)
        return 1
    signal.signal(signal.SIGTERM, on_sigterm)
    start = time.monotonic()
    TMP = tempfile.mkdtemp(prefix="skelpipe-cluster-")
    os.chmod(TMP, 0o755)  # munged wants every folder above its socket searchable by all
    try:
        prepare()
        program = unittest.main(argv=sys.argv, exit=False, verbosity=2)
        result = program.result
    finally:
        harness.remove_tmp(TMP)
    passed, failed = harness.tally(result)
    print(f"{time.monotonic() - start:.1f} s", file=sys.stderr)
    harness.print_summary(passed, failed)
    return 1 if failed or not passed else 0


if __name__ == "__main__":
    sys.exit(main())
