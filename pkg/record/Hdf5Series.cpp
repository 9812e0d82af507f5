#include "pkg/record/Hdf5Series.hpp"

#include "pkg/record/Hdf5File.hpp"

#include <algorithm>

namespace compacta {

Hdf5Series::Hdf5Series(Hdf5File& file, const std::string& path, Type type, std::vector<hsize_t> rowShape,
                       const std::string& unit, hsize_t rowsPerChunk)
    : file_(&file), path_(path), rowShape_(std::move(rowShape)) {
    hid_t fileType;
    switch (type) {
        case Type::Float64: fileType = H5T_IEEE_F64LE; memType_ = H5T_NATIVE_DOUBLE; break;
        case Type::Int64: fileType = H5T_STD_I64LE; memType_ = H5T_NATIVE_LLONG; break;
        default: fileType = H5T_STD_I32LE; memType_ = H5T_NATIVE_INT; break;
    }
    if (file.appending()) {
        openExisting(file, fileType);
        return;
    }
    std::vector<hsize_t> dims{0}, maxDims{H5S_UNLIMITED}, chunk{rowsPerChunk};
    for (hsize_t d : rowShape_) {
        dims.push_back(d);
        maxDims.push_back(d);
        chunk.push_back(d > 0 ? d : 1);
    }
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxDims.data());
    const hid_t props = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(props, static_cast<int>(chunk.size()), chunk.data());
    // A Fletcher-32 checksum per chunk, which HDF5 verifies on every read: the file format checksums only its
    // metadata, and a flipped bit in the data would read as a number. Only for one-row chunks (a record's
    // positions), which are written once: a chunk shared by several records is rewritten in place at every
    // record, and a SWMR reader polling the live file would catch it half written and fail its checksum.
    if (rowsPerChunk == 1) H5Pset_fletcher32(props);
    id_ = H5Dcreate2(file.id(), path.c_str(), fileType, space, H5P_DEFAULT, props, H5P_DEFAULT);
    H5Pclose(props);
    H5Sclose(space);
    file.check(id_, "cannot create dataset " + path);
    if (!unit.empty()) file.setAttribute(path, "unit", unit);
}

void Hdf5Series::openExisting(const Hdf5File& file, hid_t fileType) {
    id_ = file.exists(path_) ? H5Dopen2(file.id(), path_.c_str(), H5P_DEFAULT) : -1;
    file.check(id_, "the recording to append to has no dataset " + path_);
    const hid_t space = H5Dget_space(id_), type = H5Dget_type(id_);
    const int rank = H5Sget_simple_extent_ndims(space);
    std::vector<hsize_t> dims(rank > 0 ? rank : 0);
    if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    const bool sameType = H5Tequal(type, fileType) > 0;
    H5Tclose(type);
    H5Sclose(space);
    const bool sameRows = rank == static_cast<int>(rowShape_.size()) + 1 &&
                          std::equal(rowShape_.begin(), rowShape_.end(), dims.begin() + 1);
    if (!sameType || !sameRows) {
        H5Dclose(id_);  // the constructor throws: no destructor will close it
        id_ = -1;
        file.check(-1, "dataset " + path_ + " has another type or row shape than the recorder writes");
    }
    rows_ = dims[0];
}

Hdf5Series::Hdf5Series(Hdf5Series&& other) noexcept
    : file_(other.file_), path_(std::move(other.path_)), id_(other.id_), memType_(other.memType_),
      rowShape_(std::move(other.rowShape_)), rows_(other.rows_) {
    other.id_ = -1;
}

Hdf5Series::~Hdf5Series() {
    if (id_ >= 0) H5Dclose(id_);
}

void Hdf5Series::append(const void* data, hsize_t rows) {
    if (rows == 0) return;
    std::vector<hsize_t> dims{rows_ + rows}, start{rows_}, count{rows};
    for (hsize_t d : rowShape_) {
        dims.push_back(d);
        start.push_back(0);
        count.push_back(d);
    }
    file_->check(H5Dset_extent(id_, dims.data()), "cannot extend " + path_);
    const hid_t fileSpace = H5Dget_space(id_);
    H5Sselect_hyperslab(fileSpace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
    const hid_t memSpace = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
    const herr_t status = H5Dwrite(id_, memType_, memSpace, fileSpace, H5P_DEFAULT, data);
    H5Sclose(memSpace);
    H5Sclose(fileSpace);
    file_->check(status, "cannot write to " + path_);
    rows_ += rows;
}

}  // namespace compacta
