// Engine (engine.hpp): LIGGGHTS on every rank, in lock step with rank 0.
#include "liggghts-node/engine.hpp"

#include <liggghts/library.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "common/core/byte_stream.hpp"
#include "common/core/check.hpp"
#include "liggghts-node/deck.hpp"

namespace granair::lig {

namespace {

// The directory to remove at exit, when this rank made it (see engine.hpp).
std::string g_exit_dir;  // NOLINT: read by the atexit handler
bool g_exit_rank0 = false;

void at_exit() {
    if (g_exit_dir.empty()) return;
    if (g_exit_rank0) {
        // LIGGGHTS ended the process (error->all): its reason is at the end of its log.
        std::ifstream log(g_exit_dir + "/log.liggghts");
        std::vector<std::string> lines;
        for (std::string line; std::getline(log, line);)
            lines.push_back(line);
        const std::size_t from = lines.size() > 12 ? lines.size() - 12 : 0;
        if (!lines.empty()) std::fprintf(stderr, "liggghts-node: the end of LIGGGHTS' log:\n");
        for (std::size_t k = from; k < lines.size(); ++k)
            std::fprintf(stderr, "  %s\n", lines[k].c_str());
    }
    std::error_code ec;
    std::filesystem::remove_all(g_exit_dir, ec);
    g_exit_dir.clear();
}

void write_bytes(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    core::check(out.good(), "cannot write ", path);
}

}  // namespace

Engine::Engine(MPI_Comm world) : world_(world) {
    MPI_Comm_rank(world_, &rank_);
    MPI_Comm_size(world_, &size_);
}

Engine::~Engine() {
    if (lmp_) lammps_close(lmp_);
    if (made_dir_) {
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
        g_exit_dir.clear();
    }
}

void Engine::send(Op op, const std::string& bytes) {
    if (size_ == 1) return;
    int code = op;
    MPI_Bcast(&code, 1, MPI_INT, 0, world_);
    long long n = static_cast<long long>(bytes.size());
    MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, world_);
    if (n > 0) MPI_Bcast(const_cast<char*>(bytes.data()), static_cast<int>(n), MPI_CHAR, 0, world_);
}

void Engine::serve() {
    while (!closed_) {
        int code = 0;
        MPI_Bcast(&code, 1, MPI_INT, 0, world_);
        long long n = 0;
        MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, world_);
        std::string bytes(static_cast<std::size_t>(n), '\0');
        if (n > 0) MPI_Bcast(bytes.data(), static_cast<int>(n), MPI_CHAR, 0, world_);
        run(static_cast<Op>(code), bytes);
    }
}

void Engine::run(Op op, const std::string& bytes) {
    switch (op) {
        case op_open:
            return do_open(bytes);
        case op_commands:
            return do_commands(bytes);
        case op_file: {
            lammps_file(lmp_, bytes.c_str());
            return;
        }
        case op_fluid:
            return do_fluid(bytes);
        case op_gather:
            return do_gather();
        case op_close:
            return do_close();
    }
    core::check(false, "liggghts-node rank ", rank_, " got unknown op ", static_cast<int>(op));
}

void Engine::open(const std::vector<NodeFileBytes>& files) {
    std::string templ = (std::filesystem::temp_directory_path() / "liggghts-node-XXXXXX").string();
    core::check(::mkdtemp(templ.data()) != nullptr,
                "cannot make a temp dir: ", std::strerror(errno));
    core::ByteWriter w;
    w.put_string(templ);
    w.put(static_cast<std::uint64_t>(files.size()));
    for (const NodeFileBytes& f : files) {
        w.put_string(f.name);
        w.put_string(f.content);
    }
    const std::string bytes = w.take();
    made_dir_ = true;  // mkdtemp made it
    dir_ = templ;
    g_exit_dir = dir_;
    g_exit_rank0 = true;
    std::atexit(at_exit);
    send(op_open, bytes);
    run(op_open, bytes);
}

void Engine::do_open(const std::string& bytes) {
    core::ByteReader r(bytes, "the open op");
    dir_ = r.get_string();
    const auto count = r.get<std::uint64_t>();
    if (rank_ != 0) {
        // Same host: rank 0's directory is there. Another host: make the same path.
        if (::mkdir(dir_.c_str(), 0700) == 0) {
            made_dir_ = true;
            g_exit_dir = dir_;
            std::atexit(at_exit);
        }
    }
    for (std::uint64_t k = 0; k < count; ++k) {
        const std::string name = r.get_string();
        const std::string content = r.get_string();
        check_file_name(name);
        if (made_dir_) write_bytes(dir_ + "/" + name, content);
    }
    MPI_Barrier(world_);
    core::check(::chdir(dir_.c_str()) == 0, "cannot enter ", dir_, ": ", std::strerror(errno));
    // A screen file, not "none": some of LIGGGHTS writes to its screen without checking it.
    const char* args[] = {"liggghts",        "-echo", "none",        "-screen",
                          "screen.liggghts", "-log",  "log.liggghts"};
    lammps_open(7, const_cast<char**>(args), world_, &lmp_);
    core::check(lmp_ != nullptr, "LIGGGHTS did not start");
}

