// Byte strings for messages between processes of one machine type (the MPI farm): integers as
// 8 bytes in the machine's byte order, doubles as their 8 raw bytes (so a value
// arrives bit for bit, NaN payloads and signed zeros included), strings as a length and the bytes.
// The farm's handshake checks that every rank stores numbers the same way (engine/mpi_farm.cpp).
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace nw::engine::wire {

class Writer {
 public:
  Writer& u64(std::uint64_t v) { return raw(&v, sizeof v); }
  Writer& f64(double v) { return raw(&v, sizeof v); }
  Writer& str(const std::string& s) {
    u64(s.size());
    out_.append(s);
    return *this;
  }
  Writer& f64s(const std::vector<double>& v) {
    u64(v.size());
    for (double d : v) f64(d);
    return *this;
  }
  const std::string& bytes() const { return out_; }
  std::string take() { return std::move(out_); }

 private:
  Writer& raw(const void* p, std::size_t n) {
    out_.append(static_cast<const char*>(p), n);
    return *this;
  }
  std::string out_;
};

// Reads what a Writer wrote, in the same order, from byte `offset` on; throws std::runtime_error on
// a short message. It refers to `bytes`, which must outlive it (hence no temporaries).
class Reader {
 public:
  explicit Reader(const std::string& bytes, std::size_t offset = 0) : in_(bytes), pos_(offset) {}
  Reader(std::string&&, std::size_t = 0) = delete;
  std::uint64_t u64() {
    std::uint64_t v = 0;
    raw(&v, sizeof v);
    return v;
  }
  double f64() {
    double v = 0;
    raw(&v, sizeof v);
    return v;
  }
  std::string str() {
    const std::uint64_t n = u64();
    need(n);
    std::string s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::vector<double> f64s() {
    const std::uint64_t n = u64();
    need(n * sizeof(double));
    std::vector<double> v(n);
    for (auto& d : v) d = f64();
    return v;
  }
  bool done() const { return pos_ == in_.size(); }

 private:
  void need(std::uint64_t n) const {
    if (n > in_.size() - pos_) throw std::runtime_error("message too short (malformed or truncated)");
  }
  void raw(void* p, std::size_t n) {
    need(n);
    std::memcpy(p, in_.data() + pos_, n);
    pos_ += n;
  }
  const std::string& in_;
  std::size_t pos_;
};

}  // namespace nw::engine::wire
