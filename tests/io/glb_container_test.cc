// The GLB container rules (glTF 2.0 section 4.4), one test per rule: each builds a valid GLB and
// breaks that one rule, and the error carries the Khronos glTF-Validator's code for it.
#include "io/glb_container.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace skelpipe::io {
namespace {

constexpr std::uint32_t kUnknown = 0x4B4E5500;  // "\0UNK": a chunk type no spec defines

struct Chunk {
  std::uint32_t type;
  std::string data;
  std::uint32_t length;  // as written in the chunk header
};

Chunk chunk(std::uint32_t type, std::string data) {
  const auto length = static_cast<std::uint32_t>(data.size());
  return {type, std::move(data), length};
}

const std::string kJson = R"({"asset":{"version":"2.0"}})" + std::string(1, ' ');  // 28 bytes

// A GLB of `chunks`; the header's length is the real one unless `declared` is given.
std::vector<unsigned char> glb(const std::vector<Chunk>& chunks, std::int64_t declared = -1) {
  std::vector<unsigned char> out;
  auto put = [&out](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
  };
  put(kGlbMagic);
  put(2);
  put(0);  // patched below
  for (const Chunk& c : chunks) {
    put(c.length);
    put(c.type);
    out.insert(out.end(), c.data.begin(), c.data.end());
  }
  const auto length = static_cast<std::uint32_t>(declared >= 0 ? declared : static_cast<std::int64_t>(out.size()));
  for (int i = 0; i < 4; ++i) out[8 + i] = static_cast<unsigned char>(length >> (8 * i));
  return out;
}

std::string code_of(const std::vector<unsigned char>& bytes, bool named_glb = true) {
  auto c = parse_container(bytes, named_glb);
  return c ? std::string("ok") : c.error().code();
}

std::string message_of(const std::vector<unsigned char>& bytes) {
  auto c = parse_container(bytes, true);
  return c ? std::string("ok") : c.error().message();
}

TEST(GlbContainer, ReadsJsonAndBinChunksInPlace) {
  const auto bytes = glb({chunk(kChunkJson, kJson), chunk(kChunkBin, std::string(8, '\x7f'))});
  auto c = parse_container(bytes, true);
  ASSERT_TRUE(c) << c.error().message();
  EXPECT_TRUE(c->binary);
  EXPECT_EQ(c->json_text, kJson);
  EXPECT_TRUE(c->has_bin);
  EXPECT_EQ(c->bin_size, 8u);
  EXPECT_EQ(c->bin, bytes.data() + 12 + 8 + kJson.size() + 8);
  EXPECT_EQ(c->extra_bytes, 0u);
}

TEST(GlbContainer, ReadsJsonTextWholeWhenNotAGlb) {
  const std::string text = R"({"asset":{"version":"2.0"}})";
  const std::vector<unsigned char> bytes(text.begin(), text.end());
  auto c = parse_container(bytes, false);
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->binary);
  EXPECT_EQ(c->json_text, text);
}

TEST(GlbContainer, ReadsAGlbByItsMagicWhateverItsName) {
  const auto bytes = glb({chunk(kChunkJson, kJson)});  // json_text is a view into these bytes
  auto c = parse_container(bytes, false);
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->binary);
  EXPECT_EQ(c->json_text, kJson);
  EXPECT_FALSE(c->has_bin);
}

TEST(GlbContainer, RefusesAnEmptyOrShortFileNamedGlb) {
  EXPECT_EQ(code_of({}), "GLB_UNEXPECTED_END_OF_HEADER");
  EXPECT_EQ(code_of({0}), "GLB_UNEXPECTED_END_OF_HEADER");
  auto bytes = glb({chunk(kChunkJson, kJson)});
  bytes.resize(11);
  EXPECT_EQ(code_of(bytes), "GLB_UNEXPECTED_END_OF_HEADER");
}

TEST(GlbContainer, RefusesAWrongMagicInAFileNamedGlb) {
  EXPECT_EQ(code_of(std::vector<unsigned char>(12, 0)), "GLB_INVALID_MAGIC");
  const std::string text = R"({"asset":{"version":"2.0"}})";
  EXPECT_EQ(code_of(std::vector<unsigned char>(text.begin(), text.end())), "GLB_INVALID_MAGIC");
}

TEST(GlbContainer, RefusesAVersionOtherThan2) {
  auto bytes = glb({chunk(kChunkJson, kJson)});
  bytes[4] = 1;
  EXPECT_EQ(code_of(bytes), "GLB_INVALID_VERSION");
  EXPECT_NE(message_of(bytes).find("version 1, expected 2"), std::string::npos) << message_of(bytes);
}

TEST(GlbContainer, RefusesADeclaredLengthWithNoRoomForAChunk) {
  EXPECT_EQ(code_of(glb({})), "GLB_LENGTH_TOO_SMALL");                         // exactly the header
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson)}, 0)), "GLB_LENGTH_TOO_SMALL");
}

TEST(GlbContainer, RefusesAFileEndingBeforeTheDeclaredLength) {
  const auto bytes = glb({chunk(kChunkJson, kJson)});
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson)}, static_cast<std::int64_t>(bytes.size()) + 1)),
            "GLB_LENGTH_MISMATCH");
}

