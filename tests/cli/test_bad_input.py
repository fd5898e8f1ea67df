#!/usr/bin/python3
"""Acceptance test: skelpipe refuses broken glTF files cleanly.

Every case builds one broken file in a temporary folder from a valid base
(fixtures/two_bone_arm.gltf, or JSON written here) and runs

    skelpipe inspect F
    skelpipe sample F --keys --out X.json
    skelpipe copy F OUT.glb

Each run must: exit 1 (a few cases also allow 0); print exactly one line on stderr, starting
"error: ", naming F and the glTF path at fault (e.g. "animations[0].samplers[2].input") and
no library text (LIBRARY_MARKERS: tinygltf's and nlohmann's own words are translated); not
crash (no signal, no sanitizer report); finish within 20 s; stay within a memory bound; and, on
error, leave no output file and no temporary file in the output folder.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_bad_input.py [-v] [-k PATTERN]

Environment: SKELPIPE_BIN (default /work/main/build/src/skelpipe), SKELPIPE_SOURCE_DIR (default:
two folders up from this script), SKELPIPE_SANITIZED=1 (the binary is an ASan build; also detected
from the binary itself), SKELPIPE_KEEP_TMP=1 (keep the temporary folder and print it).
The last line printed is "N passed, M failed"; the exit code is non-zero when M > 0.
"""

import base64
import copy
import json
import os
import resource
import signal
import struct
import sys
import tempfile
import time
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
import harness  # noqa: E402
SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent))
BIN = Path(os.environ.get("SKELPIPE_BIN", "/work/main/build/src/skelpipe"))
BASE_FIXTURE = SOURCE_DIR / "fixtures" / "two_bone_arm.gltf"

TIMEOUT_S = 20.0
MB = 1024 * 1024
# Peak resident memory allowed for one run. Plain build: a fixed allowance for the process, the
# C++ runtime and the JSON DOM of a small file, plus a few times the file size. ASan builds carry
# shadow memory and quarantine, so only runaway allocations (a declared 2 GB buffer) are caught.
PLAIN_BASE_BYTES = 64 * MB
PLAIN_PER_FILE_BYTE = 4
SANITIZED_BOUND_BYTES = 600 * MB
# Text of the libraries skelpipe reads with: never shown to the user as it is.
LIBRARY_MARKERS = ("[json.exception", "property is missing", "File size mismatch", "requestedBytes",
                   "Invalid glTF binary", "tinygltf", "parse error at", "Chunk1", "chunk1")
SANITIZER_MARKERS = ("AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer",
                     "runtime error:", "MemorySanitizer", "ThreadSanitizer")

TMP = None  # the temporary folder, set in main()


def binary_is_sanitized():
    if os.environ.get("SKELPIPE_SANITIZED") == "1":
        return True
    # A static runtime carries the name; a dynamic one (GCC's default) leaves the symbol and the
    # library's name in the binary.
    try:
        with open(BIN, "rb") as f:
            blob = f.read()
    except OSError:
        return False
    return any(m in blob for m in (b"AddressSanitizer", b"__asan_init", b"libasan.so"))


SANITIZED = binary_is_sanitized()


# ------------------------------------------------------------------------------------------------
# Running the binary with a timeout and the child's own peak RSS (os.wait4 reports the rusage of
# exactly that child).

class Run:
    def __init__(self, args, returncode, signaled, stdout, stderr, max_rss_bytes, seconds,
                 timed_out):
        self.args, self.returncode, self.signaled = args, returncode, signaled
        self.stdout, self.stderr = stdout, stderr
        self.max_rss_bytes, self.seconds, self.timed_out = max_rss_bytes, seconds, timed_out

    def describe(self):
        what = ("TIMEOUT" if self.timed_out else
                f"signal {self.signaled}" if self.signaled else f"exit {self.returncode}")
        err = self.stderr if len(self.stderr) < 2000 else self.stderr[:2000] + "...[truncated]"
        return (f"$ {' '.join(str(a) for a in self.args)}\n  -> {what}, {self.seconds:.2f} s, "
                f"max RSS {self.max_rss_bytes / MB:.1f} MB\n  stderr: {err!r}")


