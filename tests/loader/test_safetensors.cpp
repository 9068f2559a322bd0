// SPDX-License-Identifier: Apache-2.0
// The strict safetensors reader: every file rule of docs/checkpoint-format.md (one malformed file each, from
// tools/make_malformed.py), exact values of the valid files, the writer, MappedFile, and cheap fuzzing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io/mapped_file.h"
#include "io/safetensors.h"
#include "rarm/error.h"

namespace rarm::io {
namespace {

const std::string kMalformedDir = std::string(RARM_TEST_DATA_DIR) + "/malformed";

std::string malformed_path(const std::string& file) { return kMalformedDir + "/" + file; }

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << "cannot read " << path;
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

uint32_t f32_bits(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

std::vector<uint8_t> f32_bytes(std::initializer_list<float> values) {
  std::vector<uint8_t> bytes(values.size() * 4);
  std::memcpy(bytes.data(), std::data(values), bytes.size());
  return bytes;
}

// Opening `file` (in both map and read modes) must throw rarm::Error with `code`, and the message must name
// the file and contain every phrase (the rule, and the tensor where one is involved).
void expect_rejected(const std::string& file, std::initializer_list<std::string> phrases,
                     ErrorCode code = ErrorCode::kFormat) {
  const std::string path = malformed_path(file);
  for (const MapMode mode : {MapMode::kMap, MapMode::kRead}) {
    SCOPED_TRACE(mode == MapMode::kMap ? "kMap" : "kRead");
    try {
      SafetensorsFile::open(path, mode);
      ADD_FAILURE() << path << " opened without an error";
    } catch (const Error& error) {
      const std::string message = error.what();
      EXPECT_EQ(error.code(), code) << message;
      EXPECT_NE(message.find(file), std::string::npos) << "message does not name the file: " << message;
      for (const std::string& phrase : phrases) {
        EXPECT_NE(message.find(phrase), std::string::npos) << "no \"" << phrase << "\" in: " << message;
      }
    }
  }
}

// ---- one test per malformed file ----

TEST(SafetensorsRules, EmptyFile) { expect_rejected("empty_file.safetensors", {"0 bytes, shorter than the 8-byte"}); }
TEST(SafetensorsRules, FileTooShort) {
  expect_rejected("file_too_short.safetensors", {"5 bytes, shorter than the 8-byte header length"});
}
TEST(SafetensorsRules, HeaderTooSmall) {
  expect_rejected("header_too_small.safetensors", {"header length 1 is less than 2"});
}
TEST(SafetensorsRules, HeaderTooLarge) {
  expect_rejected("header_too_large.safetensors", {"header length 100000001 exceeds the limit of 100000000"});
}
TEST(SafetensorsRules, HeaderPastEof) {
  expect_rejected("header_past_eof.safetensors", {"header length 64 runs past the end of the file (16 bytes)"});
}
TEST(SafetensorsRules, NotUtf8) { expect_rejected("not_utf8.safetensors", {"header is not valid UTF-8"}); }
TEST(SafetensorsRules, InvalidJson) { expect_rejected("invalid_json.safetensors", {"header is not valid JSON"}); }
TEST(SafetensorsRules, HeaderNotObject) {
  expect_rejected("header_not_object.safetensors", {"header is not a JSON object but an array"});
}
TEST(SafetensorsRules, BadFirstByte) {
  expect_rejected("bad_first_byte_space.safetensors", {"header must start with '{' but its first byte is 0x20"});
}
TEST(SafetensorsRules, TrailingGarbageInHeader) {
  expect_rejected("trailing_garbage_in_header.safetensors", {"bytes after the JSON object other than padding"});
}
TEST(SafetensorsRules, TrailingNewlineInHeader) {
  expect_rejected("trailing_newline_in_header.safetensors", {"bytes after the JSON object other than padding"});
}
TEST(SafetensorsRules, DuplicateName) { expect_rejected("duplicate_name.safetensors", {"duplicate tensor name 'a'"}); }
TEST(SafetensorsRules, DuplicateKeyInEntry) {
  expect_rejected("duplicate_key_in_entry.safetensors", {"tensor 'a': duplicate key 'dtype'"});
}
TEST(SafetensorsRules, EntryNotObject) {
  expect_rejected("entry_not_object.safetensors", {"tensor 'a': entry is 5, not an object"});
}
TEST(SafetensorsRules, MissingKey) {
  expect_rejected("missing_key.safetensors", {"tensor 'a': missing key 'data_offsets'"});
}
TEST(SafetensorsRules, ExtraKey) { expect_rejected("extra_key.safetensors", {"tensor 'a': unexpected key 'offset'"}); }
TEST(SafetensorsRules, DtypeNotString) {
  expect_rejected("dtype_not_string.safetensors", {"tensor 'a': dtype is 4, not a string"});
}
TEST(SafetensorsRules, UnknownDtype) {
  expect_rejected("unknown_dtype.safetensors", {"tensor 'a': unknown dtype 'F128'"});
}
TEST(SafetensorsRules, ShapeNotArray) {
  expect_rejected("shape_not_array.safetensors", {"tensor 'a': shape is \"4\", not an array"});
}
TEST(SafetensorsRules, NegativeDim) {
  expect_rejected("negative_dim.safetensors", {"tensor 'a': dimension 0 is -4, not a non-negative integer"});
}
TEST(SafetensorsRules, FloatDim) {
  expect_rejected("float_dim.safetensors", {"tensor 'a': dimension 0 is 4.0, not a non-negative integer"});
}
TEST(SafetensorsRules, StringDim) {
  expect_rejected("string_dim.safetensors", {"tensor 'a': dimension 0 is \"4\", not a non-negative integer"});
}
TEST(SafetensorsRules, DimTooLarge) {
  expect_rejected("dim_too_large.safetensors", {"tensor 'a': dimension 0 is 9223372036854775808, larger than"});
}
TEST(SafetensorsRules, RankTooHigh) {
  expect_rejected("rank_too_high.safetensors", {"tensor 'a': rank 9 exceeds the maximum of 8"});
}
TEST(SafetensorsRules, ShapeOverflow) {
  expect_rejected("shape_overflow.safetensors",
                  {"tensor 'a': element count of shape [4294967296, 4294967296] overflows"});
}
TEST(SafetensorsRules, ByteSizeOverflow) {
  expect_rejected("byte_size_overflow.safetensors",
                  {"tensor 'a': byte size of dtype F64 shape [2305843009213693952] overflows"});
}
TEST(SafetensorsRules, OffsetsNotTwo) {
  expect_rejected("offsets_not_two.safetensors",
                  {"tensor 'a': data_offsets must be [begin, end], not an array of 3 elements"});
}
TEST(SafetensorsRules, OffsetsNegative) {
  expect_rejected("offsets_negative.safetensors",
                  {"tensor 'a': data_offsets[0] is -16, not a non-negative integer"});
}
TEST(SafetensorsRules, OffsetsReversed) {
  expect_rejected("offsets_reversed.safetensors", {"tensor 'a': data_offsets [16, 0]: begin is after end"});
}
TEST(SafetensorsRules, SizeMismatch) {
  expect_rejected("size_mismatch.safetensors",
                  {"tensor 'a': data_offsets span 12 bytes but dtype F32 shape [2, 2] needs 16"});
}
TEST(SafetensorsRules, OffsetsHole) {
  expect_rejected("offsets_hole.safetensors",
                  {"tensor 'b'", "leave a hole: bytes [4, 8) of the data section belong to no tensor"});
}
TEST(SafetensorsRules, OffsetsNotFromZero) {
  expect_rejected("offsets_not_from_zero.safetensors",
                  {"tensor 'a'", "leave a hole: bytes [0, 4) of the data section belong to no tensor"});
}
TEST(SafetensorsRules, OffsetsOverlap) {
  expect_rejected("offsets_overlap.safetensors",
                  {"tensor 'b': data_offsets [4, 12] overlap tensor 'a' at [0, 8]"});
}
TEST(SafetensorsRules, OffsetsEmptyInside) {
  expect_rejected("offsets_empty_inside.safetensors",
                  {"tensor 'b': data_offsets [4, 4] overlap tensor 'a' at [0, 8]"});
}
TEST(SafetensorsRules, DataShort) {
  expect_rejected("data_short.safetensors", {"data section has 8 bytes but tensors cover 16"});
}
TEST(SafetensorsRules, DataTrailing) {
  expect_rejected("data_trailing.safetensors", {"data section has 8 bytes but tensors cover 4"});
}
TEST(SafetensorsRules, MetadataNotObject) {
  expect_rejected("metadata_not_object.safetensors", {"__metadata__ must be an object of strings, not an array"});
}
TEST(SafetensorsRules, MetadataNotString) {
  expect_rejected("metadata_not_string.safetensors", {"__metadata__: value of 'k' is 1, not a string"});
}

TEST(SafetensorsRules, MissingFileIsIoError) {
  expect_rejected("no_such_file.safetensors", {"cannot open", "No such file or directory"}, ErrorCode::kIo);
}

// Guards the generator and the README staying in step with these tests.
TEST(SafetensorsRules, EveryDataFileIsListedAndBehaves) {
  const std::vector<uint8_t> readme_bytes = read_bytes(kMalformedDir + "/README.md");
  const std::string readme(readme_bytes.begin(), readme_bytes.end());
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kMalformedDir)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".safetensors") continue;
    ++files;
    EXPECT_NE(readme.find("`" + name + "`"), std::string::npos) << name << " is not in README.md";
    if (name.rfind("valid_", 0) == 0) {
      EXPECT_NO_THROW(SafetensorsFile::open(entry.path().string())) << name;
    } else {
      EXPECT_THROW(SafetensorsFile::open(entry.path().string()), Error) << name;
    }
  }
  EXPECT_GE(files, 40);
}

