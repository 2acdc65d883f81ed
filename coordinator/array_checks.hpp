#pragma once
// The values of the arrays a node sends, checked where they arrive at the coordinator (beside
// their names, types and shapes, which Message::array() checks): a NaN or an infinity in any
// float64 array, a radius that is not positive, an id that two particles share. Each check
// says what is wrong, with the array and the index, so that the run stops naming the node and
// the tick (advance.cpp) before the value reaches results.h5, a probe or the other node.
// Cost: one pass over each array (and a table of the ids seen, or a sort of a copy of them when
// they are sparse); bench/array_check_bench measures it (docs/architecture.md, "Output safety
// and bounded input").
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "common/messaging/message.hpp"

namespace granair::coordinator {

// "array 'position' index 3 (particle 3, component z): nan", or nullopt when every value is
// finite. `components` values per row.
std::optional<std::string> non_finite_value(const std::string& array,
                                            std::span<const double> values, std::size_t components);

// Ids: "array 'id' index 3: id 0 is also at index 0", or nullopt when all are distinct.
std::optional<std::string> duplicate_id(std::span<const std::uint64_t> ids);

// Radii: "array 'radius' index 3: 0 (a radius must be positive and finite)", or nullopt.
std::optional<std::string> bad_radius(std::span<const double> radius);

// Every float64 array of `m`: the first non-finite value, or nullopt. For a ParticleState the
// ids and radii too. The arrays' shapes must have been checked before.
std::optional<std::string> bad_array_value(const messaging::Message& m);

}  // namespace granair::coordinator
