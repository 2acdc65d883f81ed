#include "dem-node/physics/dem_model.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/core/check.hpp"
#include "common/core/contact_time.hpp"

namespace granair::dem {

namespace {

constexpr double kSolidSphereInertia = 0.4;  // I = 2/5 m r^2
bool is_at_rest(const geometry::Motion& motion) {
    return std::all_of(motion.knots().begin(), motion.knots().end(),
                       [](const geometry::VelocityKnot& k) { return k.velocity.isZero(0.0); });
}

// Ranges of slots per thread in the force and kick passes (see the constructor). More ranges,
// claimed dynamically, would let a fast thread take more of them, but on the 20k pour 4 per
// thread ran 1.3x slower than 1: the forces deferred across the extra range boundaries (then in
// Morton order, many neighbours sat in another range) and the kick of ranges whose forces
// another core summed cost more than the balance saved.
constexpr int kRangesPerThread = 1;

// From this many particles the pair loop prefetches the leading edge of its window (see
// compute_forces): the data it reads per particle (~300 B) then outgrows a 16 MB share of L3.
// Measured on the pour (bench/run_dem_bench.py), the cost per particle-step rises from
// 2e4 particles on (1e4: 25 ns, 4e4: 28, 7e4: 32, 1e5: 35 without it).
constexpr std::int32_t kLeadPrefetchFrom = 50000;

// Rows per chunk of the pair loop (compute_forces): its pairs run as one loop.
constexpr std::int32_t kRowsPerChunk = 64;

// Slot i's furthest listed partner in the CSR rows (a row lists higher slots, ascending, so its
// last entry), or i for an empty row.
inline std::int32_t furthest_partner(const std::int32_t* rows, const std::int32_t* neighbor,
                                     std::int32_t i) {
    return rows[i + 1] > rows[i] ? neighbor[rows[i + 1] - 1] : i;
}

// What follows slot i's kick in a pass that drifts: its force restarts from gravity, it moves
// by drift v, and its squared speed enters the pass's largest and its non-finite count.
inline void restart_and_drift(std::int32_t i, double* x, const double* v, double* f, double* t,
                              const double* mass, const Vec3& g, double drift, double& max_speed2,
                              std::int64_t& non_finite) {
    for (int a = 0; a < 3; ++a) {
        f[3 * i + a] = mass[i] * g[a];
        t[3 * i + a] = 0.0;
    }
    const double v0 = v[3 * i], v1 = v[3 * i + 1], v2 = v[3 * i + 2];
    x[3 * i] += drift * v0;
    x[3 * i + 1] += drift * v1;
    x[3 * i + 2] += drift * v2;
    const double speed2 = v0 * v0 + v1 * v1 + v2 * v2;
    max_speed2 = std::max(max_speed2, speed2);
    non_finite += !std::isfinite(speed2);
}

// v += hm F, w += hi T for slot i: the kick with no fluid force (hm = h/m, hi = h/I).
inline void kick_free(std::int32_t i, double* v, double* w, const double* f, const double* t,
                      double hm, double hi) {
    for (int a = 0; a < 3; ++a) {
        v[3 * i + a] += hm * f[3 * i + a];
        w[3 * i + a] += hi * t[3 * i + a];
    }
}

// The kick fused into the force pass (DemModel::compute_forces): slot i's kick(dt, dt) with no
// fluid forces, the same operations in the same order as kick_all's (so the same numbers), then
// its force restarts from gravity.
struct FusedKick {
    double *x, *v, *w, *f, *t;
    const double *mass, *inv_mass, *inv_inertia;
    Vec3 g;
    double dt;
    void operator()(std::int32_t i, double& max_speed2, std::int64_t& non_finite) const {
        kick_free(i, v, w, f, t, dt * inv_mass[i], dt * inv_inertia[i]);
        restart_and_drift(i, x, v, f, t, mass, g, dt, max_speed2, non_finite);
    }
};

// A contact force on j that a range could not write itself (j belongs to a later range).
struct Deferred {
    std::int32_t slot;
    Vec3 force;
    Vec3 torque;
};

// The touching pairs of a stretch of rows, gathered (structure of arrays) so that the contact
// law runs over them as one loop without data-dependent branches: the compiler vectorises it,
// and one pair's square roots and divisions overlap the next pair's instead of waiting on a
// mispredicted "in contact?" branch each.
struct ContactBatch {
    static constexpr int kCapacity = 256;
    // Inputs: x_i - x_j, r_i + r_j, v_i - v_j, r_i w_i + r_j w_j, the stored history,
    // sqrt(m_eff).
    alignas(64) double d[3][kCapacity], rsum[kCapacity], dv[3][kCapacity], ws[3][kCapacity],
        xi[3][kCapacity], sqrt_m[kCapacity];
    // Outputs: the force on i, n x F_t, the overlap; the new history in xi.
    alignas(64) double f[3][kCapacity], n_x_ft[3][kCapacity], overlap[kCapacity];
};
// The touching pairs found and not yet run through the law, per PairSweep; ContactBatch is the
// law's workspace, one per thread, shared by the sweeps of one thread (one 44 KB batch per sweep
// instead, three steps per sweep at 1e6 particles: 23.8 against 23.5 ns per particle-step).
struct PendingContacts {
    alignas(64) std::int32_t old_at[ContactBatch::kCapacity], i[ContactBatch::kCapacity],
        j[ContactBatch::kCapacity];
    alignas(64) std::uint8_t was_touching[ContactBatch::kCapacity];
};

// The law of compute_contact() for sphere pairs (normal_force() and tangential_force() with the
// arms -r_i n and +r_j n folded in: v_c = (v_i - v_j) - (r_i w_i + r_j w_j) x n, torques
// -r n x F_t on both), written with selects instead of branches. The same operations in the
// same order as those functions, so the same numbers (a multiplication by an exact 1 where they
// skip one). `DemModel.PairLoopAppliesTheContactLawOfComputeContact` holds it to them.
// Built twice, for AVX2 (4 doubles per vector) and for the x86-64 baseline (SSE2, 2), and the
// loader picks the one the CPU runs. AVX2 without FMA: no contraction, the same numbers on both.
[[gnu::target_clones("avx2", "default")]] void contact_law_batch(ContactBatch& b, int m,
                                                                 const ContactParams& pp,
                                                                 double dt) {
    const double k_n = pp.k_n, k_t = pp.k_t, mu = pp.mu, inv_k_t = pp.inv_k_t;
    const double damping_n = pp.damping_n, damping_t = pp.damping_t;
    const bool clip = pp.clip == NormalForceClip::kNonNegative;
    double* __restrict x0 = b.xi[0];
    double* __restrict x1 = b.xi[1];
    double* __restrict x2 = b.xi[2];
    double* __restrict f0 = b.f[0];
    double* __restrict f1 = b.f[1];
    double* __restrict f2 = b.f[2];
    double* __restrict t0 = b.n_x_ft[0];
    double* __restrict t1 = b.n_x_ft[1];
    double* __restrict t2 = b.n_x_ft[2];
    const double* __restrict d0 = b.d[0];
    const double* __restrict d1 = b.d[1];
    const double* __restrict d2 = b.d[2];
    const double* __restrict u0 = b.dv[0];
    const double* __restrict u1 = b.dv[1];
    const double* __restrict u2 = b.dv[2];
    const double* __restrict w0 = b.ws[0];
    const double* __restrict w1 = b.ws[1];
    const double* __restrict w2 = b.ws[2];
    const double* __restrict rsum = b.rsum;
    const double* __restrict sqrt_m = b.sqrt_m;
    double* __restrict overlap_out = b.overlap;
    for (int c = 0; c < m; ++c) {
        const double dist2 = d0[c] * d0[c] + d1[c] * d1[c] + d2[c] * d2[c];
        const double dist = std::sqrt(dist2);
        const double inv_dist = 1.0 / dist;
        const double n0 = d0[c] * inv_dist, n1 = d1[c] * inv_dist, n2 = d2[c] * inv_dist;
        const double overlap = rsum[c] - dist;
        overlap_out[c] = overlap;
        // v_c = dv - ws x n
        const double c0 = u0[c] - (w1[c] * n2 - w2[c] * n1);
        const double c1 = u1[c] - (w2[c] * n0 - w0[c] * n2);
        const double c2 = u2[c] - (w0[c] * n1 - w1[c] * n0);
        const double v_n = c0 * n0 + c1 * n1 + c2 * n2;
        const double vt0 = c0 - v_n * n0, vt1 = c1 - v_n * n1, vt2 = c2 - v_n * n2;
        const double eta_n = damping_n * sqrt_m[c], eta_t = damping_t * sqrt_m[c];
        const double f_raw = k_n * overlap - eta_n * v_n;
        const double f_n = (clip & !(f_raw > 0)) ? 0.0 : f_raw;
        // Tangential spring: rotate into the new tangent plane, accumulate, trial force.
        double e0 = x0[c], e1 = x1[c], e2 = x2[c];
        const double old2 = e0 * e0 + e1 * e1 + e2 * e2;
        const double xi_n = e0 * n0 + e1 * n1 + e2 * n2;
        e0 -= xi_n * n0;
        e1 -= xi_n * n1;
        e2 -= xi_n * n2;
        const double xi_n2 = xi_n * xi_n;
        const double projected2 = old2 - xi_n2;
        // (Both sides of each select are computed: a quotient that is not selected may be
        // inf or NaN, harmlessly.)
        const bool rescale = (old2 > 0) & (xi_n2 > 2e-12 * old2) & (projected2 > 0);
        const double rescaled = std::sqrt(old2 / projected2);
        const double scale = rescale ? rescaled : 1.0;
        e0 *= scale;
        e1 *= scale;
        e2 *= scale;
        e0 += vt0 * dt;
        e1 += vt1 * dt;
        e2 += vt2 * dt;
        double ft0 = -k_t * e0 - eta_t * vt0, ft1 = -k_t * e1 - eta_t * vt1,
               ft2 = -k_t * e2 - eta_t * vt2;
        // Coulomb limit, eq. (6).
        const double limit = mu * std::abs(f_n);
        const double trial2 = ft0 * ft0 + ft1 * ft1 + ft2 * ft2;
        const bool sliding = trial2 > limit * limit;
        const double to_limit = limit / std::sqrt(trial2);
        const double cut = sliding ? to_limit : 1.0;
        ft0 *= cut;
        ft1 *= cut;
        ft2 *= cut;
        const double s0 = -(ft0 + eta_t * vt0) * inv_k_t, s1 = -(ft1 + eta_t * vt1) * inv_k_t,
                     s2 = -(ft2 + eta_t * vt2) * inv_k_t;
        x0[c] = sliding ? s0 : e0;
        x1[c] = sliding ? s1 : e1;
        x2[c] = sliding ? s2 : e2;
        f0[c] = f_n * n0 + ft0;
        f1[c] = f_n * n1 + ft1;
        f2[c] = f_n * n2 + ft2;
        t0[c] = n1 * ft2 - n2 * ft1;
        t1[c] = n2 * ft0 - n0 * ft2;
        t2[c] = n0 * ft1 - n1 * ft0;
    }
}

// One step's pass of the pair loop over a range of rows [lo, hi): particle-particle contacts,
// eq. (3)-(6), kRowsPerChunk rows at a time (chunk()), each particle's wall contacts once its row
// is done, and with a fused kick each slot's kick once its forces are complete. A force on
// j >= hi belongs to a later range and is deferred to it. DemModel::compute_forces runs one per
// range, and with sweep_steps > 1 several over the same rows, each a step after the one before.
//
// Chunk by chunk: the rows' leading-edge prefetches, then the chunk's pairs as one loop
// (pair_row gives each pair's row), whose distance test, branch-free, appends the touching pairs
// to the batch. One loop per row instead had a trip count (0-6, the row's length) that the
// branch predictor learns only while the rows of a whole sweep fit its tables (it replays the
// same rows every step between two builds): at 1e4 particles the loop exit was predicted, from
// ~3e4 it missed ~5 ns per row (bench/branch_probe). A particle's wall contacts are added once
// its row is done and before the next flush, while its data is in cache: the force sums come in
// the same order as with one loop per row (wall contacts right after the row), so the same
// numbers. With a fused kick, slots below the current row whose contacts are all flushed are
// final: no later row reads them (a row lists only higher slots). Those of them that earlier
// ranges reach (the head, [lo, head_end)) are finished by the thread of range r - 1 (see
// compute_forces).
struct PairSweep {
    // The particle arrays and lists. Raw pointers, copied into __restrict locals where they are
    // used: the stores into `touching` (bytes, which may alias anything) would otherwise make
    // the compiler reload every array's address at each pair.
    double *pos = nullptr, *vel = nullptr, *omega = nullptr, *frc = nullptr, *trq = nullptr;
    const double *rad = nullptr, *inv_m = nullptr, *mass = nullptr;
    const std::int32_t *rows = nullptr, *nbr = nullptr, *pair_row = nullptr;
    // Wall candidates: candidate k, the wall wall_candidate[k] against the slot wall_slot[k] (a
    // row's candidates are [wall_rows[i], wall_rows[i + 1])).
    const std::int32_t *wall_rows = nullptr, *wall_slot = nullptr, *wall_candidate = nullptr;
    std::uint8_t* touching = nullptr;  // per listed pair: in contact at the last step
    TangentialHistory* wall_history = nullptr;
    const std::vector<geometry::Sdf>* walls = nullptr;
    const ContactParams *pp = nullptr, *pw = nullptr;
    double dt = 0;
    double mono_sqrt_m = 0;  // > 0: equal spheres (DemModel::mono_sqrt_m_eff_)
    std::int32_t n = 0;
    // Gathers the batch's inputs, runs the law, scatters forces, torques and histories.
    // The partner's velocity, spin, force and torque are read only for touching pairs,
    // too sparsely for the hardware prefetcher. Where the particles outgrow the caches
    // (lead_prefetch), the pair loop fetches the leading edge of its window ahead (its
    // rows' furthest partners, kLeadAhead slots on): at 1e6 particles 10 % faster than
    // fetching them in the flush, kPrefetchAhead contacts ahead, which is what smaller sets do
    // (at 1e5 12 % faster than no prefetch; no cost in cache), and where the leading
    // edge costs 3-6 %: its lines are in cache already.
    bool lead_prefetch = false;
    const FusedKick* fused = nullptr;  // null: no fused kick

