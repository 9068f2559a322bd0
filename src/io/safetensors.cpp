// SPDX-License-Identifier: Apache-2.0
#include "io/safetensors.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <limits>
#include <sstream>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>

#include "util/check.h"

namespace rarm::io {
namespace {

using nlohmann::json;

constexpr const char* kMetadataKey = "__metadata__";
constexpr size_t kLengthPrefix = 8;  // the u64 header length in front of the header

struct DTypeInfo {
  DType dtype;
  const char* name;
  size_t size;
};

// In enum order, so that kDTypes[static_cast<size_t>(dtype)] is that dtype's entry.
constexpr DTypeInfo kDTypes[] = {
    {DType::kBool, "BOOL", 1}, {DType::kU8, "U8", 1},     {DType::kI8, "I8", 1},
    {DType::kU16, "U16", 2},   {DType::kI16, "I16", 2},   {DType::kU32, "U32", 4},
    {DType::kI32, "I32", 4},   {DType::kU64, "U64", 8},   {DType::kI64, "I64", 8},
    {DType::kF16, "F16", 2},   {DType::kBF16, "BF16", 2}, {DType::kF32, "F32", 4},
    {DType::kF64, "F64", 8},   {DType::kF8E4M3, "F8_E4M3", 1}, {DType::kF8E5M2, "F8_E5M2", 1},
};

constexpr bool dtypes_in_enum_order() {
  for (size_t i = 0; i < std::size(kDTypes); ++i) {
    if (static_cast<size_t>(kDTypes[i].dtype) != i) return false;
  }
  return true;
}
static_assert(dtypes_in_enum_order(), "kDTypes must list the dtypes in DType order");

const DTypeInfo* find_dtype(const std::string& name) {
  for (const DTypeInfo& info : kDTypes) {
    if (name == info.name) return &info;
  }
  return nullptr;
}

template <typename... Args>
[[noreturn]] void format_error(const std::string& label, const Args&... args) {
  fail(ErrorCode::kFormat, label, ": ", args...);
}

uint64_t load_u64_le(const uint8_t* bytes) {
  uint64_t value = 0;
  for (int i = 7; i >= 0; --i) value = (value << 8) | bytes[i];
  return value;
}

uint16_t load_u16_le(const uint8_t* bytes) {
  return static_cast<uint16_t>(bytes[0] | (bytes[1] << 8));
}

uint32_t load_u32_le(const uint8_t* bytes) {
  return static_cast<uint32_t>(bytes[0]) | (static_cast<uint32_t>(bytes[1]) << 8) |
         (static_cast<uint32_t>(bytes[2]) << 16) | (static_cast<uint32_t>(bytes[3]) << 24);
}

float f32_from_bits(uint32_t bits) {
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

// Offset of the first byte that does not start a well-formed UTF-8 sequence (overlong forms, surrogates
// and code points above U+10FFFF are ill-formed), or `size` if there is none.
size_t first_invalid_utf8(const uint8_t* text, size_t size) {
  size_t i = 0;
  while (i < size) {
    const uint8_t lead = text[i];
    if (lead < 0x80) {
      ++i;
      continue;
    }
    size_t length;
    uint32_t code_point;
    uint32_t smallest;  // below this the sequence is an overlong encoding
    if ((lead & 0xE0) == 0xC0) {
      length = 2, code_point = lead & 0x1Fu, smallest = 0x80;
    } else if ((lead & 0xF0) == 0xE0) {
      length = 3, code_point = lead & 0x0Fu, smallest = 0x800;
    } else if ((lead & 0xF8) == 0xF0) {
      length = 4, code_point = lead & 0x07u, smallest = 0x10000;
    } else {
      return i;
    }
    if (size - i < length) return i;
    for (size_t k = 1; k < length; ++k) {
      const uint8_t next = text[i + k];
      if ((next & 0xC0) != 0x80) return i;
      code_point = (code_point << 6) | (next & 0x3Fu);
    }
    if (code_point < smallest || code_point > 0x10FFFF || (code_point >= 0xD800 && code_point <= 0xDFFF)) {
      return i;
    }
    i += length;
  }
  return size;
}

std::string hex_byte(uint8_t byte) {
  constexpr char kDigits[] = "0123456789abcdef";
  return {'0', 'x', kDigits[byte >> 4], kDigits[byte & 0xF]};
}

// A JSON value for a message: scalars as written, containers by their type (they may be huge).
std::string describe(const json& value) {
  if (value.is_structured()) return str_cat("an ", value.type_name());
  std::string text = value.dump();
  if (text.size() > 40) text = str_cat(text.substr(0, 37), "...");
  return text;
}

// Builds the header's JSON from the parser's SAX events, in one pass. It throws on a key that repeats within
// one object (nlohmann::json would silently keep the last one, and a duplicate tensor name must not be able
// to hide another tensor) and on more than kMaxTensors tensors. nlohmann's callback parser could check the
// keys too, but it scans the enclosing container at every closing bracket: quadratic in the entry count.
class HeaderBuilder {
 public:
  explicit HeaderBuilder(const std::string& label) : label_(label) {}

  bool null() { return add(nullptr); }
  bool boolean(bool value) { return add(value); }
  bool number_integer(json::number_integer_t value) { return add(value); }
  bool number_unsigned(json::number_unsigned_t value) { return add(value); }
  bool number_float(json::number_float_t value, const json::string_t& /*text*/) { return add(value); }
  bool string(json::string_t& value) { return add(std::move(value)); }
  bool binary(json::binary_t& value) { return add(json::binary(std::move(value))); }  // never in JSON text
  bool start_object(std::size_t /*size*/) { return open(json::object()); }
  bool start_array(std::size_t /*size*/) { return open(json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(json::string_t& key) {
    if (depth_ == 1 && key != kMetadataKey) ++tensor_count_;
    if (tensor_count_ > kMaxTensors) return true;  // only counting now, to name the count in the error
    OpenContainer& object = open_.back();
    const auto [slot, inserted] = object.value->emplace(std::move(key), nullptr);
    if (!inserted) duplicate(slot.key());
    object.slot = &slot.value();
    object.slot_key = &slot.key();
    return true;
  }

  template <typename Exception>
  bool parse_error(std::size_t /*position*/, const std::string& /*last_token*/, const Exception& error) {
    throw error;
  }

  json take_root() { return std::move(root_); }

 private:
  struct OpenContainer {
    json* value;
    const std::string* key;  // the key this container is the value of (null inside arrays and at the top)
    json* slot = nullptr;    // in an object: where the value of the last key goes
    const std::string* slot_key = nullptr;
  };

  bool building() const { return tensor_count_ <= kMaxTensors; }

  // Where the next value goes, and the key it is the value of (null if none).
  std::pair<json*, const std::string*> place() {
    if (open_.empty()) return {&root_, nullptr};
    OpenContainer& parent = open_.back();
    if (parent.value->is_object()) return {parent.slot, parent.slot_key};
    parent.value->push_back(nullptr);
    return {&parent.value->back(), nullptr};
  }

  template <typename Value>
  bool add(Value&& value) {
    if (building()) *place().first = std::forward<Value>(value);
    return true;
  }

  bool open(json empty) {
    ++depth_;
    if (building()) {
      const auto [where, key] = place();
      *where = std::move(empty);
      open_.push_back({where, key});
    }
    return true;
  }

  bool close() {
    --depth_;
    if (building()) {
      open_.pop_back();
    } else if (depth_ == 0) {
      format_error(label_, "header lists ", tensor_count_, " tensors, more than the limit of ", kMaxTensors);
    }
    return true;
  }

  [[noreturn]] void duplicate(const std::string& key) const {
    const bool top_level = open_.size() == 1;
    const bool tensor_level = open_.size() == 2 && open_[0].value->is_object() && open_[1].value->is_object();
    if (top_level && key != kMetadataKey) format_error(label_, "duplicate tensor name '", key, "'");
    if (tensor_level && *open_[1].key == kMetadataKey) {
      format_error(label_, kMetadataKey, ": duplicate key '", key, "'");
    }
    if (tensor_level) format_error(label_, "tensor '", *open_[1].key, "': duplicate key '", key, "'");
    format_error(label_, "duplicate key '", key, "' in the header");
  }

  const std::string& label_;
  json root_;
  std::vector<OpenContainer> open_;
  int64_t depth_ = 0;  // containers open, counted also once only counting
  size_t tensor_count_ = 0;
};

json parse_json_rejecting_duplicates(const std::string& label, const char* begin, const char* end) {
  HeaderBuilder builder(label);
  json::sax_parse(begin, end, &builder);  // strict: the whole input must be one value
  return builder.take_root();
}

// True if the bytes hold one JSON value followed by something else; used only to explain a parse error.
bool is_json_value_with_trailing_bytes(const char* begin, const char* end) {
  std::istringstream stream(std::string(begin, end));
  json ignored;
  try {
    stream >> ignored;  // operator>> reads one value and leaves the rest of the stream alone
  } catch (const json::exception&) {
    return false;
  }
  return true;
}

json parse_header(const std::string& label, const uint8_t* header, size_t size) {
  const size_t bad_byte = first_invalid_utf8(header, size);
  if (bad_byte != size) {
    format_error(label, "header is not valid UTF-8 (byte ", bad_byte, " of the header)");
  }
  // safetensors pads the header with spaces; any other trailing byte is an error.
  size_t json_size = size;
  while (json_size > 0 && header[json_size - 1] == ' ') --json_size;
  const char* begin = reinterpret_cast<const char*>(header);
  const char* end = begin + json_size;

  json root;
  try {
    root = parse_json_rejecting_duplicates(label, begin, end);
  } catch (const json::exception& error) {  // a syntax error, or a number too large for a double
    if (is_json_value_with_trailing_bytes(begin, end)) {
      format_error(label, "header has bytes after the JSON object other than padding spaces");
    }
    format_error(label, "header is not valid JSON: ", error.what());
  }
  if (!root.is_object()) format_error(label, "header is not a JSON object but ", describe(root));
  if (header[0] != '{') {
    format_error(label, "header must start with '{' but its first byte is ", hex_byte(header[0]));
  }
  // The parser itself accepts trailing JSON whitespace (tabs, newlines): only spaces are padding.
  if (begin[json_size - 1] != '}') {
    format_error(label, "header has bytes after the JSON object other than padding spaces");
  }
  return root;
}

std::map<std::string, std::string> parse_metadata(const std::string& label, const json& value) {
  if (!value.is_object()) {
    format_error(label, kMetadataKey, " must be an object of strings, not ", describe(value));
  }
  std::map<std::string, std::string> metadata;
  for (const auto& [key, entry] : value.items()) {
    if (!entry.is_string()) {
      format_error(label, kMetadataKey, ": value of '", key, "' is ", describe(entry), ", not a string");
    }
    metadata.emplace(key, entry.get<std::string>());
  }
  return metadata;
}

// A header entry that passed every per-tensor rule; its place in the data section is checked later.
struct TensorEntry {
  std::string name;
  const DTypeInfo* dtype;
  std::vector<int64_t> shape;
  uint64_t begin;
  uint64_t end;
};

uint64_t non_negative_integer(const std::string& label, const std::string& tensor, const std::string& what,
                              const json& value) {
  if (!value.is_number_unsigned()) {
    format_error(label, "tensor '", tensor, "': ", what, " is ", describe(value), ", not a non-negative integer");
  }
  return value.get<uint64_t>();
}

TensorEntry parse_tensor(const std::string& label, const std::string& name, const json& entry) {
  const auto where = [&] { return str_cat("tensor '", name, "': "); };
  if (!entry.is_object()) {
    format_error(label, where(), "entry is ", describe(entry), ", not an object with dtype, shape and data_offsets");
  }
  for (const auto& item : entry.items()) {
    const std::string& key = item.key();
    if (key != "dtype" && key != "shape" && key != "data_offsets") {
      format_error(label, where(), "unexpected key '", key, "' (only dtype, shape and data_offsets are allowed)");
    }
  }
  for (const char* key : {"dtype", "shape", "data_offsets"}) {
    if (!entry.contains(key)) format_error(label, where(), "missing key '", key, "'");
  }

  TensorEntry tensor{name, nullptr, {}, 0, 0};
  const json& dtype = entry.at("dtype");
  if (!dtype.is_string()) format_error(label, where(), "dtype is ", describe(dtype), ", not a string");
  tensor.dtype = find_dtype(dtype.get<std::string>());
  if (tensor.dtype == nullptr) format_error(label, where(), "unknown dtype '", dtype.get<std::string>(), "'");

  const json& shape = entry.at("shape");
  if (!shape.is_array()) format_error(label, where(), "shape is ", describe(shape), ", not an array");
  if (shape.size() > kMaxRank) {
    format_error(label, where(), "rank ", shape.size(), " exceeds the maximum of ", kMaxRank);
  }
  for (size_t i = 0; i < shape.size(); ++i) {
    const uint64_t dim = non_negative_integer(label, name, str_cat("dimension ", i), shape[i]);
    if (dim > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      format_error(label, where(), "dimension ", i, " is ", dim, ", larger than 2^63 - 1");
    }
    tensor.shape.push_back(static_cast<int64_t>(dim));
  }

  const json& offsets = entry.at("data_offsets");
  if (!offsets.is_array() || offsets.size() != 2) {
    const std::string found =
        offsets.is_array() ? str_cat("an array of ", offsets.size(), " elements") : describe(offsets);
    format_error(label, where(), "data_offsets must be [begin, end], not ", found);
  }
  tensor.begin = non_negative_integer(label, name, "data_offsets[0]", offsets[0]);
  tensor.end = non_negative_integer(label, name, "data_offsets[1]", offsets[1]);
  if (tensor.begin > tensor.end) {
    format_error(label, where(), "data_offsets [", tensor.begin, ", ", tensor.end, "]: begin is after end");
  }

  // The element count must fit TensorInfo::numel() (int64) and the byte size a u64; a zero dimension
  // makes the count 0 however large the others are.
  const bool empty = std::find(tensor.shape.begin(), tensor.shape.end(), 0) != tensor.shape.end();
  uint64_t count = 1;
  for (const int64_t dim : tensor.shape) {
    if (empty) break;
    if (__builtin_mul_overflow(count, static_cast<uint64_t>(dim), &count) ||
        count > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      format_error(label, where(), "element count of shape ", shape_string(tensor.shape), " overflows");
    }
  }
  if (empty) count = 0;
  uint64_t bytes;
  if (__builtin_mul_overflow(count, static_cast<uint64_t>(tensor.dtype->size), &bytes)) {
    format_error(label, where(), "byte size of dtype ", tensor.dtype->name, " shape ", shape_string(tensor.shape),
                 " overflows");
  }
  if (tensor.end - tensor.begin != bytes) {
    format_error(label, where(), "data_offsets span ", tensor.end - tensor.begin, " bytes but dtype ",
                 tensor.dtype->name, " shape ", shape_string(tensor.shape), " needs ", bytes);
  }
  return tensor;
}

// Every byte of the data section must belong to exactly one tensor.
void check_layout(const std::string& label, std::vector<TensorEntry>& entries, uint64_t data_size) {
  // (begin, end) order puts empty tensors before a tensor starting at the same offset; the name makes
  // the order of several empty tensors at one offset deterministic.
  std::sort(entries.begin(), entries.end(), [](const TensorEntry& a, const TensorEntry& b) {
    return std::tie(a.begin, a.end, a.name) < std::tie(b.begin, b.end, b.name);
  });
  uint64_t covered = 0;  // bytes [0, covered) belong to the tensors seen so far
  const TensorEntry* previous = nullptr;
  for (const TensorEntry& entry : entries) {
    if (entry.begin > covered) {
      format_error(label, "tensor '", entry.name, "': data_offsets [", entry.begin, ", ", entry.end,
                   "] leave a hole: bytes [", covered, ", ", entry.begin, ") of the data section belong to no tensor");
    }
    if (entry.begin < covered) {
      format_error(label, "tensor '", entry.name, "': data_offsets [", entry.begin, ", ", entry.end,
                   "] overlap tensor '", previous->name, "' at [", previous->begin, ", ", previous->end, "]");
    }
    covered = entry.end;
    previous = &entry;
  }
  if (covered != data_size) {
    format_error(label, "data section has ", data_size, " bytes but tensors cover ", covered);
  }
}

}  // namespace

size_t dtype_size(DType dtype) noexcept { return kDTypes[static_cast<size_t>(dtype)].size; }
const char* dtype_name(DType dtype) noexcept { return kDTypes[static_cast<size_t>(dtype)].name; }

int64_t TensorInfo::numel() const noexcept {
  // A zero dimension wins over any overflow of the others; shapes from a SafetensorsFile never overflow,
  // hand-built ones saturate rather than wrap.
  if (std::find(shape.begin(), shape.end(), 0) != shape.end()) return 0;
  int64_t count = 1;
  for (const int64_t dim : shape) {
    if (__builtin_mul_overflow(count, dim, &count)) return std::numeric_limits<int64_t>::max();
  }
  return count;
}

SafetensorsFile SafetensorsFile::open(const std::string& path, MapMode mode) {
  SafetensorsFile file;
  file.path_ = path;
  file.file_ = std::make_shared<MappedFile>(MappedFile::open(path, mode));
  file.data_ = file.file_->data();
  file.size_ = file.file_->size();
  file.parse();
  return file;
}

SafetensorsFile SafetensorsFile::from_bytes(const uint8_t* data, size_t size, const std::string& label) {
  SafetensorsFile file;
  file.path_ = label;
  file.bytes_ = std::make_shared<std::vector<uint8_t>>();
  if (size > 0) file.bytes_->assign(data, data + size);
  file.data_ = file.bytes_->data();
  file.size_ = file.bytes_->size();
  file.parse();
  return file;
}

void SafetensorsFile::parse() {
  if (size_ < kLengthPrefix) {
    format_error(path_, "file is ", size_, " bytes, shorter than the 8-byte header length");
  }
  const uint64_t header_size = load_u64_le(data_);
  if (header_size < 2) format_error(path_, "header length ", header_size, " is less than 2");
  if (header_size > kMaxHeaderSize) {
    format_error(path_, "header length ", header_size, " exceeds the limit of ", kMaxHeaderSize);
  }
  if (header_size > size_ - kLengthPrefix) {
    format_error(path_, "header length ", header_size, " runs past the end of the file (", size_, " bytes)");
  }
  const uint8_t* header = data_ + kLengthPrefix;
  const json root = parse_header(path_, header, static_cast<size_t>(header_size));

  std::vector<TensorEntry> entries;
  for (const auto& [key, value] : root.items()) {
    if (key == kMetadataKey) {
      metadata_ = parse_metadata(path_, value);
    } else {
      entries.push_back(parse_tensor(path_, key, value));
    }
  }
  const uint8_t* data_section = header + header_size;
  const size_t data_size = size_ - kLengthPrefix - static_cast<size_t>(header_size);
  check_layout(path_, entries, data_size);

  // Offsets are now known to lie inside the data section.
  tensors_.reserve(entries.size());
  for (TensorEntry& entry : entries) {
    index_.emplace(entry.name, tensors_.size());
    TensorInfo info;
    info.name = std::move(entry.name);
    info.dtype = entry.dtype->dtype;
    info.shape = std::move(entry.shape);
    info.data = data_section + entry.begin;
    info.nbytes = static_cast<size_t>(entry.end - entry.begin);
    tensors_.push_back(std::move(info));
  }
}

const TensorInfo* SafetensorsFile::find(const std::string& name) const noexcept {
  const auto it = index_.find(name);
  return it == index_.end() ? nullptr : &tensors_[it->second];
}

const TensorInfo& SafetensorsFile::get(const std::string& name) const {
  const TensorInfo* tensor = find(name);
  if (tensor == nullptr) format_error(path_, "no tensor named '", name, "'");
  return *tensor;
}

std::vector<float> SafetensorsFile::to_f32(const TensorInfo& tensor) const {
  const size_t count = tensor.nbytes / dtype_size(tensor.dtype);
  std::vector<float> values(count);
  const uint8_t* bytes = tensor.data;
  // Byte-wise loads: tensor data is not necessarily aligned, and the file is little-endian.
  switch (tensor.dtype) {
    case DType::kF32:
      for (size_t i = 0; i < count; ++i) values[i] = f32_from_bits(load_u32_le(bytes + 4 * i));
      break;
    case DType::kF16:
      for (size_t i = 0; i < count; ++i) values[i] = f16_to_f32(load_u16_le(bytes + 2 * i));
      break;
    case DType::kBF16:
      for (size_t i = 0; i < count; ++i) values[i] = bf16_to_f32(load_u16_le(bytes + 2 * i));
      break;
    default:
      fail(ErrorCode::kShape, path_, ": tensor '", tensor.name, "' has dtype ", dtype_name(tensor.dtype),
           "; only F32, F16 and BF16 convert to f32");
  }
  return values;
}

void write_safetensors(const std::string& path, const std::map<std::string, std::string>& metadata,
                       const std::vector<TensorToWrite>& tensors) {
  json header = json::object();
  if (!metadata.empty()) header[kMetadataKey] = metadata;
  uint64_t offset = 0;
  for (const TensorToWrite& tensor : tensors) {
    RARM_CHECK(tensor.name != kMetadataKey, ErrorCode::kArgument, path, ": a tensor cannot be named ",
               kMetadataKey);
    RARM_CHECK(!header.contains(tensor.name), ErrorCode::kArgument, path, ": duplicate tensor name '",
               tensor.name, "'");
    RARM_CHECK(tensor.shape.size() <= kMaxRank, ErrorCode::kArgument, path, ": tensor '", tensor.name,
               "': rank ", tensor.shape.size(), " exceeds the maximum of ", kMaxRank);
    uint64_t expected = dtype_size(tensor.dtype);
    for (const int64_t dim : tensor.shape) {
      RARM_CHECK(dim >= 0, ErrorCode::kArgument, path, ": tensor '", tensor.name, "': negative dimension in ",
                 shape_string(tensor.shape));
      RARM_CHECK(!__builtin_mul_overflow(expected, static_cast<uint64_t>(dim), &expected), ErrorCode::kArgument,
                 path, ": tensor '", tensor.name, "': byte size of shape ", shape_string(tensor.shape),
                 " overflows");
    }
    RARM_CHECK(tensor.bytes.size() == expected, ErrorCode::kArgument, path, ": tensor '", tensor.name, "' has ",
               tensor.bytes.size(), " bytes but dtype ", dtype_name(tensor.dtype), " shape ",
               shape_string(tensor.shape), " needs ", expected);
    header[tensor.name] = {{"dtype", dtype_name(tensor.dtype)},
                           {"shape", tensor.shape},
                           {"data_offsets", {offset, offset + expected}}};
    offset += expected;
  }

  std::string text;
  try {
    text = header.dump();
  } catch (const json::exception& error) {  // a name or metadata string that is not UTF-8
    fail(ErrorCode::kArgument, path, ": cannot write the header: ", error.what());
  }
  // Padding to a multiple of 8 keeps the data section 8-byte aligned within the file.
  text.append((8 - text.size() % 8) % 8, ' ');
  RARM_CHECK(text.size() <= kMaxHeaderSize, ErrorCode::kArgument, path, ": header of ", text.size(),
             " bytes exceeds the limit of ", kMaxHeaderSize);

  uint8_t length[kLengthPrefix];
  for (size_t i = 0; i < kLengthPrefix; ++i) length[i] = static_cast<uint8_t>(uint64_t{text.size()} >> (8 * i));

  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (out == nullptr) fail(ErrorCode::kIo, path, ": cannot open for writing (", std::strerror(errno), ")");
  bool ok = std::fwrite(length, 1, sizeof length, out) == sizeof length &&
            std::fwrite(text.data(), 1, text.size(), out) == text.size();
  for (const TensorToWrite& tensor : tensors) {
    if (!ok) break;
    if (tensor.bytes.empty()) continue;  // its data() may be null, which fwrite must not get
    ok = std::fwrite(tensor.bytes.data(), 1, tensor.bytes.size(), out) == tensor.bytes.size();
  }
  const int write_errno = errno;
  const bool closed = std::fclose(out) == 0;
  if (!ok) fail(ErrorCode::kIo, path, ": cannot write (", std::strerror(write_errno), ")");
  if (!closed) fail(ErrorCode::kIo, path, ": cannot write (", std::strerror(errno), ")");
}

float f16_to_f32(uint16_t bits) noexcept {
  const uint32_t sign = static_cast<uint32_t>(bits & 0x8000u) << 16;
  const uint32_t exponent = (bits >> 10) & 0x1Fu;
  const uint32_t mantissa = bits & 0x3FFu;
  if (exponent == 0) {
    // Zero or subnormal: mantissa · 2^-24, exact in f32 (at most 10 significant bits).
    const float magnitude = static_cast<float>(mantissa) * 0x1p-24f;
    return sign ? -magnitude : magnitude;
  }
  if (exponent == 0x1F) return f32_from_bits(sign | 0x7F800000u | (mantissa << 13));  // inf, nan (payload kept)
  return f32_from_bits(sign | ((exponent + 127 - 15) << 23) | (mantissa << 13));
}

float bf16_to_f32(uint16_t bits) noexcept { return f32_from_bits(static_cast<uint32_t>(bits) << 16); }

}  // namespace rarm::io