// ---- valid files ----

TEST(SafetensorsValid, MixedFileLayoutAndMetadata) {
  const SafetensorsFile file = SafetensorsFile::open(malformed_path("valid_mixed.safetensors"));
  const std::map<std::string, std::string> expected_metadata{{"note", "ünïcödé"}, {"rarm.test", "valid_mixed"}};
  EXPECT_EQ(file.metadata(), expected_metadata);

  // Offset order, not header or name order; the two empty tensors share offset 21 and sort by name.
  std::vector<std::string> names;
  for (const TensorInfo& tensor : file.tensors()) names.push_back(tensor.name);
  EXPECT_EQ(names, (std::vector<std::string>{"u8", "f16", "empty_a", "empty_b", "f32", "bf16", "scalar"}));

  const TensorInfo& scalar = file.get("scalar");
  EXPECT_EQ(scalar.dtype, DType::kF32);
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(scalar.numel(), 1);
  EXPECT_EQ(file.to_f32(scalar), std::vector<float>{42.0f});

  const TensorInfo& empty_a = file.get("empty_a");
  EXPECT_EQ(empty_a.shape, (std::vector<int64_t>{0, 3}));
  EXPECT_EQ(empty_a.numel(), 0);
  EXPECT_EQ(empty_a.nbytes, 0u);
  EXPECT_TRUE(file.to_f32(empty_a).empty());
  EXPECT_EQ(file.get("empty_b").dtype, DType::kU8);
  EXPECT_EQ(file.get("empty_b").numel(), 0);

  const TensorInfo& u8 = file.get("u8");
  ASSERT_EQ(u8.nbytes, 3u);
  EXPECT_EQ(u8.data[0], 1);
  EXPECT_EQ(u8.data[1], 2);
  EXPECT_EQ(u8.data[2], 255);
}

