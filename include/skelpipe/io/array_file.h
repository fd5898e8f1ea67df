// Files of named n-d arrays (model/named_array.h): numpy's .npz, and skelpipe's .json twin of it.
// The twists export writes them, the SMPL / AMASS import reads them; neither sees the format.
//
// The file type goes by the extension (case-insensitive): `.npz` or `.json`. Any other extension
// is an error naming the file and the two types known.
//
// .npz (numpy.savez's format): a zip archive of one member NAME.npy per array.
//   Written: members stored uncompressed (as numpy.savez), .npy format 1.0 with the header laid out
//   byte for byte as numpy 1.24 writes it ({'descr': '<f8', 'fortran_order': False, 'shape': (3,), }
//   plus numpy's spaces and '\n', so that the data starts at a multiple of 64), little-endian, C
//   order; real arrays as '<f8', integer arrays as '<i8', text as '<U<n>' (UTF-32LE padded with
//   NULs, n the longest element in code points, at least 1). NaN and infinities are written as
//   they are (the format holds them). The archive is built in memory and written atomically
//   (io/atomic_file.h): a failed write leaves nothing. numpy.load(allow_pickle=False) reads it.
//   Read: members stored or deflated (numpy.savez_compressed), .npy versions 1.0, 2.0 and 3.0; the
//   header dict parsed strictly as a Python literal (whitespace, key order, quotes and a trailing
//   comma as numpy's own parser allows them; exactly the keys descr, fortran_order, shape); dtypes
//   float '<f2' '<f4' '<f8' (either byte order), signed and unsigned integers of 1, 2, 4 and 8 bytes
//   (either byte order; a uint64 above INT64_MAX is refused), '|b1' (read as 0 / 1), byte strings
//   '|S<n>' (kept as bytes, trailing NULs stripped as numpy does) and unicode '<U<n>' / '>U<n>'
//   (UTF-32 converted to UTF-8, trailing NULs stripped). fortran_order True is converted to C
//   order. Not read, but kept as placeholders (NamedArray::unreadable says why; the file still
//   opens, as numpy.load(allow_pickle=False) opens it and fails only on reading that key): members
//   of Python objects ('O', which need pickle), structured, complex, datetime, void or any other
//   dtype not listed above. Refused, with the file, array and reason named: members that are not
//   NAME.npy; a .npy header longer than kMaxNpyHeaderBytes; an item size of 0 ('S0', 'U0'); more
//   than kMaxTextElements strings in one array; members whose decoded elements (8 bytes per number,
//   sizeof(std::string) + the item size per string, plus the raw data) would take more than
//   kMaxDecodedArrayBytes together (a deflate bomb of '|b1' or '|S1' within the byte limits);
//   encrypted members
//   or compression other than store / deflate; a shape whose element count times the item size is
//   not the member's data size (checked with overflow-safe arithmetic before anything is
//   allocated); a member larger than kMaxArrayMemberBytes, or whose declared size no deflate
//   stream can reach from its compressed size (a zip bomb), or whose decompressed bytes differ
//   from the directory's size or CRC; a file that is not a zip, or is truncated.
//
// .json: {"format": "skelpipe-arrays/1", "arrays": {NAME: {"dtype": D, "shape": [..],
//   "data": [flat C-order list]}, ...}}, read with io's depth-bounded JSON reader.
//   Written: D is "<f8", "<i8" or "<U<n>" as in the .npz; numbers in the shortest form that reads
//   back to the same double; NaN and infinities are refused (JSON has none), naming the array.
//   Read: D any dtype string of the list above ('f' -> real, 'i' / 'u' / 'b' -> integer, 'U' / 'S'
//   -> text); data elements must be numbers (integers, for an integer dtype; true / false accepted
//   for 'b1') or strings to match, and as many as the shape holds.
//
// Arrays are returned in the file's order for an .npz (the zip directory's); in name order for a
// .json (src/io/array_json.h: the JSON reader keeps no key order). Errors read
// "FILE: array 'NAME': ..." (or "FILE: member 'M': ..." before the name is known).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/model/named_array.h"

namespace skelpipe::io {

// The largest uncompressed .npy member read (1 GiB; a pose file of 100,000 frames x 165 floats
// is 132 MB), and the most all members of one file may hold together.
constexpr std::uint64_t kMaxArrayMemberBytes = std::uint64_t{1} << 30;
constexpr std::uint64_t kMaxArrayFileBytes = std::uint64_t{2} << 30;
// The most memory the decoded arrays of one .npz may take (counted as above, before allocating),
// the most strings one text array may hold (joint names and labels are a few hundred), and the
// longest .npy header read (numpy writes under 200 bytes; it reads at most 10,000 by default).
constexpr std::uint64_t kMaxDecodedArrayBytes = std::uint64_t{2} << 30;
constexpr std::uint64_t kMaxTextElements = 1'000'000;
constexpr std::uint64_t kMaxNpyHeaderBytes = std::uint64_t{64} << 10;

// The arrays of an .npz or .json file.
Result<std::vector<NamedArray>> read_array_file(const std::filesystem::path& file);

// Writes `arrays` to an .npz or .json file, atomically. Refused before anything is written:
// an unreadable placeholder (NamedArray::unreadable), an empty name, a name with '/', '\\' or NUL, two arrays of one name, an element vector whose
// size is not the shape's element count, text that is not valid UTF-8, and (.json only) NaN or
// an infinity.
Status write_array_file(const std::filesystem::path& file, std::span<const NamedArray> arrays);

// The bytes write_array_file() would write to `file` (its name says .npz or .json), refused as it
// refuses: for files that must be written together (io/atomic_file.h write_files_atomic).
Result<std::string> array_file_bytes(const std::filesystem::path& file, std::span<const NamedArray> arrays);

}  // namespace skelpipe::io
