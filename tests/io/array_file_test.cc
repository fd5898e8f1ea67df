#include "skelpipe/io/array_file.h"

#include <gtest/gtest.h>

#include <zip.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "io/npz.h"
#include "support/file_bytes.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

using skelpipe::testing::TempDir;
using skelpipe::testing::file_bytes;

void write_bytes(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

// A zip archive of the given members, made with libzip directly (not through the code under test).
std::string zip_of(const std::vector<std::pair<std::string, std::string>>& members, bool deflate = false) {
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* memory = zip_source_buffer_create(nullptr, 0, 0, &error);
  zip_t* zip = zip_open_from_source(memory, ZIP_TRUNCATE, &error);
  zip_source_keep(memory);
  for (const auto& [name, bytes] : members) {
    zip_source_t* s = zip_source_buffer(zip, bytes.data(), bytes.size(), 0);
    const zip_int64_t i = zip_file_add(zip, name.c_str(), s, 0);
    zip_set_file_compression(zip, static_cast<zip_uint64_t>(i), deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
  }
  EXPECT_EQ(zip_close(zip), 0);
  zip_stat_t st;
  zip_source_open(memory);
  zip_source_stat(memory, &st);
  std::string out(st.size, '\0');
  zip_source_read(memory, out.data(), st.size);
  zip_source_close(memory);
  zip_source_free(memory);
  zip_error_fini(&error);
  return out;
}

// A .npy member with the header dict text as given (version 1.0, or 2.0 / 3.0 with 4 length bytes).
std::string npy(const std::string& dict, const std::string& data, int major = 1) {
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const std::size_t n = dict.size();
  out += static_cast<char>(n & 0xff);
  out += static_cast<char>((n >> 8) & 0xff);
  if (major > 1) {
    out += static_cast<char>((n >> 16) & 0xff);
    out += static_cast<char>((n >> 24) & 0xff);
  }
  return out + dict + data;
}

template <typename T>
std::string raw(std::initializer_list<T> values, bool big_endian = false) {
  std::string out;
  for (T v : values) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
  }
  return out;
}

Result<std::vector<NamedArray>> read_zip(const TempDir& dir, const std::string& archive) {
  write_bytes(dir / "in.npz", archive);
  return read_array_file(dir / "in.npz");
}

std::string read_error(const TempDir& dir, const std::string& archive) {
  auto r = read_zip(dir, archive);
  if (r) return "(read succeeded)";
  return r.error().message();
}

std::vector<NamedArray> sample_arrays() {
  return {real_array("poses", {2, 3}, {0.1, -2.5, 1e-300, 5e-324, std::numeric_limits<double>::max(), -0.0}),
          integer_array("parents", {4}, {-1, 0, 1, std::numeric_limits<std::int64_t>::min()}),
          text_array("joint_names", {3}, {"pelvis", "", "Zeh\xC3\xA9_\xF0\x9F\xA6\xB4"}),
          real_array("mocap_framerate", {}, {30.0}),
          text_array("up", {}, {"y"}),
          real_array("empty", {0, 3}, {})};
}

void expect_same(const std::vector<NamedArray>& got, const std::vector<NamedArray>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(want[i].name);
    EXPECT_EQ(got[i].name, want[i].name);
    EXPECT_EQ(got[i].kind, want[i].kind);
    EXPECT_EQ(got[i].shape, want[i].shape);
    ASSERT_EQ(got[i].real.size(), want[i].real.size());
    for (std::size_t k = 0; k < want[i].real.size(); ++k) {  // bit for bit: -0.0 stays -0.0
      EXPECT_EQ(std::signbit(got[i].real[k]), std::signbit(want[i].real[k])) << k;
      EXPECT_EQ(got[i].real[k], want[i].real[k]) << k;
    }
    EXPECT_EQ(got[i].integer, want[i].integer);
    EXPECT_EQ(got[i].text, want[i].text);
  }
}

