#!/usr/bin/python3
"""Acceptance: `skelpipe copy` round-trips every corpus asset.

For each of the corpus' main files, `skelpipe copy IN OUT.glb` and `skelpipe copy IN OUT.gltf`
(into fresh temporary folders) must
  (a) leave `skelpipe sample FILE --animation all --keys` unchanged: the parsed JSON of the copy is
      exactly equal to that of the input, every number included, except the "source" field;
  (b) add no Khronos glTF-Validator error or warning code (severity 0 or 1) that the input did not
      already have (the SET of codes is compared; tests/tools/validate.mjs, one batch);
  (c) leave the input's bytes unchanged (sha256 of every file of the asset's folder);
  (d) keep the mesh data: every mesh primitive attribute, index and morph-target accessor and
      every skin's inverseBindMatrices decode (gltf_reference.py) to identical values of the same
      component type, and every image's bytes are identical.
UnassignedSkeleton is broken on purpose: skelpipe may reject it (exit 1, "error: ..." on stderr);
if it loads it, it must round trip like the others.

Run by ctest as `/usr/bin/python3 test_roundtrip_corpus.py`; environment: SKELPIPE_BIN,
SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR, SKELPIPE_TOOLS_DIR. Ends with "N passed, M failed".
"""

import concurrent.futures
import hashlib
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
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "support"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402
from harness import serious_codes  # noqa: E402

SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
TOOLS = os.path.abspath(os.environ.get("SKELPIPE_TOOLS_DIR")
                        or os.path.join(SOURCE_DIR, "tests", "tools"))
INVALID_ASSETS = {"UnassignedSkeleton"}
RUN_TIMEOUT = 300
FORMATS = ("glb", "gltf")
MAX_DIFFS = 10


def safe_name(s):
    return re.sub(r"\W", "_", s)


def corpus_assets():
    manifest = os.path.join(CORPUS, "manifest.json")
    if not os.path.isfile(manifest):
        raise RuntimeError(f"corpus manifest not found: {manifest} (SKELPIPE_CORPUS_DIR={CORPUS})")
    with open(manifest) as f:
        m = json.load(f)
    out = [(a["name"], os.path.join(CORPUS, a["name"], a["main_file"])) for a in m["assets"]]
    if not out:
        raise RuntimeError(f"corpus manifest {manifest} lists no assets")
    return out


try:
    ASSETS = corpus_assets()
    CORPUS_ERROR = None
except Exception as e:
    ASSETS = []
    CORPUS_ERROR = str(e)

SELECTED = set()  # ids of the tests being run (filled by main)
TMP = tempfile.TemporaryDirectory(prefix="skelpipe_roundtrip_")

# --------------------------------------------------------------------------------------------
# running skelpipe
# --------------------------------------------------------------------------------------------


class Run:
    def __init__(self, argv, rc=None, stdout="", stderr="", error=None, doc=None):
        self.argv, self.rc, self.stdout, self.stderr, self.error = argv, rc, stdout, stderr, error
        self.doc = doc

    def describe(self):
        return (f"`{' '.join(self.argv)}` exit {self.rc}, stderr: {self.stderr.strip()[:800]!r}"
                + (f", {self.error}" if self.error else ""))

    def rejected(self):
        """exit 1 with the documented one-line 'error: FILE: PATH: message' on stderr."""
        first = (self.stderr.strip().splitlines() or [""])[0]
        return self.rc == 1 and first.startswith("error: ")


def run(argv):
    if not os.path.isfile(BIN):
        return Run(argv, error=f"skelpipe executable not found: {BIN}")
    try:
        p = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT)
    except subprocess.TimeoutExpired:
        return Run(argv, error=f"timed out after {RUN_TIMEOUT} s")
    except OSError as e:
        return Run(argv, error=f"cannot run skelpipe: {e}")
    return Run(argv, p.returncode, p.stdout, p.stderr)


SOURCE_FIELD = re.compile(rb'"source"\s*:\s*"(?:[^"\\]|\\.)*"\s*,?')


def sample(path, out_json):
    """Runs `sample --keys`; keeps the output's bytes with the "source" member cut out (equal
    bytes mean equal documents, so the JSON is parsed only to describe a difference)."""
    r = run([BIN, "sample", path, "--animation", "all", "--keys", "--out", out_json])
    r.out_json = out_json
    r.body = None
    if r.rc == 0:
        try:
            with open(out_json, "rb") as f:
                r.body = SOURCE_FIELD.sub(b"", f.read(), count=1)
        except OSError as e:
            r.error = f"cannot read the output JSON {out_json}: {e}"
    return r


def parsed(r):
    """The sample document of a run, without "source"; raises ValueError if not JSON."""
    if r.doc is None:
        with open(r.out_json) as f:
            r.doc = json.load(f)
        r.doc.pop("source", None)
    return r.doc


