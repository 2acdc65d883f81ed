#include "tests/support/results_reader.hpp"

#include <cstdio>
#include <optional>
#include <type_traits>

#include "common/core/check.hpp"
#include "common/io/hdf5_util.hpp"

namespace granair::io {

using core::check;

static_assert(std::is_same_v<hid_t, std::int64_t> && sizeof(long long) == sizeof(hid_t),
              "ResultsReader stores the hid_t in a long long");

namespace {

// The index-th frame of `root` ("/particles", "/fields") in name order: frames are numbered from
// 000000, or on from a checkpoint's numbers in a resumed run's file.
std::string frame_name(long long file, const std::string& path, const std::string& root,
                       std::size_t index) {
    h5::Handle group = h5::open_group(file, root, path);
    return h5::link_names(group.get(), path, root).at(index);
}

std::string shape_text(const std::vector<hsize_t>& dims) {
    std::string out = "[";
    for (std::size_t i = 0; i < dims.size(); ++i) {
        if (i > 0) out += ',';
        out += std::to_string(dims[i]);
    }
    return out + "]";
}

// Reads a dataset that must have exactly the shape `expected`.
template <typename T>
std::vector<T> read_exact(hid_t loc, const std::string& path, h5::Type type,
                          const std::vector<hsize_t>& expected, const std::string& file) {
    h5::Handle dataset = h5::open_dataset(loc, path, file);
    const std::vector<hsize_t> dims = h5::dataset_dims(dataset.get(), file, path);
    check(dims == expected, file, ": dataset ", path, " has shape ", shape_text(dims),
          ", expected ", shape_text(expected));
    std::size_t n = 1;
    for (const hsize_t d : dims)
        n *= static_cast<std::size_t>(d);
    std::vector<T> out(n);
    h5::read_dataset(dataset.get(), type, out.data(), file, path);
    return out;
}

// A scalar string attribute of the object at `object` (relative to loc), or nullopt if absent.
std::optional<std::string> read_string_attribute(hid_t loc, const std::string& object,
                                                 const std::string& name, const std::string& file,
                                                 const std::string& path) {
    const std::string where = "attribute " + name + " of " + path;
    const htri_t exists = H5Aexists_by_name(loc, object.c_str(), name.c_str(), H5P_DEFAULT);
    if (exists < 0) h5::fail(file, "look for", where);
    if (exists == 0) return std::nullopt;
    h5::Handle attr =
        h5::own(H5Aopen_by_name(loc, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, file, "open", where);
    h5::Handle type = h5::own(H5Aget_type(attr.get()), H5Tclose, file, "get type of", where);
    check(H5Tget_class(type.get()) == H5T_STRING && H5Tis_variable_str(type.get()) == 0, file, ": ",
          where, " is not a fixed-length string");
    const std::size_t size = H5Tget_size(type.get());
    std::string value(size, '\0');
    h5::check_status(H5Aread(attr.get(), type.get(), value.data()), file, "read", where);
    value.resize(value.find('\0') == std::string::npos ? size : value.find('\0'));
    return value;
}

}  // namespace

ResultsReader::ResultsReader(const std::string& h5_path) : path_(h5_path) {
    h5::quiet_errors();
    const hid_t file = H5Fopen(h5_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) h5::fail(h5_path, "open file", "");
    file_ = file;
}

ResultsReader::~ResultsReader() {
    if (file_ >= 0) H5Fclose(file_);
}

std::size_t ResultsReader::particle_frame_count() const {
    h5::quiet_errors();
    if (!h5::link_exists(file_, "/particles")) return 0;
    h5::Handle group = h5::open_group(file_, "/particles", path_);
    return h5::link_count(group.get(), path_, "/particles");
}

ParticleFrame ResultsReader::particle_frame(std::size_t index) const {
    const std::size_t count = particle_frame_count();
    check(index < count, path_, ": particle frame ", index, " requested, the file has ", count);
    const std::string group_path = "/particles/" + frame_name(file_, path_, "/particles", index);
    h5::Handle group = h5::open_group(file_, group_path, path_);

    ParticleFrame frame;
    h5::read_attribute(group.get(), "tick", h5::Type::i64, 1, &frame.tick, path_, group_path);
    h5::read_attribute(group.get(), "time", h5::Type::f64, 1, &frame.time, path_, group_path);

    // The particle count is the length of id; every other dataset must agree with it.
    const std::string id_path = group_path + "/id";
    std::vector<hsize_t> id_dims;
    {
        h5::Handle id = h5::open_dataset(file_, id_path, path_);
        id_dims = h5::dataset_dims(id.get(), path_, id_path);
    }
    check(id_dims.size() == 1, path_, ": dataset ", id_path, " has shape ", shape_text(id_dims),
          ", expected [N]");
    const hsize_t n = id_dims[0];
    frame.id = read_exact<std::uint64_t>(file_, id_path, h5::Type::u64, {n}, path_);
    frame.position =
        read_exact<double>(file_, group_path + "/position", h5::Type::f64, {n, 3}, path_);
    frame.velocity =
        read_exact<double>(file_, group_path + "/velocity", h5::Type::f64, {n, 3}, path_);
    frame.angular_velocity =
        read_exact<double>(file_, group_path + "/angular_velocity", h5::Type::f64, {n, 3}, path_);
    frame.radius = read_exact<double>(file_, group_path + "/radius", h5::Type::f64, {n}, path_);
    if (h5::link_exists(file_, group_path + "/force"))
        frame.force =
            read_exact<double>(file_, group_path + "/force", h5::Type::f64, {n, 3}, path_);
    return frame;
}

std::size_t ResultsReader::field_frame_count() const {
    h5::quiet_errors();
    if (!h5::link_exists(file_, "/fields")) return 0;
    h5::Handle group = h5::open_group(file_, "/fields", path_);
    return h5::link_count(group.get(), path_, "/fields");
}

FieldFrame ResultsReader::field_frame(std::size_t index) const {
    const std::size_t count = field_frame_count();
    check(index < count, path_, ": field frame ", index, " requested, the file has ", count);

    FieldFrame frame;
    {
        h5::Handle fields = h5::open_group(file_, "/fields", path_);
        double origin[3], spacing[3];
        h5::read_attribute(fields.get(), "cells", h5::Type::i64, 3, frame.cells, path_, "/fields");
        h5::read_attribute(fields.get(), "origin", h5::Type::f64, 3, origin, path_, "/fields");
        h5::read_attribute(fields.get(), "spacing", h5::Type::f64, 3, spacing, path_, "/fields");
        frame.origin = core::Vec3(origin[0], origin[1], origin[2]);
        frame.spacing = core::Vec3(spacing[0], spacing[1], spacing[2]);
    }
    check(frame.cells[0] > 0 && frame.cells[1] > 0 && frame.cells[2] > 0, path_,
          ": attribute cells of /fields is ", frame.cells[0], " ", frame.cells[1], " ",
          frame.cells[2], "; each must be positive");
    const auto nx = static_cast<hsize_t>(frame.cells[0]);
    const auto ny = static_cast<hsize_t>(frame.cells[1]);
    const auto nz = static_cast<hsize_t>(frame.cells[2]);

    const std::string group_path = "/fields/" + frame_name(file_, path_, "/fields", index);
    h5::Handle group = h5::open_group(file_, group_path, path_);
    h5::read_attribute(group.get(), "tick", h5::Type::i64, 1, &frame.tick, path_, group_path);
    h5::read_attribute(group.get(), "time", h5::Type::f64, 1, &frame.time, path_, group_path);

    for (const std::string& name : h5::link_names(group.get(), path_, group_path)) {
        const std::string path = group_path + "/" + name;
        std::vector<hsize_t> dims;
        {
            h5::Handle dataset = h5::open_dataset(file_, path, path_);
            dims = h5::dataset_dims(dataset.get(), path_, path);
        }
        const int components = dims.size() == 4 ? 3 : 1;
        std::vector<hsize_t> expected = {nz, ny, nx};
        if (components == 3) expected.push_back(3);
        frame.names.push_back(name);
        frame.components.push_back(components);
        frame.data.push_back(read_exact<double>(file_, path, h5::Type::f64, expected, path_));
    }
    return frame;
}

std::vector<std::string> ResultsReader::series_names() const {
    h5::quiet_errors();
    if (!h5::link_exists(file_, "/series")) return {};
    h5::Handle group = h5::open_group(file_, "/series", path_);
    return h5::link_names(group.get(), path_, "/series");
}

std::pair<std::vector<double>, std::vector<double>> ResultsReader::series(
    const std::string& name) const {
    h5::quiet_errors();
    const std::string path = "/series/" + name;
    check(!name.empty() && h5::link_exists(file_, path), path_, ": no series '", name, "'");
    std::vector<hsize_t> dims;
    {
        h5::Handle time = h5::open_dataset(file_, path + "/time", path_);
        dims = h5::dataset_dims(time.get(), path_, path + "/time");
    }
    check(dims.size() == 1, path_, ": dataset ", path, "/time has shape ", shape_text(dims),
          ", expected [T]");
    std::pair<std::vector<double>, std::vector<double>> out;
    out.first = read_exact<double>(file_, path + "/time", h5::Type::f64, dims, path_);
    out.second = read_exact<double>(file_, path + "/value", h5::Type::f64, dims, path_);
    return out;
}

bool ResultsReader::is_probe_series(const std::string& name) const {
    h5::quiet_errors();
    const std::string path = "/series/" + name;
    if (name.empty() || !h5::link_exists(file_, path)) return false;
    return read_string_attribute(file_, path, "kind", path_, path).has_value();
}

ProbeSeries ResultsReader::probe_series(const std::string& name) const {
    h5::quiet_errors();
    const std::string path = "/series/" + name;
    check(!name.empty() && h5::link_exists(file_, path), path_, ": no series '", name, "'");
    const auto kind = read_string_attribute(file_, path, "kind", path_, path);
    check(kind.has_value(), path_, ": series ", path, " is not a probe series (no kind attribute)");
    ProbeSeries out;
    out.name = name;
    if (*kind == "count_in_box") {
        out.kind = ProbeSeriesKind::count_in_box;
    } else if (*kind == "mean_velocity_in_box") {
        out.kind = ProbeSeriesKind::mean_velocity_in_box;
    } else if (*kind == "particle") {
        out.kind = ProbeSeriesKind::particle;
    } else if (*kind == "gas_pressure_in_box") {
        out.kind = ProbeSeriesKind::gas_pressure_in_box;
    } else {
        throw core::Error(
            core::detail::concat(path_, ": series ", path, " has an unknown kind '", *kind, "'"));
    }
    {
        h5::Handle group = h5::open_group(file_, path, path_);
        if (out.kind == ProbeSeriesKind::particle) {
            h5::read_attribute(group.get(), "particle_id", h5::Type::u64, 1, &out.particle_id,
                               path_, path);
        } else {
            double lo[3], hi[3];
            h5::read_attribute(group.get(), "region_min", h5::Type::f64, 3, lo, path_, path);
            h5::read_attribute(group.get(), "region_max", h5::Type::f64, 3, hi, path_, path);
            out.region_min = core::Vec3(lo[0], lo[1], lo[2]);
            out.region_max = core::Vec3(hi[0], hi[1], hi[2]);
        }
    }
    // The number of samples is the length of tick; every other column must agree with it.
    std::vector<hsize_t> dims;
    {
        h5::Handle tick = h5::open_dataset(file_, path + "/tick", path_);
        dims = h5::dataset_dims(tick.get(), path_, path + "/tick");
    }
    check(dims.size() == 1, path_, ": dataset ", path, "/tick has shape ", shape_text(dims),
          ", expected [T]");
    const hsize_t t = dims[0];
    out.tick = read_exact<std::int64_t>(file_, path + "/tick", h5::Type::i64, {t}, path_);
    out.time = read_exact<double>(file_, path + "/time", h5::Type::f64, {t}, path_);
    const auto vec = [&](const char* column) {
        return read_exact<double>(file_, path + "/" + column, h5::Type::f64, {t, 3}, path_);
    };
    switch (out.kind) {
        case ProbeSeriesKind::count_in_box:
            out.count = read_exact<std::int64_t>(file_, path + "/count", h5::Type::i64, {t}, path_);
            out.mass = read_exact<double>(file_, path + "/mass", h5::Type::f64, {t}, path_);
            break;
        case ProbeSeriesKind::mean_velocity_in_box:
            out.count = read_exact<std::int64_t>(file_, path + "/count", h5::Type::i64, {t}, path_);
            out.mean_velocity = vec("mean_velocity");
            break;
        case ProbeSeriesKind::particle:
            out.position = vec("position");
            out.velocity = vec("velocity");
            break;
        case ProbeSeriesKind::gas_pressure_in_box:
            out.count = read_exact<std::int64_t>(file_, path + "/count", h5::Type::i64, {t}, path_);
            out.pressure = read_exact<double>(file_, path + "/pressure", h5::Type::f64, {t}, path_);
            break;
    }
    return out;
}

std::string ResultsReader::units(const std::string& dataset_path) const {
    h5::quiet_errors();
    check(h5::link_exists(file_, dataset_path), path_, ": no dataset ", dataset_path);
    return read_string_attribute(file_, dataset_path, "units", path_, dataset_path).value_or("");
}

bool ResultsReader::contains(const std::string& path) const {
    h5::quiet_errors();
    return h5::link_exists(file_, path);
}

}  // namespace granair::io