    // This step and range.
    double wall_time = 0;
    ContactBatch* b = nullptr;           // the law's workspace
    PendingContacts* pending = nullptr;  // this sweep's touching pairs not yet flushed
    // The range's histories: those of the last step (read in order, one per pair that was in
    // contact then; re-read at each flush, as the sweep of the step before may still be
    // appending to them) and this step's (appended in order, one per contact).
    const std::vector<TangentialHistory>* old_hist = nullptr;
    std::vector<TangentialHistory>* new_hist = nullptr;
    std::int32_t lo = 0, hi = 0;
    int range = 0;
    const std::vector<std::int32_t>* first = nullptr;  // the ranges' first slots, +1
    std::vector<Deferred>* later = nullptr;            // later[q]: forces deferred to range q
    // Once the rows below head_end are flushed, the slots there have every sum of this range:
    // head_ready is set to `pass` so that the thread of range r - 1 may finish them.
    std::atomic<std::int64_t>* head_ready = nullptr;
    std::int64_t pass = 0;
    std::int32_t head_end = 0;

    // Progress: the next chunk's first row, slots [.., kicked) kicked, wall candidates
    // [.., walled) in, the history to read next, the batch's fill.
    std::int32_t next = 0, kicked = 0, walled = 0, old_at = 0;
    int m = 0;
    bool head_handed = false;

    // Results.
    std::int64_t contacts = 0, wall_contacts = 0, non_finite = 0;
    // The lowest slot the fused kick left with a non-finite speed (< 0: none), recorded where
    // several steps run in one sweep: the steps after it may leave others non-finite too; this
    // is the particle one step per sweep would name.
    std::int32_t first_non_finite = -1;
    double max_speed2 = 0;  // of the fused kick
    // The deepest overlaps of this step (m), particle-particle and particle-wall.
    double max_overlap = 0, max_wall_overlap = 0;

    // The head [range_lo, head_until) is kicked by the thread of range r - 1 (compute_forces).
    void start(std::int32_t range_lo, std::int32_t range_hi, std::int32_t head_until) {
        lo = range_lo;
        hi = range_hi;
        head_end = head_until;
        next = lo;
        kicked = fused ? head_end : hi;
        walled = wall_rows[lo];
        new_hist->clear();
    }
    bool done() const { return next >= hi; }
    void flush();
    void wall_contact(std::int32_t k);
    void walls_below(std::int32_t end) {
        for (const std::int32_t k_end = wall_rows[end]; walled < k_end; ++walled)
            wall_contact(walled);
    }
    void kick_below(std::int32_t end) {
        for (; kicked < end; ++kicked)
            (*fused)(kicked, max_speed2, non_finite);
    }
    // Records first_non_finite: the lowest of the slots [from, kicked) (kicked since `from` was
    // read) with a non-finite speed (the kick's own test). Called where several steps run in
    // one sweep, after each chunk() and finish() (not inside them: a branch in the chunk's
    // kick cost 2 % of the step), before the sweep after this one has kicked those slots.
    void note_non_finite(std::int32_t from) {
        if (non_finite == 0 || first_non_finite >= 0) return;
        for (std::int32_t i = from; i < kicked; ++i) {
            const double* u = vel + 3 * i;
            if (!std::isfinite(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])) {
                first_non_finite = i;
                return;
            }
        }
    }
    void hand_over_head(std::int32_t flushed_below) {
        if (head_handed || head_ready == nullptr || flushed_below < head_end) return;
        head_ready->store(pass, std::memory_order_release);
        head_handed = true;
    }
    void chunk();
    void finish() {
        flush();
        kick_below(hi);
        hand_over_head(hi);
    }
};

void PairSweep::flush() {
    constexpr int kPrefetchAhead = 8;
    double* __restrict x = pos;
    double* __restrict v = vel;
    double* __restrict w = omega;
    double* __restrict f_out = frc;
    double* __restrict t_out = trq;
    const double* __restrict r_of = rad;
    const double* __restrict inv_m_of = inv_m;
    const TangentialHistory* __restrict old = old_hist->data();
    const TangentialHistory fresh{};
    ContactBatch& bt = *b;
    const PendingContacts& q = *pending;
    for (int c = 0; c < m; ++c) {
        if (!lead_prefetch && c + kPrefetchAhead < m) {
            const std::int32_t jp = q.j[c + kPrefetchAhead];
            __builtin_prefetch(v + 3 * jp);
            __builtin_prefetch(w + 3 * jp);
            __builtin_prefetch(f_out + 3 * jp, 1);
            __builtin_prefetch(t_out + 3 * jp, 1);
        }
        const std::int32_t i = q.i[c], j = q.j[c];
        const double ri = r_of[i], rj = r_of[j];
        // A pair that was apart at the last step starts a fresh history. (Its old_at is where
        // the next kept history will be: past the end while the sweep before is still appending.)
        const bool keep = q.was_touching[c];
        const TangentialHistory& h = keep ? old[q.old_at[c]] : fresh;
        for (int a = 0; a < 3; ++a) {
            bt.d[a][c] = x[3 * i + a] - x[3 * j + a];
            bt.dv[a][c] = v[3 * i + a] - v[3 * j + a];
            bt.ws[a][c] = ri * w[3 * i + a] + rj * w[3 * j + a];
            bt.xi[a][c] = keep ? h.displacement[a] : 0.0;
        }
        bt.rsum[c] = ri + rj;
        bt.sqrt_m[c] = mono_sqrt_m > 0 ? mono_sqrt_m : std::sqrt(1.0 / (inv_m_of[i] + inv_m_of[j]));
    }
    contact_law_batch(bt, m, *pp, dt);
    for (int c = 0; c < m; ++c) {
        const std::int32_t i = q.i[c], j = q.j[c];
        const double ri = r_of[i], rj = r_of[j];
        const Vec3 f(bt.f[0][c], bt.f[1][c], bt.f[2][c]);
        const Vec3 nt(bt.n_x_ft[0][c], bt.n_x_ft[1][c], bt.n_x_ft[2][c]);
        max_overlap = std::max(max_overlap, bt.overlap[c]);
        new_hist->push_back(TangentialHistory{Vec3(bt.xi[0][c], bt.xi[1][c], bt.xi[2][c])});
        for (int a = 0; a < 3; ++a) {
            f_out[3 * i + a] += f[a];
            t_out[3 * i + a] -= ri * nt[a];
        }
        if (j < hi) {
            for (int a = 0; a < 3; ++a) {
                f_out[3 * j + a] -= f[a];
                t_out[3 * j + a] -= rj * nt[a];
            }
        } else {
            const auto r =
                std::upper_bound(first->begin() + range + 1, first->end(), j) - first->begin() - 1;
            later[r].push_back({j, -f, -rj * nt});
        }
    }
    contacts += m;
    m = 0;
}

void PairSweep::wall_contact(std::int32_t k) {
    const std::int32_t i = wall_slot[k];
    const Vec3 xi(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
    const double ri = rad[i];
    const geometry::Sdf& wall = (*walls)[static_cast<std::size_t>(wall_candidate[k])];
    // Cheap test first: only a touching particle needs the normal and velocity.
    const double phi = wall.distance(xi, wall_time);
    if (phi >= ri) {
        if (!wall_history[k].displacement.isZero(0.0)) wall_history[k].displacement.setZero();
        return;
    }
    ++wall_contacts;
    const geometry::SdfSample sample = wall.sample(xi, wall_time);
    const ContactGeometry geo = sphere_wall_geometry(ri, sample.distance, sample.gradient);
    max_wall_overlap = std::max(max_wall_overlap, geo.overlap);
    const RelativeMotion motion = RelativeMotion::against_wall(
        Vec3(vel[3 * i], vel[3 * i + 1], vel[3 * i + 2]),
        Vec3(omega[3 * i], omega[3 * i + 1], omega[3 * i + 2]), sample.velocity);
    // Equal spheres take the one mass from slot 0: mass is read by the kick, behind the pair
    // loop, and nothing fetches it ahead, so at 1e6 particles each wall contact's mass[i] was a
    // miss to memory (~0.7 ns per particle-step, 2 %).
    const double m_i = mono_sqrt_m > 0 ? mass[0] : mass[i];
    const ContactForce c = compute_contact(*pw, geo, motion, m_i, dt, wall_history[k]);
    for (int a = 0; a < 3; ++a) {
        frc[3 * i + a] += c.force_i[a];
        trq[3 * i + a] += c.torque_i[a];
    }
}

void PairSweep::chunk() {
    constexpr std::int32_t kLeadAhead = 128;
    const std::int32_t c0 = next, c1 = std::min(hi, c0 + kRowsPerChunk);
    const double* __restrict x = pos;
    const double* __restrict r_of = rad;
    const std::int32_t* __restrict row = rows;
    const std::int32_t* __restrict list = nbr;
    const std::int32_t* __restrict row_of = pair_row;
    std::uint8_t* __restrict was_touching = touching;
    PendingContacts& q = *pending;
    for (std::int32_t i = c0; i < c1 && lead_prefetch; ++i) {
        const std::int32_t p = std::min(furthest_partner(row, list, i) + kLeadAhead, n - 1);
        // Not the radius: the distance test reads it for every listed partner, a dense stream
        // of 8 B per slot that the hardware prefetcher keeps up with (its prefetch left out:
        // 1e6 faster in 9 of 12 paired rounds, by ~0.15 ns).
        __builtin_prefetch(x + 3 * p);
        __builtin_prefetch(vel + 3 * p);
        __builtin_prefetch(omega + 3 * p);
        // Read prefetches for force and torque too: the line arrives exclusive when no other
        // core holds it, and prefetching for write was slower at 1e6 (pinned A/B, 6 of 6
        // rounds: 29.7-30.4 against 29.0-29.9 ns).
        __builtin_prefetch(frc + 3 * p);
        __builtin_prefetch(trq + 3 * p);
    }
    int fill = m;
    std::int32_t at = old_at;
    const std::int32_t k_end = row[c1];
    for (std::int32_t k = row[c0]; k < k_end; ++k) {
        const std::int32_t i = row_of[k], j = list[k];
        const double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1],
                     d2 = x[3 * i + 2] - x[3 * j + 2];
        const double rsum = r_of[i] + r_of[j];
        const bool touch = d0 * d0 + d1 * d1 + d2 * d2 < rsum * rsum;
        const std::uint8_t was = was_touching[k];
        q.old_at[fill] = at;
        q.i[fill] = i;
        q.j[fill] = j;
        q.was_touching[fill] = was;
        at += was;
        was_touching[k] = touch;
        fill += touch;
        if (fill == ContactBatch::kCapacity) {
            m = fill;
            old_at = at;
            walls_below(i);  // row i is not done yet
            flush();
            kick_below(i);
            hand_over_head(i);
            fill = 0;
        }
    }
    m = fill;
    old_at = at;
    walls_below(c1);
    next = c1;
}

}  // namespace

