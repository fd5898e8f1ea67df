#!/usr/bin/python3
"""`skelpipe rotation` against scipy.spatial.transform.Rotation, an independent implementation.

Every input form (quat, matrix, rotvec, euler:SEQ for all 24 sequences) is run through
`$SKELPIPE_BIN rotation ... --json`, and every output (quaternion, matrix, rotation vector,
angle/axis, the 24 Euler decompositions and their gimbal-lock flags) is compared with scipy.
scipy's Euler notation is ours: from_euler('XYZ') is intrinsic, from_euler('xyz') extrinsic.

Hard cases: identity, 180 degrees about each axis and about diagonals, 1e-9 rad, seeded random
rotations, and gimbal lock in every sequence (there the angles are not unique, so the rotation
they rebuild is compared, and the flag is checked). Also the exit codes and argument forms.

Run by ctest as `/usr/bin/python3 test_rotation_vs_scipy.py` with SKELPIPE_BIN set; exits
non-zero on failure and ends with a line "N passed, M failed". SKELPIPE_TEST_SEED varies the
random draws.
"""

import json
import math
import os
import subprocess
import sys
import unittest
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN", "")
SEED = int(os.environ.get("SKELPIPE_TEST_SEED", "20240611"))

TAIT_BRYAN = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
PROPER = ["XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"]
SEQUENCES = TAIT_BRYAN + PROPER + [s.lower() for s in TAIT_BRYAN + PROPER]

ROT_TOL = 1e-12     # rotation distance (rad) for outputs that are exact up to rounding
ANGLE_TOL = 1e-9    # Euler angles vs scipy away from lock (scipy 1.10 uses acos/atan2 on R)
LOCK_TOL = 2e-7     # rebuild error allowed under the lock convention (kGimbalLockTolerance 1e-7)

CALLS = [0]  # number of skelpipe invocations, for the summary


def run(*args):
    CALLS[0] += 1
    return subprocess.run([BIN, "rotation", *map(str, args)], capture_output=True, text=True,
                          timeout=30)


def is_proper(seq):
    return seq[0].lower() == seq[2].lower()


def lock_values(seq):
    return [0.0, math.pi] if is_proper(seq) else [math.pi / 2, -math.pi / 2]


def rot_distance(a, b):
    """Angle (rad) of the rotation a^-1 b."""
    return float((a.inv() * b).magnitude())


def wrap_diff(a, b):
    return math.remainder(a - b, 2 * math.pi)


def scipy_euler(rot, seq):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns at gimbal lock
        return rot.as_euler(seq)


def fmt(x):
    return repr(float(x))


