#!/usr/bin/python3
"""Issue 15, acceptance 3: skelpipe as a library other CMake projects build on, and its .deb.

On the build folder running this test (SKELPIPE_BUILD_DIR):
  - `cmake --install` into a temporary prefix: the binary runs from there (its RUNPATH is
    $ORIGIN-relative, none into the build folder), the headers are the repository's include/
    tree, and the exported target skelpipe::core carries only GLM and Eigen as link interface
    (its private dependencies stay inside libskelpipe.so);
  - tests/consumer/ (find_package(skelpipe), skelpipe::core) is configured, built and run against
    that prefix: it prints LeftFoot's world position at each key of PAB_Walk resampled to 30 fps,
    compared with the independent sampler (tests/acceptance/gltf_reference.py) on the input;
  - `cpack -G DEB` makes skelpipe_<version>_amd64.deb: its control fields (Depends computed by
    dpkg-shlibdeps: Debian's runtime packages of what the binary and library link, no -dev
    package), its contents, the consumer built again against the package's extracted tree, and
    `dpkg -i` for real when the test runs as root (then `skelpipe --version` from /usr/bin, and
    `dpkg --purge`); without root, `dpkg --dry-run -i` is as far as it can go.

Run by ctest as `/usr/bin/python3 test_install.py`; environment: SKELPIPE_BUILD_DIR,
SKELPIPE_SOURCE_DIR, SKELPIPE_SANITIZE (ON in the ASan build: the consumer gets the same flags).
Ends with "N passed, M failed".
"""

import functools
import os
import re
import shutil
import subprocess
import sys
import unittest
from pathlib import Path

import numpy as np

SOURCE = Path(os.environ["SKELPIPE_SOURCE_DIR"]).resolve()
BUILD = Path(os.environ["SKELPIPE_BUILD_DIR"]).resolve()
SANITIZE = os.environ.get("SKELPIPE_SANITIZE", "OFF").upper() in ("ON", "1", "TRUE")
sys.dont_write_bytecode = True
sys.path.insert(0, str(SOURCE / "tests" / "support"))
sys.path.insert(0, str(SOURCE / "tests" / "acceptance"))
import gltf_reference as ref  # noqa: E402
import harness  # noqa: E402

TMP = None  # set by harness.run_module_in_tmp
TIMEOUT = 1200
WALK = SOURCE / "fixtures" / "PAB_Walk" / "PAB_Walk.glb"
# What the package may depend on: runtime libraries, never a -dev package.
EXPECTED_DEPENDS = ("libyaml-cpp0.7", "libzip4", "libopenmesh1", "libtinygltf2d", "libstb0", "libstdc++6", "libc6")


def version():
    m = re.search(r"project\(skelpipe VERSION (\S+)", (SOURCE / "CMakeLists.txt").read_text())
    return m.group(1)


def sh(argv, **kw):
    p = subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=TIMEOUT, **kw)
    if p.returncode != 0:
        raise AssertionError(f"`{' '.join(map(str, argv))}` exit {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}")
    return p


def sanitizer_flags():
    return ["-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined",
            "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined"] if SANITIZE else []


@functools.cache
def installed():
    prefix = harness.fresh_dir(TMP, "prefix")
    sh(["cmake", "--install", BUILD, "--prefix", prefix])
    return prefix


def libdir(root):
    found = sorted(root.rglob("libskelpipe.so.*.*.*"))
    if len(found) != 1:
        raise AssertionError(f"{root}: {len(found)} libskelpipe.so.X.Y.Z: {found}")
    return found[0].parent


def build_consumer(prefix, name):
    """tests/consumer configured and built against `prefix`; the program's path."""
    out = harness.fresh_dir(TMP, name)
    sh(["cmake", "-S", SOURCE / "tests" / "consumer", "-B", out, f"-DCMAKE_PREFIX_PATH={prefix}",
        "-DCMAKE_BUILD_TYPE=Release", *sanitizer_flags()])
    sh(["cmake", "--build", out])
    return out / "consumer"


def check_consumer_output(test, stdout):
    rows = np.array([[float(x) for x in line.split()] for line in stdout.splitlines()])
    g = ref.Gltf(str(WALK))
    node = next(i for i, n in enumerate(g.nodes) if n.get("name") == "LeftFoot")
    end = g.key_times(0)[-1]
    test.assertEqual(len(rows), len(np.arange(0, end - 1e-3, 1 / 30)) + 1, "30 fps keys plus the clip's end")
    test.assertAlmostEqual(rows[-1, 0], end, delta=1e-6)
    expected = g.pose(0, rows[:, 0], [node])[node]["world_position"]
    # Resampled values are exact samples stored as float32: a few 1e-7 of a 1 m position.
    np.testing.assert_allclose(rows[:, 1:], expected, atol=1e-5)
    test.assertGreater(np.ptp(rows[:, 1:], axis=0).max(), 0.1, "the foot moves")


