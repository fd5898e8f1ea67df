// The one accessor decoder (src/io/accessor.h): matrix column padding exactly as glTF 2.0
// 3.6.2.4 has it (each column of a byte MAT2/MAT3 or short MAT3 starts on a 4-byte boundary, the
// last element needs no padding after its last column), written back by the writer as read, and
// buffers whose data the file does not hold.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/accessor.h"
#include "io/source_document.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/io/gltf_writer.h"

#include "support/gltf_builder.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;
using skelpipe::testing::TempDir;
using skelpipe::testing::glb_bytes;
using skelpipe::testing::with_data_uri;
using skelpipe::testing::write_bytes;

// A matrix accessor laid out by hand: `count` elements of `rows` x `rows` components of
// `size` bytes (1 or 2), each column padded to 4 bytes, the last element cut after its last
// column's data; component k of element e holds 10 * e + k + 1. `view_bytes` is the bufferView's
// byteLength, `minimal` the fewest bytes the spec allows.
struct PaddedMatrices {
  int rows = 2, size = 1, count = 2;
  std::vector<unsigned char> bin;
  std::size_t minimal = 0;
  std::vector<double> expected;

  PaddedMatrices(int rows_, int size_, int count_) : rows(rows_), size(size_), count(count_) {
    const std::size_t column = (static_cast<std::size_t>(rows * size) + 3) & ~std::size_t{3};
    const std::size_t stride = column * static_cast<std::size_t>(rows);
    minimal = stride * static_cast<std::size_t>(count - 1) + column * static_cast<std::size_t>(rows - 1) +
              static_cast<std::size_t>(rows * size);
    bin.assign(stride * static_cast<std::size_t>(count), 0xEE);  // padding bytes are not zero
    for (int e = 0; e < count; ++e)
      for (int c = 0; c < rows; ++c)
        for (int r = 0; r < rows; ++r) {
          const int value = 10 * e + c * rows + r + 1;
          unsigned char* at = bin.data() + static_cast<std::size_t>(e) * stride +
                              static_cast<std::size_t>(c) * column + static_cast<std::size_t>(r * size);
          const auto v16 = static_cast<std::uint16_t>(value);
          std::memcpy(at, &v16, static_cast<std::size_t>(size));  // little-endian
          expected.push_back(value);
        }
  }

  // The document with its bufferView `view_bytes` long (the buffer holds all of `bin`).
  json doc(std::size_t view_bytes) const {
    const char* type = rows == 2 ? "MAT2" : "MAT3";
    return {{"asset", {{"version", "2.0"}}},
            {"buffers", {{{"byteLength", bin.size()}}}},
            {"bufferViews", {{{"buffer", 0}, {"byteLength", view_bytes}}}},
            {"accessors",
             {{{"bufferView", 0}, {"componentType", size == 1 ? 5121 : 5123}, {"count", count}, {"type", type}}}}};
  }
};

std::filesystem::path write_gltf_file(const std::filesystem::path& file, const json& doc,
                                      const std::vector<unsigned char>& bin) {
  write_bytes(file, file.extension() == ".glb" ? glb_bytes(doc, bin) : with_data_uri(doc, bin).dump());
  return file;
}

TEST(AccessorLayout, MatrixElementsSpanPaddedColumnsButNotTheLastColumnsPadding) {
  EXPECT_EQ(element_size(TINYGLTF_TYPE_MAT2, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE), 6u);
  EXPECT_EQ(packed_stride(TINYGLTF_TYPE_MAT2, TINYGLTF_COMPONENT_TYPE_BYTE), 8u);
  EXPECT_EQ(element_size(TINYGLTF_TYPE_MAT3, TINYGLTF_COMPONENT_TYPE_BYTE), 11u);
  EXPECT_EQ(packed_stride(TINYGLTF_TYPE_MAT3, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE), 12u);
  EXPECT_EQ(element_size(TINYGLTF_TYPE_MAT3, TINYGLTF_COMPONENT_TYPE_SHORT), 22u);
  EXPECT_EQ(packed_stride(TINYGLTF_TYPE_MAT3, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT), 24u);
  // No padding where columns are 4-byte multiples already.
  EXPECT_EQ(element_size(TINYGLTF_TYPE_MAT2, TINYGLTF_COMPONENT_TYPE_SHORT), 8u);
  EXPECT_EQ(element_size(TINYGLTF_TYPE_MAT4, TINYGLTF_COMPONENT_TYPE_BYTE), 16u);
  EXPECT_EQ(element_size(TINYGLTF_TYPE_MAT4, TINYGLTF_COMPONENT_TYPE_FLOAT), 64u);
  EXPECT_EQ(element_size(TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE), 3u);
}

