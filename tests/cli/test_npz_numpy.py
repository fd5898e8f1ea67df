#!/usr/bin/python3
"""skelpipe's .npz / .json array files (io/array_file.h) against Debian's numpy, both directions.

numpy -> skelpipe: archives written by numpy.savez and numpy.savez_compressed (and .npy versions
2.0 / 3.0 zipped by hand) holding float16/32/64, every integer width and signedness, bool,
unicode, bytes, 0-d, Fortran-order and big-endian arrays are read by skelpipe's reader and
compared value for value with numpy's own view of them. Object, complex and structured arrays
come back as unreadable placeholders (the file opens, as numpy.load(allow_pickle=False) opens
it), which cannot be written. Hostile members (item size 0 with a huge shape, deflate bombs of
'|b1' and '|S1', a header past 64 KiB) are refused before anything large is allocated.

skelpipe -> numpy: arrays given as skelpipe-arrays/1 JSON are written to .npz by skelpipe's
writer and loaded with numpy.load(allow_pickle=False): keys, dtypes ('<f8', '<i8', '<U<n>'),
shapes and values exact, every member stored and byte-identical to what numpy's own
numpy.lib.format.write_array writes for the same array. The .json writer's numbers read back
to the same doubles.

The C++ side is driven through tests/io/array_tool.cc (SKELPIPE_ARRAY_TOOL; by default
build/tests/skelpipe_array_tool beside SKELPIPE_BIN's build), a test-only program.
"""

import io
import json
import os
import pathlib
import subprocess
import sys
import unittest
import zipfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN", "")
TOOL = os.environ.get("SKELPIPE_ARRAY_TOOL") or (
    str(pathlib.Path(BIN).resolve().parent.parent / "tests" / "skelpipe_array_tool") if BIN else "")
TMP = None
RNG = np.random.default_rng(20261217)


def tool(*args):
    return subprocess.run([TOOL, *map(str, args)], capture_output=True, text=True, timeout=60)


def read_with_skelpipe(path):
    p = tool("read", path)
    if p.returncode != 0:
        raise AssertionError(f"skelpipe refused {path}: {p.stderr.strip()}")
    return {a["name"]: a for a in json.loads(p.stdout)}


def as_json_value(x):
    if isinstance(x, float) and np.isnan(x):
        return "nan"
    if isinstance(x, float) and np.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def numpy_cases():
    """name -> array, in every layout the reader must handle."""
    f64 = np.array([[0.1, -0.0, 1e-300], [5e-324, np.finfo(np.float64).max, np.pi]])
    cases = {
        "f32": RNG.standard_normal((4, 3)).astype(np.float32),
        "f64": f64,
        "special": np.array([np.nan, np.inf, -np.inf, 1.0]),
        "f16": np.array([1.0, -2.5, 6.1e-5, 65504.0], dtype=np.float16),
        "i1": np.array([-128, 0, 127], dtype=np.int8),
        "i2": np.array([-32768, 32767], dtype=np.int16),
        "i4": np.array([[-2**31, 2**31 - 1]], dtype=np.int32),
        "i8": np.array([-2**63, 2**63 - 1, -1], dtype=np.int64),
        "u1": np.array([0, 255], dtype=np.uint8),
        "u2": np.array([65535], dtype=np.uint16),
        "u4": np.array([2**32 - 1], dtype=np.uint32),
        "u8": np.array([2**63 - 1, 0], dtype=np.uint64),
        "bool": np.array([[True, False], [False, True]]),
        "unicode": np.array(["pelvis", "left_hip", "Zehé", "🦴", ""]),
        "bytes": np.array([b"male", b"caf\xc3\xa9", b""]),
        "scalar": np.array(59.94),
        "gender_u": np.array("female"),
        "gender_s": np.array(b"male"),
        "fortran": np.asfortranarray(np.arange(24, dtype=np.float64).reshape(2, 3, 4)),
        "fortran_i": np.asfortranarray(np.arange(6, dtype=np.int32).reshape(2, 3)),
        "big_f8": np.arange(5, dtype=">f8") * 0.25,
        "big_i4": np.array([-7, 1 << 20], dtype=">i4"),
        "big_u": np.array(["ab", "é"], dtype=">U2"),
        "empty": np.zeros((0, 3)),
        "one": np.array([42.0]),
    }
    return cases