TEST(NpyHeader, IsLaidOutAsNumpyWritesIt) {
  const std::size_t shape[] = {3};
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }";
  const std::string want = std::string("\x93NUMPY\x01\x00\x76\x00", 10) + dict + std::string(60, ' ') + "\n";
  EXPECT_EQ(npy_header("<f8", shape), want);
  // 0-d and 2-d: every header is a multiple of 64 bytes and ends in '\n'.
  EXPECT_EQ(npy_header("<i8", {}).substr(10, 58), "{'descr': '<i8', 'fortran_order': False, 'shape': (), }   ");
  const std::size_t two[] = {2751, 93};
  const std::string h = npy_header("<U12", two);
  EXPECT_EQ(h.size() % 64, 0u);
  EXPECT_EQ(h.back(), '\n');
  EXPECT_EQ(h.substr(10, 64), "{'descr': '<U12', 'fortran_order': False, 'shape': (2751, 93), }");
}

TEST(ArrayFile, NpzRoundTripKeepsEveryValueShapeAndOrder) {
  TempDir dir;
  const auto arrays = sample_arrays();
  ASSERT_TRUE(write_array_file(dir / "a.npz", arrays));
  auto back = read_array_file(dir / "a.npz");
  ASSERT_TRUE(back) << back.error().message();
  expect_same(*back, arrays);
  EXPECT_EQ((*back)[0].dtype, "<f8");
  EXPECT_EQ((*back)[1].dtype, "<i8");
  EXPECT_EQ((*back)[2].dtype, "<U6");  // "Zehé_🦴": 6 code points
  EXPECT_EQ((*back)[4].dtype, "<U1");
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"a.npz"}));
  // The same arrays give the same bytes (fixed time stamps).
  ASSERT_TRUE(write_array_file(dir / "b.npz", arrays));
  EXPECT_EQ(file_bytes(dir / "a.npz"), file_bytes(dir / "b.npz"));
}

TEST(ArrayFile, NpzMembersAreStoredNpyFiles) {
  TempDir dir;
  ASSERT_TRUE(write_array_file(dir / "a.npz", std::vector<NamedArray>{real_array("x", {3}, {1, 2, 3})}));
  const std::string bytes = file_bytes(dir / "a.npz");
  const std::size_t shape[] = {3};
  const std::string member = npy_header("<f8", shape) + raw<double>({1, 2, 3});
  EXPECT_NE(bytes.find(member), std::string::npos) << "the member is stored as is, uncompressed";
  EXPECT_NE(bytes.find("x.npy"), std::string::npos);
}

TEST(ArrayFile, JsonRoundTripIsExactAndInNameOrder) {
  TempDir dir;
  auto arrays = sample_arrays();
  ASSERT_TRUE(write_array_file(dir / "a.JSON", arrays));
  auto back = read_array_file(dir / "a.JSON");
  ASSERT_TRUE(back) << back.error().message();
  std::sort(arrays.begin(), arrays.end(), [](const NamedArray& a, const NamedArray& b) { return a.name < b.name; });
  expect_same(*back, arrays);
  EXPECT_NE(file_bytes(dir / "a.JSON").find("\"format\": \"skelpipe-arrays/1\""), std::string::npos);
}

