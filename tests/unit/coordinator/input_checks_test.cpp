// Unit tests of the coordinator's input checks: the values of a node's arrays
// (array_checks.hpp) and the memory estimate against the memory available
// (memory_estimate.hpp).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "common/core/check.hpp"
#include "coordinator/array_checks.hpp"
#include "coordinator/memory_estimate.hpp"

namespace granair::coordinator {
namespace {

using ::testing::HasSubstr;

TEST(ArrayChecks, NonFiniteValuesAreFoundWithTheirRowAndComponent) {
    std::vector<double> xyz(30, 1.0);
    EXPECT_EQ(non_finite_value("position", xyz, 3), std::nullopt);
    xyz[3 * 7 + 1] = std::numeric_limits<double>::infinity();
    EXPECT_EQ(non_finite_value("position", xyz, 3), "array 'position' index 7 component y: inf");
    xyz[3 * 2 + 2] = std::nan("");
    EXPECT_EQ(non_finite_value("position", xyz, 3), "array 'position' index 2 component z: nan");
    std::vector<double> p(5, 0.0);
    p[4] = -std::numeric_limits<double>::infinity();
    EXPECT_EQ(non_finite_value("pressure", p, 1), "array 'pressure' index 4: -inf");
}

TEST(ArrayChecks, RadiiMustBePositiveAndFinite) {
    EXPECT_EQ(bad_radius(std::vector<double>{1e-4, 2e-4}), std::nullopt);
    for (double r : {0.0, -1e-4, std::nan(""), std::numeric_limits<double>::infinity()})
        EXPECT_THAT(bad_radius(std::vector<double>{1e-4, r}).value_or(""),
                    HasSubstr("array 'radius' index 1: "))
            << r;
}

TEST(ArrayChecks, DuplicateIdsAreFoundDenseOrSparse) {
    // Dense ids (0..N-1, shuffled): the table of seen ids.
    std::vector<std::uint64_t> dense = {4, 2, 0, 3, 1};
    EXPECT_EQ(duplicate_id(dense), std::nullopt);
    dense[3] = 2;
    EXPECT_EQ(duplicate_id(dense), "array 'id' index 3: id 2 is also at index 1");
    // Sparse ids (above 4 N): the sort; the message names the second place in the order sent.
    std::vector<std::uint64_t> sparse = {1000000, 7, 123456789, 42};
    EXPECT_EQ(duplicate_id(sparse), std::nullopt);
    sparse[0] = 123456789;
    EXPECT_EQ(duplicate_id(sparse), "array 'id' index 2: id 123456789 is also at index 0");
    EXPECT_EQ(duplicate_id(std::vector<std::uint64_t>{}), std::nullopt);
}

TEST(MemoryEstimate, IsTheDocumentedRuleAndRefusesOnlyAboveTheMemoryAvailable) {
    config::Scene vacuum;
    vacuum.source = "scene.yaml";
    vacuum.dem.particles.count = 1000;
    EXPECT_DOUBLE_EQ(estimate_memory_bytes(vacuum), kBytesBase + 1000 * kBytesPerParticle);
    config::Scene gas = vacuum;
    gas.gas.emplace();
    gas.gas->grid.cells[0] = 10;
    gas.gas->grid.cells[1] = 20;
    gas.gas->grid.cells[2] = 30;
    const double need = kBytesBase + 1000 * kBytesPerGasParticle + 6000 * kBytesPerCell;
    EXPECT_DOUBLE_EQ(estimate_memory_bytes(gas), need);
    EXPECT_NO_THROW(check_memory(gas, need));
    try {
        check_memory(gas, need - 1);
        ADD_FAILURE() << "a scene above the memory available passed";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("scene.yaml: the run needs about "));
        EXPECT_THAT(e.what(), HasSubstr("10 x 20 x 30 gas cells"));
    }
    EXPECT_NO_THROW(check_memory(gas, std::nullopt));  // unknown: not checked
    gas.nodes.launch = config::Launch::external;       // the nodes' memory is elsewhere
    EXPECT_NO_THROW(check_memory(gas, 0.0));
}

}  // namespace
}  // namespace granair::coordinator
