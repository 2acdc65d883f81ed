// The values of the arrays a node sends (array_checks.hpp).
#include "coordinator/array_checks.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/config/format.hpp"
#include "common/messaging/names.hpp"
#include "granair/v1/envelope.pb.h"

namespace granair::coordinator {

namespace arrays = messaging::arrays;

std::optional<std::string> non_finite_value(const std::string& array,
                                            std::span<const double> values,
                                            std::size_t components) {
    const auto it =
        std::find_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); });
    if (it == values.end()) return std::nullopt;
    const auto i = static_cast<std::size_t>(it - values.begin());
    const std::size_t c = components ? components : 1;
    std::string text = "array '" + array + "' index " + std::to_string(i / c);
    if (c == 3) text += std::string(" component ") + "xyz"[i % 3];
    return text + ": " + config::format_number(*it);
}

std::optional<std::string> duplicate_id(std::span<const std::uint64_t> ids) {
    const auto at = [&](std::size_t second) -> std::optional<std::string> {
        const auto first =
            static_cast<std::size_t>(std::find(ids.begin(), ids.end(), ids[second]) - ids.begin());
        return "array 'id' index " + std::to_string(second) + ": id " +
               std::to_string(ids[second]) + " is also at index " + std::to_string(first);
    };
    if (ids.empty()) return std::nullopt;
    // The DEM numbers its particles 0..N-1 (or from a positions file, densely): one pass over
    // a table of seen ids. Sparse ids (above 4 N) are sorted instead.
    const std::uint64_t top = *std::max_element(ids.begin(), ids.end());
    if (top < 4 * static_cast<std::uint64_t>(ids.size())) {
        std::vector<std::uint8_t> seen(top + 1, 0);
        for (std::size_t i = 0; i < ids.size(); ++i) {
            if (seen[ids[i]]) return at(i);
            seen[ids[i]] = 1;
        }
        return std::nullopt;
    }
    std::vector<std::uint64_t> sorted(ids.begin(), ids.end());
    std::sort(sorted.begin(), sorted.end());
    const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
    if (dup == sorted.end()) return std::nullopt;
    // The second place of that id, in the order the node sent them.
    std::size_t seen = 0;
    for (std::size_t i = 0; i < ids.size(); ++i)
        if (ids[i] == *dup && seen++ == 1) return at(i);
    return std::nullopt;
}

std::optional<std::string> bad_radius(std::span<const double> radius) {
    for (std::size_t i = 0; i < radius.size(); ++i)
        if (!(radius[i] > 0) || !std::isfinite(radius[i]))
            return "array 'radius' index " + std::to_string(i) + ": " +
                   config::format_number(radius[i]) + " (a radius must be positive and finite)";
    return std::nullopt;
}

std::optional<std::string> bad_array_value(const messaging::Message& m) {
    for (const auto& a : m.arrays) {
        if (a.descriptor().dtype() != v1::FLOAT64) continue;
        if (auto bad = non_finite_value(a.name(), a.as_f64(), a.components())) return bad;
    }
    if (m.type() != v1::PARTICLE_STATE) return std::nullopt;
    if (auto bad = bad_radius(m.array(arrays::radius, v1::FLOAT64, 1).as_f64())) return bad;
    return duplicate_id(m.array(arrays::id, v1::UINT64, 1).as_u64());
}

}  // namespace granair::coordinator