TEST(SafetensorsValid, F32ValuesExact) {
  const SafetensorsFile file = SafetensorsFile::open(malformed_path("valid_mixed.safetensors"));
  const TensorInfo& tensor = file.get("f32");
  EXPECT_EQ(tensor.shape, (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(file.to_f32(tensor), (std::vector<float>{1.0f, -2.5f, 0.15625f, 65504.0f}));
}

TEST(SafetensorsValid, F16ValuesExactIncludingSubnormalInfNan) {
  const SafetensorsFile file = SafetensorsFile::open(malformed_path("valid_mixed.safetensors"));
  const TensorInfo& tensor = file.get("f16");
  // This tensor starts at an odd offset: the reader must not assume alignment.
  EXPECT_NE(reinterpret_cast<uintptr_t>(tensor.data) % 2, 0u);
  const std::vector<float> values = file.to_f32(tensor);
  ASSERT_EQ(values.size(), 9u);
  EXPECT_EQ(values[0], 1.0f);
  EXPECT_EQ(values[1], -2.0f);
  EXPECT_EQ(values[2], std::ldexp(1.0f, -24));
  EXPECT_EQ(values[3], std::ldexp(1023.0f, -24));
  EXPECT_EQ(values[4], std::numeric_limits<float>::infinity());
  EXPECT_EQ(values[5], -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(values[6]));
  EXPECT_EQ(f32_bits(values[7]), 0x80000000u);  // -0
  EXPECT_EQ(values[8], 65504.0f);
}

TEST(SafetensorsValid, BF16ValuesExact) {
  const SafetensorsFile file = SafetensorsFile::open(malformed_path("valid_mixed.safetensors"));
  EXPECT_EQ(file.to_f32(file.get("bf16")),
            (std::vector<float>{1.0f, -5.0f, std::numeric_limits<float>::infinity(), std::ldexp(1.0f, -133)}));
}

TEST(SafetensorsValid, EmptyHeader) {
  const SafetensorsFile file = SafetensorsFile::open(malformed_path("valid_empty.safetensors"));
  EXPECT_TRUE(file.tensors().empty());
  EXPECT_TRUE(file.metadata().empty());
}

TEST(SafetensorsValid, FindAndGet) {
  const std::string path = malformed_path("valid_mixed.safetensors");
  const SafetensorsFile file = SafetensorsFile::open(path);
  ASSERT_NE(file.find("bf16"), nullptr);
  EXPECT_EQ(file.find("bf16"), &file.get("bf16"));
  EXPECT_EQ(file.find("nope"), nullptr);
  EXPECT_EQ(file.path(), path);
  try {
    file.get("nope");
    ADD_FAILURE() << "get of a missing tensor did not throw";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(error.what()).find("valid_mixed.safetensors: no tensor named 'nope'"), std::string::npos)
        << error.what();
  }
}

TEST(SafetensorsValid, ToF32RejectsIntegerDtypes) {
  const SafetensorsFile file = SafetensorsFile::open(malformed_path("valid_mixed.safetensors"));
  try {
    file.to_f32(file.get("u8"));
    ADD_FAILURE() << "to_f32 of a U8 tensor did not throw";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kShape);
    EXPECT_NE(std::string(error.what()).find("tensor 'u8' has dtype U8"), std::string::npos) << error.what();
  }
}

