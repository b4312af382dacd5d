#include "output/series.hpp"

#include <hdf5.h>

#include <algorithm>
#include <fmt/format.h>
#include <stdexcept>

#include "core/error.hpp"

namespace vpump {

struct SeriesFile::Impl {
  hid_t file = -1;
  std::vector<hid_t> datasets;
};

namespace {
void check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5: " + what);
}
}  // namespace

SeriesFile::SeriesFile(const std::string& path, std::vector<std::string> columns, std::vector<std::string> units)
    : impl_(std::make_unique<Impl>()), path_(path), columns_(std::move(columns)), buffer_(columns_.size()) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by return codes
  impl_->file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (impl_->file < 0) throw std::runtime_error("cannot create " + path);
  const hsize_t zero = 0, unlimited = H5S_UNLIMITED, chunk = 4096;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    const hid_t space = H5Screate_simple(1, &zero, &unlimited);
    const hid_t props = H5Pcreate(H5P_DATASET_CREATE);
    check(H5Pset_chunk(props, 1, &chunk), "chunk");
    const hid_t ds = H5Dcreate2(impl_->file, ("/" + columns_[c]).c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, props,
                                H5P_DEFAULT);
    if (ds < 0) throw std::runtime_error("cannot create dataset " + columns_[c] + " in " + path);
    H5Pclose(props);
    H5Sclose(space);
    if (c < units.size()) {
      const hid_t str = H5Tcopy(H5T_C_S1);
      H5Tset_size(str, units[c].size() + 1);
      const hid_t aspace = H5Screate(H5S_SCALAR);
      const hid_t attr = H5Acreate2(ds, "units", str, aspace, H5P_DEFAULT, H5P_DEFAULT);
      check(H5Awrite(attr, str, units[c].c_str()), "units attribute");
      H5Aclose(attr);
      H5Sclose(aspace);
      H5Tclose(str);
    }
    impl_->datasets.push_back(ds);
  }
}

SeriesFile::SeriesFile(const std::string& path, std::vector<std::string> columns, Resume resume)
    : impl_(std::make_unique<Impl>()), path_(path), columns_(std::move(columns)), buffer_(columns_.size()) {
  std::vector<std::string> datasets;
  for (const auto& column : columns_) datasets.push_back("/" + column);
  check_resumable(path, datasets, resume.rows);  // read-only: nothing is cut unless every column can be
  impl_->file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (impl_->file < 0) throw InputError(fmt::format("{}: cannot be opened for appending (truncated or corrupt?)", path));
  const hsize_t rows = resume.rows;
  for (const auto& name : datasets) {
    const hid_t ds = H5Dopen2(impl_->file, name.c_str(), H5P_DEFAULT);
    if (ds < 0) throw InputError(fmt::format("{}: dataset {} cannot be opened for appending", path, name));
    impl_->datasets.push_back(ds);
    if (H5Dset_extent(ds, &rows) < 0) throw InputError(fmt::format("{}: {} cannot be cut to {} rows", path, name, rows));
  }
  written_ = rows;
}

SeriesFile::~SeriesFile() {
  try {
    flush();
  } catch (...) {
  }
  for (hid_t ds : impl_->datasets) H5Dclose(ds);
  if (impl_->file >= 0) H5Fclose(impl_->file);
}

std::uint64_t SeriesFile::buffered_rows() const { return buffer_.empty() ? 0 : buffer_[0].size(); }

void SeriesFile::append(const std::vector<double>& row) {
  if (row.size() != columns_.size()) throw std::logic_error("SeriesFile::append: wrong row width");
  for (std::size_t c = 0; c < row.size(); ++c) buffer_[c].push_back(row[c]);
}

