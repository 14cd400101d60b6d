// A thin RAII layer over the HDF5 C API for the state cache (private to
// datnav_sim: HDF5 types never reach public headers). Every failure becomes an
// Error naming the file and the dataset; the library's own error printing is
// switched off so that a corrupt file gives one message, not a stack dump.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav::hdf5 {

// Owns one hid_t and closes it with the matching H5*close.
class Handle {
 public:
  enum class Kind { File, Dataset, Dataspace, Property, Group, Attribute, Type };
  Handle() = default;
  Handle(hid_t id, Kind kind) : id_(id), kind_(kind) {}
  Handle(Handle&& o) noexcept : id_(o.id_), kind_(o.kind_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { close(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void close();
  // Closes (files: H5Fclose) and returns the close's status; the handle is
  // empty afterwards even when the close failed.
  herr_t release_and_close();

 private:
  hid_t id_ = -1;
  Kind kind_ = Kind::File;
};

// Element type tags for the typed helpers.
template <class T>
hid_t native_type();

class File {
 public:
  // Creates (truncates) `path` for writing, or opens it read-only.
  static Expected<File> create(const std::string& path);
  static Expected<File> open(const std::string& path);

  // A whole dataset of `dims` (row-major) from `data`; `chunk` (same rank)
  // enables chunking, `deflate` > 0 gzip at that level.
  template <class T>
  Expected<bool> write(const std::string& name, const std::vector<hsize_t>& dims, const T* data,
                       const std::vector<hsize_t>& chunk = {}, int deflate = 0);
  // Creates an empty chunked dataset to be filled slab by slab with write_rows().
  template <class T>
  Expected<bool> create_dataset(const std::string& name, const std::vector<hsize_t>& dims,
                                const std::vector<hsize_t>& chunk, int deflate);
  // Rows [first, first + count) of the first dimension.
  template <class T>
  Expected<bool> write_rows(const std::string& name, hsize_t first, hsize_t count, const T* data);
  template <class T>
  Expected<bool> read_rows(const std::string& name, hsize_t first, hsize_t count, T* data) const;

  // Reads a whole dataset; fails when its shape differs from `dims` (an empty
  // `dims` accepts any shape) or its element class differs from T's.
  template <class T>
  Expected<std::vector<T>> read(const std::string& name, const std::vector<hsize_t>& dims = {},
                                std::vector<hsize_t>* shape = nullptr) const;
  Expected<std::vector<hsize_t>> shape(const std::string& name) const;
  bool has(const std::string& name) const;

  Expected<bool> set_attribute(const std::string& name, const std::string& value);
  Expected<std::string> attribute(const std::string& name) const;

  // Flushes and closes; reports a failure of the final write.
  Expected<bool> close();
  const std::string& path() const { return path_; }

 private:
  Handle file_;
  std::string path_;
  // The dataset read_rows() / write_rows() used last, kept open (declared
  // after file_, so it is closed first).
  mutable Handle rows_set_;
  mutable std::string rows_name_;
  hid_t rows_dataset(const std::string& name) const;
  Error fail(const std::string& what) const;
};

}  // namespace datnav::hdf5
