#!/usr/bin/python3
"""Acceptance test of issue 11: every verb reads a GLB through the same container rules.

Each case is fixtures/two_bone_arm.gltf written as a GLB (JSON chunk, BIN chunk) with one rule of
glTF 2.0 section 4.4 broken, and goes through inspect, sample, validate, copy, resample, reduce,
run and check (test_nested_json.VERBS). Every run must exit 1 with one error line naming the file
and the rule (validate: one finding under the Khronos validator's code), no signal, nothing
written, bounded memory (test_nested_json.assert_refused). What the spec allows (a chunk of
unknown type after the BIN chunk, bytes past the declared length) must still read.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_glb_every_verb.py [-k PATTERN]

The last line printed is "N passed, M failed".
"""

import struct
import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
sys.path.insert(0, str(HERE))
import test_bad_input as bad  # noqa: E402
import test_nested_json as nested  # noqa: E402

TMP = None  # set by test_nested_json.run_program()
JSON, BIN, UNKNOWN = 0x4E4F534A, 0x004E4942, 0x4B4E5500


def chunks_of_arm():
    """[(type, data)] of the arm as GLB: its JSON chunk (space-padded) and its BIN chunk."""
    blob = bad.glb_bytes(*bad.load_base())
    out, at = [], 12
    while at < len(blob):
        length, kind = struct.unpack_from("<II", blob, at)
        out.append((kind, blob[at + 8:at + 8 + length]))
        at += 8 + length
    return out


def glb(chunks, length_delta=0, lengths=None):
    """A GLB of `chunks` [(type, data)]; `lengths` replaces the chunk headers' lengths, and the
    header's length is the real one plus `length_delta`."""
    body = b"".join(struct.pack("<II", len(d) if lengths is None else lengths[i], t) + d
                    for i, (t, d) in enumerate(chunks))
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body) + length_delta) + body


def padded(text):
    return text + b" " * (-len(text) % 4)


def cases():
    """name -> (bytes, Khronos code, words of the message)."""
    (_, j), (_, b) = chunks_of_arm()
    return {
        "chunk_length_unaligned": (glb([(JSON, j), (BIN, b)], lengths=[len(j), len(b) - 2]),
                                   "GLB_CHUNK_LENGTH_UNALIGNED", "GLB chunk 1 (BIN): length"),
        "second_bin_chunk": (glb([(JSON, j), (BIN, b), (BIN, b"\0" * 4)]), "GLB_DUPLICATE_CHUNK",
                             "GLB chunk 2 (BIN): a second BIN chunk"),
        "second_json_chunk": (glb([(JSON, j), (BIN, b), (JSON, j)]), "GLB_DUPLICATE_CHUNK",
                              "GLB chunk 2 (JSON): a second JSON chunk"),
        "bin_chunk_first": (glb([(BIN, b), (JSON, j)]), "GLB_UNEXPECTED_FIRST_CHUNK",
                            "GLB chunk 0 (BIN): the first chunk must be JSON"),
        "bin_chunk_third": (glb([(JSON, j), (UNKNOWN, b"\0" * 4), (BIN, b)]), "GLB_UNEXPECTED_BIN_CHUNK",
                            "GLB chunk 2 (BIN): the BIN chunk must be the second chunk"),
        "declared_length_past_the_end": (glb([(JSON, j), (BIN, b)], length_delta=4), "GLB_LENGTH_MISMATCH",
                                         "GLB header: declares"),
        "chunk_past_the_declared_length": (glb([(JSON, j), (BIN, b)], length_delta=-4), "GLB_CHUNK_TOO_BIG",
                                           "GLB chunk 1 (BIN): length"),
        "truncated_bin_chunk": (glb([(JSON, j), (BIN, b)])[:-4], "GLB_UNEXPECTED_END_OF_CHUNK_DATA",
                                "GLB chunk 1 (BIN): the file ends inside its data"),
        "empty_json_chunk": (glb([(JSON, b""), (BIN, b)]), "GLB_EMPTY_CHUNK", "GLB chunk 0 (JSON): empty"),
        "bom_in_json_chunk": (glb([(JSON, padded(b"\xef\xbb\xbf" + j.rstrip())), (BIN, b)]), "INVALID_JSON",
                              "byte order mark"),
        "version_1": (glb([(JSON, j), (BIN, b)])[:4] + struct.pack("<I", 1) + glb([(JSON, j), (BIN, b)])[8:],
                      "GLB_INVALID_VERSION", "GLB header: version 1, expected 2"),
    }


class GlbEveryVerb(unittest.TestCase):
    maxDiff = None

    def check_verb(self, case, verb):
        content, code, words = cases()[case]
        line = nested.assert_refused(self, f"{case}_{verb}", "arm.glb", content, verb, code, TMP)
        self.assertIn(words, line, "the rule broken")

    def test_what_the_spec_allows_still_reads(self):
        (_, j), (_, b) = chunks_of_arm()
        # A GLB without a BIN chunk: the arm's own JSON (its buffer a data URI), and a scene that
        # needs no buffer at all (tinygltf, handed such a container, refused the unknown chunk).
        data_uri_json = padded(bad.BASE_FIXTURE.read_bytes())
        bufferless = padded(b'{"asset": {"version": "2.0"}, "nodes": [{}], "scenes": [{"nodes": [0]}]}')
        for name, content in (("unknown_chunk_after_bin", glb([(JSON, j), (BIN, b), (UNKNOWN, b"abcd")])),
                              ("unknown_chunk_and_no_bin", glb([(JSON, data_uri_json), (UNKNOWN, b"abcd")])),
                              ("unknown_chunk_no_buffers", glb([(JSON, bufferless), (UNKNOWN, b"abcd")])),
                              ("extra_bytes_after_the_declared_length", glb([(JSON, j), (BIN, b)]) + b"\0" * 3)):
            folder = Path(TMP) / name
            folder.mkdir()
            (folder / "arm.glb").write_bytes(content)
            for verb in ("inspect", "validate"):
                with self.subTest(name=name, verb=verb):
                    r = bad.run_skelpipe([verb, f"{name}/arm.glb"], TMP)
                    self.assertEqual((r.returncode, r.signaled), (0, 0), r.describe())
                    self.assertNotIn("error:", r.stderr + r.stdout, r.describe())


def make_test(case, verb):
    def test(self):
        self.check_verb(case, verb)
    test.__doc__ = f"{case}, {verb}"
    return test


for _case in cases():
    for _verb in nested.VERBS:
        setattr(GlbEveryVerb, f"test_{_case}__{_verb}", make_test(_case, _verb))


if __name__ == "__main__":
    sys.exit(nested.run_program(sys.modules[__name__], "skelpipe_glb_every_verb_"))
