#include "output/checkpoint.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <stdexcept>

#include "core/error.hpp"

namespace vpump {

namespace {
void check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5 checkpoint: " + what);
}
hid_t id(long long v) { return static_cast<hid_t>(v); }

/// A scalar attribute of any HDF5 type on the root group.
void write_attribute(hid_t file, const std::string& name, hid_t type, const void* value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (attr < 0) throw std::runtime_error("HDF5 checkpoint: cannot create attribute " + name);
  check(H5Awrite(attr, type, value), "attribute " + name);
  H5Aclose(attr);
  H5Sclose(space);
}

/// Makes the file's bytes durable before the rename publishes them.
void sync_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw std::runtime_error("cannot reopen " + path + " to sync it");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw std::runtime_error("cannot sync " + path);
}
}  // namespace

std::uint64_t fnv1a(const double* data, std::size_t n) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  std::uint64_t h = 14695981039346656037ULL;
  for (std::size_t i = 0; i < n * sizeof(double); ++i) {
    h ^= bytes[i];
    h *= 1099511628211ULL;
  }
  return h;
}

CheckpointWriter::CheckpointWriter(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp") {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  file_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw std::runtime_error("cannot create checkpoint " + tmp_);
  text("format", checkpoint_format);
}

CheckpointWriter::~CheckpointWriter() {
  if (file_ >= 0) {
    H5Fclose(id(file_));
    std::remove(tmp_.c_str());
  }
}

void CheckpointWriter::text(const std::string& name, const std::string& value) {
  const hid_t str = H5Tcopy(H5T_C_S1);
  H5Tset_size(str, value.size() + 1);
  write_attribute(id(file_), name, str, value.c_str());
  H5Tclose(str);
}

void CheckpointWriter::integer(const std::string& name, long long value) {
  write_attribute(id(file_), name, H5T_NATIVE_LLONG, &value);
}

void CheckpointWriter::real(const std::string& name, double value) {
  write_attribute(id(file_), name, H5T_NATIVE_DOUBLE, &value);
}

void CheckpointWriter::array(const std::string& name, const double* data, std::size_t n) {
  const hsize_t dims = n;
  const hid_t space = H5Screate_simple(1, &dims, nullptr);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const hid_t ds = H5Dcreate2(id(file_), name.c_str(), H5T_NATIVE_DOUBLE, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
  H5Pclose(lcpl);
  H5Sclose(space);
  if (ds < 0) throw std::runtime_error("HDF5 checkpoint: cannot create dataset " + name);
  if (n > 0) check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
  const std::uint64_t hash = fnv1a(data, n);
  const hid_t aspace = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(ds, "fnv1a", H5T_NATIVE_UINT64, aspace, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(attr, H5T_NATIVE_UINT64, &hash), "hash of " + name);
  H5Aclose(attr);
  H5Sclose(aspace);
  H5Dclose(ds);
}

void CheckpointWriter::commit() {
  check(H5Fclose(id(file_)), "close " + tmp_);
  file_ = -1;
  sync_file(tmp_);
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot rename {} to {}: {}", tmp_, path_, ec.message()));
  const std::string dir = std::filesystem::path(path_).parent_path().string();
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

CheckpointReader::CheckpointReader(std::string path) : path_(std::move(path)) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::filesystem::is_regular_file(path_)) fail("no such file; accepted: a checkpoint.h5 written by vpump");
  if (H5Fis_hdf5(path_.c_str()) <= 0) fail("not an HDF5 file (truncated or corrupt?)");
  file_ = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) fail("cannot be opened as HDF5 (truncated or corrupt?)");
  std::string format;
  try {
    format = text("format");
  } catch (const InputError&) {
    fail("not a vpump checkpoint (no format tag)");
  }
  if (format != checkpoint_format)
    fail(fmt::format("format '{}'; accepted: {}", format, checkpoint_format));
}

