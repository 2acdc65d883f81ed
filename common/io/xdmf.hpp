#pragma once
// Internal to granair_io: the XDMF 3 index (results.xdmf) that lets ParaView open results.h5.
//
// The index describes up to two Temporal collections (an empty one is left out):
//   "particles": one Polyvertex grid per particle frame; Geometry XYZ from position,
//                attributes velocity, angular_velocity (Vector, Node), radius, id (Scalar, Node;
//                id is NumberType="UInt" Precision="8"), and force (Vector, Node) for a frame
//                that has it.
//   "fields":    one 3DCoRectMesh grid per field frame; Topology Dimensions are the node counts
//                "nz+1 ny+1 nx+1", Geometry ORIGIN_DXDYDZ with origin and spacing in z y x
//                order, attributes Center="Cell" (Scalar [nz,ny,nx] or Vector [nz,ny,nx,3]).
// Every grid is named "<collection>_<frame>" and carries <Time Value="..."/>. Data items refer
// to the HDF5 file by a path relative to the index ("results.h5:/particles/000000/position"),
// so the pair can be moved together.
#include <cstdint>
#include <string>
#include <vector>

#include "common/core/types.hpp"

namespace granair::io {

struct XdmfParticleFrame {
    std::string frame;  // "000000": the group /particles/<frame>
    double time = 0;    // s
    std::size_t count = 0;
    bool force = false;  // the frame has /particles/<frame>/force
};

struct XdmfField {
    std::string name;
    int components = 1;  // 1 (Scalar) or 3 (Vector)
};

struct XdmfFieldFrame {
    std::string frame;  // the group /fields/<frame>
    double time = 0;    // s
    std::vector<XdmfField> fields;
};

struct XdmfIndex {
    std::string h5_name = "results.h5";  // file name relative to the .xdmf
    std::vector<XdmfParticleFrame> particles;
    // The field grid shared by every field frame: cells (nx, ny, nz), origin and spacing (x y z).
    std::int64_t cells[3] = {0, 0, 0};
    core::Vec3 origin = core::Vec3::Zero();
    core::Vec3 spacing = core::Vec3::Ones();
    std::vector<XdmfFieldFrame> fields;
};

// The XML text of the index.
std::string xdmf_text(const XdmfIndex& index);

// Writes text to path via "<path>.tmp" and a rename, so a reader sees the old or the new file,
// never half of one. Throws core::Error naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace granair::io
