"""The public headers expose no tinygltf, yaml-cpp or OpenMesh type (issue 15; the style guide's
"tinygltf past io/" rule): each header under include/skelpipe is preprocessed on its own with the
project's include folder, and the result must not mention those libraries' namespaces or pull in
their headers. (That each header compiles on its own is the build's job: tests/CMakeLists.txt
compiles one translation unit per header, skelpipe_header_units.)"""
import glob
import os
import re
import shutil
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
INCLUDE = os.path.join(SOURCE_DIR, "include")
CXX = os.environ.get("CXX") or shutil.which("c++") or "g++"
# A private library's mark in preprocessed text: its namespace, or its headers in line markers.
FORBIDDEN = {
    "tinygltf": re.compile(r"\btinygltf\s*::|namespace\s+tinygltf\b|tiny_gltf\.h"),
    "yaml-cpp": re.compile(r"\bYAML\s*::|namespace\s+YAML\b|yaml-cpp/"),
    "OpenMesh": re.compile(r"\bOpenMesh\s*::|namespace\s+OpenMesh\b|OpenMesh/"),
    "nlohmann-json": re.compile(r"\bnlohmann\s*::|namespace\s+nlohmann\b|nlohmann/json"),
    "libzip": re.compile(r"\bzip_t\b|<zip\.h>|/zip\.h\""),
}


class PublicHeaders(unittest.TestCase):
    def test_no_private_dependency_reaches_a_public_header(self):
        headers = sorted(glob.glob(os.path.join(INCLUDE, "skelpipe", "**", "*.h"), recursive=True))
        self.assertGreater(len(headers), 50, INCLUDE)
        bad = []
        for h in headers:
            p = subprocess.run([CXX, "-std=c++20", "-E", "-x", "c++", "-I", INCLUDE, "-I/usr/include/eigen3", h],
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(p.returncode, 0, f"{h}: {p.stderr[-2000:]}")
            for lib, pattern in FORBIDDEN.items():
                m = pattern.search(p.stdout)
                if m:
                    bad.append(f"{os.path.relpath(h, INCLUDE)}: {lib} ({m.group(0)!r})")
        print(f"\n  {len(headers)} public headers preprocessed; {len(bad)} expose a private dependency")
        self.assertEqual(bad, [], "\n".join(bad))

    def test_the_check_catches_a_leak(self):
        """Each pattern finds its library in a file that includes it (the check is not vacuous)."""
        for lib, header in [("tinygltf", "tiny_gltf.h"), ("yaml-cpp", "yaml-cpp/yaml.h"),
                            ("OpenMesh", "OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh"),
                            ("nlohmann-json", "nlohmann/json.hpp"), ("libzip", "zip.h")]:
            with self.subTest(lib=lib):
                p = subprocess.run([CXX, "-std=c++20", "-E", "-x", "c++", "-"], input=f"#include <{header}>\n",
                                   capture_output=True, text=True, timeout=120)
                self.assertEqual(p.returncode, 0, p.stderr[-2000:])
                self.assertTrue(FORBIDDEN[lib].search(p.stdout), lib)


if __name__ == "__main__":
    unittest.main(verbosity=2)
