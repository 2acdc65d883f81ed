#pragma once
// results.h5 and its ParaView companion results.xdmf.
//
// Layout of results.h5 (all datasets little-endian float64 unless noted, SI units):
//   /particles/<frame>/id                 uint64 [N]
//   /particles/<frame>/position           [N,3]  m
//   /particles/<frame>/velocity           [N,3]  m/s
//   /particles/<frame>/angular_velocity   [N,3]  rad/s
//   /particles/<frame>/radius             [N]    m
//   /fields/<frame>/<name>                [nz,ny,nx] or [nz,ny,nx,3] (cell-centred)
//   /fields attributes: origin [3], spacing [3], cells [3] (nx, ny, nz)
//   /series/<name>/time [T], /series/<name>/value [T]   probe time series
// <frame> is a zero-padded frame number "000000"; each frame group has attributes
// tick (int64) and time (s). Frames are flushed as they are written, so a run that fails
// keeps what it had written.
//
// results.xdmf (rewritten after each frame) shows the particle frames as a temporal
// collection of Polyvertex grids and the field frames as a 3DCoRectMesh, so ParaView opens the
// run as two time series.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/core/types.hpp"

namespace granair::io {

struct ParticleFrameView {
    std::int64_t tick = 0;
    double time = 0;
    std::size_t count = 0;
    const std::uint64_t* id = nullptr;         // count
    const double* position = nullptr;          // 3*count, xyz per particle
    const double* velocity = nullptr;          // 3*count
    const double* angular_velocity = nullptr;  // 3*count
    const double* radius = nullptr;            // count
};

struct FieldView {
    std::string name;
    int components = 1;            // 1 or 3
    const double* data = nullptr;  // components * cell count, i fastest (i + nx*(j + ny*k))
};

struct FieldFrameView {
    std::int64_t tick = 0;
    double time = 0;
    std::int64_t cells[3] = {0, 0, 0};
    core::Vec3 origin = core::Vec3::Zero();
    core::Vec3 spacing = core::Vec3::Ones();
    std::vector<FieldView> fields;
};

// Call order: construct, then any mix of write_particles / write_fields / append_series, then
// close() (or let the destructor close). Particle and field frames are numbered separately from
// 000000. Each write checks its input first and throws core::Error (naming the file and the
// frame or dataset) on bad input or an HDF5 failure; a rejected frame leaves nothing in the file
// and the writer stays usable. Writes after close() throw. Not thread-safe.
class ResultsWriter {
  public:
    // Creates (truncates) dir/results.h5 and dir/results.xdmf. Throws core::Error naming the
    // file if it cannot.
    explicit ResultsWriter(const std::string& dir);
    ~ResultsWriter();
    ResultsWriter(const ResultsWriter&) = delete;
    ResultsWriter& operator=(const ResultsWriter&) = delete;

    void write_particles(const ParticleFrameView& frame);
    void write_fields(const FieldFrameView& frame);
    // Appends one sample (time s, value) to the scalar series /series/<name>, created on first
    // use; name must be non-empty and contain no '/'.
    void append_series(const std::string& name, double time, double value);
    void close();  // flushes and closes; also done by the destructor

    std::string h5_path() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace granair::io
