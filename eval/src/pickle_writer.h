// A minimal writer of Python pickles (protocol 3), enough for the original
// test_val_split files that the DAT code opens with pickle.load(): lists,
// dicts with string keys, strings, and float64 NumPy arrays (the opcodes NumPy
// 1.x itself writes for an ndarray, so numpy.core.multiarray._reconstruct
// rebuilds it). Private to datnav_eval.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace datnav::pickle {

static_assert(std::endian::native == std::endian::little, "pickled arrays are little-endian");

class Writer {
 public:
  Writer() { out_ += "\x80\x03"; }  // PROTO 3

  void begin_list() { out_ += "]("; }  // EMPTY_LIST, MARK
  void end_list() { out_ += 'e'; }     // APPENDS
  void begin_dict() { out_ += "}("; }  // EMPTY_DICT, MARK
  void end_dict() { out_ += 'u'; }     // SETITEMS
  void string(const std::string& s) {  // BINUNICODE (UTF-8)
    out_ += 'X';
    u32(static_cast<std::uint32_t>(s.size()));
    out_ += s;
  }
  void small_int(int v) {  // BININT1 (0..255) or BININT
    if (v >= 0 && v < 256) {
      out_ += 'K';
      out_ += static_cast<char>(v);
    } else {
      out_ += 'J';
      u32(static_cast<std::uint32_t>(v));
    }
  }
  // A C-order float64 array of shape (rows, cols).
  void float64_array(const std::vector<double>& values, int rows, int cols) {
    out_ += "cnumpy.core.multiarray\n_reconstruct\n";
    out_ += "cnumpy\nndarray\n";
    small_int(0);
    out_ += '\x85';  // TUPLE1: shape (0,)
    out_ +=
        "C\x01"
        "b";           // SHORT_BINBYTES b'b'
    out_ += "\x87R(";  // TUPLE3, REDUCE, MARK (the array's state)
    small_int(1);      // version
    small_int(rows);
    small_int(cols);
    out_ += '\x86';  // TUPLE2: shape
    out_ += "cnumpy\ndtype\n";
    string("f8");
    out_ += "\x89\x88\x87R(";  // False, True, TUPLE3, REDUCE, MARK (the dtype's state)
    small_int(3);
    string("<");
    out_ += "NNN";
    small_int(-1);
    small_int(-1);
    small_int(0);
    out_ += "tb";    // TUPLE, BUILD: dtype('<f8')
    out_ += '\x89';  // not Fortran order
    out_ += 'B';     // BINBYTES: the data, little-endian
    u32(static_cast<std::uint32_t>(values.size() * sizeof(double)));
    for (double v : values) {
      unsigned char bytes[8];
      std::memcpy(bytes, &v, 8);
      out_.append(reinterpret_cast<const char*>(bytes), 8);
    }
    out_ += "tb";  // TUPLE, BUILD
  }
  // The finished pickle.
  std::string finish() { return out_ + '.'; }

 private:
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_ += static_cast<char>((v >> (8 * i)) & 0xff);
  }
  std::string out_;
};

}  // namespace datnav::pickle