TEST(SafetensorsValid, FromBytesCopiesAndUsesLabel) {
  std::vector<uint8_t> bytes = read_bytes(malformed_path("valid_mixed.safetensors"));
  const SafetensorsFile file = SafetensorsFile::from_bytes(bytes.data(), bytes.size(), "in-memory");
  std::fill(bytes.begin(), bytes.end(), 0);  // the file must not depend on the caller's buffer
  EXPECT_EQ(file.path(), "in-memory");
  EXPECT_EQ(file.to_f32(file.get("scalar")), std::vector<float>{42.0f});

  try {
    SafetensorsFile::from_bytes(nullptr, 0, "my-label");
    ADD_FAILURE() << "an empty buffer parsed";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(error.what()).find("my-label: file is 0 bytes"), std::string::npos) << error.what();
  }
}

// ---- size limits ----

// A file of `header` and no data.
std::vector<uint8_t> file_of_header(const std::string& header) {
  std::vector<uint8_t> bytes(8 + header.size());
  for (size_t i = 0; i < 8; ++i) bytes[i] = static_cast<uint8_t>(uint64_t{header.size()} >> (8 * i));
  std::memcpy(bytes.data() + 8, header.data(), header.size());
  return bytes;
}

// A file of `count` empty F32 tensors t0, t1, ... (all at offset 0, as empty tensors may be) and no data,
// the last one renamed `last_name` where that is given.
std::vector<uint8_t> empty_tensors_file(size_t count, const std::string& last_name = "") {
  std::string header = "{";
  for (size_t i = 0; i < count; ++i) {
    const std::string name = i + 1 == count && !last_name.empty() ? last_name : "t" + std::to_string(i);
    header += (i ? ",\"" : "\"") + name + "\":{\"dtype\":\"F32\",\"shape\":[0],\"data_offsets\":[0,0]}";
  }
  return file_of_header(header + "}");
}