CheckpointReader::~CheckpointReader() {
  if (file_ >= 0) H5Fclose(id(file_));
}

void CheckpointReader::fail(const std::string& what) const {
  throw InputError(fmt::format("{}: checkpoint {}", path_, what));
}

std::string CheckpointReader::text(const std::string& name) const {
  const hid_t attr = H5Aopen(id(file_), name.c_str(), H5P_DEFAULT);
  if (attr < 0) fail("has no entry '" + name + "'");
  const hid_t type = H5Aget_type(attr);
  std::string out;
  bool ok = H5Tget_class(type) == H5T_STRING && !H5Tis_variable_str(type);
  if (ok) {
    std::vector<char> buf(H5Tget_size(type) + 1, '\0');
    ok = H5Aread(attr, type, buf.data()) >= 0;
    out = buf.data();
  }
  H5Tclose(type);
  H5Aclose(attr);
  if (!ok) fail("entry '" + name + "' is not readable text");
  return out;
}

long long CheckpointReader::integer(const std::string& name) const {
  const hid_t attr = H5Aopen(id(file_), name.c_str(), H5P_DEFAULT);
  if (attr < 0) fail("has no entry '" + name + "'");
  long long v = 0;
  const bool ok = H5Aread(attr, H5T_NATIVE_LLONG, &v) >= 0;
  H5Aclose(attr);
  if (!ok) fail("entry '" + name + "' is not a readable integer");
  return v;
}

double CheckpointReader::real(const std::string& name) const {
  const hid_t attr = H5Aopen(id(file_), name.c_str(), H5P_DEFAULT);
  if (attr < 0) fail("has no entry '" + name + "'");
  double v = 0;
  const bool ok = H5Aread(attr, H5T_NATIVE_DOUBLE, &v) >= 0;
  H5Aclose(attr);
  if (!ok) fail("entry '" + name + "' is not a readable number");
  return v;
}

std::vector<double> CheckpointReader::array(const std::string& name) const {
  const hid_t ds = H5Dopen2(id(file_), name.c_str(), H5P_DEFAULT);
  if (ds < 0) fail("has no array '" + name + "'");
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  const int rank = H5Sget_simple_extent_dims(space, &n, nullptr);
  H5Sclose(space);
  std::vector<double> out;
  bool ok = rank == 1;
  if (ok) {
    out.resize(n);
    ok = n == 0 || H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) >= 0;
  }
  std::uint64_t hash = 0;
  bool hashed = false;
  if (ok) {
    const hid_t attr = H5Aopen(ds, "fnv1a", H5P_DEFAULT);
    if (attr >= 0) {
      hashed = H5Aread(attr, H5T_NATIVE_UINT64, &hash) >= 0;
      H5Aclose(attr);
    }
  }
  H5Dclose(ds);
  if (!ok) fail("array '" + name + "' cannot be read (truncated or corrupt?)");
  if (!hashed) fail("array '" + name + "' has no hash");
  if (fnv1a(out.data(), out.size()) != hash) fail("array '" + name + "' does not match its hash (corrupt)");
  return out;
}

namespace {
herr_t collect_dataset(hid_t, const char* name, const H5O_info_t* info, void* data) {
  if (info->type == H5O_TYPE_DATASET) static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}
}  // namespace

void CheckpointReader::verify() const {
  std::vector<std::string> names;
  if (H5Ovisit(id(file_), H5_INDEX_NAME, H5_ITER_NATIVE, collect_dataset, &names) < 0)
    fail("cannot be listed (truncated or corrupt?)");
  for (const auto& name : names) (void)array(name);
}

void CheckpointReader::array_into(const std::string& name, double* data, std::size_t n) const {
  const std::vector<double> v = array(name);
  if (v.size() != n)
    fail(fmt::format("array '{}' holds {} values, this run needs {} (another grid or structure?)", name, v.size(), n));
  std::memcpy(data, v.data(), n * sizeof(double));
}

}  // namespace vpump