void SeriesFile::flush() {
  const hsize_t n = buffered_rows();
  if (n > 0) {
    const hsize_t start = written_, total = written_ + n;
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const hid_t ds = impl_->datasets[c];
      check(H5Dset_extent(ds, &total), "extend " + columns_[c]);
      const hid_t fspace = H5Dget_space(ds);
      check(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &start, nullptr, &n, nullptr), "select");
      const hid_t mspace = H5Screate_simple(1, &n, nullptr);
      check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, buffer_[c].data()), "write " + columns_[c]);
      H5Sclose(mspace);
      H5Sclose(fspace);
      buffer_[c].clear();
    }
    written_ = total;
  }
  check(H5Fflush(impl_->file, H5F_SCOPE_GLOBAL), "flush");
}

void SeriesFile::attribute(const std::string& name, double value) {
  if (H5Aexists(impl_->file, name.c_str()) > 0) check(H5Adelete(impl_->file, name.c_str()), "replace attribute " + name);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(impl_->file, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), "attribute " + name);
  H5Aclose(attr);
  H5Sclose(space);
}

long long SeriesFile::handle() const { return impl_->file; }

namespace {
hid_t link_props() {
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  return lcpl;
}
void units_attribute(hid_t ds, const std::string& units) {
  const hid_t str = H5Tcopy(H5T_C_S1);
  H5Tset_size(str, units.size() + 1);
  const hid_t aspace = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(ds, "units", str, aspace, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(attr, str, units.c_str()), "units attribute");
  H5Aclose(attr);
  H5Sclose(aspace);
  H5Tclose(str);
}
}  // namespace

void SeriesFile::write_dataset(const std::string& name, const std::vector<std::size_t>& dims,
                               const std::vector<double>& values, const std::string& units) {
  std::vector<hsize_t> d(dims.begin(), dims.end());
  std::size_t n = 1;
  for (auto x : dims) n *= x;
  if (n != values.size() || d.empty() || d.size() > 2) throw std::logic_error("write_dataset: bad shape for " + name);
  if (H5Lexists(impl_->file, name.c_str(), H5P_DEFAULT) > 0)
    check(H5Ldelete(impl_->file, name.c_str(), H5P_DEFAULT), "replace " + name);
  const hid_t space = H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr);
  const hid_t lcpl = link_props();
  const hid_t ds = H5Dcreate2(impl_->file, name.c_str(), H5T_NATIVE_DOUBLE, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
  H5Pclose(lcpl);
  if (ds < 0) throw std::runtime_error("cannot create dataset " + name);
  if (n > 0) check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "write " + name);
  units_attribute(ds, units);
  H5Dclose(ds);
  H5Sclose(space);
}

MatrixSeries::MatrixSeries(SeriesFile& file, const std::string& name, std::size_t width, const std::string& units)
    : width_(width) {
  const hsize_t zero[2] = {0, width}, max[2] = {H5S_UNLIMITED, width};
  const hsize_t chunk[2] = {std::max<hsize_t>(1, 16384 / std::max<std::size_t>(width, 1)), std::max<hsize_t>(width, 1)};
  const hid_t space = H5Screate_simple(2, zero, max);
  const hid_t props = H5Pcreate(H5P_DATASET_CREATE);
  check(H5Pset_chunk(props, 2, chunk), "chunk");
  const hid_t lcpl = link_props();
  const hid_t ds = H5Dcreate2(static_cast<hid_t>(file.handle()), name.c_str(), H5T_NATIVE_DOUBLE, space, lcpl, props,
                              H5P_DEFAULT);
  H5Pclose(lcpl);
  H5Pclose(props);
  H5Sclose(space);
  if (ds < 0) throw std::runtime_error("cannot create dataset " + name);
  units_attribute(ds, units);
  dataset_ = ds;
}