// Duplicate keys at every level are refused, each named where it is (the malformed files cover the first two).
TEST(SafetensorsLimits, DuplicateKeysAreRefusedAtEveryLevel) {
  const std::pair<std::string, std::string> cases[] = {
      {R"({"a":{"dtype":"F32","shape":[0],"data_offsets":[0,0]},"a":{}})", "duplicate tensor name 'a'"},
      {R"({"a":{"dtype":"F32","shape":[0],"shape":[0],"data_offsets":[0,0]}})", "tensor 'a': duplicate key 'shape'"},
      {R"({"__metadata__":{"k":"x","k":"y"}})", "__metadata__: duplicate key 'k'"},
      {R"({"__metadata__":{},"__metadata__":{}})", "duplicate key '__metadata__' in the header"},
      {R"({"a":{"dtype":"F32","shape":[{"x":1,"x":2}],"data_offsets":[0,0]}})", "duplicate key 'x' in the header"},
  };
  for (const auto& [header, phrase] : cases) {
    const std::vector<uint8_t> bytes = file_of_header(header);
    try {
      SafetensorsFile::from_bytes(bytes.data(), bytes.size(), "dup.safetensors");
      ADD_FAILURE() << "accepted " << header;
    } catch (const Error& error) {
      EXPECT_EQ(error.code(), ErrorCode::kFormat);
      EXPECT_NE(std::string(error.what()).find("dup.safetensors: " + phrase), std::string::npos) << error.what();
    }
  }
}

TEST(SafetensorsLimits, TooManyTensorsAreRefusedNamingTheCount) {
  const size_t count = kMaxTensors + 1;
  const std::vector<uint8_t> bytes = empty_tensors_file(count);
  try {
    SafetensorsFile::from_bytes(bytes.data(), bytes.size(), "many.safetensors");
    ADD_FAILURE() << count << " tensors were accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kFormat);
    const std::string expected = "many.safetensors: header lists " + std::to_string(count) +
                                 " tensors, more than the limit of " + std::to_string(kMaxTensors);
    EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
  }
}

// Tens of thousands of entries parse in one pass (the duplicate-key check once made this quadratic: 50 000
// entries took about 20 s), and every one of them is found and checked.
TEST(SafetensorsLimits, TensOfThousandsOfTensorsLoadAndDuplicatesAmongThemAreFound) {
  const size_t count = 50'000;
  ASSERT_LE(count, kMaxTensors);
  const std::vector<uint8_t> bytes = empty_tensors_file(count);
  const SafetensorsFile file = SafetensorsFile::from_bytes(bytes.data(), bytes.size(), "wide.safetensors");
  EXPECT_EQ(file.tensors().size(), count);
  ASSERT_NE(file.find("t49999"), nullptr);
  EXPECT_EQ(file.get("t31337").shape, std::vector<int64_t>{0});

  const std::vector<uint8_t> repeated = empty_tensors_file(count, "t0");
  try {
    SafetensorsFile::from_bytes(repeated.data(), repeated.size(), "wide.safetensors");
    ADD_FAILURE() << "a repeated tensor name was accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(error.what()).find("wide.safetensors: duplicate tensor name 't0'"), std::string::npos)
        << error.what();
  }
}

