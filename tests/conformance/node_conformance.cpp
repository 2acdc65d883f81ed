// node-conformance: plays the coordinator against one node program and checks that it honours
// the protocol (docs/writing-a-node.md, "Check your node"):
//   node-conformance --role dem|cfd [--timeout S] [--only PATTERN] [--list] -- PROGRAM [ARGS...]
// One line per check, "PASS|FAIL|SKIP <name>: <why>", then a summary. Exit 0 when no check
// failed, 1 when one did, 2 for a bad command line.
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "common/messaging/message.hpp"
#include "tests/conformance/checks.hpp"

using namespace granair;

namespace {

// PROGRAM as execv needs it: a path as given, or a bare name looked up in PATH.
std::string resolve(const std::string& program) {
    if (program.find('/') != std::string::npos) return program;
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "";
    std::size_t start = 0;
    while (start <= dirs.size()) {
        const auto end = std::min(dirs.find(':', start), dirs.size());
        const std::string candidate = dirs.substr(start, end - start) + "/" + program;
        if (::access(candidate.c_str(), X_OK) == 0) return candidate;
        start = end + 1;
    }
    return "";
}

}  // namespace

int main(int argc, char** argv) {
    // Everything after "--" is the node's command, passed on untouched.
    std::vector<std::string> command;
    int own = argc;
    for (int i = 1; i < argc; ++i)
        if (std::string(argv[i]) == "--") {
            own = i;
            command.assign(argv + i + 1, argv + argc);
            break;
        }
    CLI::App app{
        "node-conformance: plays the coordinator against a node program and checks that "
        "it honours the granair protocol (docs/writing-a-node.md). Each check runs in a "
        "fresh process of the node where it needs one. Usage: node-conformance --role "
        "dem|cfd [options] -- PROGRAM [ARGS...]; the node is started as PROGRAM ARGS "
        "--connect ENDPOINT --name dem|cfd, with GRANAIR_NODE_SECRET in its environment. "
        "Exit 0 when no check fails, 1 when one does, 2 for a bad command line.",
        "node-conformance"};
    std::string role;
    conformance::Options o;
    std::string only;
    bool list = false;
    app.add_option("--role", role, "the role of the node under test")
        ->check(CLI::IsMember({"dem", "cfd"}));
    app.add_option("--timeout", o.timeout_s,
                   "seconds to wait for any one answer of the node (its Hello, Ready, Advanced...)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option(
        "--only", only,
        "run only the checks whose name matches PATTERN: a glob such as 'unexpected.*', a "
        "part of the name, or several of these separated by commas");
    app.add_flag("--list", list, "list the checks (of --role, or all) with the rule each checks");
    try {
        app.parse(own, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    if (list) {
        for (const auto& c : conformance::catalogue())
            if (role.empty() || c.roles.find(role) != std::string::npos)
                std::cout << c.name << " [" << c.roles << "]: " << c.rule << "\n";
        return 0;
    }
    if (role.empty()) {
        std::cerr << "node-conformance: --role dem|cfd is required (--help)\n";
        return 2;
    }
    if (command.empty()) {
        std::cerr << "node-conformance: no node command: put it after '--' (--help)\n";
        return 2;
    }
    const std::string program = resolve(command[0]);
    if (program.empty() || ::access(program.c_str(), X_OK) != 0) {
        std::cerr << "node-conformance: node program '" << command[0]
                  << "' is not an executable file (nor found in PATH)\n";
        return 2;
    }
    command[0] = program;
    o.role = role == "cfd" ? v1::ROLE_CFD : v1::ROLE_DEM;
    o.command = command;
    messaging::bound_protobuf_log();
    std::cout << "node-conformance: " << role << " node '" << program << "', protocol "
              << messaging::kProtocolMajor << "." << messaging::kProtocolMinor << std::endl;
    const auto t = conformance::run_checks(o, only, std::cout);
    std::cout << "node-conformance: " << t.passed << " passed, " << t.failed << " failed, "
              << t.skipped << " skipped" << std::endl;
    if (t.passed + t.failed + t.skipped == 0) {
        std::cerr << "node-conformance: no check matches --only '" << only << "'\n";
        return 2;
    }
    return t.failed == 0 ? 0 : 1;
}