class Install(unittest.TestCase):
    def test_the_binary_runs_from_the_prefix(self):
        prefix = installed()
        p = sh([prefix / "bin" / "skelpipe", "--version"])
        self.assertEqual(p.stdout.strip(), f"skelpipe {version()}")
        dyn = sh(["readelf", "-d", prefix / "bin" / "skelpipe"]).stdout
        runpath = re.findall(r"\((?:RUNPATH|RPATH)\).*\[(.*)\]", dyn)
        self.assertEqual(len(runpath), 1, dyn)
        self.assertTrue(runpath[0].startswith("$ORIGIN/"), runpath)
        self.assertNotIn(str(BUILD), dyn)
        ldd = sh(["ldd", prefix / "bin" / "skelpipe"]).stdout
        found = re.search(r"libskelpipe\.so\.0 => (\S+)", ldd)
        self.assertIsNotNone(found, ldd)
        self.assertEqual(Path(found.group(1)).resolve(), (libdir(prefix) / "libskelpipe.so.0").resolve())

    def test_the_headers_are_the_public_tree(self):
        prefix = installed()
        mine = sorted(p.relative_to(SOURCE / "include") for p in (SOURCE / "include").rglob("*.h"))
        theirs = sorted(p.relative_to(prefix / "include") for p in (prefix / "include").rglob("*"))
        self.assertEqual([p for p in theirs if (prefix / "include" / p).is_file()], mine)

    def test_the_exported_target_keeps_private_dependencies_private(self):
        prefix = installed()
        targets = (libdir(prefix) / "cmake" / "skelpipe" / "skelpipe-targets.cmake").read_text()
        m = re.search(r'INTERFACE_LINK_LIBRARIES "([^"]*)"', targets)
        self.assertIsNotNone(m, targets)
        self.assertEqual(sorted(m.group(1).split(";")), ["Eigen3::Eigen", "glm::glm"])
        for private in ("TinyGLTF", "yaml-cpp", "libzip", "OpenMesh", "nlohmann", "stb"):
            self.assertNotIn(private, targets)

    def test_a_consumer_builds_and_runs_against_the_prefix(self):
        program = build_consumer(installed(), "consumer-prefix")
        check_consumer_output(self, sh([program, WALK, "LeftFoot"]).stdout)
        p = subprocess.run([program, WALK, "NoSuchJoint"], capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 1)


@functools.cache
def package():
    out = harness.fresh_dir(TMP, "package")
    sh(["cpack", "-G", "DEB", "-B", out, "--config", BUILD / "CPackConfig.cmake"])
    debs = sorted(out.glob("*.deb"))
    if len(debs) != 1:
        raise AssertionError(f"cpack made {debs}")
    return debs[0]


class DebianPackage(unittest.TestCase):
    def test_the_file_name_and_control_fields(self):
        deb = package()
        self.assertEqual(deb.name, f"skelpipe_{version()}_amd64.deb")
        info = sh(["dpkg-deb", "--info", deb]).stdout
        fields = dict(re.findall(r"^ (\w[\w-]*): (.*)$", info, re.M))
        self.assertEqual(fields["Package"], "skelpipe")
        self.assertEqual(fields["Version"], version())
        self.assertEqual(fields["Architecture"], "amd64")
        depends = [d.strip().split(" ")[0] for d in fields["Depends"].split(",")]
        for name in EXPECTED_DEPENDS:
            self.assertIn(name, depends, fields["Depends"])
        self.assertFalse([d for d in depends if d.endswith("-dev")], fields["Depends"])

    def test_the_contents(self):
        listing = sh(["dpkg-deb", "--contents", package()]).stdout
        paths = [line.split()[-1] if " -> " not in line else line.split()[-3] for line in listing.splitlines()]
        for want in ("./usr/bin/skelpipe", "./usr/include/skelpipe/io/gltf_reader.h",
                     "./usr/share/doc/skelpipe/README.md", "./usr/share/doc/skelpipe/LICENSE.PAB_Walk"):
            self.assertIn(want, paths)
        self.assertTrue(any(re.fullmatch(r"\./usr/lib/.*libskelpipe\.so\.\d+\.\d+\.\d+", p) for p in paths), paths)
        self.assertTrue(any(p.endswith("cmake/skelpipe/skelpipe-config.cmake") for p in paths), paths)
        self.assertFalse([p for p in paths if "/build" in p or p.endswith(".a")], paths)

    def test_a_consumer_builds_against_the_package_tree(self):
        root = harness.fresh_dir(TMP, "deb-root")
        sh(["dpkg-deb", "-x", package(), root])
        program = build_consumer(root / "usr", "consumer-deb")
        env = dict(os.environ, LD_LIBRARY_PATH=str(libdir(root)))
        check_consumer_output(self, sh([program, WALK, "LeftFoot"], env=env).stdout)

    def test_dpkg_installs_it(self):
        deb = package()
        if os.geteuid() != 0:
            # Not root: dpkg can still check the package against this system without installing.
            sh(["dpkg", "--dry-run", "-i", deb])
            return
        status = subprocess.run(["dpkg-query", "-W", "-f=${Status}", "skelpipe"], capture_output=True, text=True)
        self.assertNotIn("installed", status.stdout.replace("not-installed", ""),
                         "a skelpipe package is already installed on this machine: this test would replace it")
        try:
            sh(["dpkg", "-i", deb])
            self.assertEqual(sh(["/usr/bin/skelpipe", "--version"]).stdout.strip(), f"skelpipe {version()}")
            self.assertIn("/usr/bin/skelpipe", sh(["dpkg", "-L", "skelpipe"]).stdout)
        finally:
            subprocess.run(["dpkg", "--purge", "skelpipe"], capture_output=True, timeout=TIMEOUT)
        self.assertFalse(Path("/usr/bin/skelpipe").exists(), "dpkg --purge removed it")


if __name__ == "__main__":
    shutil.which("cpack") or sys.exit("cpack not found")
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv[1:], "skelpipe_install_"))