def tree_hashes(folder):
    out = {}
    for root, _, files in os.walk(folder):
        for fn in files:
            p = os.path.join(root, fn)
            h = hashlib.sha256()
            with open(p, "rb") as f:
                for chunk in iter(lambda: f.read(1 << 20), b""):
                    h.update(chunk)
            out[os.path.relpath(p, folder)] = h.hexdigest()
    return out


class AssetResult:
    """Everything skelpipe did with one asset."""

    def __init__(self, asset, path):
        self.asset, self.path = asset, path
        self.hash_before = self.hash_after = None
        self.sample_in = None
        self.copies = {}      # fmt -> Run
        self.outputs = {}     # fmt -> output path
        self.samples = {}     # fmt -> Run


def process_asset(asset, path):
    res = AssetResult(asset, path)
    folder = os.path.dirname(path)
    res.hash_before = tree_hashes(folder)
    work = os.path.join(TMP.name, safe_name(asset))
    os.makedirs(work, exist_ok=True)
    res.sample_in = sample(path, os.path.join(work, "input.samples.json"))
    stem = os.path.splitext(os.path.basename(path))[0]
    for fmt in FORMATS:
        d = os.path.join(work, fmt)
        os.makedirs(d, exist_ok=True)
        out = os.path.join(d, f"{stem}.{fmt}")
        res.outputs[fmt] = out
        res.copies[fmt] = run([BIN, "copy", path, out])
        if res.copies[fmt].rc == 0 and os.path.isfile(out):
            res.samples[fmt] = sample(out, os.path.join(work, f"{fmt}.samples.json"))
    res.hash_after = tree_hashes(folder)
    return res


_pool = concurrent.futures.ThreadPoolExecutor(max_workers=max(2, min(8, os.cpu_count() or 2)))
_futures = {}
_validation = None
_validation_lock = threading.Lock()


def asset_result(asset, path):
    if asset not in _futures:
        _futures[asset] = _pool.submit(process_asset, asset, path)
    return _futures[asset].result()


def setUpModule():
    """Start the selected assets' skelpipe runs now, in parallel, largest files first."""
    todo = [(a, p) for a, p in ASSETS if os.path.isfile(p)
            and (not SELECTED or any(f".test_{safe_name(a)}_" in t for t in SELECTED))]
    todo.sort(key=lambda ap: -os.path.getsize(ap[1]))
    for asset, path in todo:
        if asset not in _futures:
            _futures[asset] = _pool.submit(process_asset, asset, path)


# --------------------------------------------------------------------------------------------
# the Khronos validator, one batch for every input and output
# --------------------------------------------------------------------------------------------


def validation():
    """{abs path: report dict} or raises RuntimeError when the validator cannot run."""
    global _validation
    with _validation_lock:
        if _validation is not None:
            if isinstance(_validation, Exception):
                raise _validation
            return _validation
        try:
            files = []
            for asset, path in ASSETS:
                if not os.path.isfile(path):
                    continue
                files.append(path)  # every input, so that the validator is always exercised
                if SELECTED and asset not in _futures:
                    continue
                res = asset_result(asset, path)
                for fmt in FORMATS:
                    if res.copies[fmt].rc == 0 and os.path.isfile(res.outputs[fmt]):
                        files.append(res.outputs[fmt])
            _validation = harness.run_validator(files, TOOLS, timeout=600)
        except Exception as e:
            _validation = RuntimeError(str(e))
            raise _validation
        return _validation


# --------------------------------------------------------------------------------------------
# comparisons
# --------------------------------------------------------------------------------------------