TEST(GlbContainer, RefusesAFileEndingInsideAChunkHeader) {
  auto bytes = glb({chunk(kChunkJson, kJson), chunk(kChunkBin, "abcd")});
  bytes.resize(12 + 8 + kJson.size() + 5);
  EXPECT_EQ(code_of(bytes), "GLB_UNEXPECTED_END_OF_CHUNK_HEADER");
  EXPECT_NE(message_of(bytes).find("GLB chunk 1"), std::string::npos) << message_of(bytes);
  bytes.resize(13);
  EXPECT_EQ(code_of(bytes), "GLB_UNEXPECTED_END_OF_CHUNK_HEADER");
}

TEST(GlbContainer, RefusesAFileEndingInsideAChunksData) {
  auto bytes = glb({chunk(kChunkJson, kJson), chunk(kChunkBin, "abcdefgh")});
  bytes.pop_back();
  EXPECT_EQ(code_of(bytes), "GLB_UNEXPECTED_END_OF_CHUNK_DATA");
  bytes.resize(30);
  EXPECT_EQ(code_of(bytes), "GLB_UNEXPECTED_END_OF_CHUNK_DATA");
}

TEST(GlbContainer, RefusesAChunkLengthNotAMultipleOf4) {
  Chunk json = chunk(kChunkJson, kJson.substr(0, 27));
  EXPECT_EQ(code_of(glb({json})), "GLB_CHUNK_LENGTH_UNALIGNED");
  Chunk bin = chunk(kChunkBin, "abcdefgh");
  bin.length = 6;  // the data is still 8 bytes, as a writer that pads but forgets the length
  const auto bytes = glb({chunk(kChunkJson, kJson), bin});
  EXPECT_EQ(code_of(bytes), "GLB_CHUNK_LENGTH_UNALIGNED");
  EXPECT_NE(message_of(bytes).find("GLB chunk 1 (BIN): length 6 is not a multiple of 4"), std::string::npos)
      << message_of(bytes);
}

TEST(GlbContainer, RefusesAChunkPastTheDeclaredLength) {
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson)}, 13)), "GLB_CHUNK_TOO_BIG");
  Chunk bin = chunk(kChunkBin, "abcd");
  bin.length = 0xFFFFFFFC;
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson), bin})), "GLB_CHUNK_TOO_BIG");
}

TEST(GlbContainer, RefusesAFirstChunkThatIsNotJson) {
  EXPECT_EQ(code_of(glb({chunk(kChunkBin, "abcd")})), "GLB_UNEXPECTED_FIRST_CHUNK");
  EXPECT_EQ(code_of(glb({chunk(kUnknown, "abcd"), chunk(kChunkJson, kJson)})), "GLB_UNEXPECTED_FIRST_CHUNK");
  EXPECT_EQ(code_of(glb({chunk(0, "")})), "GLB_UNEXPECTED_FIRST_CHUNK");
}

TEST(GlbContainer, RefusesAnEmptyJsonChunk) {
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, "")})), "GLB_EMPTY_CHUNK");
}

TEST(GlbContainer, RefusesASecondJsonOrBinChunk) {
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson), chunk(kChunkJson, kJson)})), "GLB_DUPLICATE_CHUNK");
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson), chunk(kChunkBin, "abcd"), chunk(kChunkBin, "abcd")})),
            "GLB_DUPLICATE_CHUNK");
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson), chunk(kChunkBin, "abcd"), chunk(kUnknown, "abcd"),
                         chunk(kChunkJson, kJson)})),
            "GLB_DUPLICATE_CHUNK");
}

TEST(GlbContainer, RefusesABinChunkThatIsNotTheSecond) {
  EXPECT_EQ(code_of(glb({chunk(kChunkJson, kJson), chunk(kUnknown, "abcd"), chunk(kChunkBin, "abcd")})),
            "GLB_UNEXPECTED_BIN_CHUNK");
}

TEST(GlbContainer, SkipsChunksOfUnknownTypeAfterTheJson) {
  auto c = parse_container(glb({chunk(kChunkJson, kJson), chunk(kChunkBin, "abcd"), chunk(kUnknown, "wxyz")}), true);
  ASSERT_TRUE(c) << c.error().message();
  EXPECT_EQ(c->bin_size, 4u);
  auto without_bin = parse_container(glb({chunk(kChunkJson, kJson), chunk(kUnknown, "wxyz")}), true);
  ASSERT_TRUE(without_bin) << without_bin.error().message();
  EXPECT_FALSE(without_bin->has_bin);
}

TEST(GlbContainer, AcceptsAnEmptyBinChunk) {
  auto c = parse_container(glb({chunk(kChunkJson, kJson), chunk(kChunkBin, "")}), true);
  ASSERT_TRUE(c) << c.error().message();
  EXPECT_TRUE(c->has_bin);
  EXPECT_EQ(c->bin_size, 0u);
}

TEST(GlbContainer, CountsBytesAfterTheDeclaredLength) {
  auto bytes = glb({chunk(kChunkJson, kJson)});
  bytes.push_back(0);
  auto c = parse_container(bytes, true);
  ASSERT_TRUE(c) << c.error().message();
  EXPECT_EQ(c->extra_bytes, 1u);
  EXPECT_EQ(c->json_text, kJson);
}

}  // namespace
}  // namespace skelpipe::io
