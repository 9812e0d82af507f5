#pragma once
#include <hdf5.h>

#include <string>
#include <vector>

namespace compacta {

// A thin RAII layer over the HDF5 C API: just what the recorder needs (groups, attributes, fixed
// datasets). Every failure throws CompactaError naming the file and the object.
class Hdf5File {
public:
    static Hdf5File create(const std::string& path);  // truncates
    Hdf5File(Hdf5File&& other) noexcept;
    Hdf5File& operator=(Hdf5File&& other) noexcept;
    Hdf5File(const Hdf5File&) = delete;
    Hdf5File& operator=(const Hdf5File&) = delete;
    ~Hdf5File();

    hid_t id() const { return id_; }
    const std::string& path() const { return path_; }
    void createGroup(const std::string& group);
    void setAttribute(const std::string& object, const std::string& name, double value);
    void setAttribute(const std::string& object, const std::string& name, long value);
    void setAttribute(const std::string& object, const std::string& name, const std::string& value);
    void setAttribute(const std::string& object, const std::string& name, const std::vector<std::string>& values);
    void setAttribute(const std::string& object, const std::string& name, const std::vector<long>& values);
    void writeDoubles(const std::string& dataset, const std::vector<double>& values, const std::string& unit);
    void writeStrings(const std::string& dataset, const std::vector<std::string>& values);
    void flush();
    // Throws a CompactaError naming the file if status is negative.
    void check(long status, const std::string& what) const;

private:
    Hdf5File(hid_t id, std::string path) : id_(id), path_(std::move(path)) {}
    hid_t openObject(const std::string& object) const;
    void writeAttribute(const std::string& object, const std::string& name, hid_t type, hid_t space,
                        const void* data);
    hid_t id_ = -1;
    std::string path_;
};

}  // namespace compacta
