#include "common/io/results_writer.hpp"

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "common/core/check.hpp"
#include "common/core/log.hpp"
#include "common/io/hdf5_util.hpp"
#include "common/io/xdmf.hpp"

namespace granair::io {

using core::check;

namespace {

// "000000", "000001", ...: zero-padded so that name order is frame order.
std::string frame_name(std::size_t index) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%06zu", index);
    return buffer;
}

// A name usable as one HDF5 link (and one XDMF attribute name).
bool valid_link_name(const std::string& name) {
    return !name.empty() && name != "." && name.find('/') == std::string::npos;
}

// "(x, y, z)" for messages.
std::string vec_text(const core::Vec3& v) {
    return core::detail::concat("(", v.x(), ", ", v.y(), ", ", v.z(), ")");
}

}  // namespace

struct ResultsWriter::Impl {
    struct Series {
        h5::Handle group, time, value;
        hsize_t size = 0;
    };

    std::string h5_path, xdmf_path;
    h5::Handle file, particles, fields, series_root;
    std::map<std::string, Series> series;
    XdmfIndex index;
    bool has_grid = false;
    bool closed = false;

    void check_open(const char* what) const {
        check(!closed, h5_path, ": ", what, " after close()");
    }

    // Makes a frame's data durable, then publishes it in the index (so the .xdmf never names
    // data that is not on disk).
    void commit_frame() {
        h5::check_status(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), h5_path, "flush", "");
        write_file_atomically(xdmf_path, xdmf_text(index));
    }
};