MatrixSeries::MatrixSeries(SeriesFile& file, const std::string& name, std::size_t width, SeriesFile::Resume resume)
    : width_(width) {
  const hid_t ds = H5Dopen2(static_cast<hid_t>(file.handle()), name.c_str(), H5P_DEFAULT);
  if (ds < 0) throw InputError(fmt::format("{}: no dataset {}; accepted: the series.h5 of the checkpoint's run", file.path(), name));
  dataset_ = ds;
  const hid_t space = H5Dget_space(ds);
  hsize_t dims[2] = {0, 0};
  const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
  H5Sclose(space);
  if (rank != 2 || dims[1] != width || dims[0] < resume.rows)
    throw InputError(fmt::format("{}: {} is not [>= {} x {}]; accepted: the series.h5 of the checkpoint's run", file.path(),
                                 name, resume.rows, width));
  const hsize_t total[2] = {resume.rows, width};
  if (H5Dset_extent(ds, total) < 0) throw InputError(fmt::format("{}: {} cannot be cut to {} rows", file.path(), name, resume.rows));
  written_ = resume.rows;
}

MatrixSeries::~MatrixSeries() {
  try {
    flush();
  } catch (...) {
  }
  if (dataset_ >= 0) H5Dclose(static_cast<hid_t>(dataset_));
}

void MatrixSeries::append(const std::vector<double>& row) {
  if (row.size() != width_) throw std::logic_error("MatrixSeries::append: wrong row width");
  buffer_.insert(buffer_.end(), row.begin(), row.end());
}

void MatrixSeries::flush() {
  if (width_ == 0 || buffer_.empty()) return;
  const hid_t ds = static_cast<hid_t>(dataset_);
  const hsize_t n = buffer_.size() / width_;
  const hsize_t start[2] = {written_, 0}, count[2] = {n, width_}, total[2] = {written_ + n, width_};
  check(H5Dset_extent(ds, total), "extend");
  const hid_t fspace = H5Dget_space(ds);
  check(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr), "select");
  const hid_t mspace = H5Screate_simple(2, count, nullptr);
  check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, buffer_.data()), "write");
  H5Sclose(mspace);
  H5Sclose(fspace);
  buffer_.clear();
  written_ += n;
}

void check_resumable(const std::string& path, const std::vector<std::string>& datasets, std::uint64_t rows) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string accepted = "accepted: the series.h5 of the run that wrote the checkpoint";
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError(fmt::format("{}: the run's series cannot be read as HDF5 (missing, truncated or corrupt); {}", path, accepted));
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw InputError(fmt::format("{}: the run's series cannot be opened (truncated or corrupt?); {}", path, accepted));
  std::string problem;
  for (const auto& name : datasets) {
    const hid_t ds = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    if (ds < 0) {
      problem = fmt::format("no dataset {}", name);
      break;
    }
    const hid_t space = H5Dget_space(ds);
    hsize_t dims[2] = {0, 0};
    const int rank = space < 0 ? -1 : H5Sget_simple_extent_dims(space, dims, nullptr);
    if (space >= 0) H5Sclose(space);
    H5Dclose(ds);
    if (rank < 1 || dims[0] < rows) {
      problem = fmt::format("{} holds {} rows, the checkpoint needs {}", name, rank < 1 ? 0 : dims[0], rows);
      break;
    }
  }
  H5Fclose(file);
  if (!problem.empty()) throw InputError(fmt::format("{}: {}; {}", path, problem, accepted));
}

std::vector<double> read_series(const std::string& path, const std::string& dataset) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw InputError(path + ": not a readable HDF5 file");
  const hid_t ds = H5Dopen2(file, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) {
    H5Fclose(file);
    throw InputError(fmt::format("{}: no dataset {}", path, dataset));
  }
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  const int rank = H5Sget_simple_extent_dims(space, &n, nullptr);
  std::vector<double> out;
  if (rank == 1) {
    out.resize(n);
    if (n > 0 && H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) out.clear();
  }
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(file);
  if (rank != 1) throw InputError(fmt::format("{}: dataset {} is not one-dimensional", path, dataset));
  return out;
}

}  // namespace vpump
