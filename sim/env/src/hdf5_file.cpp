#include "hdf5_file.h"

#include <mutex>

namespace datnav::hdf5 {
namespace {

// HDF5's automatic error stack printing would dump pages for one bad file.
// H5dont_atexit (before anything initialises the library): a file whose
// close failed (disk full) stays in HDF5's ID table, and the library's
// exit-time clean-up then crashes in H5F__close_cb (seen with 1.10.8: exit
// 139 after the clear message). Every file datnav writes is closed, and its
// close checked, before the process ends, so that clean-up has nothing to do.
// The automatic printing is a per-thread setting in a thread-safe HDF5 (an
// eval worker opening a truncated features.h5 printed the whole stack), so it
// is turned off once in every thread that opens a file.
void quiet_library() {
  static std::once_flag once;
  std::call_once(once, [] { H5dont_atexit(); });
  thread_local bool quiet = false;
  if (!quiet) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    quiet = true;
  }
}

}  // namespace

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    close();
    id_ = o.id_;
    kind_ = o.kind_;
    o.id_ = -1;
  }
  return *this;
}

herr_t Handle::release_and_close() {
  if (id_ < 0) return 0;
  herr_t result = 0;
  switch (kind_) {
    case Kind::File:
      result = H5Fclose(id_);
      break;
    default:
      close();
      return 0;
  }
  id_ = -1;
  return result;
}

void Handle::close() {
  if (id_ < 0) return;
  switch (kind_) {
    case Kind::File:
      H5Fclose(id_);
      break;
    case Kind::Dataset:
      H5Dclose(id_);
      break;
    case Kind::Dataspace:
      H5Sclose(id_);
      break;
    case Kind::Property:
      H5Pclose(id_);
      break;
    case Kind::Group:
      H5Gclose(id_);
      break;
    case Kind::Attribute:
      H5Aclose(id_);
      break;
    case Kind::Type:
      H5Tclose(id_);
      break;
  }
  id_ = -1;
}

template <>
hid_t native_type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}
template <>
hid_t native_type<std::int8_t>() {
  return H5T_NATIVE_INT8;
}
template <>
hid_t native_type<std::int16_t>() {
  return H5T_NATIVE_INT16;
}
template <>
hid_t native_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
hid_t native_type<std::uint32_t>() {
  return H5T_NATIVE_UINT32;
}
template <>
hid_t native_type<float>() {
  return H5T_NATIVE_FLOAT;
}

// HDF5 keeps the messages of a failed call on the calling thread's error
// stack (strings it strdup'ed) until the stack is cleared; a worker thread
// that ended with them there leaked them (LeakSanitizer, in the truncated
// features.h5 test). Cleared with every failure datnav reports.
Error File::fail(const std::string& what) const {
  H5Eclear2(H5E_DEFAULT);
  return make_error(path_, what);
}

Expected<File> File::create(const std::string& path) {
  quiet_library();
  File f;
  f.path_ = path;
  // No object times: the same content gives the same bytes (the root group's
  // here, each dataset's in create_dataset()).
  Handle creation(H5Pcreate(H5P_FILE_CREATE), Handle::Kind::Property);
  H5Pset_obj_track_times(creation.get(), false);
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, creation.get(), H5P_DEFAULT);
  if (id < 0) return f.fail("cannot be created (HDF5)");
  f.file_ = Handle(id, Handle::Kind::File);
  return f;
}

Expected<File> File::open(const std::string& path) {
  quiet_library();
  File f;
  f.path_ = path;
  if (H5Fis_hdf5(path.c_str()) <= 0) return f.fail("missing or not an HDF5 file");
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) return f.fail("cannot be opened (corrupt HDF5 file?)");
  f.file_ = Handle(id, Handle::Kind::File);
  return f;
}

bool File::has(const std::string& name) const {
  return H5Lexists(file_.get(), name.c_str(), H5P_DEFAULT) > 0;
}