TEST(ArrayFile, ReadsWhatNumpyWritesInEveryLayout) {
  TempDir dir;
  const std::string a = npy("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", raw<float>({1.5f, -2.0f}, true));
  const std::string b = npy("{\"shape\":(2,3),\"fortran_order\":True,\"descr\":\"<i2\"}\n",  // key order, quotes
                            raw<std::int16_t>({1, 4, 2, 5, 3, 6}), 2);
  const std::string c = npy("{ 'descr' : '|b1' , 'fortran_order' : False , 'shape' : ( 3 , ) }", std::string("\x01\x00\x01", 3), 3);
  const std::string d = npy("{'descr': '|S4', 'fortran_order': False, 'shape': (2,), }", std::string("maleab\0\0", 8));
  const std::string e = npy("{'descr': '>U2', 'fortran_order': False, 'shape': (), }", raw<std::uint32_t>({0xE9, 0}, true));
  const std::string f = npy("{'descr': '<u8', 'fortran_order': False, 'shape': (1,), }", raw<std::uint64_t>({1ull << 40}));
  const std::string g = npy("{'descr': '<f2', 'fortran_order': False, 'shape': (3,), }", raw<std::uint16_t>({0x3C00, 0xC000, 0x0001}));
  const std::string h = npy("{'descr': '>i8', 'fortran_order': False, 'shape': (1,), }", raw<std::int64_t>({-3}, true));
  for (bool deflate : {false, true}) {
    SCOPED_TRACE(deflate ? "deflated" : "stored");
    auto r = read_zip(dir, zip_of({{"a.npy", a}, {"b.npy", b}, {"c.npy", c}, {"d.npy", d}, {"e.npy", e},
                                   {"f.npy", f}, {"g.npy", g}, {"h.npy", h}},
                                  deflate));
    ASSERT_TRUE(r) << r.error().message();
    ASSERT_EQ(r->size(), 8u);
    EXPECT_EQ((*r)[0].real, (std::vector<double>{1.5, -2.0}));
    EXPECT_EQ((*r)[0].dtype, ">f4");
    EXPECT_EQ((*r)[1].shape, (std::vector<std::size_t>{2, 3}));
    EXPECT_EQ((*r)[1].integer, (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6})) << "Fortran order -> C order";
    EXPECT_EQ((*r)[2].integer, (std::vector<std::int64_t>{1, 0, 1}));
    EXPECT_EQ((*r)[3].text, (std::vector<std::string>{"male", "ab"}));
    EXPECT_EQ((*r)[3].kind, ArrayKind::text);
    EXPECT_TRUE((*r)[4].shape.empty());
    EXPECT_EQ((*r)[4].text, (std::vector<std::string>{"\xC3\xA9"}));
    EXPECT_EQ((*r)[5].integer, (std::vector<std::int64_t>{std::int64_t{1} << 40}));
    EXPECT_EQ((*r)[6].real, (std::vector<double>{1.0, -2.0, std::ldexp(1.0, -24)}));
    EXPECT_EQ((*r)[7].integer, (std::vector<std::int64_t>{-3}));
  }
}

TEST(ArrayFile, FortranOrderOfThreeAxes) {
  TempDir dir;
  // C-order values 0..23 of shape (2, 3, 4), laid out in Fortran order: element (i, j, k) at
  // i + 2 j + 6 k holds 12 i + 4 j + k.
  std::vector<double> fortran(24);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) fortran[i + 2 * j + 6 * k] = 12 * i + 4 * j + k;
  std::string data(reinterpret_cast<const char*>(fortran.data()), 24 * sizeof(double));
  auto r = read_zip(dir, zip_of({{"x.npy", npy("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3, 4), }", data)}}));
  ASSERT_TRUE(r) << r.error().message();
  for (int n = 0; n < 24; ++n) EXPECT_EQ((*r)[0].real[n], n);
}

TEST(ArrayFile, KeepsObjectComplexAndStructuredMembersAsUnreadablePlaceholders) {
  TempDir dir;
  const std::string d8 = raw<double>({1.0});
  auto r = read_zip(dir, zip_of({{"gender.npy", npy("{'descr': '|O', 'fortran_order': False, 'shape': (), }", "\x80\x04")},
                                 {"z.npy", npy("{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }", d8 + d8)},
                                 {"rec.npy", npy("{'descr': [('a', '<f8'), ('b', [('c', '<i4')])], "
                                                 "'fortran_order': False, 'shape': (1,), }", d8)},
                                 {"fine.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", d8)}}));
  ASSERT_TRUE(r) << r.error().message();
  ASSERT_EQ(r->size(), 4u);
  EXPECT_NE((*r)[0].unreadable.find("holds Python objects, which need pickle"), std::string::npos) << (*r)[0].unreadable;
  EXPECT_EQ((*r)[0].dtype, "|O");
  EXPECT_NE((*r)[1].unreadable.find("dtype '<c16' is not read"), std::string::npos) << (*r)[1].unreadable;
  EXPECT_NE((*r)[2].unreadable.find("structured dtype"), std::string::npos) << (*r)[2].unreadable;
  EXPECT_EQ((*r)[2].dtype, "[('a', '<f8'), ('b', [('c', '<i4')])]");
  EXPECT_EQ((*r)[2].shape, std::vector<std::size_t>{1});
  EXPECT_TRUE((*r)[3].unreadable.empty());
  EXPECT_EQ((*r)[3].real, std::vector<double>{1.0});
  // A placeholder cannot be written back.
  auto w = write_array_file(dir / "out.npz", *r);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message().find("array 'gender' was not read"), std::string::npos) << w.error().message();
  EXPECT_FALSE(std::filesystem::exists(dir / "out.npz"));
}