double shortest_contact_duration(const ContactSettings& contacts, double min_mass) {
    GRANAIR_ASSERT(min_mass > 0);
    const ContactParams& pp = contacts.particle_particle;
    const ContactParams& pw = contacts.particle_wall;
    return std::min(core::contact_duration(pp.k_n, 0.5 * min_mass, pp.e),
                    core::contact_duration(pw.k_n, min_mass, pw.e));
}

// Scratch kept between rebuilds: nothing is allocated once the sizes settle (a fresh page costs
// ~10 us to fault in on a VM, which at 1e6 particles would dominate a rebuild).
struct DemModel::Impl {
    // Forces deferred from range r to range q > r (their slots), at [r * ranges + q]; reused.
    std::vector<std::vector<Deferred>> deferred;
    std::vector<std::unique_ptr<ContactBatch>> batch;       // per thread
    std::vector<std::unique_ptr<PendingContacts>> pending;  // per thread, or per sweep of a step
    std::vector<std::int32_t> range_first;  // slot ranges of the force and kick passes, +1
    // Per range r, [range_first[r], fused_from[r]) holds the slots that earlier ranges' rows
    // reach (read, and deferred forces): a fused kick moves them only after the barrier.
    std::vector<std::int32_t> fused_from;
    std::vector<int> range_owner;  // the thread that ran each range's force pass
    // Measured balance: seconds each range's force and kick passes took since the last build,
    // the work it held, and its share of the work.
    std::vector<double> busy, range_work, share;
    std::vector<std::int64_t> cell_of;
    std::vector<std::int32_t> order, new_slot;
    std::vector<std::uint64_t> ids;
    Eigen::Matrix3Xd scratch3;
    Eigen::VectorXd scratch1;
    // The previous list and histories while the new ones are built.
    std::vector<std::int32_t> old_row_start, old_neighbor, old_wall_row_start, old_wall_candidate;
    std::vector<TangentialHistory> old_history, old_wall_history;
    std::vector<std::uint8_t> old_touching;
    // Each thread's part of the new lists. One cache line apart: a push_back writes the vector's
    // end pointer, and two threads' vectors side by side shared a line (the neighbour search ran
    // 1.25x faster on 2 threads than on 1 until they were padded).
    struct alignas(64) ThreadLists {
        std::vector<std::int32_t> rows, counts, walls;
        std::vector<TangentialHistory> wall_history;
        std::size_t used = 0;     // rows[0, used) holds the thread's rows
        std::int32_t offset = 0;  // where they go in the joint list
    };
    std::vector<ThreadLists> of_thread;
    std::vector<std::int64_t> work;         // prefix sums of the pair loop's work per row
    std::vector<std::int64_t> work_part;    // per thread, while they are summed
    std::vector<std::int32_t> range_reach;  // per range, its rows' furthest partner
    // The tangential histories of the pairs in contact, per range, in the order the pair loop
    // meets them; written afresh each step (into `next`, then
    // swapped). Between builds this is where the histories live: the pair loop reads and
    // writes them as two dense streams, where one history per listed pair (pair_history_, used
    // only while the lists are rebuilt) was read sparsely, a cache line per contact, and
    // missed every cache at 1e6 particles.
    struct alignas(64) LiveHistories {
        std::vector<TangentialHistory> live, next;
        // With several steps per sweep: those of each step but the last.
        std::vector<std::vector<TangentialHistory>> between;
    };
    std::vector<PairSweep> sweeps;         // of the steps of one sweep (compute_forces)
    std::vector<std::int32_t> degree;      // listed partners per slot (steps_for_one_sweep)
    std::vector<LiveHistories> histories;  // per range
    // The force pass's hand-over between ranges (compute_forces), per range: the pass number
    // (`pass`) at which its rows below fused_from were flushed (head_ready) and at which it
    // finished, its deferred lists complete (range_done).
    std::int64_t pass = 0;
    std::unique_ptr<std::atomic<std::int64_t>[]> head_ready, range_done;
};

DemModel::DemModel(const DemParameters& params, FilledParticles particles, std::vector<Wall> walls)
    : params_(params), walls_(std::move(walls)) {
    const auto n = static_cast<std::int64_t>(particles.radius.size());
    core::check_input(n > 0, "the DEM needs at least one particle");
    core::check_input(n < std::numeric_limits<std::int32_t>::max(),
                      "at most 2^31 - 1 particles, got ", n);
    core::check_input(particles.position.cols() == n, "particle positions (",
                      particles.position.cols(), ") and radii (", n, ") differ in count");
    core::check_input(params.dt > 0, "the DEM time step must be positive, got ", params.dt, " s");
    core::check_input(params.density > 0, "particle density must be positive, got ", params.density,
                      " kg/m^3");
    core::check_input(params.skin >= 0, "neighbour skin must be >= 0, got ", params.skin, " m");
    core::check_input(params.steps_per_sweep >= 1 && params.steps_per_sweep <= kMaxStepsPerSweep,
                      "steps per sweep must be 1 to ", kMaxStepsPerSweep, ", got ",
                      params.steps_per_sweep);
    core::check_input(particles.radius.minCoeff() > 0, "particle radii must be positive");

    id_.resize(static_cast<std::size_t>(n));
    slot_of_id_.resize(static_cast<std::size_t>(n));
    for (std::int64_t p = 0; p < n; ++p) {
        id_[static_cast<std::size_t>(p)] = static_cast<std::uint64_t>(p);
        slot_of_id_[static_cast<std::size_t>(p)] = p;
    }
    position_ = std::move(particles.position);
    radius_ = std::move(particles.radius);
    velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    angular_velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    force_ = Eigen::Matrix3Xd::Zero(3, n);
    torque_ = Eigen::Matrix3Xd::Zero(3, n);
    volume_ = (4.0 / 3.0 * std::numbers::pi) * radius_.array().cube().matrix();
    mass_ = volume_ * params.density;
    inv_mass_ = mass_.cwiseInverse();
    inv_inertia_ =
        (kSolidSphereInertia * mass_.array() * radius_.array().square()).inverse().matrix();

    min_mass_ = mass_.minCoeff();
    max_mass_ = mass_.maxCoeff();
    const double t_c = shortest_contact_duration(params.contacts, min_mass_);
    core::check_input(params.dt <= t_c / kMaxStepFraction, "the DEM step ", params.dt,
                      " s exceeds t_c/", kMaxStepFraction, " = ", t_c / kMaxStepFraction,
                      " s, the limit for the lightest particle (m = ", min_mass_,
                      " kg; contact duration t_c = ", t_c, " s)");

    // Equal spheres share one sqrt(m_eff) (the pair loop's only per-contact square root besides
    // the distance).
    if (radius_.maxCoeff() == radius_.minCoeff()) mono_sqrt_m_eff_ = std::sqrt(0.5 * mass_[0]);
    skin_ = params.skin > 0 ? params.skin : 0.2 * radius_.maxCoeff();
    threads_ = params.threads > 0 ? params.threads : omp_get_max_threads();
    // The passes split their work into threads_ parts, one per thread of the team, so the team
    // must be that large: OpenMP gives fewer under OMP_THREAD_LIMIT or inside another parallel
    // region (nesting is off by default). Take the team it gives.
    {
        int team = 1;
#pragma omp parallel num_threads(threads_)
        {
#pragma omp single
            team = omp_get_num_threads();
        }
        threads_ = team;
    }
    impl_ = std::make_unique<Impl>();
    // kRangesPerThread ranges per thread. A range writes only its own slots, and the forces it
    // defers to later ranges are added in a fixed order, so which thread runs a range changes
    // no number: a run is reproducible at a given thread count.
    const int ranges = threads_ > 1 ? kRangesPerThread * threads_ : 1;
    impl_->range_first.assign(static_cast<std::size_t>(ranges + 1), 0);
    impl_->range_owner.assign(static_cast<std::size_t>(ranges), 0);
    impl_->fused_from.assign(static_cast<std::size_t>(ranges), 0);
    impl_->busy.assign(static_cast<std::size_t>(ranges), 0.0);
    impl_->range_work.assign(static_cast<std::size_t>(ranges), 0.0);
    impl_->share.assign(static_cast<std::size_t>(ranges), 1.0 / ranges);
    impl_->deferred.resize(static_cast<std::size_t>(ranges * ranges));
    impl_->histories.resize(static_cast<std::size_t>(ranges));
    impl_->head_ready = std::make_unique<std::atomic<std::int64_t>[]>(ranges);
    impl_->range_done = std::make_unique<std::atomic<std::int64_t>[]>(ranges);
    for (int r = 0; r < ranges; ++r) {
        impl_->head_ready[r].store(0);
        impl_->range_done[r].store(0);
    }
    for (int t = 0; t < threads_; ++t) {
        impl_->batch.push_back(std::make_unique<ContactBatch>());
        impl_->pending.push_back(std::make_unique<PendingContacts>());
    }

    for (const Wall& w : walls_) {
        wall_sdf_.push_back(is_at_rest(w.motion) ? w.shape : geometry::moving(w.shape, w.motion));
        wall_shapes_static_ = wall_shapes_static_ && w.shape.is_static();
    }

    rebuild_neighbors(0.0);

    // Nothing may overlap at the start beyond params.start_overlap: the springs would release
    // energy that no one put in (a settled packing's overlaps hold its weight).
    for (std::int32_t i = 0; i < n; ++i) {
        for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k) {
            const std::int32_t j = neighbor_[k];
            const double gap =
                (position_.col(i) - position_.col(j)).norm() - radius_[i] - radius_[j];
            core::check_input(gap >= -params.start_overlap * std::min(radius_[i], radius_[j]),
                              "particles ", id_[i], " and ", id_[j], " overlap by ", -gap,
                              " m at the start (allowed: ", params.start_overlap,
                              " of the smaller radius)");
        }
        for (std::int32_t k = wall_row_start_[i]; k < wall_row_start_[i + 1]; ++k) {
            const std::int32_t w = wall_candidate_[k];
            const double gap = wall_sdf_[w].distance(position_.col(i), 0.0) - radius_[i];
            core::check_input(gap >= -params.start_overlap * radius_[i], "particle ", id_[i],
                              " overlaps wall '", walls_[w].name, "' by ", -gap,
                              " m at the start (centre at ", position_(0, i), ", ", position_(1, i),
                              ", ", position_(2, i), ")");
        }
    }
}

DemModel::~DemModel() = default;
DemModel::DemModel(DemModel&&) noexcept = default;

void DemModel::set_velocity(std::int64_t id, const Vec3& v) {
    velocity_.col(slot_of(id)) = v;
}

void DemModel::set_angular_velocity(std::int64_t id, const Vec3& w) {
    angular_velocity_.col(slot_of(id)) = w;
}

// ---- Neighbour list ------------------------------------------------------------------------

// row_of[k] = the row of entry k of the CSR rows `start` (for the loops that run over entries).
void DemModel::fill_rows(const std::vector<std::int32_t>& start,
                         std::vector<std::int32_t>& row_of) {
    const auto rows = static_cast<std::int32_t>(start.size()) - 1;
    row_of.resize(static_cast<std::size_t>(start.back()));
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int32_t i = 0; i < rows; ++i)
        std::fill(row_of.begin() + start[i], row_of.begin() + start[i + 1], i);
}