template <class T>
Expected<bool> File::create_dataset(const std::string& name, const std::vector<hsize_t>& dims,
                                    const std::vector<hsize_t>& chunk, int deflate) {
  Handle space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), Handle::Kind::Dataspace);
  if (!space.valid()) return fail(name + ": bad dataspace");
  Handle props(H5Pcreate(H5P_DATASET_CREATE), Handle::Kind::Property);
  H5Pset_obj_track_times(props.get(), false);  // reproducible bytes (File::create)
  bool empty = false;
  for (hsize_t d : dims) empty = empty || d == 0;
  if (!chunk.empty() && !empty) {
    H5Pset_chunk(props.get(), int(chunk.size()), chunk.data());
    if (deflate > 0) {
      H5Pset_shuffle(props.get());
      H5Pset_deflate(props.get(), unsigned(deflate));
    }
  }
  Handle set(H5Dcreate2(file_.get(), name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT,
                        props.get(), H5P_DEFAULT),
             Handle::Kind::Dataset);
  if (!set.valid()) return fail(name + ": cannot create the dataset");
  return true;
}

template <class T>
Expected<bool> File::write(const std::string& name, const std::vector<hsize_t>& dims, const T* data,
                           const std::vector<hsize_t>& chunk, int deflate) {
  auto created = create_dataset<T>(name, dims, chunk, deflate);
  if (!created) return created.error();
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  if (total == 0) return true;
  Handle set(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), Handle::Kind::Dataset);
  if (H5Dwrite(set.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    return fail(name + ": write failed (disk full?)");
  return true;
}

namespace {
// Selects rows [first, first + count) of a dataset; returns (file space, memory space).
bool select_rows(hid_t set, hsize_t first, hsize_t count, Handle& file_space, Handle& mem_space) {
  file_space = Handle(H5Dget_space(set), Handle::Kind::Dataspace);
  const int rank = H5Sget_simple_extent_ndims(file_space.get());
  if (rank < 1) return false;
  std::vector<hsize_t> dims(rank), start(rank, 0), size;
  H5Sget_simple_extent_dims(file_space.get(), dims.data(), nullptr);
  if (first + count > dims[0]) return false;
  size = dims;
  start[0] = first;
  size[0] = count;
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, size.data(),
                          nullptr) < 0)
    return false;
  mem_space = Handle(H5Screate_simple(rank, size.data(), nullptr), Handle::Kind::Dataspace);
  return mem_space.valid();
}
}  // namespace

hid_t File::rows_dataset(const std::string& name) const {
  if (!rows_set_.valid() || rows_name_ != name) {
    rows_set_ = Handle(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), Handle::Kind::Dataset);
    rows_name_ = name;
  }
  return rows_set_.get();
}

template <class T>
Expected<bool> File::write_rows(const std::string& name, hsize_t first, hsize_t count,
                                const T* data) {
  const hid_t set = rows_dataset(name);
  if (set < 0) return fail(name + ": no such dataset");
  Handle file_space, mem_space;
  if (!select_rows(set, first, count, file_space, mem_space))
    return fail(name + ": rows out of range");
  if (H5Dwrite(set, native_type<T>(), mem_space.get(), file_space.get(), H5P_DEFAULT, data) < 0)
    return fail(name + ": write failed (disk full?)");
  return true;
}

template <class T>
Expected<bool> File::read_rows(const std::string& name, hsize_t first, hsize_t count,
                               T* data) const {
  const hid_t set = rows_dataset(name);
  if (set < 0) return fail("no dataset \"" + name + "\"");
  Handle file_space, mem_space;
  if (!select_rows(set, first, count, file_space, mem_space))
    return fail(name + ": rows out of range");
  if (H5Dread(set, native_type<T>(), mem_space.get(), file_space.get(), H5P_DEFAULT, data) < 0)
    return fail(name + ": read failed (corrupt file?)");
  return true;
}

Expected<std::vector<hsize_t>> File::shape(const std::string& name) const {
  if (!has(name)) return fail("no dataset \"" + name + "\"");
  Handle set(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), Handle::Kind::Dataset);
  if (!set.valid()) return fail(name + ": cannot open the dataset");
  Handle space(H5Dget_space(set.get()), Handle::Kind::Dataspace);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) return fail(name + ": bad dataspace");
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