def run_skelpipe(args, workdir, address_space_bytes=None):
    """Runs skelpipe with `args` in `workdir`; with `address_space_bytes`, under that RLIMIT_AS (an
    allocation past it fails: std::bad_alloc, not the machine's memory). Not for a sanitizer
    build, which reserves terabytes of address space for its shadow memory."""
    out_path = Path(workdir) / ".stdout"
    err_path = Path(workdir) / ".stderr"
    argv = [str(BIN)] + [str(a) for a in args]
    start = time.monotonic()
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        pid = os.fork()
        if pid == 0:  # child: own session so a timeout can stop it and anything it started
            try:
                os.setsid()
                os.dup2(out.fileno(), 1)
                os.dup2(err.fileno(), 2)
                devnull = os.open(os.devnull, os.O_RDONLY)
                os.dup2(devnull, 0)
                os.chdir(workdir)
                if address_space_bytes:
                    resource.setrlimit(resource.RLIMIT_AS, (address_space_bytes, address_space_bytes))
                os.execv(argv[0], argv)
            finally:
                os._exit(127)
        timed_out = False
        while True:
            wpid, status, usage = os.wait4(pid, os.WNOHANG)
            if wpid == pid:
                break
            if time.monotonic() - start > TIMEOUT_S:
                timed_out = True
                try:
                    os.killpg(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                wpid, status, usage = os.wait4(pid, 0)
                break
            time.sleep(0.005)
    seconds = time.monotonic() - start
    stdout = out_path.read_bytes().decode("utf-8", "replace")
    stderr = err_path.read_bytes().decode("utf-8", "replace")
    out_path.unlink()
    err_path.unlink()
    signaled = os.WTERMSIG(status) if os.WIFSIGNALED(status) else 0
    rc = os.WEXITSTATUS(status) if os.WIFEXITED(status) else -signaled
    return Run(argv, rc, signaled, stdout, stderr, usage.ru_maxrss * 1024, seconds, timed_out)


# ------------------------------------------------------------------------------------------------
# Building files

def load_base():
    """The valid base: (glTF JSON as dict, buffer 0 bytes)."""
    doc = json.loads(BASE_FIXTURE.read_text())
    uri = doc["buffers"][0]["uri"]
    data = bytearray(base64.b64decode(uri.split(",", 1)[1]))
    assert len(data) == doc["buffers"][0]["byteLength"]
    return doc, data


def data_uri(data):
    return "data:application/octet-stream;base64," + base64.b64encode(bytes(data)).decode()


def gltf_text(doc, data=None):
    """JSON text; with `data`, buffer 0 becomes a data: URI holding it."""
    doc = copy.deepcopy(doc)
    if data is not None:
        doc["buffers"][0]["uri"] = data_uri(data)
    return json.dumps(doc, indent=1).encode()


def glb_bytes(doc, data, json_chunk=None):
    """GLB 2.0 (spec 4.4): buffer 0 in the BIN chunk."""
    doc = copy.deepcopy(doc)
    doc["buffers"][0].pop("uri", None)
    doc["buffers"][0]["byteLength"] = len(data)
    j = json_chunk if json_chunk is not None else json.dumps(doc, separators=(",", ":")).encode()
    j += b" " * (-len(j) % 4)
    b = bytes(data) + bytes(-len(data) % 4)
    body = struct.pack("<II", len(j), 0x4E4F534A) + j + struct.pack("<II", len(b), 0x004E4942) + b
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body


def append_view(doc, data, payload, name):
    """Appends `payload` to buffer 0 (4-byte aligned) and a bufferView for it; returns its index."""
    while len(data) % 4:
        data.append(0)
    offset = len(data)
    data += payload
    doc["buffers"][0]["byteLength"] = len(data)
    doc["bufferViews"].append({"buffer": 0, "byteOffset": offset, "byteLength": len(payload),
                               "name": name})
    return len(doc["bufferViews"]) - 1


def append_times(doc, data, times, name):
    """A new SCALAR FLOAT accessor holding `times` (min/max as declared by the valid input)."""
    view = append_view(doc, data, struct.pack(f"<{len(times)}f", *times), name)
    finite = [t for t in times if t == t and abs(t) != float("inf")]
    doc["accessors"].append({"bufferView": view, "componentType": 5126, "count": len(times),
                             "type": "SCALAR", "min": [min(finite)], "max": [max(finite)],
                             "name": name})
    return len(doc["accessors"]) - 1


def sampler(doc, k):
    return doc["animations"][0]["samplers"][k]


def accessor_of(doc, k, what="output"):
    return sampler(doc, k)[what]


# ------------------------------------------------------------------------------------------------
# The cases. Each builder gets the case folder and returns the path of the file to run on, or
# (path, expect) when the expected glTF path depends on indices found in the base file.
# `expect`: alternatives for the glTF path; each alternative is a string or a tuple of strings that
# must all appear in the message (with the file path cut out). None: no glTF path applies (file
# level errors); the message must still name the file.

CASES = []


def case(name, expect, codes=(1,), memory_factor=None):
    def register(builder):
        CASES.append({"name": name, "build": builder, "expect": expect, "codes": codes,
                      "memory_factor": memory_factor})
        return builder
    return register


def write(folder, name, content):
    path = Path(folder) / name
    path.write_bytes(content)
    return path


def gltf_case(name, expect, **kw):
    """Registers a case from mutate(doc, data) -> None, written as a .gltf with a data: URI."""
    def register(mutate):
        def build(folder):
            doc, data = load_base()
            mutate(doc, data)
            return write(folder, "arm.gltf", gltf_text(doc, data))
        case(name, expect, **kw)(build)
        return mutate
    return register


# --- controls: the unbroken base in each container must succeed, or nothing below means anything

@case("control_valid_gltf_data_uri", None, codes=(0,))
def _(folder):
    doc, data = load_base()
    return write(folder, "arm.gltf", gltf_text(doc, data))


@case("control_valid_glb", None, codes=(0,))
def _(folder):
    doc, data = load_base()
    return write(folder, "arm.glb", glb_bytes(doc, data))


@case("control_valid_gltf_external_bin", None, codes=(0,))
def _(folder):
    doc, data = load_base()
    doc["buffers"][0]["uri"] = "arm.bin"
    write(folder, "arm.bin", data)
    return write(folder, "arm.gltf", gltf_text(doc))


# --- files that are not glTF at all

@case("file_does_not_exist", None)
def _(folder):
    return Path(folder) / "missing.gltf"


@case("directory_instead_of_file", None)
def _(folder):
    path = Path(folder) / "dir.gltf"
    path.mkdir()
    return path


@case("empty_gltf_file", None)
def _(folder):
    return write(folder, "empty.gltf", b"")


@case("empty_glb_file", None)
def _(folder):
    return write(folder, "empty.glb", b"")


@case("invalid_json_truncated", ["JSON"])
def _(folder):
    doc, data = load_base()
    text = gltf_text(doc, data)
    return write(folder, "arm.gltf", text[: len(text) // 2])


@case("invalid_json_garbage_bytes", ["JSON"])
def _(folder):
    garbage = bytes((i * 151 + 7) % 256 for i in range(4096))  # deterministic, not UTF-8
    return write(folder, "arm.gltf", garbage)


@case("json_array_at_top_level", ["JSON"])
def _(folder):
    doc, data = load_base()
    return write(folder, "arm.gltf", b"[" + gltf_text(doc, data) + b"]")


@case("glb_with_invalid_json_chunk", ["JSON"])
def _(folder):
    doc, data = load_base()
    return write(folder, "arm.glb", glb_bytes(doc, data, json_chunk=b'{"asset": {"version": "2.0"'))


# --- GLB container

def glb_cut(fraction_of):
    def build(folder):
        doc, data = load_base()
        blob = glb_bytes(doc, data)
        json_len = struct.unpack_from("<I", blob, 12)[0]
        return write(folder, "arm.glb", blob[: fraction_of(len(blob), json_len, len(data))])
    return build


case("glb_truncated_inside_header", ["GLB"])(glb_cut(lambda n, j, b: 10))
case("glb_truncated_inside_json_chunk_header", ["GLB"])(glb_cut(lambda n, j, b: 16))
case("glb_truncated_inside_json_chunk", ["GLB"])(glb_cut(lambda n, j, b: 20 + j // 2))
case("glb_truncated_inside_bin_chunk_header", ["GLB"])(glb_cut(lambda n, j, b: 20 + j + 4))
case("glb_truncated_inside_bin_chunk", ["GLB"])(glb_cut(lambda n, j, b: n - b // 2))
case("glb_truncated_last_byte", ["GLB"])(glb_cut(lambda n, j, b: n - 1))


def glb_patch(offset_of, value):
    """A GLB whose u32 at offset_of(json_len) is replaced by value(json_len, bin_len)."""
    def build(folder):
        doc, data = load_base()
        blob = bytearray(glb_bytes(doc, data))
        j = struct.unpack_from("<I", blob, 12)[0]
        b = struct.unpack_from("<I", blob, 20 + j)[0]
        struct.pack_into("<I", blob, offset_of(j), value(j, b))
        return write(folder, "arm.glb", bytes(blob))
    return build


case("glb_json_chunk_length_past_end", ["GLB"])(glb_patch(lambda j: 12, lambda j, b: j + b + 64))
case("glb_json_chunk_length_0xffffffff", ["GLB"])(glb_patch(lambda j: 12, lambda j, b: 0xFFFFFFFF))
case("glb_bin_chunk_length_past_end", ["GLB", "buffers[0]"])(
    glb_patch(lambda j: 20 + j, lambda j, b: b + 4096))
case("glb_bin_chunk_length_0xfffffff8", ["GLB", "buffers[0]"])(
    glb_patch(lambda j: 20 + j, lambda j, b: 0xFFFFFFF8))
case("glb_header_length_larger_than_file", ["GLB"])(
    glb_patch(lambda j: 8, lambda j, b: 20 + j + 8 + b + 1024))
case("glb_version_1", ["GLB"])(glb_patch(lambda j: 4, lambda j, b: 1))


@case("glb_buffer_bytelength_2GB_small_bin_chunk", ["buffers[0].byteLength", "buffers[0]"])
def _(folder):
    doc, data = load_base()
    doc["buffers"] = [{"byteLength": 2147483648}]  # the BIN chunk holds the real, small data
    return write(folder, "arm.glb", glb_bytes(doc, data, json_chunk=json.dumps(doc).encode()))


# --- buffers

@case("missing_external_buffer_file", ["buffers[0].uri"])
def _(folder):
    doc, _ = load_base()
    doc["buffers"][0]["uri"] = "arm.bin"  # never written
    return write(folder, "arm.gltf", gltf_text(doc))


@case("external_buffer_declared_2GB_small_file", ["buffers[0].byteLength"])
def _(folder):
    doc, data = load_base()
    doc["buffers"][0]["uri"] = "arm.bin"
    doc["buffers"][0]["byteLength"] = 2147483648
    write(folder, "arm.bin", data)
    return write(folder, "arm.gltf", gltf_text(doc))


@gltf_case("data_uri_declared_2GB", ["buffers[0].byteLength"])
def _(doc, data):
    doc["buffers"][0]["byteLength"] = 2147483648


@case("data_uri_invalid_base64", ["buffers[0].uri", "buffers[0]"])
def _(folder):
    doc, _ = load_base()
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@@@not*base64!!" + "=" * 3
    return write(folder, "arm.gltf", gltf_text(doc))


@case("data_uri_base64_too_short", ["buffers[0].byteLength", "buffers[0]"])
def _(folder):
    doc, data = load_base()
    doc["buffers"][0]["uri"] = data_uri(data[: len(data) // 2])
    return write(folder, "arm.gltf", gltf_text(doc))


# --- buffer views and accessors (accessor 8-ish: the output of sampler 1, root translation)

def out_paths(doc, k):
    a = accessor_of(doc, k)
    return [f"accessors[{a}]", f"animations[0].samplers[{k}].output"]


@case("accessor_past_its_buffer_view", None)
def _accessor_past_view(folder):
    doc, data = load_base()
    a = accessor_of(doc, 1)
    doc["accessors"][a]["byteOffset"] = 12  # one VEC3 further: the last key runs past the view
    return write(folder, "arm.gltf", gltf_text(doc, data)), out_paths(doc, 1)


@case("buffer_view_past_its_buffer", None)
def _view_past_buffer(folder):
    doc, data = load_base()
    a = accessor_of(doc, 1)
    v = doc["accessors"][a]["bufferView"]
    doc["bufferViews"][v]["byteLength"] += 4096
    return (write(folder, "arm.gltf", gltf_text(doc, data)),
            [f"bufferViews[{v}]"] + out_paths(doc, 1))


@case("buffer_view_offset_2pow32", None)
def _view_offset_huge(folder):
    doc, data = load_base()
    a = accessor_of(doc, 1)
    v = doc["accessors"][a]["bufferView"]
    doc["bufferViews"][v]["byteOffset"] = 2 ** 32 + 16  # wraps to 16 in 32-bit arithmetic
    return (write(folder, "arm.gltf", gltf_text(doc, data)),
            [f"bufferViews[{v}]"] + out_paths(doc, 1))


@case("mesh_accessor_past_its_buffer_view", ["accessors[1]", "meshes[0].primitives[0]"])
def _(folder):
    doc, data = load_base()
    assert doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] == 1
    doc["accessors"][1]["byteOffset"] = 12
    return write(folder, "arm.gltf", gltf_text(doc, data))


def misaligned(on_view):
    def build(folder):
        doc, data = load_base()
        a = accessor_of(doc, 1)
        acc = doc["accessors"][a]
        src = doc["bufferViews"][acc["bufferView"]]
        start = src.get("byteOffset", 0)
        payload = bytes(data[start: start + src["byteLength"]])
        v = append_view(doc, data, bytes(4) + payload, "misaligned")  # room for a 2-byte shift
        acc["bufferView"] = v
        if on_view:
            doc["bufferViews"][v]["byteOffset"] += 2  # view offset + 0 is not a multiple of 4
            doc["bufferViews"][v]["byteLength"] -= 2
        else:
            acc["byteOffset"] = 2  # accessor.byteOffset not a multiple of the 4-byte component
        return (write(folder, "arm.gltf", gltf_text(doc, data)),
                [f"bufferViews[{v}]"] + out_paths(doc, 1))
    return build


case("accessor_byte_offset_misaligned", None)(misaligned(on_view=False))
case("buffer_view_byte_offset_misaligned", None)(misaligned(on_view=True))


@case("accessor_count_2pow31", None)
def _count_huge(folder):
    doc, data = load_base()
    a = accessor_of(doc, 1)
    doc["accessors"][a]["count"] = 2 ** 31
    return write(folder, "arm.gltf", gltf_text(doc, data)), out_paths(doc, 1)


@case("accessor_count_negative", None)
def _count_negative(folder):
    doc, data = load_base()
    a = accessor_of(doc, 1)
    doc["accessors"][a]["count"] = -1
    return write(folder, "arm.gltf", gltf_text(doc, data)), out_paths(doc, 1)


@case("accessor_buffer_view_index_out_of_range", None)
def _acc_view_oob(folder):
    doc, data = load_base()
    a = accessor_of(doc, 1)
    doc["accessors"][a]["bufferView"] = 99
    return write(folder, "arm.gltf", gltf_text(doc, data)), out_paths(doc, 1)


@gltf_case("buffer_view_buffer_index_out_of_range", ["bufferViews[0].buffer", "bufferViews[0]"])
def _(doc, data):
    doc["bufferViews"][0]["buffer"] = 5


def sparse_on_root_translation(indices, index_type="<B", count=None):
    """Sparse substitution on sampler 1's output accessor (31 keys): returns (build, accessor)."""
    def build(folder):
        doc, data = load_base()
        a = accessor_of(doc, 1)
        n = len(indices)
        iv = append_view(doc, data, struct.pack(f"{index_type[0]}{n}{index_type[1]}", *indices),
                         "sparse.indices")
        vv = append_view(doc, data, struct.pack(f"<{3 * n}f", *([0.5] * 3 * n)), "sparse.values")
        component = {"B": 5121, "H": 5123, "I": 5125}[index_type[1]]
        doc["accessors"][a]["sparse"] = {
            "count": n if count is None else count,
            "indices": {"bufferView": iv, "componentType": component},
            "values": {"bufferView": vv}}
        return (write(folder, "arm.gltf", gltf_text(doc, data)),
                [f"accessors[{a}].sparse", ("animations[0].samplers[1].output", "sparse")])
    return build


case("sparse_index_out_of_range", None)(sparse_on_root_translation([3, 31]))
case("sparse_index_0xffffffff", None)(sparse_on_root_translation([3, 0xFFFFFFFF], "<I"))
case("sparse_indices_not_increasing", None)(sparse_on_root_translation([5, 4]))
case("sparse_count_2pow31", None)(sparse_on_root_translation([3, 4], count=2 ** 31))


# --- nodes

@gltf_case("node_cycle_detached", ["nodes[5].children", "nodes[6].children"])
def _(doc, data):
    doc["nodes"] += [{"name": "loop_a", "children": [6]}, {"name": "loop_b", "children": [5]}]
    assert len(doc["nodes"]) == 7


@gltf_case("node_cycle_through_scene_root",
           ["nodes[0].children", "nodes[1].children", "nodes[2].children", "scenes[0].nodes"])
def _(doc, data):
    doc["nodes"][2]["children"] = [0]  # hand -> shoulder


@gltf_case("node_is_its_own_child", ["nodes[2].children"])
def _(doc, data):
    doc["nodes"][2]["children"] = [2]


@gltf_case("node_with_two_parents", ["nodes[0].children", "nodes[1].children"])
def _(doc, data):
    doc["nodes"][0]["children"] = [1, 2]  # hand is already elbow's child


@gltf_case("node_child_index_out_of_range", ["nodes[2].children"])
def _(doc, data):
    doc["nodes"][2]["children"] = [99]


@gltf_case("node_child_index_negative", ["nodes[2].children"])
def _(doc, data):
    doc["nodes"][2]["children"] = [-1]


@gltf_case("scene_root_index_out_of_range", ["scenes[0].nodes"])
def _(doc, data):
    doc["scenes"][0]["nodes"].append(42)


@gltf_case("skin_joint_index_out_of_range", ["skins[0].joints"])
def _(doc, data):
    doc["skins"][0]["joints"][1] = 77


@gltf_case("node_translation_nan_literal_is_invalid_json", ["JSON", "nodes[1]"])
def _(doc, data):
    doc["nodes"][1]["translation"] = [float("nan"), 0, 0]  # json.dumps writes NaN: not JSON


# --- animations

@case("time_array_not_increasing", ["animations[0].samplers[2].input"])
def _times_not_increasing(folder):
    doc, data = load_base()
    t = [i / 30 for i in range(31)]
    t[7] = t[6]  # equal keys: not strictly increasing (spec 3.11.2)
    sampler(doc, 2)["input"] = append_times(doc, data, t, "bad.time")
    return write(folder, "arm.gltf", gltf_text(doc, data))


@case("time_array_decreasing", ["animations[0].samplers[3].input"])
def _times_decreasing(folder):
    doc, data = load_base()
    t = [i / 30 for i in range(31)]
    t[10], t[11] = t[11], t[10]
    sampler(doc, 3)["input"] = append_times(doc, data, t, "bad.time")
    return write(folder, "arm.gltf", gltf_text(doc, data))


@case("time_array_nan", ["animations[0].samplers[3].input"])
def _times_nan(folder):
    doc, data = load_base()
    t = [i / 30 for i in range(31)]
    t[3] = float("nan")
    sampler(doc, 3)["input"] = append_times(doc, data, t, "bad.time")
    return write(folder, "arm.gltf", gltf_text(doc, data))


@case("time_array_infinite", ["animations[0].samplers[1].input"])
def _times_inf(folder):
    doc, data = load_base()
    t = [i / 30 for i in range(31)]
    t[30] = float("inf")
    sampler(doc, 1)["input"] = append_times(doc, data, t, "bad.time")
    return write(folder, "arm.gltf", gltf_text(doc, data))


@gltf_case("channel_targets_missing_node", ["animations[0].channels[1].target.node",
                                            "animations[0].channels[1]"])
def _(doc, data):
    doc["animations"][0]["channels"][1]["target"]["node"] = 99


@gltf_case("channel_sampler_index_out_of_range", ["animations[0].channels[2].sampler",
                                                  "animations[0].channels[2]"])
def _(doc, data):
    doc["animations"][0]["channels"][2]["sampler"] = 7


@gltf_case("sampler_output_accessor_index_out_of_range", ["animations[0].samplers[1].output"])
def _(doc, data):
    sampler(doc, 1)["output"] = 99


@gltf_case("sampler_input_accessor_index_out_of_range", ["animations[0].samplers[2].input"])
def _(doc, data):
    sampler(doc, 2)["input"] = 1000


@gltf_case("output_count_mismatch", ["animations[0].samplers[1]"])
def _(doc, data):
    doc["accessors"][accessor_of(doc, 1)]["count"] -= 1  # 30 outputs for 31 keys


@gltf_case("cubicspline_output_not_3x", ["animations[0].samplers[3]"])
def _(doc, data):
    sampler(doc, 3)["interpolation"] = "CUBICSPLINE"  # 31 outputs, 93 needed


@gltf_case("unknown_interpolation", ["animations[0].samplers[2].interpolation"])
def _(doc, data):
    sampler(doc, 2)["interpolation"] = "SMOOTH"


@gltf_case("rotation_output_is_vec3", ["animations[0].samplers[0].output",
                                       "animations[0].channels[0]"])
def _(doc, data):
    a = accessor_of(doc, 0)
    doc["accessors"][a]["type"] = "VEC3"
    doc["accessors"][a]["count"] = 31


# --- what a library would otherwise say (tinygltf, nlohmann): translated, positioned

def line_column(text, index):
    """1-based line and column of text[index]."""
    line = text.count(b"\n", 0, index) + 1
    return line, index - (text.rfind(b"\n", 0, index) + 1) + 1


@case("invalid_json_says_line_and_column", None)
def _(folder):
    doc, data = load_base()
    text = gltf_text(doc, data).replace(b'"name": "elbow"', b'"name": elbow', 1)
    line, column = line_column(text, text.index(b"elbow,"))  # where the bad literal starts
    return write(folder, "arm.gltf", text), [("invalid JSON: ", f"line {line}, column {column}: ")]


@case("json_number_overflow_says_line_and_column", None)
def _(folder):
    doc, data = load_base()
    text = gltf_text(doc, data).replace(b'"name": "elbow"', b'"name": "elbow", "extras": 1e400', 1)
    line, column = line_column(text, text.index(b"1e400"))
    return write(folder, "arm.gltf", text), [(f"line {line}, column {column}: ", "1e400")]


@case("external_buffer_larger_than_declared", None)
def _(folder):
    # tinygltf: "File size mismatch : arm.bin, requestedBytes N, but got M"
    doc, data = load_base()
    doc["buffers"][0]["uri"] = "arm.bin"
    write(folder, "arm.bin", bytes(data) + bytes(116))
    return (write(folder, "arm.gltf", gltf_text(doc)),
            [("buffers[0].byteLength", f"{len(data)} bytes declared", "arm.bin",
              f"has {len(data) + 116} bytes")])


@gltf_case("mesh_primitive_without_attributes", ["meshes[0].primitives[0].attributes",
                                                 ("meshes[0].primitives[0]:", "property 'attributes'")])
def _(doc, data):
    doc["meshes"] = [{"primitives": [{}]}]


@gltf_case("mesh_primitive_indices_out_of_range", ["meshes[0].primitives[0].indices"])
def _(doc, data):
    doc["meshes"] = [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 99}]}]


@gltf_case("camera_without_type", ["cameras[0].type", ("cameras[0]:", "property 'type'")])
def _(doc, data):
    doc["cameras"] = [{}]


@gltf_case("perspective_camera_without_yfov", ["cameras[0].perspective.yfov",
                                               ("cameras[0].perspective:", "property 'yfov'")])
def _(doc, data):
    doc["cameras"] = [{"type": "perspective", "perspective": {"znear": 0.1}}]


@gltf_case("image_without_uri_or_buffer_view", ["images[0]"])
def _(doc, data):
    doc["images"] = [{"name": "nothing"}]


@gltf_case("material_base_color_of_3_numbers", ["materials[0].pbrMetallicRoughness.baseColorFactor"])
def _(doc, data):
    doc["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1]}}]


@gltf_case("skin_without_joints", ["skins[0].joints", ("skins[0]:", "property 'joints'")])
def _(doc, data):
    del doc["skins"][0]["joints"]


@gltf_case("channel_without_sampler", ["animations[0].channels[1].sampler",
                                       ("animations[0].channels[1]:", "property 'sampler'")])
def _(doc, data):
    del doc["animations"][0]["channels"][1]["sampler"]


@gltf_case("sampler_without_output", ["animations[0].samplers[2].output",
                                      ("animations[0].samplers[2]:", "property 'output'")])
def _(doc, data):
    del sampler(doc, 2)["output"]


@gltf_case("light_without_type", ["extensions.KHR_lights_punctual.lights[0].type"])
def _(doc, data):
    doc["extensionsUsed"] = doc.get("extensionsUsed", []) + ["KHR_lights_punctual"]
    doc.setdefault("extensions", {})["KHR_lights_punctual"] = {"lights": [{"color": [1, 1, 1]}]}


def glb_tail(tail, patch=None):
    """The base as GLB, then `tail` bytes appended (the header's length covering them); `patch`
    may change the blob first (offsets from the JSON chunk length j)."""
    def build(folder):
        doc, data = load_base()
        blob = bytearray(glb_bytes(doc, data))
        if patch:
            patch(blob, struct.unpack_from("<I", blob, 12)[0])
        blob += tail
        struct.pack_into("<I", blob, 8, len(blob))
        return write(folder, "arm.glb", bytes(blob))
    return build


def set_u32(offset_of, value):
    return lambda blob, j: struct.pack_into("<I", blob, offset_of(j), value)


# A chunk of unknown type is skipped (glTF 2.0 section 4.4.3): buffers[0] then has no BIN chunk.
case("glb_bin_chunk_of_unknown_type", ["buffers[0]", "BIN chunk"])(
    glb_tail(b"", set_u32(lambda j: 24 + j, 0x12345678)))
case("glb_bin_chunk_length_not_multiple_of_4", ["GLB chunk 1"])(
    glb_tail(b"\0" * 8, set_u32(lambda j: 20 + j, 6)))


@case("glb_json_chunk_empty", ["GLB chunk 0"])
def _(folder):
    doc, data = load_base()
    blob = bytearray(glb_bytes(doc, data, json_chunk=b""))
    return write(folder, "arm.glb", bytes(blob))


# --- odd but not necessarily wrong: exit 0 or 1, never a crash

@case("invalid_utf8_in_node_name", None, codes=(0, 1))
def _(folder):
    doc, data = load_base()
    text = gltf_text(doc, data).replace(b'"name": "hand"', b'"name": "h\xff\xfend"', 1)
    assert b"\xff" in text
    return write(folder, "arm.gltf", text)


DEEP = 100_000


@case("deep_node_nesting_100000", None, codes=(0, 1), memory_factor=64)
def _(folder):
    # Node i has the single child i + 1: a chain 100000 deep. The JSON itself is flat.
    nodes = ",".join('{"name":"n%d","children":[%d]}' % (i, i + 1) for i in range(DEEP - 1))
    text = ('{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[%s,'
            '{"name":"n%d","translation":[0,0.001,0]}]}' % (nodes, DEEP - 1))
    return write(folder, "deep.gltf", text.encode())


# ------------------------------------------------------------------------------------------------

VERBS = {
    "inspect": lambda f, out: ["inspect", f],
    "sample": lambda f, out: ["sample", f, "--keys", "--out", out / "X.json"],
    "copy": lambda f, out: ["copy", f, out / "OUT.glb"],
}


class BadInput(unittest.TestCase):
    maxDiff = None

    def check(self, spec, verb):
        folder = Path(TMP) / f"{spec['name']}.{verb}"
        folder.mkdir()
        out_dir = folder / "out"
        out_dir.mkdir()
        built = spec["build"](folder)
        path, expect = built if isinstance(built, tuple) else (built, spec["expect"])
        r = run_skelpipe(VERBS[verb](path, out_dir), folder)
        info = "\n" + r.describe()

        self.assertFalse(r.timed_out, "no hang (timeout %.0f s)" % TIMEOUT_S + info)
        self.assertEqual(r.signaled, 0, "no crash (killed by a signal)" + info)
        for marker in SANITIZER_MARKERS:
            self.assertNotIn(marker, r.stderr, "no sanitizer report" + info)
        file_size = path.stat().st_size if path.is_file() else 0
        if SANITIZED:
            bound = SANITIZED_BOUND_BYTES * (2 if spec["memory_factor"] else 1)
        else:
            bound = PLAIN_BASE_BYTES + (spec["memory_factor"] or PLAIN_PER_FILE_BYTE) * file_size
        self.assertLessEqual(r.max_rss_bytes, bound,
                             f"peak memory bound {bound / MB:.0f} MB" + info)
        self.assertIn(r.returncode, spec["codes"], f"exit code in {spec['codes']}" + info)

        leftovers = sorted(p.name for p in out_dir.iterdir())
        if r.returncode == 0:
            if verb == "copy":
                self.assertEqual(leftovers, ["OUT.glb"],
                                 "copy writes OUT.glb, no temp files" + info)
            if verb == "sample":
                self.assertEqual(leftovers, ["X.json"], "sample writes X.json" + info)
            if spec["codes"] == (0,):
                self.assertNotIn("error:", r.stderr, "no error on valid input" + info)
            return
        self.assertEqual(leftovers, [], "no output file and no temp file after an error" + info)

        lines = r.stderr.splitlines()
        self.assertEqual(len(lines), 1, "stderr is exactly one line" + info)
        line = lines[0]
        self.assertTrue(line.startswith("error: "), "stderr starts with 'error: '" + info)
        self.assertIn(str(path), line, "the message names the file" + info)
        for marker in LIBRARY_MARKERS:
            self.assertNotIn(marker, line, "no library text" + info)
        message = line.replace(str(path), "<FILE>")
        if expect:
            alternatives = [(e,) if isinstance(e, str) else tuple(e) for e in expect]
            self.assertTrue(any(all(part in message for part in alt) for alt in alternatives),
                            f"the message names the glTF path: one of {expect}" + info)


def make_test(spec, verb):
    def test(self):
        self.check(spec, verb)
    test.__doc__ = f"{spec['name']} ({verb})"
    return test


for _spec in CASES:
    for _verb in VERBS:
        setattr(BadInput, f"test_{_spec['name']}__{_verb}", make_test(_spec, _verb))


def main():
    global TMP
    if not BASE_FIXTURE.is_file():
        print(f"base fixture missing: {BASE_FIXTURE}")
        print("0 passed, 1 failed")
        return 1
    if not os.access(BIN, os.X_OK):
        print(f"skelpipe binary not found or not executable: {BIN} (set SKELPIPE_BIN)")
        print("0 passed, 1 failed")
        return 1
    TMP = tempfile.mkdtemp(prefix="skelpipe_bad_input_")
    print(f"binary {BIN} ({'sanitized' if SANITIZED else 'plain'} build), cases in {TMP}",
          flush=True)
    start = time.monotonic()
    try:
        program = unittest.main(module=__name__, exit=False,
                                testRunner=unittest.TextTestRunner(stream=sys.stdout,
                                                                   verbosity=1))
        result = program.result
    finally:
        harness.remove_tmp(TMP)
    passed, failed = harness.tally(result)
    print(f"total {time.monotonic() - start:.1f} s", flush=True)
    harness.print_summary(passed, failed)
    return 1 if failed or result.testsRun == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