def expected_entry(arr):
    """(kind, shape, flat C-order values) as the reader must give them, computed by numpy."""
    flat = np.ascontiguousarray(arr).reshape(-1)
    if arr.dtype.kind == "f":
        return "real", list(arr.shape), [as_json_value(float(v)) for v in flat.astype(np.float64)]
    if arr.dtype.kind in "iub":
        return "integer", list(arr.shape), [int(v) for v in flat]
    if arr.dtype.kind == "S":
        return "text", list(arr.shape), [v.decode("utf-8") for v in flat]
    return "text", list(arr.shape), [str(v) for v in flat]


class NumpyToSkelpipe(unittest.TestCase):
    def check_archive(self, path, cases):
        got = read_with_skelpipe(path)
        self.assertEqual(set(got), set(cases))
        for name, arr in cases.items():
            with self.subTest(array=name):
                kind, shape, values = expected_entry(arr)
                self.assertEqual(got[name]["kind"], kind)
                self.assertEqual(got[name]["shape"], shape)
                self.assertEqual(got[name]["dtype"], arr.dtype.str)
                self.assertEqual(got[name]["data"], values)

    def test_savez(self):
        cases = numpy_cases()
        path = os.path.join(TMP, "savez.npz")
        np.savez(path, **cases)
        self.check_archive(path, cases)

    def test_savez_compressed(self):
        cases = numpy_cases()
        path = os.path.join(TMP, "compressed.npz")
        np.savez_compressed(path, **cases)
        with zipfile.ZipFile(path) as z:  # the case is real: members are deflated
            self.assertTrue(all(i.compress_type == zipfile.ZIP_DEFLATED for i in z.infolist()))
        self.check_archive(path, cases)

    def test_npy_versions_2_and_3(self):
        cases = {"v2": np.arange(6.0).reshape(3, 2), "v3": np.array(["ä", "b"])}
        path = os.path.join(TMP, "versions.npz")
        with zipfile.ZipFile(path, "w") as z:
            for (name, arr), version in zip(cases.items(), [(2, 0), (3, 0)]):
                buf = io.BytesIO()
                np.lib.format.write_array(buf, arr, version=version, allow_pickle=False)
                self.assertEqual(buf.getvalue()[6], version[0])
                z.writestr(name + ".npy", buf.getvalue())
        self.check_archive(path, cases)

    def test_objects_complex_and_structured_are_unreadable_placeholders(self):
        # numpy.load(allow_pickle=False) opens such a file and fails only on reading that key.
        for name, arr, words in [
                ("gender", np.array(["female", None], dtype=object), "holds Python objects, which need pickle"),
                ("z", np.array([1 + 2j]), "dtype '<c16' is not read"),
                ("rec", np.zeros(2, dtype=[("a", "<f8"), ("b", "<i4")]), "structured dtype")]:
            with self.subTest(array=name):
                path = os.path.join(TMP, f"unreadable_{name}.npz")
                np.savez(path, **{name: arr, "fine": np.arange(2.0)})
                got = read_with_skelpipe(path)
                self.assertEqual(set(got), {name, "fine"})
                self.assertEqual(got["fine"]["data"], [0.0, 1.0])
                self.assertNotIn("unreadable", got["fine"])
                self.assertIn(words, got[name].get("unreadable", ""))
                self.assertEqual(got[name]["shape"], list(arr.shape))
                self.assertEqual(got[name]["data"], [])
                copy = os.path.join(TMP, f"unreadable_{name}_copy.npz")
                p = tool("copy", path, copy)
                self.assertEqual(p.returncode, 1, p.stderr)
                self.assertIn(f"array '{name}' was not read", p.stderr)
                self.assertFalse(os.path.exists(copy))


def npy_member(descr, shape, data=b"", version=1):
    """A .npy member written by hand: numpy will not write these hostile headers."""
    d = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (descr, repr(tuple(shape)))
    prefix = 10 if version == 1 else 12
    d += " " * ((64 - (prefix + len(d) + 1) % 64) % 64) + "\n"
    size = len(d).to_bytes(2 if version == 1 else 4, "little")
    return b"\x93NUMPY" + bytes([version, 0]) + size + d.encode() + data