class RotationVsScipy(unittest.TestCase):
    """Each test runs many cases as subtests; a failing case names its input."""

    def query(self, from_, values, degrees=False):
        # "--" so negative values never look like options, whatever their spelling.
        args = (["--degrees"] if degrees else []) + ["--json", from_, "--", *map(fmt, values)]
        proc = run(*args)
        self.assertEqual(proc.returncode, 0, f"rotation {' '.join(args)}: {proc.stderr}")
        return json.loads(proc.stdout), proc.stderr

    def check_report(self, rep, ref, degrees=False, locked_seqs=None):
        """Compares every output of one --json report with the scipy rotation `ref`.
        locked_seqs: sequences that must report gimbal lock (None: decide from scipy's middle
        angle, flagging only cases that are clearly locked or clearly not)."""
        unit = math.pi / 180 if degrees else 1.0
        self.assertEqual(rep["units"], "deg" if degrees else "rad")

        # Quaternion: up to sign, with w >= 0 and unit norm.
        q = np.array(rep["quat_xyzw"])
        self.assertGreaterEqual(q[3], 0.0)
        self.assertAlmostEqual(float(np.linalg.norm(q)), 1.0, delta=1e-15)
        qr = ref.as_quat()
        self.assertLess(min(np.abs(q - qr).max(), np.abs(q + qr).max()), 1e-12, (q, qr))

        # Matrix, row by row.
        m = np.array(rep["matrix_row_major"]).reshape(3, 3)
        np.testing.assert_allclose(m, ref.as_matrix(), atol=1e-12, rtol=0)

        # Rotation vector and angle/axis. At ~pi the sign of the axis is a choice: compare
        # as rotations there.
        angle = rep["angle"] * unit
        self.assertAlmostEqual(angle, float(ref.magnitude()), delta=1e-12)
        self.assertGreaterEqual(angle, 0.0)
        self.assertLessEqual(angle, math.pi + 1e-15)
        rotvec = np.array(rep["rotvec"]) * unit
        axis = np.array(rep["axis"])
        self.assertAlmostEqual(float(np.linalg.norm(axis)), 1.0, delta=1e-15)
        if angle < math.pi - 1e-6:
            np.testing.assert_allclose(rotvec, ref.as_rotvec(), atol=1e-12, rtol=0)
        else:
            self.assertLess(rot_distance(Rotation.from_rotvec(rotvec), ref), ROT_TOL)
            self.assertAlmostEqual(float(np.linalg.norm(rotvec)), angle, delta=1e-12)
        if angle == 0.0:
            self.assertEqual(list(axis), [1.0, 0.0, 0.0])  # identity: x by convention
        else:
            self.assertLess(rot_distance(Rotation.from_rotvec(axis * angle), ref), ROT_TOL)
        if q[3] == 0.0:  # exactly 180 degrees: the axis sign is a convention, not the data's
            first_nonzero = next(c for c in axis if c != 0.0)
            self.assertGreater(first_nonzero, 0.0)

        # All 24 Euler decompositions.
        self.assertEqual(sorted(rep["euler"]), sorted(SEQUENCES))
        self.assertEqual(sorted(rep["gimbal_lock"]), sorted(SEQUENCES))
        for seq in SEQUENCES:
            with self.subTest(euler=seq):
                a = np.array(rep["euler"][seq]) * unit
                locked = rep["gimbal_lock"][seq]
                self.assertIsInstance(locked, bool)
                # Ranges.
                for k in (0, 2):
                    self.assertGreater(a[k], -math.pi - 1e-15)
                    self.assertLessEqual(a[k], math.pi + 1e-15)
                if is_proper(seq):
                    self.assertTrue(0.0 <= a[1] <= math.pi + 1e-15, a)
                else:
                    self.assertTrue(-math.pi / 2 - 1e-15 <= a[1] <= math.pi / 2 + 1e-15, a)
                # The flag.
                b = scipy_euler(ref, seq)
                distance_to_lock = min(abs(b[1] - v) for v in lock_values(seq))
                if locked_seqs is not None and seq in locked_seqs:
                    self.assertTrue(locked, f"{seq}: expected gimbal lock")
                elif distance_to_lock > 1e-5:
                    self.assertFalse(locked, f"{seq}: no gimbal lock expected ({b})")
                elif distance_to_lock < 1e-9:
                    self.assertTrue(locked, f"{seq}: expected gimbal lock ({b})")
                # The angles.
                rebuilt = Rotation.from_euler(seq, a)
                if locked:
                    self.assertEqual(a[2], 0.0)  # the third angle as written
                    self.assertLess(rot_distance(rebuilt, ref), LOCK_TOL)
                else:
                    self.assertLess(rot_distance(rebuilt, ref), ROT_TOL)
                    if distance_to_lock > 1e-4:  # scipy's own angles are exact enough here
                        for k in range(3):
                            self.assertLess(abs(wrap_diff(a[k], b[k])), ANGLE_TOL, (a, b))

    # ---- hard and random rotations, shared by the FROM forms -------------------------------

    @staticmethod
    def rotations():
        diag = np.ones(3) / math.sqrt(3)
        skew = np.array([0.36, 0.48, 0.8])  # unit
        cases = [
            ("identity", Rotation.identity()),
            ("180 about x", Rotation.from_rotvec([math.pi, 0, 0])),
            ("180 about y", Rotation.from_rotvec([0, math.pi, 0])),
            ("180 about z", Rotation.from_rotvec([0, 0, math.pi])),
            ("180 about the diagonal", Rotation.from_rotvec(math.pi * diag)),
            ("180 about (1, -1, 0)",
             Rotation.from_rotvec(math.pi * np.array([1, -1, 0]) / math.sqrt(2))),
            ("pi - 1e-6 about a skew axis", Rotation.from_rotvec((math.pi - 1e-6) * skew)),
            ("90 about x", Rotation.from_rotvec([math.pi / 2, 0, 0])),
            ("1e-9 rad about x", Rotation.from_rotvec([1e-9, 0, 0])),
            ("1e-9 rad about a skew axis", Rotation.from_rotvec(1e-9 * skew)),
        ]
        rng = np.random.default_rng(SEED)
        for i in range(12):
            q = rng.normal(size=4)
            cases.append((f"random #{i} (SKELPIPE_TEST_SEED={SEED})", Rotation.from_quat(q)))
        return cases

    # ---- FROM forms -------------------------------------------------------------------------

    def test_from_quat(self):
        for label, ref in self.rotations():
            for sign in (1.0, -1.0):  # q and -q: the same rotation, the same report
                with self.subTest(case=label, sign=sign):
                    rep, _ = self.query("quat", sign * ref.as_quat())
                    self.check_report(rep, ref)

    def test_from_quat_normalises_with_a_warning(self):
        ref = Rotation.from_quat([0.1, -0.2, 0.3, 0.9])
        rep, stderr = self.query("quat", 3.0 * ref.as_quat())
        self.check_report(rep, ref)
        self.assertIn("warning", stderr)
        rep, stderr = self.query("quat", (1 + 1e-6) * ref.as_quat())  # within 1e-3: silent
        self.check_report(rep, ref)
        self.assertEqual(stderr, "")

    def test_from_matrix(self):
        for label, ref in self.rotations():
            with self.subTest(case=label):
                rep, stderr = self.query("matrix", ref.as_matrix().reshape(-1))  # row by row
                self.check_report(rep, ref)
                self.assertEqual(stderr, "")

    def test_from_matrix_reorthonormalises_with_a_warning(self):
        ref = Rotation.from_rotvec([0.4, -1.1, 0.6])
        noisy = ref.as_matrix() + np.array([[0, 2e-4, 0], [0, 0, -1e-4], [1e-4, 0, 0]])
        rep, stderr = self.query("matrix", noisy.reshape(-1))
        self.assertIn("warning", stderr)
        # Polar decomposition = the nearest rotation in the Frobenius norm; via SVD in numpy.
        u, _, vt = np.linalg.svd(noisy)
        nearest = Rotation.from_matrix(u @ vt)
        self.check_report(rep, nearest)
        self.assertLess(rot_distance(nearest, ref), 1e-3)

    def test_from_rotvec(self):
        for label, ref in self.rotations():
            with self.subTest(case=label):
                rep, _ = self.query("rotvec", ref.as_rotvec())
                self.check_report(rep, ref)
        for v in ([4.0, 0, 0], [0, -7.0, 2.0], [0, 0, 2 * math.pi]):  # |v| > pi wraps
            with self.subTest(rotvec=v):
                rep, _ = self.query("rotvec", v)
                self.check_report(rep, Rotation.from_rotvec(v))

    def test_from_rotvec_in_degrees(self):
        for v in ([90, 0, 0], [10, -20, 30], [0, 180, 0]):
            with self.subTest(rotvec_deg=v):
                rep, _ = self.query("rotvec", v, degrees=True)
                self.check_report(rep, Rotation.from_rotvec(v, degrees=True), degrees=True)

    def test_from_euler_every_sequence(self):
        rng = np.random.default_rng(SEED + 1)
        for seq in SEQUENCES:
            for i in range(3):
                lo, hi = (0.05, math.pi - 0.05) if is_proper(seq) else (-1.5, 1.5)
                angles = [rng.uniform(-math.pi, math.pi), rng.uniform(lo, hi),
                          rng.uniform(-math.pi, math.pi)]
                with self.subTest(seq=seq, angles=angles, seed=SEED):
                    rep, _ = self.query("euler:" + seq, angles)
                    ref = Rotation.from_euler(seq, angles)
                    self.check_report(rep, ref)
                    # The same sequence must give back the same angles (away from lock).
                    np.testing.assert_allclose(rep["euler"][seq], angles, atol=1e-12, rtol=0)

    def test_from_euler_every_sequence_in_degrees(self):
        for seq in SEQUENCES:
            angles = [35.0, 60.0 if is_proper(seq) else -25.0, -110.0]
            with self.subTest(seq=seq):
                rep, _ = self.query("euler:" + seq, angles, degrees=True)
                ref = Rotation.from_euler(seq, angles, degrees=True)
                self.check_report(rep, ref, degrees=True)
                np.testing.assert_allclose(rep["euler"][seq], angles, atol=1e-10, rtol=0)

    def test_gimbal_lock_in_every_sequence(self):
        for seq in SEQUENCES:
            for lock in lock_values(seq):
                angles = [0.3, lock, -0.5]
                with self.subTest(seq=seq, middle=lock):
                    rep, _ = self.query("euler:" + seq, angles)
                    ref = Rotation.from_euler(seq, angles)
                    self.check_report(rep, ref, locked_seqs={seq})
                    got = rep["euler"][seq]
                    self.assertEqual(got[2], 0.0)
                    self.assertEqual(got[1], lock)  # snapped to the exact lock value
                    self.assertLess(rot_distance(Rotation.from_euler(seq, got), ref), ROT_TOL)

    def test_near_gimbal_lock_rebuilds_the_rotation(self):
        for seq in SEQUENCES:
            lock = lock_values(seq)[0]
            for off in (1e-9, -1e-7, 1e-7, 3e-7, -1e-6):
                angles = [0.7, lock + off, -0.4]
                with self.subTest(seq=seq, offset=off):
                    rep, _ = self.query("euler:" + seq, angles)
                    ref = Rotation.from_euler(seq, angles)
                    got = rep["euler"][seq]
                    self.assertLess(rot_distance(Rotation.from_euler(seq, got), ref), 1e-6)
                    if abs(off) <= 1e-9:
                        self.assertTrue(rep["gimbal_lock"][seq])
                    if abs(off) >= 3e-7:
                        self.assertFalse(rep["gimbal_lock"][seq])
                        self.assertLess(rot_distance(Rotation.from_euler(seq, got), ref), ROT_TOL)

    # ---- the command line itself ------------------------------------------------------------

    def test_degrees_applies_to_input_and_every_output_angle(self):
        rep, _ = self.query("euler:XYZ", [90, 0, 0], degrees=True)
        h = math.sqrt(0.5)
        np.testing.assert_allclose(rep["quat_xyzw"], [h, 0, 0, h], atol=1e-15)
        self.assertEqual(rep["units"], "deg")
        self.assertAlmostEqual(rep["angle"], 90.0, delta=1e-12)
        np.testing.assert_allclose(rep["rotvec"], [90, 0, 0], atol=1e-12)
        np.testing.assert_allclose(rep["euler"]["XYZ"], [90, 0, 0], atol=1e-12)
        rad, _ = self.query("euler:XYZ", [math.pi / 2, 0, 0])
        self.assertEqual(rad["units"], "rad")
        self.assertAlmostEqual(rad["angle"], math.pi / 2, delta=1e-15)

    def test_negative_values_are_positionals(self):
        ref = Rotation.from_euler("XYZ", [-0.5, 1.2, 0])
        for args in (["euler:XYZ", "-0.5", "1.2", "0"],
                     ["euler:XYZ", "-.5", "1.2", "-0"],
                     ["euler:XYZ", "--", "-.5", "1.2", "0"],
                     ["--json", "euler:XYZ", "-5e-1", "+1.2", "-.0"],
                     ["euler:XYZ", "-0.5", "--", "1.2", "0"]):
            with self.subTest(args=args):
                full = args if "--json" in args else ["--json"] + args
                proc = run(*full)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                rep = json.loads(proc.stdout)
                self.assertLess(rot_distance(Rotation.from_quat(rep["quat_xyzw"]), ref), ROT_TOL)
        proc = run("euler:zyx", "-.25", "-.5", "-.75", "--json")  # several "-." values in order
        self.assertEqual(proc.returncode, 0, proc.stderr)
        ref = Rotation.from_euler("zyx", [-0.25, -0.5, -0.75])
        self.assertLess(rot_distance(Rotation.from_quat(json.loads(proc.stdout)["quat_xyzw"]), ref),
                        ROT_TOL)

    def test_usage_errors_exit_2(self):
        for args in (["bogus", "1", "2", "3"],          # unknown FROM
                     ["quat", "0", "0", "1"],            # wrong count
                     ["quat", "0", "0", "0", "1", "0"],
                     ["matrix", "1", "0", "0"],
                     ["rotvec", "1", "2"],
                     ["euler:XYZ", "1", "2"],
                     ["euler:XXY", "1", "2", "3"],      # bad sequences
                     ["euler:XyZ", "1", "2", "3"],
                     ["euler:XYZW", "1", "2", "3"],
                     ["euler", "1", "2", "3"],
                     ["rotvec", "1", "abc", "2"],        # not a number
                     ["rotvec", "nan", "0", "0"],        # not finite (cli/numbers.h)
                     ["rotvec", "0", "1e308", "0"],      # beyond +-1e9
                     ["rotvec", "1", "2", "3", "--bogus"],
                     []):
            with self.subTest(args=args):
                proc = run(*args)
                self.assertEqual(proc.returncode, 2, proc.stdout + proc.stderr)
                self.assertTrue(proc.stderr.strip(), "a usage error must say what is wrong")

    def test_data_errors_exit_1(self):
        for args in (["quat", "0", "0", "0", "0"],                            # zero quaternion
                     ["matrix", "1", "0", "0", "0", "1", "0", "0", "0", "-1"],  # det < 0
                     ["matrix", "1", "0", "0", "0", "1", "0", "0", "0", "0"]):  # singular
            with self.subTest(args=args):
                proc = run(*args)
                self.assertEqual(proc.returncode, 1, proc.stdout + proc.stderr)
                self.assertIn("error", proc.stderr)

    def test_text_output_lists_every_sequence(self):
        proc = run("euler:XYZ", "0.3", str(math.pi / 2), "0.2")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for seq in SEQUENCES:
            self.assertRegex(proc.stdout, rf"(?m)^\s+{seq}\s")
        self.assertIn("gimbal lock", proc.stdout)
        self.assertIn("quaternion", proc.stdout)

    def test_help_has_examples(self):
        proc = run("--help")
        self.assertEqual(proc.returncode, 0)
        self.assertIn("Examples:", proc.stdout)
        self.assertIn("euler:SEQ", proc.stdout)


def main():
    if not BIN or not os.access(BIN, os.X_OK):
        print(f"SKELPIPE_BIN must name the skelpipe executable (got {BIN!r})", file=sys.stderr)
        return 2
    suite = unittest.defaultTestLoader.loadTestsFromTestCase(RotationVsScipy)
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    passed, failed = harness.tally(result)
    harness.print_summary(passed, failed, f" ({CALLS[0]} skelpipe runs, seed {SEED})")
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
