#include "pkg/record/Hdf5File.hpp"

#include "core/Errors.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace compacta {

namespace {
// HDF5 prints its own error stack by default; compacta reports errors as exceptions instead.
void silenceHdf5() {
    static const bool silenced = [] {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        return true;
    }();
    (void)silenced;
}

hid_t variableString() {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    return t;
}
}  // namespace

Hdf5File Hdf5File::create(const std::string& path) {
    silenceHdf5();
    struct stat existing;
    if (::stat(path.c_str(), &existing) == 0 && !S_ISREG(existing.st_mode))
        throw CompactaError("cannot create HDF5 file '" + path + "': it exists and is not a regular file");
    const std::size_t slash = path.find_last_of('/');
    const std::string folder = slash == std::string::npos ? "" : path.substr(0, slash + 1);
    const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    const std::string building = folder + "." + name + ".creating-" + std::to_string(::getpid());
    const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    const hid_t id = H5Fcreate(building.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
    H5Pclose(access);
    if (id < 0)
        throw CompactaError("cannot create HDF5 file '" + path + "': its folder is missing or not writable");
    return Hdf5File(id, path, building);
}

Hdf5File Hdf5File::openForAppend(const std::string& path) {
    silenceHdf5();
    const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDWR, access);
    H5Pclose(access);
    if (id < 0)
        throw CompactaError("cannot open HDF5 file '" + path + "' to append to it: it is missing, not writable, "
                            "not HDF5, or still marked as open by a writer");
    return Hdf5File(id, path, "", true);
}

bool Hdf5File::exists(const std::string& object) const {
    // Every link on the way must exist before H5Lexists may look at the next one.
    for (std::size_t slash = object.find('/', 1);; slash = object.find('/', slash + 1)) {
        const std::string prefix = object.substr(0, slash);
        if (H5Lexists(id_, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
        if (slash == std::string::npos) return true;
    }
}

long Hdf5File::readLong(const std::string& object, const std::string& name) const {
    const hid_t o = openObject(object);
    const hid_t a = H5Aopen(o, name.c_str(), H5P_DEFAULT);
    long long v = 0;
    const herr_t status = a < 0 ? -1 : H5Aread(a, H5T_NATIVE_LLONG, &v);
    if (a >= 0) H5Aclose(a);
    H5Oclose(o);
    check(status, "cannot read attribute " + object + "@" + name);
    return static_cast<long>(v);
}

void Hdf5File::publish() {
    if (building_.empty()) return;
    if (std::rename(building_.c_str(), path_.c_str()) != 0)
        throw CompactaError("cannot create HDF5 file '" + path_ + "': " + std::strerror(errno));
    building_.clear();
}

Hdf5File::Hdf5File(Hdf5File&& other) noexcept
    : id_(other.id_), path_(std::move(other.path_)), building_(std::move(other.building_)),
      appending_(other.appending_) {
    other.id_ = -1;
    other.building_.clear();
}

Hdf5File& Hdf5File::operator=(Hdf5File&& other) noexcept {
    if (this != &other) {
        release();
        id_ = other.id_;
        path_ = std::move(other.path_);
        building_ = std::move(other.building_);
        appending_ = other.appending_;
        other.id_ = -1;
        other.building_.clear();
    }
    return *this;
}

Hdf5File::~Hdf5File() { release(); }

void Hdf5File::release() {
    if (id_ >= 0) H5Fclose(id_);
    id_ = -1;
    if (!building_.empty()) std::remove(building_.c_str());  // never published: leave nothing behind
    building_.clear();
}

void Hdf5File::check(long status, const std::string& what) const {
    if (status < 0) throw CompactaError("HDF5 error in '" + path_ + "': " + what);
}

void Hdf5File::createGroup(const std::string& group) {
    if (appending_ && exists(group)) return;
    const hid_t g = H5Gcreate2(id_, group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    check(g, "cannot create group " + group);
    H5Gclose(g);
}

hid_t Hdf5File::openObject(const std::string& object) const {
    const hid_t o = H5Oopen(id_, object.c_str(), H5P_DEFAULT);
    check(o, "cannot open " + object);
    return o;
}

void Hdf5File::writeAttribute(const std::string& object, const std::string& name, hid_t type, hid_t space,
                              const void* data) {
    const hid_t o = openObject(object);
    if (H5Aexists(o, name.c_str()) > 0) H5Adelete(o, name.c_str());
    const hid_t a = H5Acreate2(o, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t status = a < 0 ? -1 : H5Awrite(a, type, data);
    if (a >= 0) H5Aclose(a);
    H5Oclose(o);
    check(status, "cannot write attribute " + object + "@" + name);
}

void Hdf5File::setAttribute(const std::string& object, const std::string& name, double value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    writeAttribute(object, name, H5T_NATIVE_DOUBLE, space, &value);
    H5Sclose(space);
}

void Hdf5File::setAttribute(const std::string& object, const std::string& name, long value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const long long v = value;
    writeAttribute(object, name, H5T_NATIVE_LLONG, space, &v);
    H5Sclose(space);
}

void Hdf5File::setAttribute(const std::string& object, const std::string& name, const std::string& value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t type = variableString();
    const char* text = value.c_str();
    writeAttribute(object, name, type, space, &text);
    H5Tclose(type);
    H5Sclose(space);
}

void Hdf5File::setAttribute(const std::string& object, const std::string& name,
                            const std::vector<std::string>& values) {
    const hsize_t n = values.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t type = variableString();
    std::vector<const char*> text;
    for (const auto& v : values) text.push_back(v.c_str());
    writeAttribute(object, name, type, space, text.data());
    H5Tclose(type);
    H5Sclose(space);
}

void Hdf5File::setAttribute(const std::string& object, const std::string& name, const std::vector<long>& values) {
    const hsize_t n = values.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const std::vector<long long> v(values.begin(), values.end());
    writeAttribute(object, name, H5T_NATIVE_LLONG, space, v.data());
    H5Sclose(space);
}

void Hdf5File::writeDoubles(const std::string& dataset, const std::vector<double>& values, const std::string& unit) {
    const hsize_t n = values.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t d = H5Dcreate2(id_, dataset.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t status = d < 0 ? -1 : H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    if (d >= 0) H5Dclose(d);
    H5Sclose(space);
    check(status, "cannot write dataset " + dataset);
    setAttribute(dataset, "unit", unit);
}

void Hdf5File::writeStrings(const std::string& dataset, const std::vector<std::string>& values) {
    const hsize_t n = values.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t type = variableString();
    std::vector<const char*> text;
    for (const auto& v : values) text.push_back(v.c_str());
    const hid_t d = H5Dcreate2(id_, dataset.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t status = d < 0 ? -1 : (n ? H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()) : 0);
    if (d >= 0) H5Dclose(d);
    H5Tclose(type);
    H5Sclose(space);
    check(status, "cannot write dataset " + dataset);
}

void Hdf5File::updateAttribute(const std::string& object, const std::string& name, long value) {
    const hid_t o = openObject(object);
    const hid_t a = H5Aopen(o, name.c_str(), H5P_DEFAULT);
    const long long v = value;
    const herr_t status = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_LLONG, &v);
    if (a >= 0) H5Aclose(a);
    H5Oclose(o);
    check(status, "cannot update attribute " + object + "@" + name);
}

void Hdf5File::startSwmrWrite() { check(H5Fstart_swmr_write(id_), "cannot start SWMR write mode"); }

void Hdf5File::flush() { check(H5Fflush(id_, H5F_SCOPE_GLOBAL), "cannot flush"); }

}  // namespace compacta