class HostileMembers(unittest.TestCase):
    """Small files that would make the reader allocate far more than their bytes: refused first."""

    def refused(self, path, name, words):
        p = tool("list", path)
        self.assertEqual(p.returncode, 1, p.stdout[:200])
        self.assertIn(f"{path}: array '{name}': ", p.stderr)
        self.assertIn(words, p.stderr)
        self.assertEqual(p.stdout, "")

    def test_item_size_zero_with_a_huge_shape(self):
        for descr in ["|S0", "<U0"]:
            with self.subTest(descr=descr):
                path = os.path.join(TMP, f"size0_{descr[1]}.npz")
                with zipfile.ZipFile(path, "w") as z:
                    z.writestr("names.npy", npy_member(descr, (2 ** 62,)))
                self.assertLess(os.path.getsize(path), 300)
                self.refused(path, "names", "elements of 0 bytes")

    def write_bomb(self, path, name, descr, count):
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
            with z.open(name + ".npy", "w") as m:
                m.write(npy_member(descr, (count,)))
                chunk = bytes(1 << 24)
                for start in range(0, count, len(chunk)):
                    m.write(chunk[:min(len(chunk), count - start)])

    def test_deflate_bomb_of_booleans(self):
        # 250 MB of zeros in ~250 kB: decoded as int64 that is 2 GB, past kMaxDecodedArrayBytes.
        path = os.path.join(TMP, "bomb_b1.npz")
        self.write_bomb(path, "flags", "|b1", 250_000_000)
        self.assertLess(os.path.getsize(path), 1 << 20)
        self.refused(path, "flags", "more than 2147483648 bytes, skelpipe's limit for one file")

    def test_deflate_bomb_of_byte_strings(self):
        # 2 MB of |S1 in a few kB: 2 million std::strings, past kMaxTextElements.
        path = os.path.join(TMP, "bomb_s1.npz")
        self.write_bomb(path, "labels", "|S1", 2_000_000)
        self.assertLess(os.path.getsize(path), 1 << 16)
        self.refused(path, "labels", "holds 2000000 strings; skelpipe reads text arrays of at most 1000000")

    def test_header_longer_than_64_kib(self):
        path = os.path.join(TMP, "long_header.npz")
        text = "{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }"
        length = 64 * 1094 - 12  # 70,004 bytes; the data starts at a multiple of 64
        d = (text + " " * (length - len(text) - 1) + "\n").encode()
        member = b"\x93NUMPY\x02\x00" + len(d).to_bytes(4, "little") + d + np.zeros(1).tobytes()
        self.assertEqual(np.load(io.BytesIO(member), max_header_size=10 ** 6).tolist(), [0.0])  # numpy reads it
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("x.npy", member)
        self.refused(path, "x", "skelpipe reads headers of at most 65536")


def skelpipe_arrays():
    """What the writer is given: (name, dtype, shape, flat data), as JSON."""
    poses = RNG.standard_normal((5, 3 * 4))
    names = ["pelvis", "left_hip", "Zehé_🦴", ""]
    return [
        ("poses", "<f8", [5, 12], poses.ravel().tolist()),
        ("trans", "<f8", [5, 3], (RNG.standard_normal((5, 3)) * 1e-7).ravel().tolist()),
        ("tiny", "<f8", [4], [5e-324, -0.0, 1e308, 0.1]),
        ("parents", "<i8", [4], [-1, 0, 1, 2]),
        ("big", "<i8", [2], [-2**63, 2**63 - 1]),
        ("joint_names", f"<U{max(len(n) for n in names)}", [4], names),  # len: code points
        ("mocap_framerate", "<f8", [], [120.0]),
        ("reference", "<U13", [], ["world_aligned"]),
        ("twists", "<f8", [2, 4, 6], RNG.standard_normal(48).tolist()),
        ("empty", "<f8", [0, 3], []),
        # A dict long enough that numpy's growth-axis spaces carry the header to 192 bytes.
        ("many_axes", "<f8", [1] * 19, [2.5]),
    ]


def write_json(path, arrays):
    doc = {"format": "skelpipe-arrays/1",
           "arrays": {n: {"dtype": d, "shape": s, "data": v} for n, d, s, v in arrays}}
    pathlib.Path(path).write_text(json.dumps(doc), encoding="utf-8")


