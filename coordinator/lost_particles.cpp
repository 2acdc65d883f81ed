// Lost particles: outside the gas domain or inside a wall (lost_particles.hpp).
#include "coordinator/lost_particles.hpp"

#include "common/config/format.hpp"
#include "common/core/log.hpp"
#include "coordinator/fault.hpp"
#include "coordinator/scene_to_setup.hpp"

namespace granair::coordinator {

LostParticles::LostParticles(const config::Scene& scene) : scene_(scene) {
    for (const auto& w : scene.dem.walls)
        walls_.push_back(node::wall_from_proto(wall_proto(w)));
}

LostCount LostParticles::count(std::span<const std::uint64_t> id, std::span<const double> position,
                               double t) const {
    LostCount c;
    std::vector<core::Vec3> shift;
    for (const auto& w : walls_)
        shift.push_back(w.motion.displacement(t));
    const config::Box* domain = scene_.gas ? &scene_.gas->grid.box : nullptr;
    for (std::size_t i = 0; i < id.size(); ++i) {
        const core::Vec3 x(position[3 * i], position[3 * i + 1], position[3 * i + 2]);
        std::string where;
        if (domain && !((x.array() >= domain->min.array()).all() &&
                        (x.array() <= domain->max.array()).all())) {
            ++c.outside_domain;
            where = "outside the gas domain";
        } else {
            for (std::size_t k = 0; k < walls_.size(); ++k)
                if (walls_[k].shape.distance(x - shift[k], 0.0) < 0) {
                    ++c.inside_wall;
                    where = "inside wall '" + walls_[k].name + "'";
                    break;
                }
        }
        if (!where.empty() && c.first.empty())
            c.first = "particle " + std::to_string(id[i]) + " at " + config::format_vec(x) +
                      " is " + where;
    }
    return c;
}

void LostParticles::check(std::int64_t tick, double t, std::span<const std::uint64_t> id,
                          std::span<const double> position) {
    const LostCount c = count(id, position, t);
    summary_.latest = c.total();
    if (c.total() == 0) return;
    if (summary_.first_tick < 0) summary_.first_tick = tick;
    if (c.total() > summary_.most) {
        summary_.most = c.total();
        summary_.outside_domain = c.outside_domain;
        summary_.inside_wall = c.inside_wall;
    }
    const std::string what = core::detail::concat(
        c.total(), " lost particles at tick ", tick, " (", c.outside_domain,
        " outside the gas domain, ", c.inside_wall, " inside a wall; first: ", c.first, ")");
    if (scene_.on_lost_particles == config::OnLostParticles::fail)
        throw RunError(what + " (scene.on_lost_particles: fail)");
    if (c.total() >= 2 * logged_ || logged_ == 0) {
        core::log_warn(what);
        logged_ = c.total();
    }
}

}  // namespace granair::coordinator
