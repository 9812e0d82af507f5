#pragma once
#include <hdf5.h>

#include <string>
#include <vector>

namespace compacta {

// A thin RAII layer over the HDF5 C API: just what the recorder needs (groups, attributes, fixed
// datasets). Every failure throws CompactaError naming the file and the object.
class Hdf5File {
public:
    // The file uses the latest format (superblock 3), which single-writer/multiple-reader access (SWMR)
    // needs. It is built under a temporary name in the same folder and appears at `path` (replacing what was
    // there) only on publish(), so nobody, not even after a kill, ever sees a half-made file at `path`.
    static Hdf5File create(const std::string& path);
    // Opens an existing, cleanly closed file of the latest format for appending: createGroup keeps a group that
    // exists, and Hdf5Series opens its dataset instead of creating it.
    static Hdf5File openForAppend(const std::string& path);
    bool appending() const { return appending_; }
    bool exists(const std::string& object) const;
    // A scalar integer attribute (what updateAttribute writes).
    long readLong(const std::string& object, const std::string& name) const;
    void publish();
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
    // Rewrites an existing scalar integer attribute in place: the one attribute change SWMR write mode allows.
    void updateAttribute(const std::string& object, const std::string& name, long value);
    // From here on no object may be created, and readers that open the file with SWMR read access see
    // every flushed state consistently (HDF5 orders the metadata writes of each flush).
    void startSwmrWrite();
    void flush();
    // Throws a CompactaError naming the file if status is negative.
    void check(long status, const std::string& what) const;

private:
    Hdf5File(hid_t id, std::string path, std::string building, bool appending = false)
        : id_(id), path_(std::move(path)), building_(std::move(building)), appending_(appending) {}
    hid_t openObject(const std::string& object) const;
    void release();
    void writeAttribute(const std::string& object, const std::string& name, hid_t type, hid_t space,
                        const void* data);
    hid_t id_ = -1;
    std::string path_;
    std::string building_;  // the temporary name until publish(), then empty
    bool appending_ = false;
};

}  // namespace compacta