void Engine::commands(const std::vector<std::string>& lines) {
    core::ByteWriter w;
    w.put(static_cast<std::uint64_t>(lines.size()));
    for (const std::string& l : lines)
        w.put_string(l);
    const std::string bytes = w.take();
    send(op_commands, bytes);
    run(op_commands, bytes);
}

void Engine::do_commands(const std::string& bytes) {
    core::ByteReader r(bytes, "the commands op");
    const auto n = r.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < n; ++k) {
        const std::string line = r.get_string();
        lammps_command(lmp_, line.c_str());
    }
}

void Engine::file(const std::string& name) {
    check_file_name(name);
    send(op_file, name);
    run(op_file, name);
}

void Engine::set_fluid(const FluidTerms& t) {
    core::ByteWriter w;
    w.put(t.ksl);
    w.put(t.uf);
    w.put(t.force);
    const std::string bytes = w.take();
    send(op_fluid, bytes);
    run(op_fluid, bytes);
}

void Engine::do_fluid(const std::string& bytes) {
    core::ByteReader r(bytes, "the fluid op");
    std::vector<double> ksl, uf, force;
    r.get(ksl);
    r.get(uf);
    r.get(force);
    const int nlocal = *static_cast<int*>(lammps_extract_global(lmp_, "nlocal"));
    const int* tag = static_cast<int*>(lammps_extract_atom(lmp_, "id"));
    auto* k_atom = static_cast<double*>(lammps_extract_fix(lmp_, "Ksl", 1, 1, 0, 0));
    auto** u_atom = static_cast<double**>(lammps_extract_fix(lmp_, "uf", 1, 2, 0, 0));
    auto** f_atom = static_cast<double**>(lammps_extract_fix(lmp_, "dragforce", 1, 2, 0, 0));
    core::check(tag && k_atom && u_atom && f_atom,
                "LIGGGHTS has no atom ids or no Ksl/uf/dragforce (fix couple/cfd/force/implicit)");
    // The next step's opening half kick uses the force array of the last step, which holds the
    // old fluid terms: swap them for the new ones there too (with the velocity at hand), so that
    // the new terms act from the interval's first kick, as in dem-node.
    auto** f = static_cast<double**>(lammps_extract_atom(lmp_, "f"));
    auto** v = static_cast<double**>(lammps_extract_atom(lmp_, "v"));
    core::check(f && v, "LIGGGHTS has no force or velocity arrays");
    for (int i = 0; i < nlocal; ++i) {
        const auto row = static_cast<std::size_t>(tag[i] - 1);
        core::check(row < ksl.size(), "LIGGGHTS atom tag ", tag[i], " has no fluid terms");
        for (int c = 0; c < 3; ++c) {
            const double u_new = uf[3 * row + static_cast<std::size_t>(c)];
            const double f_new = force[3 * row + static_cast<std::size_t>(c)];
            f[i][c] += (ksl[row] * (u_new - v[i][c]) + f_new) -
                       (k_atom[i] * (u_atom[i][c] - v[i][c]) + f_atom[i][c]);
            u_atom[i][c] = u_new;
            f_atom[i][c] = f_new;
        }
        k_atom[i] = ksl[row];
    }
}

AtomData Engine::gather() {
    send(op_gather, "");
    run(op_gather, "");
    return std::move(gathered_);
}

void Engine::do_gather() {
    AtomData d;
    d.count = static_cast<std::int64_t>(lammps_get_natoms(lmp_));
    const auto n = static_cast<std::size_t>(d.count);
    d.position.resize(3 * n);
    d.velocity.resize(3 * n);
    d.omega.resize(3 * n);
    d.radius.resize(n);
    d.force.resize(3 * n);
    if (n > 0) {
        lammps_gather_atoms(lmp_, "x", 1, 3, d.position.data());
        lammps_gather_atoms(lmp_, "v", 1, 3, d.velocity.data());
        lammps_gather_atoms(lmp_, "omega", 1, 3, d.omega.data());
        lammps_gather_atoms(lmp_, "radius", 1, 1, d.radius.data());
        lammps_gather_atoms(lmp_, "f", 1, 3, d.force.data());
    }
    if (rank_ == 0) gathered_ = std::move(d);
}

void Engine::close() {
    if (closed_) return;
    send(op_close, "");
    run(op_close, "");
}

void Engine::do_close() {
    closed_ = true;
    // The directory first: a node that is slow to end (LIGGGHTS' and MPI's shutdown on a loaded
    // machine) may be killed by the coordinator before it gets further. LIGGGHTS' open log
    // stays writable after the unlink.
    if (made_dir_) {
        if (::chdir("/") != 0) {
        }
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
        made_dir_ = false;
        g_exit_dir.clear();
    }
    if (lmp_) lammps_close(lmp_);
    lmp_ = nullptr;
    MPI_Barrier(world_);
}

}  // namespace granair::lig