std::int32_t DemModel::first_non_finite_position() const {
    Eigen::Index bad = 0;
    (!position_.array().isFinite()).colwise().any().maxCoeff(&bad);
    return static_cast<std::int32_t>(bad);
}

void DemModel::throw_non_finite(std::int32_t slot) const {
    throw core::Error("particle " + std::to_string(id_[static_cast<std::size_t>(slot)]) +
                      " has a non-finite position at t = " + std::to_string(time_) +
                      " s: the DEM step is unstable (reduce dem.dt or the fluid forces)");
}

void DemModel::rebuild_neighbors(double wall_time) {
    sweep_limits_.reach = -1;  // the lists change
    const auto n = static_cast<std::int32_t>(size());
    const double r_max = radius_.maxCoeff();
    double cell = 2.0 * r_max + skin_;

    // Grid over the particles' bounding box; coordinates outside it are clamped into the border
    // cells, which keeps "near in space" => "in the same or an adjacent cell".
    // (In parallel: on two threads the serial parts of the rebuild held the speed-up of the
    // whole step back. min and max are exact, so the box is the same in any order.)
    Vec3 lo, hi;
    std::int64_t non_finite = 0;
    {
        constexpr double kInf = std::numeric_limits<double>::infinity();
        double l0 = kInf, l1 = kInf, l2 = kInf, h0 = -kInf, h1 = -kInf, h2 = -kInf;
        const double* __restrict x = position_.data();
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(min : l0, l1, l2) \
    reduction(max : h0, h1, h2) reduction(+ : non_finite)
        for (std::int32_t s = 0; s < n; ++s) {
            const double x0 = x[3 * s], x1 = x[3 * s + 1], x2 = x[3 * s + 2];
            l0 = std::min(l0, x0);
            l1 = std::min(l1, x1);
            l2 = std::min(l2, x2);
            h0 = std::max(h0, x0);
            h1 = std::max(h1, x1);
            h2 = std::max(h2, x2);
            non_finite += !(std::isfinite(x0) && std::isfinite(x1) && std::isfinite(x2));
        }
        lo = Vec3(l0, l1, l2);
        hi = Vec3(h0, h1, h2);
    }
    if (non_finite > 0) throw_non_finite(first_non_finite_position());
    const Vec3 extent = (hi - lo).cwiseMax(cell);
    // At most ~4 cells per particle, so a few strays far away cannot blow up memory.
    const double budget = 4.0 * n + 64.0;
    const double cells_wanted =
        (extent.x() / cell + 1) * (extent.y() / cell + 1) * (extent.z() / cell + 1);
    if (cells_wanted > budget) cell *= std::cbrt(cells_wanted / budget);
    std::int64_t dims[3];
    for (int a = 0; a < 3; ++a)
        dims[a] = static_cast<std::int64_t>(extent[a] / cell) + 1;
    const std::int64_t cell_count = dims[0] * dims[1] * dims[2];
    const double inv_cell = 1.0 / cell;
    auto cell_coord = [&](double x, int a) {
        auto c = static_cast<std::int64_t>((x - lo[a]) * inv_cell);
        return std::clamp<std::int64_t>(c, 0, dims[a] - 1);
    };

    // The new slot order: particles sorted by cell, the cells in row-major order with the axis
    // of the fewest cells varying fastest and that of the most slowest. The pair loop then sweeps
    // the domain along its longest axis, and the partners of a particle lie within one layer of
    // cells across the two shorter axes ahead of it, a window of slots that moves forward with
    // the sweep (hardware prefetch follows it). For the 1e6 pour (303 x 303 x 11 cells) that is
    // ~3,700 particles, ~470 KB of the arrays the pair loop reads. A Morton (Z-order) curve, used
    // before, put some partners N/2 slots away across its coarse block boundaries: at 1e6 those
    // pairs missed every cache (the partner's position load was 19 % of the force pass).
    Impl& w = *impl_;
    std::int64_t stride[3];
    int axes[3] = {0, 1, 2};  // fastest to slowest
    std::stable_sort(axes, axes + 3, [&](int a, int b) { return dims[a] < dims[b]; });
    stride[axes[0]] = 1;
    stride[axes[1]] = dims[axes[0]];
    stride[axes[2]] = dims[axes[0]] * dims[axes[1]];
    w.cell_of.resize(static_cast<std::size_t>(n));
    w.order.resize(static_cast<std::size_t>(n));
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int32_t s = 0; s < n; ++s) {
        const std::int64_t cx = cell_coord(position_(0, s), 0), cy = cell_coord(position_(1, s), 1),
                           cz = cell_coord(position_(2, s), 2);
        w.cell_of[s] = cx * stride[0] + cy * stride[1] + cz * stride[2];
    }
    cell_begin_.assign(static_cast<std::size_t>(cell_count), 0);
    cell_end_.assign(static_cast<std::size_t>(cell_count), 0);
    // Counting sort by cell (stable: within a cell the old order stays), O(N + cells);
    // [cell_begin, cell_end) are each cell's slots.
    for (std::int32_t s = 0; s < n; ++s)
        ++cell_end_[w.cell_of[s]];
    std::int32_t filled = 0;
    for (std::int64_t c = 0; c < cell_count; ++c) {
        cell_begin_[c] = filled;
        filled += cell_end_[c];
        cell_end_[c] = cell_begin_[c];
    }
    for (std::int32_t s = 0; s < n; ++s)
        w.order[cell_end_[w.cell_of[s]]++] = s;
    std::vector<std::int32_t>& order = w.order;  // new slot -> old slot

    // Permute the per-slot arrays (into the scratch, which then holds the old storage), in one
    // parallel region (one loop each, a barrier between: ten regions of their own cost a fork
    // and join each). The positions also become the positions at this build. Equal spheres
    // share every per-particle constant, so those arrays stay as they are. Force and torque are
    // not carried: a rebuild comes after a kick that restarted them from gravity (or before the
    // first forces), so each slot gets m g and no torque.
    drag_kick_.h = -1;  // its arrays are by slot
    const bool equal = mono_sqrt_m_eff_ > 0;
    w.scratch3.resize(3, n);
    if (!equal) w.scratch1.resize(n);
    w.ids.resize(static_cast<std::size_t>(n));
    w.new_slot.resize(static_cast<std::size_t>(n));
    position_at_build_.resize(3, n);
    const Vec3 g = params_.gravity;
#pragma omp parallel num_threads(threads_)
    {
        const auto permute3 = [&](Eigen::Matrix3Xd& m, bool at_build) {
#pragma omp for schedule(static)
            for (std::int32_t s = 0; s < n; ++s) {
                w.scratch3.col(s) = m.col(order[s]);
                if (at_build) position_at_build_.col(s) = w.scratch3.col(s);
            }
#pragma omp single
            m.swap(w.scratch3);
        };
        const auto permute1 = [&](Eigen::VectorXd& v) {
#pragma omp for schedule(static)
            for (std::int32_t s = 0; s < n; ++s)
                w.scratch1[s] = v[order[s]];
#pragma omp single
            v.swap(w.scratch1);
        };
        permute3(position_, true);
        permute3(velocity_, false);
        permute3(angular_velocity_, false);
        if (!equal) {  // (equal spheres share every constant, and each slot holds m g already)
            permute1(radius_);
            permute1(mass_);
            permute1(inv_mass_);
            permute1(inv_inertia_);
            permute1(volume_);
#pragma omp for schedule(static) nowait
            for (std::int32_t s = 0; s < n; ++s) {
                force_.col(s) = mass_[s] * g;
                torque_.col(s).setZero();
            }
        }
#pragma omp for schedule(static)
        for (std::int32_t s = 0; s < n; ++s) {
            w.ids[s] = id_[order[s]];
            slot_of_id_[w.ids[s]] = s;
            w.new_slot[order[s]] = s;
        }
    }
    id_.swap(w.ids);

    // The histories of the pairs in contact back into the list's per-pair array (the old
    // list's ranges: see Impl::histories), for the search below to carry over.
    expand_histories();

    // The pairs: row s lists the slots j > s within r_s + r_j + skin. The old list and
    // histories move to the scratch (swap: both keep their storage).
    row_start_.swap(w.old_row_start);
    neighbor_.swap(w.old_neighbor);
    pair_history_.swap(w.old_history);
    pair_touching_.swap(w.old_touching);
    wall_row_start_.swap(w.old_wall_row_start);
    wall_candidate_.swap(w.old_wall_candidate);
    wall_history_.swap(w.old_wall_history);
    const std::vector<std::int32_t>& old_row_start = w.old_row_start;
    const std::vector<std::int32_t>& old_neighbor = w.old_neighbor;
    const std::vector<TangentialHistory>& old_history = w.old_history;
    const std::vector<std::uint8_t>& old_touching = w.old_touching;
    const std::vector<std::int32_t>& old_wall_row_start = w.old_wall_row_start;
    const std::vector<std::int32_t>& old_wall_candidate = w.old_wall_candidate;
    const std::vector<TangentialHistory>& old_wall_history = w.old_wall_history;
    const bool have_old = !old_row_start.empty();

    std::vector<Impl::ThreadLists>& of_thread = w.of_thread;
    of_thread.resize(static_cast<std::size_t>(threads_));
    std::vector<std::int32_t> first(static_cast<std::size_t>(threads_ + 1));
    for (int t = 0; t <= threads_; ++t)
        first[t] = static_cast<std::int32_t>(static_cast<std::int64_t>(n) * t / threads_);

    // The stencil: a particle's partners j > i lie in its own cell or in the 13 neighbouring
    // cells of higher index (slots ascend with the cell index). Those cells lie in five columns
    // along the fastest axis (its own column from its own cell on, and the four columns of
    // higher index around it), and a column's cells are consecutive, so are their slots: five
    // runs of slots per particle instead of 14 cells (a loop exit each, unpredictable with
    // 0-2 particles per cell). Visited in ascending order, so each row comes out sorted: the
    // same rows as cell by cell.
    constexpr int kRun = 8;  // runs up to this long go through one sequence (below)
    struct StencilColumn {
        std::int64_t d1, d2;  // along the middle and the slowest axis
        std::int64_t offset;  // of the column's cell level with the own cell
        bool own;             // the own column: from the own cell on
    };
    const int a0 = axes[0], a1 = axes[1], a2 = axes[2];
    const std::array<StencilColumn, 5> columns{{{0, 0, 0, true},
                                                {1, 0, stride[a1], false},
                                                {-1, 1, stride[a2] - stride[a1], false},
                                                {0, 1, stride[a2], false},
                                                {1, 1, stride[a2] + stride[a1], false}}};
    std::int64_t checks = 0;
    int search_team = threads_;
