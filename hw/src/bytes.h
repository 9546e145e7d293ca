// Little-endian byte writers and readers for the packed CRTP layouts. Private to hw/src.
// Thread-safe as free functions; a ByteWriter/ByteReader is used by one thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace hw {

// Appends values to a fixed buffer; overflow() turns true instead of writing past the end.
class ByteWriter {
 public:
  ByteWriter(uint8_t* data, size_t capacity) : data_(data), capacity_(capacity) {}
  void U8(uint8_t v) { Raw(&v, 1); }
  void U16(uint16_t v) {
    const uint8_t b[2] = {static_cast<uint8_t>(v), static_cast<uint8_t>(v >> 8)};
    Raw(b, 2);
  }
  void U24(uint32_t v) {
    const uint8_t b[3] = {static_cast<uint8_t>(v), static_cast<uint8_t>(v >> 8),
                          static_cast<uint8_t>(v >> 16)};
    Raw(b, 3);
  }
  void U32(uint32_t v) {
    const uint8_t b[4] = {static_cast<uint8_t>(v), static_cast<uint8_t>(v >> 8),
                          static_cast<uint8_t>(v >> 16), static_cast<uint8_t>(v >> 24)};
    Raw(b, 4);
  }
  void U64(uint64_t v) {
    U32(static_cast<uint32_t>(v));
    U32(static_cast<uint32_t>(v >> 32));
  }
  void I16(int16_t v) { U16(static_cast<uint16_t>(v)); }
  void F32(float v) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    U32(u);
  }
  void F64(double v) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    U64(u);
  }
  // The string and its terminating NUL.
  void CString(const std::string& s) {
    Raw(reinterpret_cast<const uint8_t*>(s.c_str()), s.size() + 1);
  }
  void Raw(const uint8_t* p, size_t n) {
    if (size_ + n > capacity_) {
      overflow_ = true;
      return;
    }
    std::memcpy(data_ + size_, p, n);
    size_ += n;
  }
  size_t size() const { return size_; }
  bool overflow() const { return overflow_; }

 private:
  uint8_t* data_;
  size_t capacity_;
  size_t size_ = 0;
  bool overflow_ = false;
};

// Reads values from a buffer; reading past the end returns zeros and sets short_read().
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t U8() {
    uint8_t b[1] = {0};
    Raw(b, 1);
    return b[0];
  }
  uint16_t U16() {
    uint8_t b[2] = {0, 0};
    Raw(b, 2);
    return static_cast<uint16_t>(b[0] | (b[1] << 8));
  }
  uint32_t U24() {
    uint8_t b[3] = {0, 0, 0};
    Raw(b, 3);
    return static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8) |
           (static_cast<uint32_t>(b[2]) << 16);
  }
  uint32_t U32() {
    uint8_t b[4] = {0, 0, 0, 0};
    Raw(b, 4);
    return static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8) |
           (static_cast<uint32_t>(b[2]) << 16) | (static_cast<uint32_t>(b[3]) << 24);
  }
  uint64_t U64() {
    const uint64_t lo = U32();
    const uint64_t hi = U32();
    return lo | (hi << 32);
  }
  int16_t I16() { return static_cast<int16_t>(U16()); }
  float F32() {
    const uint32_t u = U32();
    float v;
    std::memcpy(&v, &u, 4);
    return v;
  }
  double F64() {
    const uint64_t u = U64();
    double v;
    std::memcpy(&v, &u, 8);
    return v;
  }
  // A NUL-terminated string; a missing terminator is a short read.
  std::string CString() {
    std::string s;
    while (pos_ < size_ && data_[pos_] != 0) s.push_back(static_cast<char>(data_[pos_++]));
    if (pos_ >= size_) {
      short_read_ = true;
      return s;
    }
    ++pos_;  // the NUL
    return s;
  }
  void Raw(uint8_t* out, size_t n) {
    if (pos_ + n > size_) {
      short_read_ = true;
      pos_ = size_;
      return;
    }
    std::memcpy(out, data_ + pos_, n);
    pos_ += n;
  }
  size_t remaining() const { return size_ - pos_; }
  size_t position() const { return pos_; }
  bool short_read() const { return short_read_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  bool short_read_ = false;
};

}  // namespace hw
