// Little-endian byte containers for model files and checkpoints: a writer that appends typed
// values, a reader that refuses to read past the end, and CRC-32 for integrity.
// Values, not files: callers decide where bytes live (a file, a SQLite BLOB).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"

namespace engine {

uint32_t Crc32(const uint8_t* data, size_t size, uint32_t crc = 0);

class ByteWriter {
 public:
  void U8(uint8_t v) { bytes_.push_back(v); }
  void U32(uint32_t v);
  void U64(uint64_t v);
  void I64(int64_t v) { U64(static_cast<uint64_t>(v)); }
  void F32(float v);
  void F64(double v);
  void Raw(const void* data, size_t size);
  void Floats(const float* data, size_t count);  // count is written first (u64)
  void String(const std::string& s);             // length (u32) then bytes
  std::vector<uint8_t>& bytes() { return bytes_; }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

// Every read checks the remaining size; after the first failure ok() is false and reads return 0.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t U8();
  uint32_t U32();
  uint64_t U64();
  int64_t I64() { return static_cast<int64_t>(U64()); }
  float F32();
  double F64();
  bool Raw(void* out, size_t size);
  // Reads a float array written by ByteWriter::Floats; it must hold exactly `expected` values.
  bool Floats(float* out, size_t expected);
  std::string String(size_t max_size = 1 << 24);
  bool ok() const { return ok_; }
  size_t remaining() const { return size_ - pos_; }
  size_t position() const { return pos_; }

 private:
  bool Take(size_t n);
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  bool ok_ = true;
};

Status WriteFileAtomic(const std::string& path, const std::vector<uint8_t>& bytes);
StatusOr<std::vector<uint8_t>> ReadFileBytes(const std::string& path, size_t max_size = 1ull << 31);

}  // namespace engine