#pragma omp parallel num_threads(threads_) reduction(+ : checks)
    {
        const int t = omp_get_thread_num();
        if (t == 0) search_team = omp_get_num_threads();
        // The thread's rows, list[0, used): each candidate is written at list[used] and kept
        // by advancing `used` by the distance test (no branch on it: it goes either way).
        std::vector<std::int32_t>& list = of_thread[t].rows;
        std::vector<std::int32_t>& counts = of_thread[t].counts;
        std::size_t used = 0;
        counts.assign(static_cast<std::size_t>(first[t + 1] - first[t]), 0);
        for (std::int32_t i = first[t]; i < first[t + 1]; ++i) {
            std::int64_t c[3];
            for (int a = 0; a < 3; ++a)
                c[a] = cell_coord(position_(a, i), a);
            const std::int64_t own = c[0] * stride[0] + c[1] * stride[1] + c[2] * stride[2];
            const Vec3 xi = position_.col(i);
            const double reach = radius_[i] + skin_;
            const std::size_t before = used;
            // The cells of a column: one before (other columns) and one after the own level,
            // where the grid has them.
            const std::int64_t below = c[a0] > 0 ? 1 : 0, above = c[a0] + 1 < dims[a0] ? 1 : 0;
            std::int32_t run_begin[5], run_end[5];
            std::size_t candidates = 0;
            std::int32_t longest = 0;
            for (int r = 0; r < 5; ++r) {
                const StencilColumn& col = columns[r];
                const std::int64_t x1 = c[a1] + col.d1, x2 = c[a2] + col.d2;
                run_begin[r] = run_end[r] = 0;
                if (x1 < 0 || x1 >= dims[a1] || x2 >= dims[a2]) continue;
                const std::int64_t at = own + col.offset;
                const std::int64_t from = col.own ? at : at - below;
                run_begin[r] = std::max(cell_begin_[from], i + 1);
                run_end[r] = std::max(run_begin[r], cell_end_[at + above]);
                candidates += static_cast<std::size_t>(run_end[r] - run_begin[r]);
                longest = std::max(longest, run_end[r] - run_begin[r]);
            }
            if (list.size() < used + candidates)
                list.resize(std::max(2 * list.size(), used + candidates + 64));
            std::int32_t* __restrict out = list.data();
            const auto test = [&](std::int32_t j) {
                const double cut = reach + radius_[j];
                out[used] = j;
                used += (position_.col(j) - xi).squaredNorm() < cut * cut;
            };
            if (longest <= kRun) {
                // The runs' slots into one sequence (each run written as kRun consecutive
                // slots, the next run from where this one ends), then one loop over them:
                // one loop exit per particle instead of one per run.
                std::int32_t sequence[5 * kRun + kRun];
                int length = 0;
                for (int r = 0; r < 5; ++r) {
                    for (int u = 0; u < kRun; ++u)
                        sequence[length + u] = run_begin[r] + u;
                    length += run_end[r] - run_begin[r];
                }
                for (int q = 0; q < length; ++q)
                    test(sequence[q]);
            } else {
                for (int r = 0; r < 5; ++r)
                    for (std::int32_t j = run_begin[r]; j < run_end[r]; ++j)
                        test(j);
            }
            checks += static_cast<std::int64_t>(candidates);
            counts[i - first[t]] = static_cast<std::int32_t>(used - before);
        }
        of_thread[t].used = used;
        // The CSR rows: each thread's rows start where the lists of the threads before it end.
#pragma omp barrier
#pragma omp single
        {
            std::int32_t at = 0;
            for (int u = 0; u < threads_; ++u) {
                of_thread[u].offset = at;
                at += static_cast<std::int32_t>(of_thread[u].used);
            }
            row_start_.resize(static_cast<std::size_t>(n + 1));
            row_start_[0] = 0;
            neighbor_.resize(static_cast<std::size_t>(at));
            pair_row_.resize(static_cast<std::size_t>(at));
            pair_touching_.resize(static_cast<std::size_t>(at));
        }
        std::int32_t at = of_thread[t].offset;
        for (std::int32_t i = first[t]; i < first[t + 1]; ++i) {
            const std::int32_t end = at + counts[i - first[t]];
            std::fill(pair_row_.begin() + at, pair_row_.begin() + end, i);
            row_start_[i + 1] = at = end;
        }
        std::copy_n(list.begin(), used, neighbor_.begin() + of_thread[t].offset);
        std::fill_n(pair_touching_.begin() + of_thread[t].offset, used, 0);
    }

    core::check(search_team == threads_, "the DEM neighbour search got ", search_team,
                " OpenMP threads where the model was set up with ", threads_,
                " (the team shrank after the start: OMP_DYNAMIC?)");

    // Tangential histories survive the rebuild. Only a touching pair's history is live (a
    // separated pair leaves a stale one behind: see compute_forces), so each pair that touched
    // at the last step looks up its new row (rows ascend: binary search); a few per particle,
    // where scanning the old row for every new pair cost ~50 compares per particle. Each old
    // pair is one new pair, so no two writes meet.
    // (pair_touching_ was cleared by the search above and new_slot filled with the
    // permutation; a pair's history is read only where pair_touching_ marks it, so the others
    // are left as they are.)
    pair_history_.resize(neighbor_.size());
    const std::vector<std::int32_t>& new_slot = w.new_slot;  // old slot -> new slot
    if (have_old) {
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::int32_t a = 0; a < n; ++a) {
            for (std::int32_t q = old_row_start[a]; q < old_row_start[a + 1]; ++q) {
                if (!old_touching[q]) continue;
                std::int32_t i = new_slot[a], j = new_slot[old_neighbor[q]];
                if (i > j) std::swap(i, j);
                const auto row_begin = neighbor_.begin() + row_start_[i];
                const auto row_end = neighbor_.begin() + row_start_[i + 1];
                const auto found = std::lower_bound(row_begin, row_end, j);
                // A touching pair is within the skin, so it is in the new list.
                if (found == row_end || *found != j) continue;
                const auto k = found - neighbor_.begin();
                pair_history_[k] = old_history[q];
                pair_touching_[k] = 1;
            }
        }
    }

    // Wall candidates: walls within r + skin of the centre (phi is 1-Lipschitz, so no contact
    // is missed while particle and wall together moved less than the skin).
    const auto walls = static_cast<std::int32_t>(wall_sdf_.size());
    wall_row_start_.assign(static_cast<std::size_t>(n + 1), 0);
    wall_candidate_.clear();
    wall_history_.clear();
    if (walls > 0) {
#pragma omp parallel num_threads(threads_)
        {
            const int t = omp_get_thread_num();
            auto& list = of_thread[t].walls;
            auto& histories = of_thread[t].wall_history;
            list.clear();
            histories.clear();
            for (std::int32_t i = first[t]; i < first[t + 1]; ++i) {
                for (std::int32_t k = 0; k < walls; ++k) {
                    if (!(wall_sdf_[k].distance(position_.col(i), wall_time) < radius_[i] + skin_))
                        continue;
                    list.push_back(k);
                    TangentialHistory h;
                    if (have_old) {
                        const std::int32_t o = order[i];
                        for (std::int32_t q = old_wall_row_start[o]; q < old_wall_row_start[o + 1];
                             ++q)
                            if (old_wall_candidate[q] == k) h = old_wall_history[q];
                    }
                    histories.push_back(h);
                }
                wall_row_start_[i + 1] = static_cast<std::int32_t>(list.size());  // within t
            }
        }
        // Thread-local row ends -> global CSR offsets.
        std::int32_t offset = 0;
        for (int t = 0; t < threads_; ++t) {
            for (std::int32_t i = first[t]; i < first[t + 1]; ++i)
                wall_row_start_[i + 1] += offset;
            offset += static_cast<std::int32_t>(of_thread[t].walls.size());
            wall_candidate_.insert(wall_candidate_.end(), of_thread[t].walls.begin(),
                                   of_thread[t].walls.end());
            wall_history_.insert(wall_history_.end(), of_thread[t].wall_history.begin(),
                                 of_thread[t].wall_history.end());
        }
    }
    fill_rows(wall_row_start_, wall_slot_);

    travel_ = 0;
    wall_shift_at_build_.clear();
    for (const Wall& wall : walls_)
        wall_shift_at_build_.push_back(wall.motion.displacement(wall_time));

    // Balance the force and kick passes by work, in units of a distance check: a particle's
    // kick and row cost kParticleWeight, a pair in contact kContactWeight more (its contact
    // law), a wall candidate kContactWeight (an SDF evaluation). Contacts change little
    // between builds.
    constexpr std::int64_t kParticleWeight = 4;
    constexpr std::int64_t kContactWeight = 6;
    std::vector<std::int32_t>& bounds = impl_->range_first;
    const auto ranges = static_cast<int>(bounds.size()) - 1;
    std::fill(bounds.begin(), bounds.end(), n);
    bounds[0] = 0;
    const std::int64_t total = row_start_[n];
    if (ranges > 1) {
        std::vector<std::int64_t>& work = impl_->work;
        work.resize(static_cast<std::size_t>(n + 1));
        work[0] = 0;
        // Prefix sums in parallel: each thread sums its own part, then adds the parts before it
        // (integers: the same sums in any order).
        std::vector<std::int64_t>& part = impl_->work_part;
        part.assign(static_cast<std::size_t>(threads_), 0);
#pragma omp parallel num_threads(threads_)
        {
            const int t = omp_get_thread_num(), team = omp_get_num_threads();
            const auto from = static_cast<std::int32_t>(static_cast<std::int64_t>(n) * t / team);
            const auto to =
                static_cast<std::int32_t>(static_cast<std::int64_t>(n) * (t + 1) / team);
            std::int64_t sum = 0;
            for (std::int32_t i = from; i < to; ++i) {
                std::int64_t row = kParticleWeight + (row_start_[i + 1] - row_start_[i]) +
                                   kContactWeight * (wall_row_start_[i + 1] - wall_row_start_[i]);
                for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k)
                    row += kContactWeight * pair_touching_[k];
                work[i + 1] = sum += row;
            }
            part[t] = sum;
#pragma omp barrier
            std::int64_t before = 0;
            for (int u = 0; u < t; ++u)
                before += part[u];
            for (std::int32_t i = from; i < to; ++i)
                work[i + 1] += before;
        }
        // Each range's share of the work: equal, or (balance_by_speed) in proportion to the
        // speed its thread showed since the last build (work done per second), half-way from
        // the old share to damp the noise of one interval.
        std::vector<double>& share = impl_->share;
        const std::vector<double>& busy = impl_->busy;
        const bool measured = params_.balance_by_speed &&
                              std::all_of(busy.begin(), busy.end(), [](double b) { return b > 0; });
        if (measured) {
            std::vector<double> speed(static_cast<std::size_t>(ranges));
            double sum = 0;
            for (int r = 0; r < ranges; ++r)
                sum += speed[r] = impl_->range_work[r] / busy[r];
            for (int r = 0; r < ranges; ++r)
                share[r] = std::clamp(0.5 * share[r] + 0.5 * speed[r] / sum, 0.1 / ranges,
                                      1.0 - 0.1 / ranges);
            double total_share = 0;
            for (double x : share)
                total_share += x;
            for (double& x : share)
                x /= total_share;
        }
        std::int32_t s = 0;
        double cumulative = 0;
        for (int r = 1; r < ranges; ++r) {
            cumulative += share[r - 1];
            const auto target =
                static_cast<std::int64_t>(cumulative * static_cast<double>(work[n]));
            s = static_cast<std::int32_t>(
                std::lower_bound(work.begin() + s, work.begin() + n, target) - work.begin());
            bounds[r] = s;
        }
        for (int r = 0; r < ranges; ++r) {
            impl_->range_work[r] = static_cast<double>(work[bounds[r + 1]] - work[bounds[r]]);
            impl_->busy[r] = 0;
        }
    }
    // The slots of each range that rows of earlier ranges reach: up to the furthest partner of
    // any earlier row.
    {
        std::vector<std::int32_t>& furthest = impl_->range_reach;  // per range, of its rows
        furthest.assign(static_cast<std::size_t>(ranges), -1);
#pragma omp parallel for num_threads(threads_) schedule(static, 1)
        for (int r = 0; r < ranges - 1; ++r)  // the last range reaches no later one
            for (std::int32_t i = bounds[r]; i < bounds[r + 1]; ++i)
                furthest[r] =
                    std::max(furthest[r], furthest_partner(row_start_.data(), neighbor_.data(), i));
        std::int32_t reach = -1;
        for (int r = 0; r < ranges; ++r) {
            impl_->fused_from[r] = std::clamp(reach + 1, bounds[r], bounds[r + 1]);
            reach = std::max(reach, furthest[r]);
        }
    }
    compress_histories();
    ++counters_.neighbor_builds;
    counters_.pairs = total;
    counters_.distance_checks = checks;
}

// Impl::histories <-> pair_history_ (for the pairs that pair_touching_ marks): the pairs of
// each range in row order, as the pair loop meets them.
void DemModel::expand_histories() {
    const std::vector<std::int32_t>& first = impl_->range_first;
    const auto ranges = static_cast<int>(first.size()) - 1;
    if (row_start_.empty()) return;
#pragma omp parallel for num_threads(threads_) schedule(static, 1)
    for (int r = 0; r < ranges; ++r) {
        const std::vector<TangentialHistory>& live = impl_->histories[r].live;
        std::size_t at = 0;
        for (std::int32_t k = row_start_[first[r]]; k < row_start_[first[r + 1]]; ++k)
            if (pair_touching_[k]) pair_history_[k] = live[at++];
    }
}