template <class T>
Expected<std::vector<T>> File::read(const std::string& name, const std::vector<hsize_t>& dims,
                                    std::vector<hsize_t>* shape_out) const {
  auto found = shape(name);
  if (!found) return found.error();
  const std::vector<hsize_t>& actual = *found;
  auto text = [](const std::vector<hsize_t>& d) {
    std::string s = "[";
    for (std::size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
    return s + "]";
  };
  if (!dims.empty() && dims != actual)
    return fail(name + ": shape " + text(actual) + ", expected " + text(dims));
  Handle set(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), Handle::Kind::Dataset);
  Handle type(H5Dget_type(set.get()), Handle::Kind::Type);
  if (H5Tget_class(type.get()) != H5Tget_class(native_type<T>()) ||
      H5Tget_size(type.get()) != sizeof(T))
    return fail(name + ": unexpected element type");
  hsize_t total = 1;
  for (hsize_t d : actual) total *= d;
  std::vector<T> out(total);
  if (total > 0 &&
      H5Dread(set.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    return fail(name + ": read failed (corrupt file?)");
  if (shape_out) *shape_out = actual;
  return out;
}

Expected<bool> File::set_attribute(const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), Handle::Kind::Type);
  H5Tset_size(type.get(), value.size() + 1);
  Handle space(H5Screate(H5S_SCALAR), Handle::Kind::Dataspace);
  Handle attr(
      H5Acreate2(file_.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
      Handle::Kind::Attribute);
  if (!attr.valid() || H5Awrite(attr.get(), type.get(), value.c_str()) < 0)
    return fail("attribute " + name + ": write failed");
  return true;
}

Expected<std::string> File::attribute(const std::string& name) const {
  if (H5Aexists(file_.get(), name.c_str()) <= 0) return fail("no attribute \"" + name + "\"");
  Handle attr(H5Aopen(file_.get(), name.c_str(), H5P_DEFAULT), Handle::Kind::Attribute);
  Handle type(H5Aget_type(attr.get()), Handle::Kind::Type);
  if (H5Tget_class(type.get()) != H5T_STRING) return fail("attribute " + name + ": not a string");
  if (H5Tis_variable_str(type.get()) > 0) return fail("attribute " + name + ": variable string");
  std::string value(H5Tget_size(type.get()), '\0');
  if (H5Aread(attr.get(), type.get(), value.data()) < 0)
    return fail("attribute " + name + ": read failed");
  value.resize(value.find('\0') == std::string::npos ? value.size() : value.find('\0'));
  return value;
}

Expected<bool> File::close() {
  if (!file_.valid()) return true;
  rows_set_.close();
  rows_name_.clear();
  const hid_t id = file_.get();
  const bool flushed = H5Fflush(id, H5F_SCOPE_LOCAL) >= 0;
  // Close once whatever happened: a second try would fail the same way.
  const bool closed = file_.release_and_close() >= 0;
  if (!flushed || !closed) return fail("write failed while closing the file (disk full?)");
  return true;
}

// NOLINTBEGIN(bugprone-macro-parentheses): T is a type
#define DATNAV_HDF5_INSTANTIATE(T)                                                                 \
  template Expected<bool> File::write<T>(const std::string&, const std::vector<hsize_t>&,          \
                                         const T*, const std::vector<hsize_t>&, int);              \
  template Expected<bool> File::create_dataset<T>(const std::string&, const std::vector<hsize_t>&, \
                                                  const std::vector<hsize_t>&, int);               \
  template Expected<bool> File::write_rows<T>(const std::string&, hsize_t, hsize_t, const T*);     \
  template Expected<bool> File::read_rows<T>(const std::string&, hsize_t, hsize_t, T*) const;      \
  template Expected<std::vector<T>> File::read<T>(const std::string&, const std::vector<hsize_t>&, \
                                                  std::vector<hsize_t>*) const;
DATNAV_HDF5_INSTANTIATE(std::uint8_t)
DATNAV_HDF5_INSTANTIATE(std::int8_t)
DATNAV_HDF5_INSTANTIATE(std::int16_t)
DATNAV_HDF5_INSTANTIATE(std::int32_t)
DATNAV_HDF5_INSTANTIATE(std::uint32_t)
DATNAV_HDF5_INSTANTIATE(float)
#undef DATNAV_HDF5_INSTANTIATE
// NOLINTEND(bugprone-macro-parentheses)

}  // namespace datnav::hdf5