TEST(AccessorLayout, ReadsPaddedMatricesFromTheFewestBytesAndRefusesOneLess) {
  struct Case { int rows, size; std::size_t minimal; };
  // MAT2 of bytes: 8 + 6; MAT3 of bytes: 12 + 11; MAT3 of shorts: 24 + 22.
  for (const Case& c : {Case{2, 1, 14}, Case{3, 1, 23}, Case{3, 2, 46}}) {
    SCOPED_TRACE("MAT" + std::to_string(c.rows) + " of " + std::to_string(c.size) + "-byte components");
    const PaddedMatrices m(c.rows, c.size, 2);
    ASSERT_EQ(m.minimal, c.minimal);
    TempDir dir;
    std::vector<std::string> warnings;
    auto doc = open_document(write_gltf_file(dir.path() / "exact.gltf", m.doc(m.minimal), m.bin), warnings);
    ASSERT_TRUE(doc.has_value()) << doc.error().message();
    auto values = read_accessor(**doc, 0, "test");
    ASSERT_TRUE(values.has_value()) << values.error().message();
    EXPECT_EQ(values->values, m.expected);

    auto short_by_one = open_document(write_gltf_file(dir.path() / "short.gltf", m.doc(m.minimal - 1), m.bin), warnings);
    ASSERT_FALSE(short_by_one.has_value());
    EXPECT_EQ(short_by_one.error().code(), "ACCESSOR_TOO_LONG") << short_by_one.error().message();
    EXPECT_NE(short_by_one.error().message().find("accessors[0]"), std::string::npos)
        << short_by_one.error().message();
  }
}

TEST(AccessorLayout, AWriteReadRoundTripKeepsPaddedMatrices) {
  // MAT2 of bytes and MAT3 of shorts in one buffer, each view exactly as long as the spec needs;
  // the writer copies them into its own buffer, which must keep every column where it was.
  const PaddedMatrices mat2(2, 1, 3), mat3(3, 2, 2);
  std::vector<unsigned char> bin = mat2.bin;
  bin.resize((bin.size() + 3) & ~std::size_t{3}, 0);
  const std::size_t second = bin.size();
  bin.insert(bin.end(), mat3.bin.begin(), mat3.bin.end());
  json doc = mat2.doc(mat2.minimal);
  doc["buffers"][0]["byteLength"] = bin.size();
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", second}, {"byteLength", mat3.minimal}});
  doc["accessors"].push_back(mat3.doc(mat3.minimal)["accessors"][0]);
  doc["accessors"][1]["bufferView"] = 1;
  for (const char* out_name : {"out.gltf", "out.glb"}) {
    SCOPED_TRACE(out_name);
    TempDir dir;
    auto asset = read_gltf(write_gltf_file(dir.path() / "in.gltf", doc, bin));
    ASSERT_TRUE(asset.has_value()) << asset.error().message();
    auto written = write_gltf(*asset, dir.path() / out_name);
    ASSERT_TRUE(written.has_value()) << written.error().message();
    std::vector<std::string> warnings;
    auto back = open_document(dir.path() / out_name, warnings);
    ASSERT_TRUE(back.has_value()) << back.error().message();
    auto a = read_accessor(**back, 0, "MAT2");
    auto b = read_accessor(**back, 1, "MAT3");
    ASSERT_TRUE(a.has_value()) << a.error().message();
    ASSERT_TRUE(b.has_value()) << b.error().message();
    EXPECT_EQ(a->values, mat2.expected);
    EXPECT_EQ(b->values, mat3.expected);
    const json& views = (*back)->json["bufferViews"];
    EXPECT_EQ(views[0]["byteLength"], mat2.minimal);
    EXPECT_EQ(views[1]["byteLength"], mat3.minimal);
    for (const json& v : views) EXPECT_EQ(v.value("byteOffset", 0) % 4, 0) << v.dump();
  }
}

// A .gltf whose buffer has no uri: its data is unknown (not zeros). Key times at accessor 0.
json unknown_buffer_doc() {
  return {{"asset", {{"version", "2.0"}}},
          {"nodes", {{{"name", "n"}}}},
          {"buffers", {{{"byteLength", 8}}}},
          {"bufferViews", {{{"buffer", 0}, {"byteLength", 8}}}},
          {"accessors",
           {{{"bufferView", 0}, {"componentType", 5126}, {"count", 2}, {"type", "SCALAR"}},
            {{"componentType", 5126}, {"count", 2}, {"type", "VEC3"}}}},
          {"animations",
           {{{"samplers", {{{"input", 0}, {"output", 1}}}},
             {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}}}}}};
}