void DemModel::compress_histories() {
    const std::vector<std::int32_t>& first = impl_->range_first;
    const auto ranges = static_cast<int>(first.size()) - 1;
#pragma omp parallel for num_threads(threads_) schedule(static, 1)
    for (int r = 0; r < ranges; ++r) {
        std::vector<TangentialHistory>& live = impl_->histories[r].live;
        live.clear();
        for (std::int32_t k = row_start_[first[r]]; k < row_start_[first[r + 1]]; ++k)
            if (pair_touching_[k]) live.push_back(pair_history_[k]);
    }
}

double DemModel::wall_shift(double wall_time) const {
    double shift = 0;
    for (std::size_t w = 0; w < walls_.size(); ++w)
        shift = std::max(
            shift, (walls_[w].motion.displacement(wall_time) - wall_shift_at_build_[w]).norm());
    return shift;
}

double DemModel::max_wall_step(double from, double to) const {
    double step = 0;
    for (const Wall& w : walls_)
        step = std::max(step, (w.motion.displacement(to) - w.motion.displacement(from)).norm());
    return step;
}

double DemModel::max_wall_speed(double at) const {
    double top = 0;
    for (const Wall& w : walls_)
        top = std::max(top, w.motion.velocity(at).norm());
    return top;
}

bool DemModel::needs_rebuild(double wall_time) {
    const double walls = wall_shift(wall_time);
    // A pair closes by at most twice the largest particle shift, a particle and a wall by the
    // particle's shift plus the wall's: both stay below the skin while this holds. travel_ (the
    // sum of dt times the top speed of each step) bounds the shift without reading the positions
    // at the build; only when the bound reaches the skin are the true shifts measured (a
    // particle that rattles in place runs up travel_ but not its shift).
    if (2.0 * travel_ + walls < skin_) return false;
    const auto n = static_cast<std::int32_t>(size());
    const double* __restrict x = position_.data();
    const double* __restrict x0 = position_at_build_.data();
    double shift2 = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : shift2)
    for (std::int32_t i = 0; i < 3 * n; i += 3) {
        const double d0 = x[i] - x0[i], d1 = x[i + 1] - x0[i + 1], d2 = x[i + 2] - x0[i + 2];
        shift2 = std::max(shift2, d0 * d0 + d1 * d1 + d2 * d2);
    }
    travel_ = std::sqrt(shift2);
    return 2.0 * travel_ + walls >= skin_;
}

// ---- Forces --------------------------------------------------------------------------------

DemModel::Drift DemModel::compute_forces(double wall_time, bool init, bool fused_kick,
                                         int sweep_steps, const double* wall_times, Drift* drifts) {
    const auto n = static_cast<std::int32_t>(size());
    const double dt = params_.dt;
    const Vec3 g = params_.gravity;
    std::int64_t contacts = 0, wall_contacts = 0, non_finite = 0;
    double max_speed2 = 0, max_overlap = 0, max_wall_overlap = 0;
    const FusedKick fused{position_.data(),
                          velocity_.data(),
                          angular_velocity_.data(),
                          force_.data(),
                          torque_.data(),
                          mass_.data(),
                          inv_mass_.data(),
                          inv_inertia_.data(),
                          g,
                          dt};
    const auto sweep_for = [&](double at, const FusedKick* kick) {
        PairSweep s;
        s.pos = position_.data();
        s.vel = velocity_.data();
        s.omega = angular_velocity_.data();
        s.frc = force_.data();
        s.trq = torque_.data();
        s.rad = radius_.data();
        s.inv_m = inv_mass_.data();
        s.mass = mass_.data();
        s.rows = row_start_.data();
        s.nbr = neighbor_.data();
        s.pair_row = pair_row_.data();
        s.wall_rows = wall_row_start_.data();
        s.wall_slot = wall_slot_.data();
        s.wall_candidate = wall_candidate_.data();
        s.touching = pair_touching_.data();
        s.wall_history = wall_history_.data();
        s.walls = &wall_sdf_;
        s.pp = &params_.contacts.particle_particle;
        s.pw = &params_.contacts.particle_wall;
        s.dt = dt;
        s.mono_sqrt_m = mono_sqrt_m_eff_;
        s.n = n;
        s.lead_prefetch = n >= kLeadPrefetchFrom;
        s.fused = kick;
        s.wall_time = at;
        return s;
    };

    if (sweep_steps > 1) {
        // sweep_steps steps in one sweep (see steps_for_one_sweep): sweep k trails sweep k - 1
        // by the window, so that every slot it reads has been kicked and moved by the one
        // before (and its force restarted), and reads what that one just wrote while it is in
        // cache. Each does what a pass of its own would, in the same order: the same numbers.
        GRANAIR_ASSERT(fused_kick && !init && impl_->histories.size() == 1 &&
                       wall_times[0] == wall_time);
        Impl::LiveHistories& histories = impl_->histories[0];
        const auto k_steps = static_cast<std::size_t>(sweep_steps);
        histories.between.resize(k_steps - 1);
        while (impl_->pending.size() < k_steps)
            impl_->pending.push_back(std::make_unique<PendingContacts>());
        std::vector<PairSweep>& sweeps = impl_->sweeps;
        sweeps.clear();
        for (std::size_t k = 0; k < k_steps; ++k) {
            PairSweep& sw = sweeps.emplace_back(sweep_for(wall_times[k], &fused));
            sw.b = impl_->batch[0].get();
            sw.pending = impl_->pending[k].get();
            sw.old_hist = k == 0 ? &histories.live : &histories.between[k - 1];
            sw.new_hist = k + 1 == k_steps ? &histories.next : &histories.between[k];
            // The trailing sweeps' lines come from cache (the sweep before read them a window
            // ago): there the leading-edge prefetch only costs (1e6 particles: 25.9 against
            // 24.1 ns per particle-step with it, two steps per sweep).
            if (k > 0) sw.lead_prefetch = false;
            sw.start(0, n, 0);
        }
        // Sweep k's next chunk reads slots below its last row + reach + 1: it runs once sweep
        // k - 1 has kicked them.
        const std::int64_t reach = sweep_limits_.reach;
        const auto ready = [&](std::size_t k) {
            return !sweeps[k].done() &&
                   sweeps[k - 1].kicked >=
                       std::min<std::int64_t>(n, sweeps[k].next + kRowsPerChunk + reach);
        };
        // Each chunk() or finish() is followed by note_non_finite() for the slots it kicked.
        const auto advance = [&](std::size_t k, bool finish) {
            PairSweep& sw = sweeps[k];
            const std::int32_t from = sw.kicked;
            if (finish)
                sw.finish();
            else
                sw.chunk();
            sw.note_non_finite(from);
        };
        while (!sweeps[0].done()) {
            advance(0, false);
            for (std::size_t k = 1; k < k_steps; ++k)
                while (ready(k))
                    advance(k, false);
        }
        for (std::size_t k = 0; k < k_steps; ++k) {
            advance(k, true);
            for (std::size_t q = k + 1; q < k_steps; ++q)
                while (ready(q))
                    advance(q, false);
        }
        histories.live.swap(histories.next);
        for (std::size_t k = 0; k < k_steps; ++k) {
            const PairSweep& sw = sweeps[k];
            drifts[k] = {sw.max_speed2, sw.non_finite};
        }
        const PairSweep& last = sweeps.back();
        counters_.contacts = last.contacts;
        counters_.wall_contacts = last.wall_contacts;
        last_overlap_ = {last.max_overlap, last.max_wall_overlap};
        last_pass_wall_time_ = last.wall_time;
        return drifts[k_steps - 1];
    }

    const std::int64_t pass = ++impl_->pass;
#pragma omp parallel num_threads(threads_) reduction(+ : contacts, wall_contacts, non_finite) \
    reduction(max : max_speed2, max_overlap, max_wall_overlap)
    {
        // Gravity (here, or already by the kick pass that used the last forces); the fluid
        // forces are added in kick() (they change between steps).
        if (init) {
#pragma omp for schedule(static)
            for (std::int32_t i = 0; i < n; ++i) {
                force_.col(i) = mass_[i] * g;
                torque_.col(i).setZero();
            }
        }
        // (implicit barrier: every force is initialised before the pair loop writes into it)

        // Particle-particle and particle-wall contacts, range r on thread r % threads (see
        // PairSweep).
        const std::vector<std::int32_t>& first = impl_->range_first;
        const auto ranges = static_cast<int>(first.size()) - 1;
#pragma omp for schedule(static, 1) nowait
        for (int r = 0; r < ranges; ++r) {
            impl_->range_owner[r] = omp_get_thread_num();
            const double started = omp_get_wtime();
            std::vector<Deferred>* later = &impl_->deferred[static_cast<std::size_t>(r * ranges)];
            for (int q = r + 1; q < ranges; ++q)
                later[q].clear();
            Impl::LiveHistories& histories = impl_->histories[r];
            PairSweep sweep = sweep_for(wall_time, fused_kick ? &fused : nullptr);
            sweep.b = impl_->batch[omp_get_thread_num()].get();
            sweep.pending = impl_->pending[omp_get_thread_num()].get();
            sweep.old_hist = &histories.live;
            sweep.new_hist = &histories.next;
            sweep.range = r;
            sweep.first = &first;
            sweep.later = later;
            sweep.head_ready = &impl_->head_ready[r];
            sweep.pass = pass;
            sweep.start(first[r], first[r + 1], impl_->fused_from[r]);
            while (!sweep.done())
                sweep.chunk();
            sweep.finish();
            histories.live.swap(histories.next);
            contacts += sweep.contacts;
            wall_contacts += sweep.wall_contacts;
            non_finite += sweep.non_finite;
            max_speed2 = std::max(max_speed2, sweep.max_speed2);
            max_overlap = std::max(max_overlap, sweep.max_overlap);
            max_wall_overlap = std::max(max_wall_overlap, sweep.max_wall_overlap);

            impl_->busy[r] += omp_get_wtime() - started;
            impl_->range_done[r].store(pass, std::memory_order_release);
        }  // ranges
        // The head of range q, [first[q], fused_from[q]): the slots that earlier ranges' rows
        // reach. Once those ranges are done and q has flushed its rows there, the thread of
        // range q - 1 adds the forces the earlier ranges deferred to them, in range order (the
        // same sums in the same order whichever thread adds them), and with fused_kick kicks
        // them. No barrier: range q goes on with its other rows meanwhile (which read no slot
        // below their own). With a barrier here both threads waited for the slower range and
        // then for range q's head: 8 % of the pass on 2 threads at 20k particles, of which the
        // hand-over saves the head's part (the pass ~2 % faster; what is left is the wait at the
        // region's end for the slower range).
        const auto wait_for = [pass](const std::atomic<std::int64_t>& flag) {
            while (flag.load(std::memory_order_acquire) != pass) {
#if defined(__x86_64__) || defined(__i386__)
                __builtin_ia32_pause();
#endif
            }
        };
        const int team = omp_get_num_threads();
        for (int q = omp_get_thread_num() + 1; q < ranges; q += team) {  // range q - 1 was ours
            wait_for(impl_->head_ready[q]);
            for (int r = 0; r < q; ++r)
                wait_for(impl_->range_done[r]);
            const double started = omp_get_wtime();
            for (int r = 0; r < q; ++r)
                for (const Deferred& d :
                     impl_->deferred[static_cast<std::size_t>(r * ranges + q)]) {
                    force_.col(d.slot) += d.force;
                    torque_.col(d.slot) += d.torque;
                }
            if (fused_kick)  // the slots earlier ranges reached, final now
                for (std::int32_t i = impl_->range_first[q]; i < impl_->fused_from[q]; ++i)
                    fused(i, max_speed2, non_finite);
            impl_->busy[q - 1] += omp_get_wtime() - started;
        }
    }
    counters_.contacts = contacts;
    counters_.wall_contacts = wall_contacts;
    last_overlap_ = {max_overlap, max_wall_overlap};
    last_pass_wall_time_ = wall_time;
    return {max_speed2, non_finite};
}

