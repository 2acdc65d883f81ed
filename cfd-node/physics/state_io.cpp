// GasSolver::save_state / restore_state: the gas fields a step reads from the steps before, as
// one byte string (a checkpoint's gas part): the face velocities, the pressure (the warm start of
// the next pressure solve), the void fraction now and the one the interval moves to, the exchange
// and solids fields, the clock. What follows from them is rebuilt at the next advance (the faces,
// the matrix and its preconditioner, from the same inputs: restore marks them stale).
#include "cfd-node/physics/gas_solver.hpp"
#include "common/core/byte_stream.hpp"

namespace granair::cfd {
namespace {
constexpr char kMagic[] = "granair-gas-state-1";
}

template <class IO>
void GasSolver::state_io(IO& io) {
    io(time_);
    io(substeps_);
    for (std::vector<double>* v : {&p_, &eps_, &eps_next_, &beta_, &vs_, &vsolid_})
        io(*v);
    for (int a = 0; a < 3; ++a) {
        io(u_[a]);
        io(solids_flux_[a]);
    }
    io.tag("END.");
}

std::string GasSolver::save_state() const {
    core::ByteWriter w;
    w.put_string(kMagic);
    for (int a = 0; a < 3; ++a)
        w.put(n_[a]);
    // state_io walks mutable references for both directions; saving reads them only.
    const_cast<GasSolver&>(*this).state_io(w);
    return w.take();
}

void GasSolver::restore_state(const std::string& bytes) {
    core::ByteReader r(bytes, "the gas state");
    const std::string magic = r.get_string();
    core::check_input(magic == kMagic, "the gas state is of format '", magic.substr(0, 40),
                      "', this cfd-node reads '", kMagic, "'");
    std::int64_t n[3];
    for (int a = 0; a < 3; ++a)
        r.get(n[a]);
    core::check_input(n[0] == n_[0] && n[1] == n_[1] && n[2] == n_[2], "the gas state is of ", n[0],
                      " x ", n[1], " x ", n[2], " cells, this setup's grid ", n_[0], " x ", n_[1],
                      " x ", n_[2]);
    state_io(r);
    r.expect_end();
    const auto cells = static_cast<std::size_t>(grid_.count());
    core::check_input(p_.size() == cells && eps_.size() == cells && eps_next_.size() == cells &&
                          beta_.size() == cells && vs_.size() == 3 * cells &&
                          vsolid_.size() == 3 * cells,
                      "the gas state's fields do not fit its grid (a damaged state)");
    for (int a = 0; a < 3; ++a)
        core::check_input(static_cast<std::int64_t>(u_[a].size()) == face_count(a) &&
                              static_cast<std::int64_t>(solids_flux_[a].size()) == face_count(a),
                          "the gas state's faces do not fit its grid (a damaged state)");
    dirty_ = true;
}

}  // namespace granair::cfd
