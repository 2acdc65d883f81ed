#include "common/io/hdf5_util.hpp"

#include <utility>

#include "common/core/check.hpp"

namespace granair::io::h5 {

using core::check;

Handle& Handle::operator=(Handle&& other) noexcept {
    if (this != &other) {
        reset();
        id_ = std::exchange(other.id_, -1);
        closer_ = other.closer_;
    }
    return *this;
}

herr_t Handle::close() {
    if (id_ < 0 || closer_ == nullptr) return 0;
    const herr_t status = closer_(id_);
    id_ = -1;
    return status;
}

void quiet_errors() {
    // The error-stack settings are per thread in a thread-safe HDF5 build.
    thread_local bool quiet = false;
    if (!quiet) {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        quiet = true;
    }
}

namespace {

herr_t innermost(unsigned /*n*/, const H5E_error2_t* error, void* client) {
    auto* out = static_cast<std::string*>(client);
    if (out->empty() && error != nullptr && error->desc != nullptr) *out = error->desc;
    return 0;
}

}  // namespace

std::string error_detail() {
    std::string out;
    // Walking upward starts at the innermost (most specific) error.
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &out);
    H5Eclear2(H5E_DEFAULT);
    return out;
}

void fail(const std::string& file, std::string_view action, std::string_view object,
          core::SourceLocation where) {
    std::string message = file + ": cannot ";
    message += action;
    if (!object.empty()) {
        message += ' ';
        message += object;
    }
    const std::string detail = error_detail();
    if (!detail.empty()) message += " (HDF5: " + detail + ")";
    throw core::Error(message, where);
}

void check_status(herr_t status, const std::string& file, std::string_view action,
                  std::string_view object, core::SourceLocation where) {
    if (status < 0) fail(file, action, object, where);
}

Handle own(hid_t id, Handle::Closer closer, const std::string& file, std::string_view action,
           std::string_view object, core::SourceLocation where) {
    if (id < 0) fail(file, action, object, where);
    return Handle(id, closer);
}

std::string join(std::string_view parent, std::string_view name) {
    std::string out(parent);
    if (out.empty() || out.back() != '/') out += '/';
    out += name;
    return out;
}

hid_t mem_type(Type type) {
    switch (type) {
        case Type::f64:
            return H5T_NATIVE_DOUBLE;
        case Type::u64:
            return H5T_NATIVE_UINT64;
        case Type::i64:
            return H5T_NATIVE_INT64;
    }
    return H5T_NATIVE_DOUBLE;
}

hid_t file_type(Type type) {
    switch (type) {
        case Type::f64:
            return H5T_IEEE_F64LE;
        case Type::u64:
            return H5T_STD_U64LE;
        case Type::i64:
            return H5T_STD_I64LE;
    }
    return H5T_IEEE_F64LE;
}

namespace {

hsize_t element_count(const std::vector<hsize_t>& dims) {
    hsize_t n = 1;
    for (const hsize_t d : dims)
        n *= d;
    return n;
}

}  // namespace

Handle create_group(hid_t loc, const std::string& name, bool track_order, const std::string& file,
                    const std::string& path) {
    Handle gcpl = own(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, file, "create properties for", path);
    if (track_order) {
        check_status(
            H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
            file, "set link order for", path);
    }
    return own(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose, file,
               "create group", path);
}

void write_dataset(hid_t loc, const std::string& name, Type type, const std::vector<hsize_t>& dims,
                   const void* data, const std::string& file, const std::string& path) {
    Handle space = own(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                       H5Sclose, file, "create dataspace for dataset", path);
    Handle dataset = own(H5Dcreate2(loc, name.c_str(), file_type(type), space.get(), H5P_DEFAULT,
                                    H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, file, "create dataset", path);
    if (element_count(dims) > 0) {
        check(data != nullptr, file, ": no data given for dataset ", path);
        check_status(H5Dwrite(dataset.get(), mem_type(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
                     file, "write dataset", path);
    }
    check_status(dataset.close(), file, "close dataset", path);
}

void write_attribute(hid_t obj, const std::string& name, Type type, std::size_t count,
                     const void* data, const std::string& file, const std::string& path) {
    const std::string where = "attribute " + name + " of " + path;
    const hsize_t dims[1] = {count};
    Handle space = own(count == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, nullptr),
                       H5Sclose, file, "create dataspace for", where);
    Handle attr =
        own(H5Acreate2(obj, name.c_str(), file_type(type), space.get(), H5P_DEFAULT, H5P_DEFAULT),
            H5Aclose, file, "create", where);
    check_status(H5Awrite(attr.get(), mem_type(type), data), file, "write", where);
    check_status(attr.close(), file, "close", where);
}

Handle create_extendible(hid_t loc, const std::string& name, const std::string& file,
                         const std::string& path) {
    // 512 samples (4 KiB) per chunk: small enough for short series, few chunks for long ones.
    const hsize_t dims[1] = {0};
    const hsize_t max_dims[1] = {H5S_UNLIMITED};
    const hsize_t chunk[1] = {512};
    Handle space = own(H5Screate_simple(1, dims, max_dims), H5Sclose, file,
                       "create dataspace for dataset", path);
    Handle dcpl =
        own(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, file, "create properties for dataset", path);
    check_status(H5Pset_chunk(dcpl.get(), 1, chunk), file, "set chunking of dataset", path);
    return own(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(),
                          H5P_DEFAULT),
               H5Dclose, file, "create dataset", path);
}

void append_value(hid_t dataset, hsize_t size, double value, const std::string& file,
                  const std::string& path) {
    const hsize_t new_size[1] = {size + 1};
    check_status(H5Dset_extent(dataset, new_size), file, "extend dataset", path);
    Handle file_space = own(H5Dget_space(dataset), H5Sclose, file, "get dataspace of", path);
    const hsize_t start[1] = {size};
    const hsize_t count[1] = {1};
    check_status(
        H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), file,
        "select the end of dataset", path);
    Handle mem_space = own(H5Screate_simple(1, count, nullptr), H5Sclose, file,
                           "create memory dataspace for", path);
    check_status(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(),
                          H5P_DEFAULT, &value),
                 file, "append to dataset", path);
}