def json_diffs(a, b, path=()):
    """Yield (path tuple, a value, b value) of the differences between two parsed JSON values."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                yield path + (k,), a.get(k, "<missing>"), b.get(k, "<missing>")
            else:
                yield from json_diffs(a[k], b[k], path + (k,))
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield path + ("len",), len(a), len(b)
        for i, (x, y) in enumerate(zip(a, b)):
            yield from json_diffs(x, y, path + (i,))
    elif type(a) is not type(b) and not (isinstance(a, (int, float)) and
                                         isinstance(b, (int, float))
                                         and not isinstance(a, bool) and not isinstance(b, bool)):
        yield path, a, b
    elif a != b:
        yield path, a, b


def describe_path(doc, path):
    """'animation 0 'Walk' skin 0 joint 3 (node 7 'Hip') world_position t=0.5 [1]' for a path
    into a skelpipe-samples document."""
    parts = []
    try:
        if len(path) >= 2 and path[0] == "animations" and isinstance(path[1], int):
            a = doc["animations"][path[1]]
            parts.append(f"animation {path[1]} '{a.get('name')}'")
            rest = path[2:]
            if len(rest) >= 4 and rest[0] == "skins" and rest[2] == "joints":
                si, ji = rest[1], rest[3]
                j = doc["skins"][si]["joints"][ji]
                parts.append(f"skin {si} joint {ji} (node {j.get('node')} '{j.get('name')}')")
                rest = rest[4:]
                if rest:
                    parts.append(str(rest[0]))
                    if len(rest) > 1 and isinstance(rest[1], int):
                        parts.append(f"t={a['times'][rest[1]]!r}")
                        rest = rest[2:]
                    else:
                        rest = rest[1:]
            if rest:
                parts.append("/".join(str(x) for x in rest))
            return " ".join(parts)
    except (KeyError, IndexError, TypeError):
        pass
    return "/".join(str(x) for x in path)


def compare_data(asset, fmt, gin, gout):
    errs = []
    a_items, b_items = R.data_accessors(gin), R.data_accessors(gout)
    for p in sorted(set(a_items) - set(b_items)):
        errs.append(f"{asset} -> .{fmt}: {p} is missing in the copy")
    for p in sorted(set(b_items) - set(a_items)):
        errs.append(f"{asset} -> .{fmt}: {p} appears in the copy only")
    for p in sorted(set(a_items) & set(b_items)):
        ia, ib = a_items[p], b_items[p]
        try:
            acc_a, acc_b = gin.json["accessors"][ia], gout.json["accessors"][ib]
            for k in ("type", "componentType", "count"):
                if acc_a.get(k) != acc_b.get(k):
                    errs.append(f"{asset} -> .{fmt}: {p}: accessor {k} {acc_a.get(k)!r} became "
                                f"{acc_b.get(k)!r}")
            if bool(acc_a.get("normalized", False)) != bool(acc_b.get("normalized", False)):
                errs.append(f"{asset} -> .{fmt}: {p}: normalized {acc_a.get('normalized')!r} "
                            f"became {acc_b.get('normalized')!r}")
            ra, rb = gin.accessor_raw(ia), gout.accessor_raw(ib)
            fa, fb = gin.accessor(ia), gout.accessor(ib)
        except Exception as e:
            errs.append(f"{asset} -> .{fmt}: {p}: cannot decode: {e}")
            continue
        if fa.shape != fb.shape or not np.array_equal(fa, fb, equal_nan=True):
            if fa.shape != fb.shape:
                errs.append(f"{asset} -> .{fmt}: {p}: shape {fa.shape} became {fb.shape}")
            else:
                bad = np.nonzero(~((fa == fb) | (np.isnan(fa) & np.isnan(fb))))
                i, c = int(bad[0][0]), int(bad[1][0])
                errs.append(f"{asset} -> .{fmt}: {p} (accessor {ia} -> {ib}): "
                            f"{len(set(bad[0].tolist()))} elements differ; first: element {i} "
                            f"component {c}: {fa[i, c]!r} became {fb[i, c]!r}")
        elif ra.dtype == rb.dtype and ra.tobytes() != rb.tobytes():
            errs.append(f"{asset} -> .{fmt}: {p}: stored bytes differ")
    ia_list = gin.json.get("images", [])
    ib_list = gout.json.get("images", [])
    if len(ia_list) != len(ib_list):
        errs.append(f"{asset} -> .{fmt}: {len(ia_list)} images became {len(ib_list)}")
    for i in range(min(len(ia_list), len(ib_list))):
        try:
            a, b = gin.image_bytes(i), gout.image_bytes(i)
        except Exception as e:
            errs.append(f"{asset} -> .{fmt}: /images/{i}: cannot read: {e}")
            continue
        if a != b:
            errs.append(f"{asset} -> .{fmt}: /images/{i} ({ia_list[i].get('name') or ia_list[i].get('uri', '')[:40]}): "
                        f"{len(a)} bytes (sha256 {hashlib.sha256(a).hexdigest()[:12]}) became "
                        f"{len(b)} bytes (sha256 {hashlib.sha256(b).hexdigest()[:12]})")
        ma, mb = ia_list[i].get("mimeType"), ib_list[i].get("mimeType")
        if ma is not None and mb is not None and ma != mb:
            errs.append(f"{asset} -> .{fmt}: /images/{i}: mimeType {ma!r} became {mb!r}")
    return errs


# --------------------------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------------------------


class CorpusPresent(unittest.TestCase):
    def test_corpus_present(self):
        if CORPUS_ERROR:
            self.fail(CORPUS_ERROR)
        missing = [p for _, p in ASSETS if not os.path.isfile(p)]
        self.assertFalse(missing, f"corpus files missing: {missing}")
        self.assertEqual(len(ASSETS), 28, "the corpus manifest should list 28 assets")

    def test_executable_present(self):
        self.assertTrue(os.path.isfile(BIN) and os.access(BIN, os.X_OK),
                        f"skelpipe executable not found or not executable: {BIN}")

    def test_validator_present(self):
        try:
            validation()
        except RuntimeError as e:
            self.fail(str(e))


class RoundTrip(unittest.TestCase):
    maxDiff = None

    def check_input_unchanged(self, asset, path):
        res = asset_result(asset, path)
        changed = sorted(k for k in set(res.hash_before) | set(res.hash_after)
                         if res.hash_before.get(k) != res.hash_after.get(k))
        self.assertFalse(changed, f"{asset}: input files changed by skelpipe: {changed}")

    def check_copy(self, asset, path, fmt):
        res = asset_result(asset, path)
        cp = res.copies[fmt]
        out = res.outputs[fmt]
        if cp.rc != 0:
            if asset in INVALID_ASSETS and cp.rejected():
                print(f"note: {asset} -> .{fmt}: rejected: {cp.stderr.strip().splitlines()[0]}")
                return
            self.fail(f"{asset} -> .{fmt}: copy failed: {cp.describe()}")
        errs = []
        if not os.path.isfile(out):
            self.fail(f"{asset} -> .{fmt}: copy exited 0 but wrote no {out}")
        with open(out, "rb") as f:
            head = f.read(4)
        if fmt == "glb" and head != b"glTF":
            errs.append(f"{asset} -> .glb: {out} does not start with the GLB magic (got {head!r})")
        if fmt == "gltf" and head[:1] not in (b"{", b" ", b"\n", b"\t", b"\r", b"\xef"):
            errs.append(f"{asset} -> .gltf: {out} is not JSON text (starts with {head!r})")

        # (a) sample output unchanged
        si, so = res.sample_in, res.samples.get(fmt)
        if si.rc != 0 or si.body is None:
            if not (asset in INVALID_ASSETS and si.rejected() and so is not None
                    and so.rejected()):
                errs.append(f"{asset}: sample of the input failed although copy loaded it: "
                            f"{si.describe()}")
        elif so is None or so.rc != 0 or so.body is None:
            errs.append(f"{asset} -> .{fmt}: sample of the copy failed: "
                        f"{so.describe() if so else 'not run'}")
        elif si.body != so.body:
            try:
                a, b = parsed(si), parsed(so)
            except ValueError as e:
                a = b = None
                errs.append(f"{asset} -> .{fmt}: sample output is not JSON: {e}")
            diffs = []
            if a is not None and a != b:
                for d in json_diffs(a, b):
                    diffs.append(d)
                    if len(diffs) >= MAX_DIFFS + 1:
                        break
            if diffs:
                errs.append(f"{asset} -> .{fmt}: `sample --keys` output changed"
                            f"{' (first ' + str(MAX_DIFFS) + ')' if len(diffs) > MAX_DIFFS else ''}:")
                for p, x, y in diffs[:MAX_DIFFS]:
                    errs.append(f"    {describe_path(a, p)}: input {str(x)[:120]} copy "
                                f"{str(y)[:120]}")

        # (b) no new validator errors / warnings
        try:
            v = validation()
            rin, rout = v[os.path.abspath(path)], v[os.path.abspath(out)]
            if "fatal" in rout:
                errs.append(f"{asset} -> .{fmt}: the validator cannot read the copy: "
                            f"{rout['fatal']}")
            else:
                new = sorted(serious_codes(rout) - serious_codes(rin))
                if new:
                    msgs = [m for m in rout.get("messages", []) if m["code"] in new][:5]
                    errs.append(f"{asset} -> .{fmt}: new validator errors/warnings {new} "
                                f"(input had {sorted(serious_codes(rin))}); e.g. " + "; ".join(
                                    f"{m['code']} at {m.get('pointer')}: {m['message']}"
                                    for m in msgs))
        except RuntimeError as e:
            errs.append(f"{asset} -> .{fmt}: {e}")

        # (d) mesh, skin and image data
        try:
            errs += compare_data(asset, fmt, R.Gltf(path), R.Gltf(out))
        except Exception as e:
            errs.append(f"{asset} -> .{fmt}: the reference reader cannot read the copy: {e!r}")

        if errs:
            self.fail("\n" + "\n".join(errs))


def _make(kind, asset, path, fmt=None):
    if kind == "input":
        def test(self):
            self.check_input_unchanged(asset, path)
    else:
        def test(self):
            self.check_copy(asset, path, fmt)
    return test


for _asset, _path in ASSETS:
    if not os.path.isfile(_path):
        continue
    for _fmt in FORMATS:
        setattr(RoundTrip, f"test_{safe_name(_asset)}_{_fmt}", _make("copy", _asset, _path, _fmt))
    setattr(RoundTrip, f"test_{safe_name(_asset)}_input_unchanged", _make("input", _asset, _path))


def main(argv):
    """Runs every test, or those whose name contains one of `-k PATTERN` (repeatable)."""
    return harness.run_module(sys.modules[__name__], argv, SELECTED)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
