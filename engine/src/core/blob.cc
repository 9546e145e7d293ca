#include "engine/blob.h"

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace engine {
namespace {

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

}  // namespace

uint32_t Crc32(const uint8_t* data, size_t size, uint32_t crc) {
  static const std::array<uint32_t, 256> kTable = MakeCrcTable();
  crc = ~crc;
  for (size_t i = 0; i < size; ++i) crc = kTable[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

void ByteWriter::U32(uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void ByteWriter::U64(uint64_t v) {
  for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void ByteWriter::F32(float v) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  U32(u);
}
void ByteWriter::F64(double v) {
  uint64_t u;
  std::memcpy(&u, &v, 8);
  U64(u);
}
void ByteWriter::Raw(const void* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  bytes_.insert(bytes_.end(), p, p + size);
}
void ByteWriter::Floats(const float* data, size_t count) {
  U64(count);
  // The host is little-endian (x86-64, aarch64), so floats go out as their bytes.
  Raw(data, count * sizeof(float));
}
void ByteWriter::String(const std::string& s) {
  U32(static_cast<uint32_t>(s.size()));
  Raw(s.data(), s.size());
}

bool ByteReader::Take(size_t n) {
  if (!ok_ || n > size_ - pos_) {
    ok_ = false;
    return false;
  }
  return true;
}
uint8_t ByteReader::U8() { return Take(1) ? data_[pos_++] : 0; }
uint32_t ByteReader::U32() {
  if (!Take(4)) return 0;
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(data_[pos_ + i]) << (8 * i);
  pos_ += 4;
  return v;
}
uint64_t ByteReader::U64() {
  if (!Take(8)) return 0;
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(data_[pos_ + i]) << (8 * i);
  pos_ += 8;
  return v;
}
float ByteReader::F32() {
  const uint32_t u = U32();
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}
double ByteReader::F64() {
  const uint64_t u = U64();
  double v;
  std::memcpy(&v, &u, 8);
  return v;
}
bool ByteReader::Raw(void* out, size_t size) {
  if (!Take(size)) return false;
  // An empty destination (an empty vector's data()) may be null, and memcpy from or to null is
  // undefined even for zero bytes (tests/fuzz/model_file_fuzz found it: a container without a
  // payload).
  if (size == 0) return true;
  std::memcpy(out, data_ + pos_, size);
  pos_ += size;
  return true;
}
bool ByteReader::Floats(float* out, size_t expected) {
  const uint64_t count = U64();
  if (!ok_ || count != expected) {
    ok_ = false;
    return false;
  }
  return Raw(out, expected * sizeof(float));
}
std::string ByteReader::String(size_t max_size) {
  const uint32_t n = U32();
  if (!ok_ || n > max_size || !Take(n)) {
    ok_ = false;
    return {};
  }
  std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
  pos_ += n;
  return s;
}

Status WriteFileAtomic(const std::string& path, const std::vector<uint8_t>& bytes) {
  // Write beside the target and rename, so a crash never leaves a half-written model behind.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      return Status::IoError("cannot open " + tmp + " for writing: " + std::strerror(errno));
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) return Status::IoError("cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    return Status::IoError("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
  return Status::Ok();
}

StatusOr<std::vector<uint8_t>> ReadFileBytes(const std::string& path, size_t max_size) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return Status::NotFound("cannot open " + path + ": " + std::strerror(errno));
  const std::streamoff size = in.tellg();
  if (size < 0) return Status::IoError("cannot size " + path);
  if (static_cast<size_t>(size) > max_size)
    return Status::InvalidArgument("path", path + " is too large");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) return Status::IoError("cannot read " + path);
  return bytes;
}

}  // namespace engine
