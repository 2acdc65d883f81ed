#include "common/io/xdmf.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>

#include "common/core/check.hpp"

namespace granair::io {

using core::check;

namespace {

// Shortest text that reads back as the same double.
std::string num(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

std::string escaped(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            case '\'':
                out += "&apos;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

// <DataItem> referring to an HDF5 dataset. number_type "Float" or "UInt", 8 bytes.
void hdf_item(std::ostream& os, const std::string& indent, const std::string& dims,
              const char* number_type, const std::string& h5_name, const std::string& path) {
    os << indent << "<DataItem Dimensions=\"" << dims << "\" NumberType=\"" << number_type
       << "\" Precision=\"8\" Format=\"HDF\">" << escaped(h5_name) << ':' << escaped(path)
       << "</DataItem>\n";
}

void particle_grid(std::ostream& os, const XdmfIndex& index, const XdmfParticleFrame& frame) {
    const std::string group = "/particles/" + frame.frame;
    const std::string n = std::to_string(frame.count);
    const std::string in = "        ";
    os << "      <Grid Name=\"particles_" << frame.frame << "\" GridType=\"Uniform\">\n"
       << in << "<Time Value=\"" << num(frame.time) << "\"/>\n"
       << in << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
       << "\" NodesPerElement=\"1\"/>\n"
       << in << "<Geometry GeometryType=\"XYZ\">\n";
    hdf_item(os, in + "  ", n + " 3", "Float", index.h5_name, group + "/position");
    os << in << "</Geometry>\n";
    struct Attribute {
        const char* name;
        bool vector;
        const char* number_type;
    };
    constexpr Attribute attributes[] = {{"velocity", true, "Float"},
                                        {"angular_velocity", true, "Float"},
                                        {"radius", false, "Float"},
                                        {"id", false, "UInt"},
                                        {"force", true, "Float"}};
    for (const Attribute& a : attributes) {
        if (!frame.force && std::string_view(a.name) == "force") continue;  // optional
        os << in << "<Attribute Name=\"" << a.name << "\" AttributeType=\""
           << (a.vector ? "Vector" : "Scalar") << "\" Center=\"Node\">\n";
        hdf_item(os, in + "  ", a.vector ? n + " 3" : n, a.number_type, index.h5_name,
                 group + "/" + a.name);
        os << in << "</Attribute>\n";
    }
    os << "      </Grid>\n";
}

void field_grid(std::ostream& os, const XdmfIndex& index, const XdmfFieldFrame& frame) {
    const std::int64_t nx = index.cells[0], ny = index.cells[1], nz = index.cells[2];
    const std::string cells =
        std::to_string(nz) + " " + std::to_string(ny) + " " + std::to_string(nx);
    const std::string in = "        ";
    os << "      <Grid Name=\"fields_" << frame.frame << "\" GridType=\"Uniform\">\n"
       << in << "<Time Value=\"" << num(frame.time) << "\"/>\n"
       << in << "<Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << nz + 1 << ' ' << ny + 1
       << ' ' << nx + 1 << "\"/>\n"
       << in << "<Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
       << in << "  <DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" "
       << "Precision=\"8\" Format=\"XML\">" << num(index.origin.z()) << ' ' << num(index.origin.y())
       << ' ' << num(index.origin.x()) << "</DataItem>\n"
       << in << "  <DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" "
       << "Precision=\"8\" Format=\"XML\">" << num(index.spacing.z()) << ' '
       << num(index.spacing.y()) << ' ' << num(index.spacing.x()) << "</DataItem>\n"
       << in << "</Geometry>\n";
    for (const XdmfField& field : frame.fields) {
        const bool vector = field.components == 3;
        os << in << "<Attribute Name=\"" << escaped(field.name) << "\" AttributeType=\""
           << (vector ? "Vector" : "Scalar") << "\" Center=\"Cell\">\n";
        hdf_item(os, in + "  ", vector ? cells + " 3" : cells, "Float", index.h5_name,
                 "/fields/" + frame.frame + "/" + field.name);
        os << in << "</Attribute>\n";
    }
    os << "      </Grid>\n";
}

}  // namespace

std::string xdmf_text(const XdmfIndex& index) {
    std::ostringstream os;
    os << "<?xml version=\"1.0\" ?>\n"
       << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
       << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
       << "  <Domain>\n";
    if (!index.particles.empty()) {
        os << "    <Grid Name=\"particles\" GridType=\"Collection\" "
              "CollectionType=\"Temporal\">\n";
        for (const XdmfParticleFrame& frame : index.particles)
            particle_grid(os, index, frame);
        os << "    </Grid>\n";
    }
    if (!index.fields.empty()) {
        os << "    <Grid Name=\"fields\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
        for (const XdmfFieldFrame& frame : index.fields)
            field_grid(os, index, frame);
        os << "    </Grid>\n";
    }
    os << "  </Domain>\n"
       << "</Xdmf>\n";
    return os.str();
}

void write_file_atomically(const std::string& path, const std::string& text) {
    const std::string temp = path + ".tmp";
    {
        std::ofstream out(temp, std::ios::binary | std::ios::trunc);
        check(out.good(), "cannot write ", temp, ": ", std::strerror(errno));
        out << text;
        out.close();
        check(!out.fail(), "cannot write ", temp, ": ", std::strerror(errno));
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        const int error = errno;
        std::remove(temp.c_str());
        throw core::Error(
            core::detail::concat("cannot rename ", temp, " to ", path, ": ", std::strerror(error)));
    }
}

}  // namespace granair::io