// ---- conversions ----

// Independent reference: the f16 value computed in double arithmetic.
double f16_reference(uint16_t bits) {
  const int exponent = (bits >> 10) & 0x1F;
  const int mantissa = bits & 0x3FF;
  const double sign = (bits & 0x8000) ? -1.0 : 1.0;
  if (exponent == 0) return sign * std::ldexp(mantissa, -24);
  if (exponent == 0x1F) return mantissa == 0 ? sign * HUGE_VAL : std::nan("");
  return sign * std::ldexp(1024 + mantissa, exponent - 25);
}

TEST(SafetensorsConvert, F16AllBitPatterns) {
  for (uint32_t bits = 0; bits <= 0xFFFF; ++bits) {
    const float value = f16_to_f32(static_cast<uint16_t>(bits));
    const double reference = f16_reference(static_cast<uint16_t>(bits));
    if (std::isnan(reference)) {
      ASSERT_TRUE(std::isnan(value)) << std::hex << bits;
      EXPECT_EQ((f32_bits(value) >> 13) & 0x3FF, bits & 0x3FF) << "payload of " << std::hex << bits;
    } else {
      ASSERT_EQ(static_cast<double>(value), reference) << std::hex << bits;
      ASSERT_EQ(std::signbit(value), (bits & 0x8000) != 0) << std::hex << bits;
    }
  }
}

TEST(SafetensorsConvert, BF16KnownPatterns) {
  EXPECT_EQ(bf16_to_f32(0x3F80), 1.0f);
  EXPECT_EQ(bf16_to_f32(0xC0A0), -5.0f);
  EXPECT_EQ(bf16_to_f32(0x0001), std::ldexp(1.0f, -133));
  EXPECT_EQ(f32_bits(bf16_to_f32(0x8000)), 0x80000000u);
  EXPECT_EQ(bf16_to_f32(0xFF80), -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(bf16_to_f32(0x7FC0)));
}

TEST(SafetensorsConvert, DtypeNamesAndSizes) {
  EXPECT_STREQ(dtype_name(DType::kBF16), "BF16");
  EXPECT_STREQ(dtype_name(DType::kF8E4M3), "F8_E4M3");
  EXPECT_EQ(dtype_size(DType::kF64), 8u);
  EXPECT_EQ(dtype_size(DType::kBool), 1u);
  EXPECT_EQ(dtype_size(DType::kF16), 2u);
}

// ---- writer ----

std::vector<TensorToWrite> sample_tensors() {
  return {
      {"w", DType::kF32, {2, 3}, f32_bytes({1, 2, 3, 4, 5, 6})},
      {"h", DType::kF16, {3}, {0x00, 0x3C, 0x01, 0x00, 0x00, 0x7C}},
      {"b", DType::kBF16, {1}, {0x80, 0x3F}},
      {"none", DType::kU8, {0}, {}},
      {"count", DType::kI64, {}, {7, 0, 0, 0, 0, 0, 0, 0}},
  };
}