Vec3 DemModel::fluid_force(std::int32_t slot) const {
    Vec3 f = Vec3::Zero();
    if (!grad_p_.empty()) {
        const std::int64_t c = gas_grid_.locate(position_.col(slot));
        if (c >= 0)
            f -= volume_[slot] * Vec3(grad_p_[3 * c], grad_p_[3 * c + 1], grad_p_[3 * c + 2]);
    }
    const auto id = static_cast<Eigen::Index>(id_[static_cast<std::size_t>(slot)]);
    if (fixed_force_.cols() > 0) f += fixed_force_.col(id);
    if (drag_) f -= volume_[slot] * drag_->pressure_gradient.col(id);  // eq. (1)
    return f;
}

namespace {
// The per-particle arrays a kick pass touches (raw pointers: see compute_forces).
struct KickArrays {
    double* x;
    const double* v;
    double* force;
    double* torque;
    const double* mass;
    Vec3 gravity;
};
struct KickResult {
    double max_speed2 = 0;
    std::int64_t non_finite = 0;
};
// Runs kick_one(i) for every slot; with drift > 0 then x += drift v and the forces, now used,
// restart from gravity for the next evaluation (one pass over the particles instead of three).
// Returns the largest squared speed after the kick and the number of non-finite speeds.
template <class KickOne>
KickResult kick_all(const std::vector<std::int32_t>& first, const std::vector<int>& owner,
                    std::vector<double>& busy, int threads, double drift, KickArrays a,
                    const KickOne& kick_one) {
    // Each thread kicks the ranges whose forces it summed in the force pass (they are in its
    // cache). The kick of a particle is independent of the others: no number depends on this.
    const auto ranges = static_cast<int>(first.size()) - 1;
    double max_speed2 = 0;
    std::int64_t non_finite = 0;
    if (drift > 0) {
        double* __restrict x = a.x;
        const double* __restrict v = a.v;
        double* __restrict f = a.force;
        double* __restrict tq = a.torque;
        const double* __restrict mass = a.mass;
        const Vec3 g = a.gravity;
#pragma omp parallel num_threads(threads) reduction(max : max_speed2) reduction(+ : non_finite)
        for (int r = 0; r < ranges; ++r) {
            if (owner[r] % omp_get_num_threads() != omp_get_thread_num()) continue;
            const double started = omp_get_wtime();
            for (std::int32_t i = first[r]; i < first[r + 1]; ++i) {
                kick_one(i);
                restart_and_drift(i, x, v, f, tq, mass, g, drift, max_speed2, non_finite);
            }
            busy[r] += omp_get_wtime() - started;
        }
    } else {
#pragma omp parallel num_threads(threads)
        for (int r = 0; r < ranges; ++r) {
            if (owner[r] % omp_get_num_threads() != omp_get_thread_num()) continue;
            for (std::int32_t i = first[r]; i < first[r + 1]; ++i)
                kick_one(i);
        }
    }
    return {max_speed2, non_finite};
}
}  // namespace

void DemModel::build_drag_kick(double h) {
    const auto n = static_cast<std::size_t>(size());
    DragKick& k = drag_kick_;
    k.decay.resize(n);
    k.gain.resize(n);
    k.target.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto slot = static_cast<std::int32_t>(i);
        const auto id = static_cast<Eigen::Index>(id_[i]);
        const double a = drag_->beta[id] * inv_mass_[slot] * h;
        const double decay = std::exp(-a);
        const double phi = a > 1e-12 ? -std::expm1(-a) / a : 1.0 - 0.5 * a;
        const double gain = phi * h * inv_mass_[slot];
        // fluid_force() depends on the position only through a grid grad p (set_pressure_
        // gradient), which a cached kick cannot follow: kick() does not use the cache then.
        const Vec3 target = (1.0 - decay) * drag_->gas_velocity.col(id) + gain * fluid_force(slot);
        k.decay[i] = decay;
        k.gain[i] = gain;
        for (int a3 = 0; a3 < 3; ++a3)
            k.target[3 * i + static_cast<std::size_t>(a3)] = target[a3];
    }
    k.h = h;
}

DemModel::Drift DemModel::kick(double h, double drift) {
    const bool fluid = !grad_p_.empty() || fixed_force_.cols() > 0 || drag_;
    const KickArrays arrays{position_.data(), velocity_.data(), force_.data(),
                            torque_.data(),   mass_.data(),     params_.gravity};
    double* __restrict v = velocity_.data();
    double* __restrict w = angular_velocity_.data();
    const double* __restrict f = force_.data();
    const double* __restrict t = torque_.data();
    const double* __restrict inv_m = inv_mass_.data();
    const double* __restrict inv_i = inv_inertia_.data();
    KickResult r;
    if (drag_ && grad_p_.empty() && h == params_.dt) {
        // The same update as below with the per-slot factors built once (build_drag_kick).
        if (drag_kick_.h != h) build_drag_kick(h);
        const double* __restrict decay = drag_kick_.decay.data();
        const double* __restrict gain = drag_kick_.gain.data();
        const double* __restrict target = drag_kick_.target.data();
        r = kick_all(impl_->range_first, impl_->range_owner, impl_->busy, threads_, drift, arrays,
                     [=](std::int32_t i) {
                         const double hi = h * inv_i[i];
                         for (int a = 0; a < 3; ++a) {
                             v[3 * i + a] = decay[i] * v[3 * i + a] + target[3 * i + a] +
                                            gain[i] * f[3 * i + a];
                             w[3 * i + a] += hi * t[3 * i + a];
                         }
                     });
    } else if (drag_) {
        // m dv/dt = F + beta (u - v) with F, beta and u held over the kick: the exact solution,
        // v(h) = E v + (1 - E) u + phi h F / m with a = h beta / m, E = exp(-a) and
        // phi = (1 - E) / a. Stable for any m / beta (a particle whose relaxation time is below
        // the step goes straight to its terminal velocity u + F / beta), exact for slow drag.
        r = kick_all(impl_->range_first, impl_->range_owner, impl_->busy, threads_, drift, arrays,
                     [&](std::int32_t i) {
                         const auto id = static_cast<Eigen::Index>(id_[i]);
                         const double a = drag_->beta[id] * inv_m[i] * h;
                         const double decay = std::exp(-a);
                         const double phi = a > 1e-12 ? -std::expm1(-a) / a : 1.0 - 0.5 * a;
                         velocity_.col(i) = decay * velocity_.col(i) +
                                            (1.0 - decay) * drag_->gas_velocity.col(id) +
                                            (phi * h * inv_m[i]) * (force_.col(i) + fluid_force(i));
                         angular_velocity_.col(i) += h * inv_i[i] * torque_.col(i);
                     });
    } else if (fluid) {
        r = kick_all(impl_->range_first, impl_->range_owner, impl_->busy, threads_, drift, arrays,
                     [&](std::int32_t i) {
                         velocity_.col(i) += h * inv_m[i] * (force_.col(i) + fluid_force(i));
                         angular_velocity_.col(i) += h * inv_i[i] * torque_.col(i);
                     });
    } else {
        if (mono_sqrt_m_eff_ > 0) {  // equal spheres: one mass, one moment of inertia
            const double hm = h * inv_m[0], hi = h * inv_i[0];
            r = kick_all(impl_->range_first, impl_->range_owner, impl_->busy, threads_, drift,
                         arrays, [=](std::int32_t i) { kick_free(i, v, w, f, t, hm, hi); });
        } else {
            r = kick_all(
                impl_->range_first, impl_->range_owner, impl_->busy, threads_, drift, arrays,
                [=](std::int32_t i) { kick_free(i, v, w, f, t, h * inv_m[i], h * inv_i[i]); });
        }
    }
    return {r.max_speed2, r.non_finite};
}

// How many of the next steps (1 to `most`) may run in one sweep (compute_forces with
// sweep_steps > 1). The first step's forces use the lists checked for it (needs_rebuild); the
// later ones need them to hold after the drifts before them, which are not known before the
// sweep. So the speed after each kick is bounded from what is known: the drift speed v_0 of the
// last step and the deepest overlaps of the last force pass. Each step the overlaps deepen by at
// most 2 dt v for a pair (it closes by at most twice the largest shift) and 2 (dt v + s) for a
// particle and a wall (the particle's shift plus the wall's, s, since the pass before: from the
// walls' prescribed motion, exactly; taken twice as a margin for a sampled SDF's interpolation),
// and the contact law's force there is at most |F_n| <= k_n delta + eta_n |v_n| (eq. 4;
// |v_n| <= 2 v, or v + u against a wall whose velocity at that step's time is u) with
// |F_t| <= mu |F_n| (eq. 6) on each of a particle's listed partners and wall candidates:
// v_k+1 <= v_k + dt a_k. Steps are added while twice travel_ plus the bound's drifts
// (a pair closes by both particles' shifts), plus the walls' shift at that step's time, stays
// below the skin: needs_rebuild's test with the travel_ those drifts would give. Then each
// step's lists are the ones a step of its own would use (no build falls between them), and so
// are the numbers. run() checks the measured speeds against the bound. wall_times[k]: the walls'
// time at step k (the first: the one just checked), k < most.
int DemModel::steps_for_one_sweep(double speed, int most, const double* wall_times) {
    const auto n = static_cast<std::int32_t>(size());
    if (sweep_limits_.reach < 0) {  // once per build: the window, the most partners of a slot
        std::vector<std::int32_t>& degree = impl_->degree;
        degree.assign(static_cast<std::size_t>(n), 0);
        std::int32_t reach = 0, walls = 0;
        for (std::int32_t i = 0; i < n; ++i) {
            const std::int32_t k0 = row_start_[i], k1 = row_start_[i + 1];
            reach = std::max(reach, furthest_partner(row_start_.data(), neighbor_.data(), i) - i);
            degree[i] += k1 - k0;
            for (std::int32_t k = k0; k < k1; ++k)
                ++degree[neighbor_[k]];
            walls = std::max(walls, wall_row_start_[i + 1] - wall_row_start_[i]);
        }
        sweep_limits_.reach = reach;
        sweep_limits_.max_degree = *std::max_element(degree.begin(), degree.end());
        sweep_limits_.max_walls = walls;
    }
    const ContactParams& pp = params_.contacts.particle_particle;
    const ContactParams& pw = params_.contacts.particle_wall;
    const double dt = params_.dt;
    // eta = damping sqrt(m_eff), m_eff <= m_max / 2 for a pair, m_max for a wall.
    const double eta_pair = pp.damping_n * std::sqrt(0.5 * max_mass_);
    const double eta_wall = pw.damping_n * std::sqrt(max_mass_);
    double v = speed, pair_overlap = last_overlap_.pair, wall_overlap = last_overlap_.wall;
    double travel = travel_;
    double wall_time_before = last_pass_wall_time_;  // the pass that measured the overlaps
    int steps = 1;
    std::vector<double>& bound = sweep_limits_.speed_bound;
    bound.clear();
    // |F| = sqrt(F_n^2 + F_t^2) <= sqrt(1 + mu^2) |F_n|.
    const double coulomb_pair = std::sqrt(1.0 + pp.mu * pp.mu);
    const double coulomb_wall = std::sqrt(1.0 + pw.mu * pw.mu);
    // The bounds hold in exact arithmetic; kRoundOff covers the rounding of the kicks and of the
    // bound itself (~1e-16 relative).
    constexpr double kRoundOff = 1e-9;
    while (steps < most) {
        // The walls at this step's pass: their shift since the pass before, and their speed.
        const double wall_time = wall_times[steps - 1];
        const double wall_step = max_wall_step(wall_time_before, wall_time);
        const double u = max_wall_speed(wall_time);
        wall_time_before = wall_time;
        pair_overlap += 2.0 * dt * v;
        wall_overlap += 2.0 * (dt * v + wall_step);
        const double pair = coulomb_pair * (pp.k_n * pair_overlap + eta_pair * 2.0 * v);
        const double wall = coulomb_wall * (pw.k_n * wall_overlap + eta_wall * (v + u));
        const double accel =
            params_.gravity.norm() +
            (sweep_limits_.max_degree * pair + sweep_limits_.max_walls * wall) / min_mass_;
        v = (v + dt * accel) * (1.0 + kRoundOff);  // bounds the speed after this step's kick
        // needs_rebuild's test at the next step, with the travel_ this step's drift would give.
        travel += dt * v;
        if (!(2.0 * travel + wall_shift(wall_times[steps]) < skin_)) break;
        bound.push_back(v);
        ++steps;
    }
    return steps;
}