TEST(ArrayFile, RefusesItemSizeZeroAndLongHeaders) {
  TempDir dir;
  std::string msg = read_error(dir, zip_of({{"s.npy", npy("{'descr': '|S0', 'fortran_order': False, 'shape': "
                                                          "(4611686018427387904,), }", "")}}));
  EXPECT_NE(msg.find("in.npz: array 's': dtype '|S0' has elements of 0 bytes"), std::string::npos) << msg;
  msg = read_error(dir, zip_of({{"x.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }" +
                                                  std::string(70000, ' '), raw<double>({1.0}), 2)}}));
  EXPECT_NE(msg.find("in.npz: array 'x': its .npy header claims"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at most 65536"), std::string::npos) << msg;
}

TEST(ArrayFile, RefusesBadHeaders) {
  TempDir dir;
  const std::string d8 = raw<double>({1.0});
  for (const char* dict : {"{'descr': '<f8', 'fortran_order': False}",                        // no shape
                           "{'descr': '<f8', 'fortran_order': False, 'shape': (1), }",          // (1) is no tuple
                           "{'descr': '<f8', 'fortran_order': 0, 'shape': (1,), }",             // not a bool
                           "{'descr': '<f8', 'fortran_order': False, 'shape': (1,), 'x': 1}",   // extra key
                           "{'descr': '<f8', 'descr': '<f8', 'fortran_order': False, 'shape': (1,)}",
                           "{'descr': '<f8', 'fortran_order': False, 'shape': (-1,), }",
                           "{'descr': '<f8', 'fortran_order': False, 'shape': (1,), } x",
                           "{'descr': [('a', '<f8'), 'fortran_order': False, 'shape': (1,), }",  // unbalanced
                           "'descr': '<f8'"}) {
    const std::string msg = read_error(dir, zip_of({{"x.npy", npy(dict, d8)}}));
    EXPECT_NE(msg.find("in.npz: array 'x': "), std::string::npos) << dict << " -> " << msg;
  }
  EXPECT_NE(read_error(dir, zip_of({{"x.npy", std::string("\x93NUMPX\x01\x00\x00\x00", 10)}})).find("magic"), std::string::npos);
  EXPECT_NE(read_error(dir, zip_of({{"x.npy", npy("{}", "", 4)}})).find("version 4.0"), std::string::npos);
  EXPECT_NE(read_error(dir, zip_of({{"x.txt", "hello"}})).find("member 'x.txt' is not a NAME.npy"), std::string::npos);
}

TEST(ArrayFile, RefusesAShapeThatDoesNotFitTheData) {
  TempDir dir;
  const std::string d3 = raw<double>({1, 2, 3});
  std::string msg = read_error(dir, zip_of({{"x.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }", d3)}}));
  EXPECT_NE(msg.find("array 'x': shape (4,) of dtype '<f8' does not fit the member's 24 bytes"), std::string::npos) << msg;
  msg = read_error(dir, zip_of({{"x.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", d3)}}));
  EXPECT_NE(msg.find("array 'x': shape (2,) of dtype '<f8' does not fit the member's 24 bytes"), std::string::npos) << msg;
  // An element count that overflows: refused by arithmetic, nothing allocated.
  msg = read_error(dir, zip_of({{"x.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296), }", d3)}}));
  EXPECT_NE(msg.find("does not fit"), std::string::npos) << msg;
  msg = read_error(dir, zip_of({{"x.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2305843009213693952,), }", "")}}));
  EXPECT_NE(msg.find("does not fit"), std::string::npos) << msg;
  msg = read_error(dir, zip_of({{"x.npy", npy("{'descr': '<u8', 'fortran_order': False, 'shape': (1,), }", raw<std::uint64_t>({~0ull}))}}));
  EXPECT_NE(msg.find("larger than int64"), std::string::npos) << msg;
}