TEST(SafetensorsWrite, RoundTripMapAndRead) {
  const std::string path = std::string(RARM_TEST_TMP_DIR) + "/roundtrip.safetensors";
  const std::map<std::string, std::string> metadata{{"rarm.config", "{\"format_version\": 1}"}};
  const std::vector<TensorToWrite> written = sample_tensors();
  write_safetensors(path, metadata, written);

  const std::vector<uint8_t> raw = read_bytes(path);
  ASSERT_GE(raw.size(), 8u);
  uint64_t header_size = 0;
  for (int i = 7; i >= 0; --i) header_size = (header_size << 8) | raw[static_cast<size_t>(i)];
  EXPECT_EQ(header_size % 8, 0u);
  EXPECT_EQ(raw[8], '{');

  const SafetensorsFile mapped = SafetensorsFile::open(path, MapMode::kMap);
  const SafetensorsFile read = SafetensorsFile::open(path, MapMode::kRead);
  for (const SafetensorsFile* file : {&mapped, &read}) {
    EXPECT_EQ(file->metadata(), metadata);
    ASSERT_EQ(file->tensors().size(), written.size());
    for (size_t i = 0; i < written.size(); ++i) {
      const TensorInfo& tensor = file->tensors()[i];  // offsets follow the given order
      EXPECT_EQ(tensor.name, written[i].name);
      EXPECT_EQ(tensor.dtype, written[i].dtype);
      EXPECT_EQ(tensor.shape, written[i].shape);
      ASSERT_EQ(tensor.nbytes, written[i].bytes.size());
      EXPECT_TRUE(std::equal(tensor.data, tensor.data + tensor.nbytes, written[i].bytes.begin())) << tensor.name;
    }
  }
  EXPECT_EQ(mapped.to_f32(mapped.get("h")), (std::vector<float>{1.0f, std::ldexp(1.0f, -24),
                                                                std::numeric_limits<float>::infinity()}));
  EXPECT_EQ(read.to_f32(read.get("b")), std::vector<float>{1.0f});
}

TEST(SafetensorsWrite, NoMetadataKeyWhenEmpty) {
  const std::string path = std::string(RARM_TEST_TMP_DIR) + "/no_metadata.safetensors";
  write_safetensors(path, {}, sample_tensors());
  const std::vector<uint8_t> raw = read_bytes(path);
  EXPECT_EQ(std::string(raw.begin(), raw.end()).find("__metadata__"), std::string::npos);
  EXPECT_TRUE(SafetensorsFile::open(path).metadata().empty());

  write_safetensors(path, {}, {});
  EXPECT_TRUE(SafetensorsFile::open(path).tensors().empty());
}

TEST(SafetensorsWrite, WrongByteCountIsArgumentError) {
  const std::string path = std::string(RARM_TEST_TMP_DIR) + "/bad.safetensors";
  try {
    write_safetensors(path, {}, {{"w", DType::kF32, {2, 2}, f32_bytes({1, 2, 3})}});
    ADD_FAILURE() << "a short tensor was written";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kArgument);
    EXPECT_NE(std::string(error.what()).find("tensor 'w' has 12 bytes but dtype F32 shape [2, 2] needs 16"),
              std::string::npos)
        << error.what();
  }
  std::vector<TensorToWrite> twice = sample_tensors();
  twice.push_back(twice.front());
  EXPECT_THROW(write_safetensors(path, {}, twice), Error);
}

TEST(SafetensorsWrite, UnwritablePathIsIoError) {
  const std::string path = std::string(RARM_TEST_TMP_DIR) + "/no/such/dir/out.safetensors";
  try {
    write_safetensors(path, {}, sample_tensors());
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kIo);
    EXPECT_NE(std::string(error.what()).find(path), std::string::npos) << error.what();
  }
}

// ---- MappedFile ----

TEST(MappedFileTest, MapAndReadGiveSameBytes) {
  const std::string path = malformed_path("valid_mixed.safetensors");
  const MappedFile mapped = MappedFile::open(path, MapMode::kMap);
  const MappedFile read = MappedFile::open(path, MapMode::kRead);
  const MappedFile automatic = MappedFile::open(path);
  EXPECT_TRUE(mapped.is_mapped());
  EXPECT_FALSE(read.is_mapped());
  EXPECT_EQ(mapped.path(), path);
  ASSERT_EQ(mapped.size(), read.size());
  ASSERT_EQ(mapped.size(), automatic.size());
  EXPECT_EQ(std::memcmp(mapped.data(), read.data(), mapped.size()), 0);
  EXPECT_EQ(std::memcmp(mapped.data(), automatic.data(), mapped.size()), 0);
  EXPECT_EQ(read_bytes(path), std::vector<uint8_t>(read.data(), read.data() + read.size()));
}