TEST(AccessorData, ABufferWithoutUriIsReadForStructureAndRefusedOnlyWhereItsDataIsNeeded) {
  TempDir dir;
  const auto file = dir.path() / "unknown.gltf";
  write_bytes(file, unknown_buffer_doc().dump());
  std::vector<std::string> warnings;
  auto doc = open_document(file, warnings);
  ASSERT_TRUE(doc.has_value()) << doc.error().message();
  EXPECT_TRUE(check_accessor_bounds(**doc, 0));
  EXPECT_FALSE(has_stored_data(**doc, 0));
  EXPECT_FALSE(has_stored_data(**doc, 1)) << "no bufferView: zeros, not stored";
  auto times = read_accessor(**doc, 0, "animations[0].samplers[0].input");
  ASSERT_FALSE(times.has_value());
  EXPECT_EQ(times.error().code(), kDataUnknown);
  for (const char* part : {"animations[0].samplers[0].input", "accessors[0]", "buffers[0]"})
    EXPECT_NE(times.error().message().find(part), std::string::npos) << times.error().message();
  auto zeros = read_accessor(**doc, 1, "output");
  ASSERT_TRUE(zeros.has_value()) << zeros.error().message();
  EXPECT_EQ(zeros->values, std::vector<double>(6, 0.0));

  // The Scene needs the key times: the reader refuses, naming the accessor and the buffer.
  auto asset = read_gltf(file);
  ASSERT_FALSE(asset.has_value());
  for (const char* part : {"accessors[0]", "buffers[0]", "no uri"})
    EXPECT_NE(asset.error().message().find(part), std::string::npos) << asset.error().message();

  // Without the animation nothing needs the data: the file reads.
  json still = unknown_buffer_doc();
  still.erase("animations");
  write_bytes(file, still.dump());
  auto read = read_gltf(file);
  EXPECT_TRUE(read.has_value()) << read.error().message();
}

// Zeros (no bufferView) are not backed by bytes: their decoded values are capped by the bytes of
// data the file holds (64 Ki values at least), so a lying count cannot make the reader allocate
// a hundred times the file: 4,096 MAT4 (65,536 values) read, 4,097 are refused before any
// allocation.
TEST(AccessorData, ZerosAreCappedByTheFilesData) {
  TempDir dir;
  const auto file = dir.path() / "zeros.gltf";
  for (int count : {4096, 4097}) {
    SCOPED_TRACE(count);
    json doc = {{"asset", {{"version", "2.0"}}},
                {"buffers", {{{"byteLength", 8}, {"uri", "data:application/octet-stream;base64,AAAAAAAAAAA="}}}},
                {"accessors", {{{"componentType", 5126}, {"count", count}, {"type", "MAT4"}}}}};
    write_bytes(file, doc.dump());
    std::vector<std::string> warnings;
    auto opened = open_document(file, warnings);
    ASSERT_TRUE(opened.has_value()) << opened.error().message();
    auto values = read_accessor(**opened, 0, "accessors[0]");
    if (count == 4096) {
      ASSERT_TRUE(values.has_value()) << values.error().message();
      EXPECT_EQ(values->values.size(), 65536u);
    } else {
      ASSERT_FALSE(values.has_value());
      EXPECT_NE(values.error().message().find("65552 values, no bufferView"), std::string::npos)
          << values.error().message();
    }
  }
}

TEST(AccessorData, ABufferViewPastADataLessBufferIsStillOutOfBounds) {
  TempDir dir;
  json doc = unknown_buffer_doc();
  doc["bufferViews"][0]["byteLength"] = 12;  // the buffer declares 8
  const auto file = dir.path() / "long.gltf";
  write_bytes(file, doc.dump());
  std::vector<std::string> warnings;
  auto opened = open_document(file, warnings);
  ASSERT_FALSE(opened.has_value());
  EXPECT_EQ(opened.error().code(), "BUFFER_VIEW_TOO_LONG") << opened.error().message();
}

TEST(AccessorData, ReadsIntegersWrittenWithAFraction) {
  // JSON does not tell 1.0 from 1 (json/integer_written_as_float.gltf of the Khronos suite).
  const float times[] = {0.0f, 1.0f};
  std::vector<unsigned char> bin(sizeof times);
  std::memcpy(bin.data(), times, sizeof times);
  const std::string text =
      R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 8.0}],
          "bufferViews": [{"buffer": 0.0, "byteLength": 8e0}],
          "accessors": [{"bufferView": 0.0, "componentType": 5126.0, "count": 2.0, "type": "SCALAR",
                         "extras": {"kept": 1.0}}]})";
  TempDir dir;
  const auto file = write_gltf_file(dir.path() / "floats.gltf", json::parse(text), bin);
  std::vector<std::string> warnings;
  auto doc = open_document(file, warnings);
  ASSERT_TRUE(doc.has_value()) << doc.error().message();
  auto values = read_accessor(**doc, 0, "times");
  ASSERT_TRUE(values.has_value()) << values.error().message();
  EXPECT_EQ(values->values, (std::vector<double>{0.0, 1.0}));
  EXPECT_TRUE((*doc)->json["accessors"][0]["count"].is_number_integer());
  EXPECT_TRUE((*doc)->json["accessors"][0]["extras"]["kept"].is_number_float()) << "extras as written";
}

}  // namespace
}  // namespace skelpipe::io