ResultsWriter::ResultsWriter(const std::string& dir) : impl_(std::make_unique<Impl>()) {
    h5::quiet_errors();
    check(!dir.empty(), "results directory is empty");
    const std::filesystem::path base(dir);
    impl_->h5_path = (base / "results.h5").string();
    impl_->xdmf_path = (base / "results.xdmf").string();
    Impl& s = *impl_;

    s.file = h5::own(H5Fcreate(s.h5_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                     H5Fclose, s.h5_path, "create file", "");
    s.particles = h5::create_group(s.file.get(), "particles", false, s.h5_path, "/particles");
    s.fields = h5::create_group(s.file.get(), "fields", false, s.h5_path, "/fields");
    s.series_root = h5::create_group(s.file.get(), "series", true, s.h5_path, "/series");
    h5::check_status(H5Fflush(s.file.get(), H5F_SCOPE_GLOBAL), s.h5_path, "flush", "");
    write_file_atomically(s.xdmf_path, xdmf_text(s.index));
}

ResultsWriter::~ResultsWriter() {
    try {
        close();
    } catch (const std::exception& e) {
        core::log_error(e.what());
    }
}

std::string ResultsWriter::h5_path() const {
    return impl_->h5_path;
}

void ResultsWriter::write_particles(const ParticleFrameView& frame) {
    h5::quiet_errors();
    Impl& s = *impl_;
    s.check_open("write_particles");
    const std::string name = frame_name(s.index.particles.size());
    const std::string group_path = "/particles/" + name;
    if (frame.count > 0) {
        check(frame.id != nullptr && frame.position != nullptr && frame.velocity != nullptr &&
                  frame.angular_velocity != nullptr && frame.radius != nullptr,
              s.h5_path, ": particle frame ", group_path, " (tick ", frame.tick,
              ") has a null data pointer for ", frame.count, " particles");
    }

    const auto n = static_cast<hsize_t>(frame.count);
    try {
        h5::Handle group = h5::create_group(s.particles.get(), name, false, s.h5_path, group_path);
        h5::write_attribute(group.get(), "tick", h5::Type::i64, 0, &frame.tick, s.h5_path,
                            group_path);
        h5::write_attribute(group.get(), "time", h5::Type::f64, 0, &frame.time, s.h5_path,
                            group_path);
        const auto write = [&](const char* dataset, h5::Type type, const std::vector<hsize_t>& dims,
                               const void* data) {
            h5::write_dataset(group.get(), dataset, type, dims, data, s.h5_path,
                              group_path + "/" + dataset);
        };
        write("id", h5::Type::u64, {n}, frame.id);
        write("position", h5::Type::f64, {n, 3}, frame.position);
        write("velocity", h5::Type::f64, {n, 3}, frame.velocity);
        write("angular_velocity", h5::Type::f64, {n, 3}, frame.angular_velocity);
        write("radius", h5::Type::f64, {n}, frame.radius);
        h5::check_status(group.close(), s.h5_path, "close group", group_path);
    } catch (...) {
        // Leave no half-written frame behind; the next frame reuses the name.
        H5Ldelete(s.particles.get(), name.c_str(), H5P_DEFAULT);
        H5Eclear2(H5E_DEFAULT);
        throw;
    }
    s.index.particles.push_back({name, frame.time, frame.count});
    s.commit_frame();
}

void ResultsWriter::write_fields(const FieldFrameView& frame) {
    h5::quiet_errors();
    Impl& s = *impl_;
    s.check_open("write_fields");
    const std::string name = frame_name(s.index.fields.size());
    const std::string group_path = "/fields/" + name;

    // Preconditions first: nothing is written for a frame that would be rejected.
    const std::int64_t nx = frame.cells[0], ny = frame.cells[1], nz = frame.cells[2];
    check(nx > 0 && ny > 0 && nz > 0, s.h5_path, ": field frame ", group_path, " (tick ",
          frame.tick, ") has cells ", nx, " x ", ny, " x ", nz, "; each must be positive");
    if (s.has_grid) {
        const bool same = nx == s.index.cells[0] && ny == s.index.cells[1] &&
                          nz == s.index.cells[2] && frame.origin == s.index.origin &&
                          frame.spacing == s.index.spacing;
        check(same, s.h5_path, ": field frame ", group_path, " (tick ", frame.tick,
              ") has grid cells ", nx, " x ", ny, " x ", nz, ", origin ", vec_text(frame.origin),
              ", spacing ", vec_text(frame.spacing), " but /fields was written with cells ",
              s.index.cells[0], " x ", s.index.cells[1], " x ", s.index.cells[2], ", origin ",
              vec_text(s.index.origin), ", spacing ", vec_text(s.index.spacing),
              "; every field frame must use the same grid");
    }
    std::set<std::string> names;
    for (const FieldView& field : frame.fields) {
        check(valid_link_name(field.name), s.h5_path, ": field frame ", group_path,
              " has an invalid field name '", field.name, "' (empty, '.' or containing '/')");
        check(names.insert(field.name).second, s.h5_path, ": field frame ", group_path,
              " has field '", field.name, "' twice");
        check(field.components == 1 || field.components == 3, s.h5_path, ": field ", group_path,
              "/", field.name, " has ", field.components, " components; expected 1 or 3");
        check(field.data != nullptr, s.h5_path, ": field ", group_path, "/", field.name,
              " has no data");
    }

    if (!s.has_grid) {
        const std::int64_t cells[3] = {nx, ny, nz};
        const double origin[3] = {frame.origin.x(), frame.origin.y(), frame.origin.z()};
        const double spacing[3] = {frame.spacing.x(), frame.spacing.y(), frame.spacing.z()};
        h5::write_attribute(s.fields.get(), "cells", h5::Type::i64, 3, cells, s.h5_path, "/fields");
        h5::write_attribute(s.fields.get(), "origin", h5::Type::f64, 3, origin, s.h5_path,
                            "/fields");
        h5::write_attribute(s.fields.get(), "spacing", h5::Type::f64, 3, spacing, s.h5_path,
                            "/fields");
        s.index.cells[0] = nx;
        s.index.cells[1] = ny;
        s.index.cells[2] = nz;
        s.index.origin = frame.origin;
        s.index.spacing = frame.spacing;
        s.has_grid = true;
    }

    XdmfFieldFrame entry{name, frame.time, {}};
    try {
        h5::Handle group = h5::create_group(s.fields.get(), name, true, s.h5_path, group_path);
        h5::write_attribute(group.get(), "tick", h5::Type::i64, 0, &frame.tick, s.h5_path,
                            group_path);
        h5::write_attribute(group.get(), "time", h5::Type::f64, 0, &frame.time, s.h5_path,
                            group_path);
        for (const FieldView& field : frame.fields) {
            std::vector<hsize_t> dims = {static_cast<hsize_t>(nz), static_cast<hsize_t>(ny),
                                         static_cast<hsize_t>(nx)};
            if (field.components == 3) dims.push_back(3);
            h5::write_dataset(group.get(), field.name, h5::Type::f64, dims, field.data, s.h5_path,
                              group_path + "/" + field.name);
            entry.fields.push_back({field.name, field.components});
        }
        h5::check_status(group.close(), s.h5_path, "close group", group_path);
    } catch (...) {
        H5Ldelete(s.fields.get(), name.c_str(), H5P_DEFAULT);
        H5Eclear2(H5E_DEFAULT);
        throw;
    }
    s.index.fields.push_back(std::move(entry));
    s.commit_frame();
}

void ResultsWriter::append_series(const std::string& name, double time, double value) {
    h5::quiet_errors();
    Impl& s = *impl_;
    s.check_open("append_series");
    auto it = s.series.find(name);
    if (it == s.series.end()) {
        check(valid_link_name(name), s.h5_path, ": invalid series name '", name,
              "' (empty, '.' or containing '/')");
        const std::string path = "/series/" + name;
        Impl::Series series;
        series.group = h5::create_group(s.series_root.get(), name, false, s.h5_path, path);
        series.time = h5::create_extendible(series.group.get(), "time", s.h5_path, path + "/time");
        series.value =
            h5::create_extendible(series.group.get(), "value", s.h5_path, path + "/value");
        it = s.series.emplace(name, std::move(series)).first;
    }
    Impl::Series& series = it->second;
    const std::string path = "/series/" + name;
    h5::append_value(series.time.get(), series.size, time, s.h5_path, path + "/time");
    h5::append_value(series.value.get(), series.size, value, s.h5_path, path + "/value");
    ++series.size;
}

void ResultsWriter::close() {
    h5::quiet_errors();
    Impl& s = *impl_;
    if (s.closed) return;
    s.closed = true;
    // Close every object first: with the default (weak) close degree the file would otherwise
    // stay open behind our back.
    for (auto& [name, series] : s.series) {
        const std::string path = "/series/" + name;
        h5::check_status(series.time.close(), s.h5_path, "close dataset", path + "/time");
        h5::check_status(series.value.close(), s.h5_path, "close dataset", path + "/value");
        h5::check_status(series.group.close(), s.h5_path, "close group", path);
    }
    s.series.clear();
    h5::check_status(s.particles.close(), s.h5_path, "close group", "/particles");
    h5::check_status(s.fields.close(), s.h5_path, "close group", "/fields");
    h5::check_status(s.series_root.close(), s.h5_path, "close group", "/series");
    h5::check_status(H5Fflush(s.file.get(), H5F_SCOPE_GLOBAL), s.h5_path, "flush", "");
    h5::check_status(s.file.close(), s.h5_path, "close file", "");
}

}  // namespace granair::io