void DemModel::run(std::int64_t count, bool move_clock, const std::function<void()>& after_each) {
    if (count <= 0) return;
    const double dt = params_.dt;
    if (first_forces_) {
        compute_forces(move_clock ? time_ : 0.0, true);
        first_forces_ = false;
    }
    // With no fluid forces the kicks of dt between the steps run inside the force pass
    // (DemParameters::fuse_kick): `fused` says the last pass did this step's kick.
    const bool can_fuse =
        params_.fuse_kick && !drag_ && grad_p_.empty() && fixed_force_.cols() == 0;
    // Several steps per sweep (steps_for_one_sweep): one range, fused kicks, walls that are
    // static shapes (moved, if at all, by their prescribed motion).
    const bool sweepable = can_fuse && params_.steps_per_sweep > 1 &&
                           impl_->histories.size() == 1 && wall_shapes_static_;
    bool fused = false;
    Drift fused_drift{0, 0};
    run_max_speed2_ = 0;
    for (std::int64_t s = 0; s < count; ++s) {
        const double wall_next = move_clock ? time_ + dt : 0.0;
        // The first step's half kick; after it, the previous step's closing half kick and this
        // step's opening one are one kick of dt (velocity Verlet written as leapfrog: the same
        // numbers, one pass over the particles fewer), fused with the drift.
        const Drift d = fused ? fused_drift : kick(s == 0 ? 0.5 * dt : dt, dt);
        run_max_speed2_ = std::max(run_max_speed2_, d.max_speed2);
        if (move_clock) time_ += dt;
        // No particle moved further from its place at the last build than travel_.
        travel_ += dt * std::sqrt(d.max_speed2);
        // A non-finite velocity forces a rebuild, which names the particle (its position is
        // non-finite too by now, or will be after the next drift).
        if (d.non_finite > 0 || needs_rebuild(wall_next)) rebuild_neighbors(wall_next);
        // Steps left after this one's pass: the run's last pass leaves its forces for the
        // closing half kick, so it is a pass of its own.
        int group = 1;
        // The walls' time at the steps of a sweep: the clock's, advanced as the steps would.
        std::array<double, kMaxStepsPerSweep> wall_times{};
        if (sweepable && d.non_finite == 0 && count - s > 2) {
            const auto most =
                static_cast<int>(std::min<std::int64_t>(params_.steps_per_sweep, count - s - 1));
            wall_times[0] = wall_next;
            for (int k = 1; k < most; ++k)
                wall_times[k] = move_clock ? wall_times[k - 1] + dt : 0.0;
            group = steps_for_one_sweep(std::sqrt(d.max_speed2), most, wall_times.data());
        }
        if (group > 1) {
            std::array<Drift, kMaxStepsPerSweep> drifts{};
            fused_drift =
                compute_forces(wall_next, false, true, group, wall_times.data(), drifts.data());
            // Steps s + 1 .. s + group - 1: their drifts came from the sweeps before. The state
            // is the last step's, so the clock and the travel follow it first.
            // A step whose kick left a speed non-finite: one step per sweep would name the
            // particle at the next step's build, after `done` steps. The sweeps after it ran on
            // (and may have left other particles non-finite), so the particle named is the one
            // that step's sweep recorded, the clock and counters those of the `done` steps.
            int done = group;
            for (int k = 1; k < group; ++k) {
                const Drift& before = drifts[static_cast<std::size_t>(k - 1)];
                // The bound held.
                const double bound = sweep_limits_.speed_bound[static_cast<std::size_t>(k - 1)];
                core::check(before.non_finite > 0 || std::sqrt(before.max_speed2) <= bound,
                            "internal error: a particle reached ", std::sqrt(before.max_speed2),
                            " m/s in a sweep of ", group,
                            " steps, above the bound of steps_for_one_sweep(), ", bound,
                            " m/s (set steps_per_sweep = 1 and report this)");
                run_max_speed2_ = std::max(run_max_speed2_, before.max_speed2);
                if (move_clock) time_ += dt;
                travel_ += dt * std::sqrt(before.max_speed2);
                if (before.non_finite > 0) {
                    done = k;
                    break;
                }
            }
            const std::int64_t steps_before = counters_.steps;
            counters_.steps += done;
            counters_.grouped_steps += done;
            if (done < group) {  // the counters of the last step done
                const PairSweep& sweep = impl_->sweeps[static_cast<std::size_t>(done - 1)];
                counters_.contacts = sweep.contacts;
                counters_.wall_contacts = sweep.wall_contacts;
            }
            if (after_each) {
                // after_each sees each step's counters; they are the last step's again after it,
                // also if it throws (a cancelled run).
                const DemCounters last = counters_;
                struct Restore {
                    DemCounters& counters;
                    const DemCounters& last;
                    ~Restore() { counters = last; }
                } restore{counters_, last};
                for (int k = 0; k < done; ++k) {
                    const PairSweep& sweep = impl_->sweeps[static_cast<std::size_t>(k)];
                    counters_.contacts = sweep.contacts;
                    counters_.wall_contacts = sweep.wall_contacts;
                    counters_.steps = steps_before + k + 1;
                    after_each();
                }
            }
            if (done < group) {
                const std::int32_t slot =
                    impl_->sweeps[static_cast<std::size_t>(done - 1)].first_non_finite;
                // Every kick of a sweep is followed by note_non_finite(), so it is recorded.
                GRANAIR_ASSERT(slot >= 0);
                throw_non_finite(slot >= 0 ? slot : first_non_finite_position());
            }
            s += group - 1;
            fused = true;  // s + 1 < count
            continue;
        }
        fused = can_fuse && s + 1 < count;
        fused_drift = compute_forces(wall_next, false, fused);
        ++counters_.steps;
        if (after_each) after_each();
    }
    kick(0.5 * dt, 0.0);  // the closing half kick: velocities at the whole step again
}

void DemModel::step() {
    run(1, true, {});
}

void DemModel::steps(std::int64_t count, const std::function<void()>& after_each) {
    run(count, true, after_each);
}

double DemModel::settle(double duration, double speed_tolerance,
                        const std::function<void(double spent)>& progress) {
    core::check_input(duration >= 0, "settle time must be >= 0, got ", duration, " s");
    const auto total = static_cast<std::int64_t>(std::floor(duration / params_.dt));
    const double tol2 = speed_tolerance * speed_tolerance;
    std::int64_t s = 0;
    while (s < total) {
        const std::int64_t chunk = std::min<std::int64_t>(100, total - s);
        run(chunk, false, {});
        s += chunk;
        if (progress) progress(static_cast<double>(s) * params_.dt);
        // Slow at every step of the run, not only now: a bouncing particle passes its apex.
        if (tol2 > 0 &&
            std::max(run_max_speed2_, velocity_.colwise().squaredNorm().maxCoeff()) < tol2)
            break;
    }
    // The walls stayed at their t = 0 place, where time() = 0 finds them: the forces hold.
    return static_cast<double>(s) * params_.dt;
}

// ---- Fluid coupling ------------------------------------------------------------------------

void DemModel::set_fluid_drag(FluidDrag drag) {
    const auto n = size();
    core::check(params_.fluid_force == FluidForceMode::per_substep,
                "drag coefficients arrived but the scene's fluid force is 'fixed'");
    core::check(drag.beta.size() == n && drag.gas_velocity.cols() == n &&
                    drag.pressure_gradient.cols() == n,
                "fluid drag for ", drag.beta.size(), " particles, the DEM has ", n);
    core::check((drag.beta.array() >= 0).all(), "a drag coefficient is negative");
    drag_ = std::move(drag);
    drag_kick_.h = -1;
}

void DemModel::set_fixed_fluid_force(Eigen::Matrix3Xd force_by_id) {
    core::check(params_.fluid_force == FluidForceMode::fixed,
                "fixed fluid forces arrived but the scene's fluid force is 'per_substep'");
    core::check(force_by_id.cols() == size(), "fixed fluid forces for ", force_by_id.cols(),
                " particles, the DEM has ", size());
    fixed_force_ = std::move(force_by_id);
}

void DemModel::set_pressure_gradient(const GridShape& grid, std::vector<double> grad_p) {
    core::check(grad_p.empty() || static_cast<std::int64_t>(grad_p.size()) == 3 * grid.count(),
                "pressure gradient has ", grad_p.size(), " values for ", grid.count(), " cells");
    gas_grid_ = grid;
    grad_p_ = std::move(grad_p);
    drag_kick_.h = -1;
}

std::vector<double> DemModel::void_fraction(const GridShape& grid) const {
    std::vector<double> solid(static_cast<std::size_t>(grid.count()), 0.0);
    for (std::int64_t p = 0; p < size(); ++p) {
        const std::int64_t c = grid.locate(position_.col(p));
        if (c >= 0) solid[static_cast<std::size_t>(c)] += volume_[p];
    }
    const double cell_volume = grid.cell_volume();
    for (double& s : solid)
        s = std::max(0.0, 1.0 - s / cell_volume);
    return solid;
}

// ---- Views and energies --------------------------------------------------------------------

ParticlesById DemModel::by_id() const {
    const auto n = size();
    ParticlesById out;
    out.position.resize(3, n);
    out.velocity.resize(3, n);
    out.angular_velocity.resize(3, n);
    out.force.resize(3, n);
    out.radius.resize(n);
    for (std::int64_t s = 0; s < n; ++s) {
        const auto k = static_cast<Eigen::Index>(id_[static_cast<std::size_t>(s)]);
        out.position.col(k) = position_.col(s);
        out.velocity.col(k) = velocity_.col(s);
        out.angular_velocity.col(k) = angular_velocity_.col(s);
        Vec3 f = force_.col(s) + fluid_force(static_cast<std::int32_t>(s));
        if (drag_) f += drag_->beta[k] * (drag_->gas_velocity.col(k) - velocity_.col(s));
        out.force.col(k) = f;
        out.radius[k] = radius_[s];
    }
    return out;
}

double DemModel::kinetic_energy() const {
    double e = 0;
    for (std::int64_t s = 0; s < size(); ++s)
        e += 0.5 * mass_[s] * velocity_.col(s).squaredNorm() +
             0.5 / inv_inertia_[s] * angular_velocity_.col(s).squaredNorm();
    return e;
}

double DemModel::potential_energy() const {
    double e = 0;
    for (std::int64_t s = 0; s < size(); ++s)
        e -= mass_[s] * params_.gravity.dot(position_.col(s));
    return e;
}

double DemModel::elastic_energy() const {
    const ContactParams& pp = params_.contacts.particle_particle;
    const ContactParams& pw = params_.contacts.particle_wall;
    double e = 0;
    const auto n = static_cast<std::int32_t>(size());
    // The histories of the pairs in contact at the last step, in the pair loop's order.
    const std::vector<std::int32_t>& first = impl_->range_first;
    int r = 0;
    std::size_t at = 0;
    for (std::int32_t i = 0; i < n; ++i) {
        while (i >= first[r + 1]) {
            ++r;
            at = 0;
        }
        for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k) {
            const std::int32_t j = neighbor_[k];
            const double overlap =
                radius_[i] + radius_[j] - (position_.col(i) - position_.col(j)).norm();
            const TangentialHistory* h =
                pair_touching_[k] ? &impl_->histories[r].live[at++] : nullptr;
            if (overlap > 0)
                e += 0.5 * pp.k_n * overlap * overlap +
                     (h ? 0.5 * pp.k_t * h->displacement.squaredNorm() : 0.0);
        }
        for (std::int32_t k = wall_row_start_[i]; k < wall_row_start_[i + 1]; ++k) {
            const double overlap =
                radius_[i] - wall_sdf_[wall_candidate_[k]].distance(position_.col(i), time_);
            if (overlap > 0)
                e += 0.5 * pw.k_n * overlap * overlap +
                     0.5 * pw.k_t * wall_history_[k].displacement.squaredNorm();
        }
    }
    return e;
}

}  // namespace granair::dem
