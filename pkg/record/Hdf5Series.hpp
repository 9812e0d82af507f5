#pragma once
#include <hdf5.h>

#include <string>
#include <vector>

namespace compacta {

class Hdf5File;

// A dataset that grows by rows along its first dimension (chunked, unlimited): a time series, or the
// concatenated contact lists of all records. In a file opened for appending it opens the dataset of that path,
// which must have the type and row shape given, and appends after its rows.
class Hdf5Series {
public:
    enum class Type { Float64, Int64, Int32 };
    Hdf5Series(Hdf5File& file, const std::string& path, Type type, std::vector<hsize_t> rowShape,
               const std::string& unit, hsize_t rowsPerChunk);
    Hdf5Series(Hdf5Series&& other) noexcept;
    Hdf5Series(const Hdf5Series&) = delete;
    Hdf5Series& operator=(const Hdf5Series&) = delete;
    Hdf5Series& operator=(Hdf5Series&&) = delete;
    ~Hdf5Series();

    // Appends `rows` rows from data (native type matching Type, row-major).
    void append(const void* data, hsize_t rows);
    hsize_t rows() const { return rows_; }
    const std::string& path() const { return path_; }

private:
    void openExisting(const Hdf5File& file, hid_t fileType);
    const Hdf5File* file_;
    std::string path_;
    hid_t id_ = -1;
    hid_t memType_ = -1;
    std::vector<hsize_t> rowShape_;
    hsize_t rows_ = 0;
};

}  // namespace compacta