// Overwrites the uncompressed-size field of the first member's local header and central
// directory entry (both, so that they agree with each other and only lie about the data).
std::string with_claimed_size(std::string archive, std::uint32_t size) {
  const std::size_t local = archive.find("PK\x03\x04");
  const std::size_t central = archive.find("PK\x01\x02");
  EXPECT_NE(local, std::string::npos);
  EXPECT_NE(central, std::string::npos);
  std::memcpy(archive.data() + local + 22, &size, 4);
  std::memcpy(archive.data() + central + 24, &size, 4);
  return archive;
}

TEST(ArrayFile, RefusesZipBombsAndDirectoryLies) {
  TempDir dir;
  const std::string member = npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1000,), }", std::string(8000, '\0'));
  const std::string deflated = zip_of({{"x.npy", member}}, true);
  // A deflated member that claims far more than deflate can reach from its compressed bytes.
  std::string msg = read_error(dir, with_claimed_size(deflated, 900'000'000));
  EXPECT_NE(msg.find("array 'x': the zip directory claims 900000000 bytes"), std::string::npos) << msg;
  // Past the member limit.
  msg = read_error(dir, with_claimed_size(deflated, 0xF0000000u));
  EXPECT_NE(msg.find("skelpipe reads members of at most"), std::string::npos) << msg;
  // A stored member whose sizes disagree.
  msg = read_error(dir, with_claimed_size(zip_of({{"x.npy", member}}), 9000));
  EXPECT_NE(msg.find("in.npz: array 'x': the zip directory claims 9000 bytes from 8070"), std::string::npos) << msg;
  // A deflated member that claims a few bytes more than its stream holds.
  msg = read_error(dir, with_claimed_size(deflated, static_cast<std::uint32_t>(member.size() + 8)));
  EXPECT_NE(msg.find("in.npz: array 'x': "), std::string::npos) << msg;
  msg = read_error(dir, with_claimed_size(deflated, static_cast<std::uint32_t>(member.size() - 8)));
  EXPECT_NE(msg.find("in.npz: array 'x': "), std::string::npos) << msg;
}

TEST(ArrayFile, RefusesTruncatedAndNonZipFiles) {
  TempDir dir;
  ASSERT_TRUE(write_array_file(dir / "good.npz", sample_arrays()));
  const std::string good = file_bytes(dir / "good.npz");
  for (std::size_t cut : {std::size_t{10}, good.size() / 2, good.size() - 1}) {
    const std::string msg = read_error(dir, good.substr(0, good.size() - cut));
    EXPECT_EQ(msg.rfind((dir / "in.npz").string() + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find("zip"), std::string::npos) << msg;
  }
  EXPECT_NE(read_error(dir, "{\"format\": 1}").find("not a zip archive"), std::string::npos);
  EXPECT_NE(read_error(dir, "").find("not a zip archive"), std::string::npos);
  // Data damaged inside a stored member: the CRC check catches it.
  std::string damaged = good;
  const std::size_t pelvis = damaged.find(std::string("p\0\0\0e\0\0\0l\0\0\0", 12));  // UTF-32LE
  ASSERT_NE(pelvis, std::string::npos);
  damaged[pelvis] = 'P';
  EXPECT_NE(read_error(dir, damaged).find("array 'joint_names'"), std::string::npos);
}

TEST(ArrayFile, UnknownExtensionIsAnErrorNamingTheKnownOnes) {
  TempDir dir;
  for (const char* name : {"a.npy", "a.txt", "noext"}) {
    auto r = read_array_file(dir / name);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message().find(name), std::string::npos) << r.error().message();
    EXPECT_NE(r.error().message().find(".npz (numpy) and .json"), std::string::npos) << r.error().message();
    EXPECT_FALSE(write_array_file(dir / name, sample_arrays()));
  }
  EXPECT_TRUE(dir.names().empty());
}