bool link_exists(hid_t loc, const std::string& path) {
    // H5Lexists fails (rather than returning false) when an intermediate group is missing, so
    // walk the path one component at a time.
    std::string prefix = path.starts_with('/') ? "/" : "";
    std::size_t begin = prefix.size();
    while (begin < path.size()) {
        std::size_t end = path.find('/', begin);
        if (end == std::string::npos) end = path.size();
        if (end > begin) {
            if (!prefix.empty() && prefix.back() != '/') prefix += '/';
            prefix += path.substr(begin, end - begin);
            const htri_t exists = H5Lexists(loc, prefix.c_str(), H5P_DEFAULT);
            if (exists <= 0) {
                H5Eclear2(H5E_DEFAULT);
                return false;
            }
        }
        begin = end + 1;
    }
    return true;
}

Handle open_group(hid_t loc, const std::string& path, const std::string& file) {
    return own(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), H5Gclose, file, "open group", path);
}

Handle open_dataset(hid_t loc, const std::string& path, const std::string& file) {
    return own(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose, file, "open dataset", path);
}

std::size_t link_count(hid_t group, const std::string& file, const std::string& path) {
    H5G_info_t info;
    check_status(H5Gget_info(group, &info), file, "list group", path);
    return static_cast<std::size_t>(info.nlinks);
}

std::vector<std::string> link_names(hid_t group, const std::string& file, const std::string& path) {
    Handle gcpl = own(H5Gget_create_plist(group), H5Pclose, file, "get properties of group", path);
    unsigned order_flags = 0;
    check_status(H5Pget_link_creation_order(gcpl.get(), &order_flags), file,
                 "get link order of group", path);
    const H5_index_t index =
        (order_flags & H5P_CRT_ORDER_TRACKED) != 0 ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;

    const std::size_t n = link_count(group, file, path);
    std::vector<std::string> names;
    names.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        const ssize_t length =
            H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
        if (length < 0) fail(file, "list group", path);
        std::string name(static_cast<std::size_t>(length), '\0');
        if (H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, name.data(), name.size() + 1,
                               H5P_DEFAULT) < 0) {
            fail(file, "list group", path);
        }
        names.push_back(std::move(name));
    }
    return names;
}

std::vector<hsize_t> dataset_dims(hid_t dataset, const std::string& file, const std::string& path) {
    Handle space = own(H5Dget_space(dataset), H5Sclose, file, "get dataspace of dataset", path);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) fail(file, "get shape of dataset", path);
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    if (H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) {
        fail(file, "get shape of dataset", path);
    }
    return dims;
}

void read_dataset(hid_t dataset, Type type, void* out, const std::string& file,
                  const std::string& path) {
    if (element_count(dataset_dims(dataset, file, path)) == 0) return;
    check_status(H5Dread(dataset, mem_type(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, out), file,
                 "read dataset", path);
}

void read_attribute(hid_t obj, const std::string& name, Type type, std::size_t count, void* out,
                    const std::string& file, const std::string& path) {
    const std::string where = "attribute " + name + " of " + path;
    Handle attr = own(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, file, "open", where);
    Handle space = own(H5Aget_space(attr.get()), H5Sclose, file, "get dataspace of", where);
    const hssize_t points = H5Sget_simple_extent_npoints(space.get());
    if (points < 0) fail(file, "get size of", where);
    check(static_cast<std::size_t>(points) == count, file, ": ", where, " has ", points,
          " elements, expected ", count);
    check_status(H5Aread(attr.get(), mem_type(type), out), file, "read", where);
}

}  // namespace granair::io::h5