class SkelpipeToNumpy(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.arrays = skelpipe_arrays()
        cls.src = os.path.join(TMP, "given.json")
        cls.npz = os.path.join(TMP, "written.npz")
        write_json(cls.src, cls.arrays)
        p = tool("copy", cls.src, cls.npz)
        if p.returncode != 0:
            raise AssertionError(p.stderr)

    def test_numpy_loads_keys_dtypes_shapes_values(self):
        with np.load(self.npz, allow_pickle=False) as z:
            self.assertEqual(sorted(z.files), sorted(n for n, *_ in self.arrays))
            for name, dtype, shape, data in self.arrays:
                with self.subTest(array=name):
                    a = z[name]
                    self.assertEqual(a.dtype.str, dtype)
                    self.assertEqual(list(a.shape), shape)
                    self.assertFalse(a.dtype.hasobject)
                    want = np.array(data, dtype=dtype).reshape(shape)
                    self.assertTrue(np.array_equal(a, want), f"{a!r} != {want!r}")
                    if a.dtype.kind == "f":  # bit for bit (-0.0, subnormals)
                        self.assertEqual(a.tobytes(), want.tobytes())

    def test_members_are_stored_and_byte_identical_to_numpys(self):
        with zipfile.ZipFile(self.npz) as z:
            infos = z.infolist()
            self.assertEqual(len(infos), len(self.arrays))
            for info in infos:
                with self.subTest(member=info.filename):
                    self.assertEqual(info.compress_type, zipfile.ZIP_STORED)
                    name = info.filename[:-4]
                    self.assertTrue(info.filename.endswith(".npy"))
                    _, dtype, shape, data = next(a for a in self.arrays if a[0] == name)
                    buf = io.BytesIO()
                    np.lib.format.write_array(buf, np.array(data, dtype=dtype).reshape(shape),
                                              version=(1, 0), allow_pickle=False)
                    self.assertEqual(z.read(info), buf.getvalue())

    def test_numpy_archive_through_skelpipe_back_to_numpy(self):
        cases = {k: v for k, v in numpy_cases().items() if v.dtype.kind != "S"}
        src = os.path.join(TMP, "numpy_src.npz")
        out = os.path.join(TMP, "numpy_copy.npz")
        np.savez_compressed(src, **cases)
        p = tool("copy", src, out)
        self.assertEqual(p.returncode, 0, p.stderr)
        with np.load(out, allow_pickle=False) as z:
            for name, arr in cases.items():
                with self.subTest(array=name):
                    want_dtype = {"f": "<f8", "i": "<i8", "u": "<i8", "b": "<i8"}.get(arr.dtype.kind)
                    if want_dtype:
                        self.assertEqual(z[name].dtype.str, want_dtype)
                    else:
                        self.assertEqual(z[name].dtype.kind, "U")
                    self.assertEqual(z[name].shape, arr.shape)
                    self.assertTrue(np.array_equal(z[name], arr.astype(z[name].dtype), equal_nan=arr.dtype.kind == "f"))

    def test_json_writer_numbers_round_trip_exactly(self):
        out = os.path.join(TMP, "written.json")
        p = tool("copy", self.npz, out)
        self.assertEqual(p.returncode, 0, p.stderr)
        doc = json.loads(pathlib.Path(out).read_text(encoding="utf-8"))
        self.assertEqual(doc["format"], "skelpipe-arrays/1")
        for name, dtype, shape, data in self.arrays:
            with self.subTest(array=name):
                entry = doc["arrays"][name]
                self.assertEqual((entry["dtype"], entry["shape"]), (dtype, shape))
                self.assertEqual(np.array(entry["data"], dtype=dtype).tobytes(), np.array(data, dtype=dtype).tobytes())

    def test_failed_writes_leave_nothing(self):
        folder = harness.fresh_dir(TMP, "failed")
        nan_src = folder / "nan.npz"
        np.savez(nan_src, weights=np.array([1.0, np.nan]))
        p = tool("copy", nan_src, folder / "out.json")
        self.assertEqual(p.returncode, 1)
        self.assertIn("array 'weights': element 1 is nan", p.stderr)
        p = tool("copy", self.src, folder / "missing" / "out.npz")
        self.assertEqual(p.returncode, 1)
        p = tool("copy", self.src, folder / "out.npy")
        self.assertEqual(p.returncode, 1)
        self.assertIn(".npz (numpy) and .json", p.stderr)
        self.assertEqual(sorted(os.listdir(folder)), ["nan.npz"])
        self.assertEqual(harness.temporaries(folder), [])


def main():
    if not TOOL or not os.access(TOOL, os.X_OK):
        print(f"SKELPIPE_ARRAY_TOOL must name tests/io/array_tool.cc's program (got {TOOL!r})", file=sys.stderr)
        return 2
    return harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_npz_")


if __name__ == "__main__":
    sys.exit(main())