TEST(ArrayFile, AFailedWriteLeavesNothingAndKeepsTheOldFile) {
  TempDir dir;
  write_bytes(dir / "old.json", "previous");
  write_bytes(dir / "old.npz", "previous");
  const std::vector<std::vector<NamedArray>> refused = {
      {real_array("x", {1}, {std::nan("")})},                                       // JSON only
      {real_array("x", {1}, {1.0}), real_array("x", {1}, {2.0})},                   // twice
      {real_array("", {1}, {1.0})},
      {real_array("a/b", {1}, {1.0})},
      {text_array("t", {1}, {"\xC3"})},                                             // bad UTF-8
  };
  for (std::size_t i = 0; i < refused.size(); ++i) {
    EXPECT_FALSE(write_array_file(dir / "old.json", refused[i])) << i;
    if (i > 0) {
      EXPECT_FALSE(write_array_file(dir / "old.npz", refused[i])) << i;
    }
  }
  NamedArray wrong_size = real_array("x", {1}, {1.0});
  wrong_size.shape = {2};
  auto s = write_array_file(dir / "old.npz", std::vector<NamedArray>{wrong_size});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message().find("array 'x': 1 elements for a shape that holds 2"), std::string::npos);
  s = write_array_file(dir / "old.json", refused[0]);
  EXPECT_NE(s.error().message().find("array 'x': element 0 is nan"), std::string::npos) << s.error().message();
  EXPECT_FALSE(write_array_file(dir / "missing" / "a.npz", sample_arrays()));
  EXPECT_EQ(file_bytes(dir / "old.json"), "previous");
  EXPECT_EQ(file_bytes(dir / "old.npz"), "previous");
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"old.json", "old.npz"}));
  // NaN is a value the .npz holds.
  EXPECT_TRUE(write_array_file(dir / "nan.npz", refused[0]));
}

TEST(ArrayFile, RefusesBadJson) {
  TempDir dir;
  auto error_of = [&](const std::string& text) {
    write_bytes(dir / "in.json", text);
    auto r = read_array_file(dir / "in.json");
    return r ? std::string("(read succeeded)") : r.error().message();
  };
  const std::string head = "{\"format\": \"skelpipe-arrays/1\", \"arrays\": {\"x\": ";
  EXPECT_NE(error_of("{\"format\": \"other\", \"arrays\": {}}").find("expected \"skelpipe-arrays/1\""), std::string::npos);
  EXPECT_NE(error_of(head + "{\"dtype\": \"<f8\", \"shape\": [2], \"data\": [1]}}}").find("array 'x': \"data\" has 1 elements"),
            std::string::npos);
  EXPECT_NE(error_of(head + "{\"dtype\": \"<i8\", \"shape\": [1], \"data\": [1.5]}}}").find("not an integer"), std::string::npos);
  EXPECT_NE(error_of(head + "{\"dtype\": \"<U3\", \"shape\": [], \"data\": [1]}}}").find("not a string"), std::string::npos);
  EXPECT_NE(error_of(head + "{\"dtype\": \"|O\", \"shape\": [], \"data\": [1]}}}").find("Python objects"), std::string::npos);
  EXPECT_NE(error_of(head + "{\"dtype\": \"<f8\", \"shape\": [-1], \"data\": []}}}").find("non-negative"), std::string::npos);
  EXPECT_NE(error_of(std::string(500, '[')).find("nested"), std::string::npos);
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  // The integer and bool forms read.
  write_bytes(dir / "ok.json", head + "{\"dtype\": \"|b1\", \"shape\": [2], \"data\": [true, 0]}}}");
  auto r = read_array_file(dir / "ok.json");
  ASSERT_TRUE(r) << r.error().message();
  EXPECT_EQ((*r)[0].integer, (std::vector<std::int64_t>{1, 0}));
}

}  // namespace
}  // namespace skelpipe::io
