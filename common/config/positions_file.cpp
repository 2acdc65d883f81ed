// positions_file.hpp: the CSV of start positions named by dem.particles.positions_file.
#include "common/config/positions_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "common/config/format.hpp"
#include "common/core/check.hpp"

namespace granair::config {

using core::InputError;
using core::Vec3;

std::vector<Vec3> read_positions(const Document& document, const ParticleSet& particles) {
    const std::string key = "dem.particles.positions_file";
    const Place place = document.place_of(key);
    std::filesystem::path path(particles.positions_file);
    if (path.is_relative()) path = std::filesystem::path(document.source()).parent_path() / path;
    // Only a regular file: a directory reads as empty, and a device (/dev/zero) or a pipe
    // could be read for ever.
    std::error_code ec;
    if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
        fail(place, key, "the positions file '" + path.string() + "' is not a regular file");
    std::ifstream file(path);
    if (!file.good()) fail(place, key, "cannot read the positions file '" + path.string() + "'");
    const std::string name = path.string();
    auto bad = [&](int line, const std::string& what) {
        throw InputError(name + ":" + std::to_string(line) + ": " + what + " (" + key + ")");
    };
    std::string line;
    int number = 0;
    auto strip = [](std::string t) {
        t.erase(std::remove_if(t.begin(), t.end(), [](char c) { return c == ' ' || c == '\r'; }),
                t.end());
        return t;
    };
    if (!std::getline(file, line)) bad(1, "the file is empty; it needs the header x,y,z");
    number = 1;
    if (strip(line) != "x,y,z") bad(1, "the header must be x,y,z, got '" + line + "'");
    std::vector<Vec3> out;
    out.reserve(static_cast<std::size_t>(particles.count));
    while (std::getline(file, line)) {
        ++number;
        const std::string t = strip(line);
        if (t.empty()) continue;
        Vec3 v;
        std::size_t start = 0;
        for (int a = 0; a < 3; ++a) {
            const std::size_t end = a < 2 ? t.find(',', start) : t.size();
            if (end == std::string::npos)
                bad(number, "expected three numbers x,y,z, got '" + line + "'");
            const std::string field = t.substr(start, end - start);
            char* stop = nullptr;
            const double value = std::strtod(field.c_str(), &stop);
            if (field.empty() || *stop != '\0' || !std::isfinite(value))
                bad(number, std::string(kAxis[a]) + " is not a finite number: '" + field + "'");
            v[a] = value;
            start = end + 1;
        }
        if ((v.array() < particles.region.min.array()).any() ||
            (v.array() > particles.region.max.array()).any()) {
            bad(number, "position " + format_vec(v) + " lies outside dem.particles.region " +
                            format_vec(particles.region.min) + " .. " +
                            format_vec(particles.region.max));
        }
        out.push_back(v);
    }
    if (static_cast<std::int64_t>(out.size()) != particles.count) {
        fail(place, key,
             "'" + name + "' holds " + std::to_string(out.size()) +
                 " positions; dem.particles.count is " + std::to_string(particles.count));
    }
    return out;
}

}  // namespace granair::config