TEST(MappedFileTest, EmptyFileInEveryMode) {
  for (const MapMode mode : {MapMode::kAuto, MapMode::kMap, MapMode::kRead}) {
    const MappedFile file = MappedFile::open(malformed_path("empty_file.safetensors"), mode);
    EXPECT_EQ(file.size(), 0u);
  }
}

TEST(MappedFileTest, MoveKeepsBytes) {
  MappedFile file = MappedFile::open(malformed_path("valid_mixed.safetensors"));
  const uint8_t* data = file.data();
  const MappedFile moved = std::move(file);
  EXPECT_EQ(moved.data(), data);
}

TEST(MappedFileTest, MissingFileAndDirectoryAreIoErrors) {
  const std::string missing = malformed_path("does_not_exist.bin");
  try {
    MappedFile::open(missing);
    ADD_FAILURE() << "opened a missing file";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kIo);
    EXPECT_NE(std::string(error.what()).find(missing + ": cannot open (No such file or directory)"),
              std::string::npos)
        << error.what();
  }
  try {
    MappedFile::open(kMalformedDir, MapMode::kRead);
    ADD_FAILURE() << "opened a directory";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::kIo);
    EXPECT_NE(std::string(error.what()).find("not a regular file"), std::string::npos) << error.what();
  }
}

// ---- cheap fuzzing: only rarm::Error or success, never a crash (the suite runs under ASan/UBSan) ----

// Touches everything a successful parse hands out, so that the sanitizers see any bad pointer.
void use_every_tensor(const SafetensorsFile& file) {
  for (const TensorInfo& tensor : file.tensors()) {
    ASSERT_EQ(static_cast<uint64_t>(tensor.numel()) * dtype_size(tensor.dtype), tensor.nbytes) << tensor.name;
    unsigned sum = 0;
    for (size_t i = 0; i < tensor.nbytes; ++i) sum += tensor.data[i];
    (void)sum;
    if (tensor.dtype == DType::kF32 || tensor.dtype == DType::kF16 || tensor.dtype == DType::kBF16) {
      EXPECT_EQ(file.to_f32(tensor).size(), static_cast<size_t>(tensor.numel()));
    }
  }
}

TEST(SafetensorsFuzz, EveryTruncationIsRejected) {
  const std::vector<uint8_t> bytes = read_bytes(malformed_path("valid_mixed.safetensors"));
  for (size_t length = 0; length < bytes.size(); ++length) {
    EXPECT_THROW(SafetensorsFile::from_bytes(bytes.data(), length, "prefix"), Error) << "length " << length;
  }
  use_every_tensor(SafetensorsFile::from_bytes(bytes.data(), bytes.size(), "whole"));
}

TEST(SafetensorsFuzz, RandomByteFlips) {
  const std::vector<uint8_t> original = read_bytes(malformed_path("valid_mixed.safetensors"));
  std::mt19937 random(20240611);
  std::uniform_int_distribution<size_t> position(0, original.size() - 1);
  std::uniform_int_distribution<int> flips(1, 3);
  std::uniform_int_distribution<int> mask(1, 255);
  int accepted = 0;
  int rejected = 0;
  for (int iteration = 0; iteration < 4000; ++iteration) {
    std::vector<uint8_t> bytes = original;
    for (int flip = flips(random); flip > 0; --flip) bytes[position(random)] ^= static_cast<uint8_t>(mask(random));
    try {
      use_every_tensor(SafetensorsFile::from_bytes(bytes.data(), bytes.size(), "flipped"));
      ++accepted;
    } catch (const Error&) {
      ++rejected;
    }
  }
  // Flips in the data section keep the file valid; most flips in the header break it.
  EXPECT_GT(accepted, 0);
  EXPECT_GT(rejected, 0);
}

}  // namespace
}  // namespace rarm::io
