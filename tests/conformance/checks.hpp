#pragma once
// The checks of node-conformance: each one a rule of docs/writing-a-node.md (the section is in
// its description) tried against a node process; run_checks() runs the selected ones and
// prints one line per check: "PASS|FAIL|SKIP <name>: <why>".
#include <iosfwd>
#include <string>
#include <vector>

#include "tests/conformance/harness.hpp"

namespace granair::conformance {

struct CheckInfo {
    std::string name;
    std::string roles;  // "dem", "cfd" or "dem cfd"
    std::string rule;   // what it checks, and the section of the guide that says so
};

// Every check, in the order they run.
const std::vector<CheckInfo>& catalogue();

struct Totals {
    int passed = 0, failed = 0, skipped = 0;
};

// Runs the checks of the option's role whose name matches `only` (a glob, or a substring;
// "": all), printing each line to `out` as it finishes.
Totals run_checks(const Options& options, const std::string& only, std::ostream& out);

}  // namespace granair::conformance
