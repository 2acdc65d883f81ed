#pragma once
// Engine: one LIGGGHTS instance per MPI rank, driven in lock step. Rank 0 (the protocol side)
// calls the operations below; each one first broadcasts an op code and its bytes to the other
// ranks (MPI_Bcast on MPI_COMM_WORLD), which run the same operation in serve(), so that every
// rank issues the same lammps_command sequence, as LIGGGHTS requires of its ranks.
//
// The private directory: rank 0 makes it with mkdtemp and broadcasts its path; a rank on another
// host (where the path does not exist) makes the same path. Every rank works in it (chdir), so
// that a deck's relative file names and whatever LIGGGHTS writes (log.liggghts) stay inside it;
// the rank that made it removes it first thing in close(), or at exit (atexit: LIGGGHTS'
// error->all() ends the process with exit(1), after printing the end of its log to stderr).
#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

namespace granair::lig {

struct NodeFileBytes {
    std::string name, content;
};

// Per particle, by LIGGGHTS tag (row k: tag k + 1).
struct AtomData {
    std::int64_t count = 0;
    std::vector<double> position, velocity, omega, radius, force;  // 3, 3, 3, 1, 3 per particle
};

// The fluid terms per particle by tag (row k: tag k + 1): F = ksl (uf - v) + force.
struct FluidTerms {
    std::vector<double> ksl, uf, force;  // 1, 3, 3 per particle
};

class Engine {
  public:
    explicit Engine(MPI_Comm world);
    ~Engine();
    Engine(const Engine&) = delete;
    Engine& operator=(const Engine&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }
    const std::string& dir() const { return dir_; }

    // Rank 0: makes the private directory, writes `files` into it, starts LIGGGHTS there.
    void open(const std::vector<NodeFileBytes>& files);
    void commands(const std::vector<std::string>& lines);
    void file(const std::string& name);  // lammps_file of a file in the directory
    void set_fluid(const FluidTerms& terms);
    AtomData gather();  // collective; the arrays on rank 0
    void close();       // ends serve() on the other ranks; removes the directory
    // The other ranks: run the operations rank 0 broadcasts until close().
    void serve();

  private:
    enum Op : int { op_open = 1, op_commands, op_file, op_fluid, op_gather, op_close };
    void send(Op op, const std::string& bytes);
    void run(Op op, const std::string& bytes);
    void do_open(const std::string& bytes);
    void do_commands(const std::string& bytes);
    void do_fluid(const std::string& bytes);
    void do_gather();
    void do_close();

    MPI_Comm world_;
    int rank_ = 0, size_ = 1;
    void* lmp_ = nullptr;
    std::string dir_;
    bool made_dir_ = false;
    bool closed_ = false;
    AtomData gathered_;
};

}  // namespace granair::lig
