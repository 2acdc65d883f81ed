// Checkpoint files and the restart's checks (checkpoint.hpp).
#include "coordinator/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/core/byte_stream.hpp"
#include "common/core/check.hpp"
#include "common/messaging/build_id.hpp"
#include "coordinator/scene_to_setup.hpp"
#include "coordinator/schedule.hpp"

namespace granair::coordinator {
namespace {

namespace fs = std::filesystem;
using core::detail::concat;
using nlohmann::json;

constexpr const char* kFormat = "granair-checkpoint-1";
constexpr const char* kManifest = "manifest.json";

std::string deterministic(const google::protobuf::MessageLite& m) {
    std::string out;
    {
        google::protobuf::io::StringOutputStream stream(&out);
        google::protobuf::io::CodedOutputStream coded(&stream);
        coded.SetSerializationDeterministic(true);
        m.SerializeToCodedStream(&coded);
    }
    return out;
}

std::string generation_name(std::int64_t tick) {
    char name[32];
    std::snprintf(name, sizeof name, "%012lld", static_cast<long long>(tick));
    return name;
}

void fsync_path(const fs::path& p, int flags) {
    const int fd = ::open(p.c_str(), flags);
    core::check(fd >= 0, "cannot open '", p.string(), "' to sync it: ", std::strerror(errno));
    const int r = ::fsync(fd);
    const int err = errno;
    ::close(fd);
    core::check(r == 0, "cannot sync '", p.string(), "': ", std::strerror(err));
}

// Temp file, fsync, rename: the file is either whole under its name or not there.
void write_durably(const fs::path& path, const std::string& bytes) {
    const fs::path tmp = path.string() + ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        f.flush();
        core::check(f.good(), "cannot write the checkpoint file '", tmp.string(), "'");
    }
    fsync_path(tmp, O_RDONLY);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    core::check(!ec, "cannot rename '", tmp.string(), "' to '", path.string(), "': ", ec.message());
}

std::string read_all(const fs::path& path) {
    std::ifstream f(path, std::ios::binary);
    core::check_input(f.good(), "the checkpoint file '", path.string(),
                      "' is missing or unreadable");
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
}

void put_message(core::ByteWriter& w, const HeldMessage& h) {
    w.put(h.tick);
    w.put<std::uint8_t>(h.message ? 1 : 0);
    if (!h.message) return;
    const messaging::Message& m = *h.message;
    w.put_string(m.envelope.SerializeAsString());
    w.put_string(m.payload);
    w.put<std::uint64_t>(m.arrays.size());
    for (const messaging::Array& a : m.arrays) {
        v1::ArrayDescriptor d = a.descriptor();
        d.clear_shared();  // the values follow here, not in a segment
        w.put_string(d.SerializeAsString());
        w.put_string(std::string(static_cast<const char*>(a.data()), a.bytes()));
    }
}

HeldMessage get_message(core::ByteReader& r) {
    HeldMessage h;
    r.get(h.tick);
    if (r.get<std::uint8_t>() == 0) return h;
    messaging::Message m;
    core::check_input(m.envelope.ParseFromString(r.get_string()),
                      "coordinator.state: a held message's envelope does not parse");
    m.envelope.clear_arrays();
    m.payload = r.get_string();
    const auto n = r.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < n; ++k) {
        v1::ArrayDescriptor d;
        core::check_input(d.ParseFromString(r.get_string()),
                          "coordinator.state: a held array's descriptor does not parse");
        auto bytes = std::make_shared<const std::string>(r.get_string());
        core::check_input(
            bytes->size() == d.count() * d.components() * messaging::Array::element_size(d.dtype()),
            "coordinator.state: array '", d.name(), "' has ", bytes->size(),
            " bytes, its descriptor another size");
        *m.envelope.add_arrays() = d;
        m.arrays.push_back(messaging::Array::view(d, bytes, bytes->data(), bytes->size()));
    }
    h.message = std::move(m);
    return h;
}

// One probe sample, for both directions (io(x) writes or reads x).
template <class IO>
void probe_io(IO& io, ProbeSummary& p) {
    io(p.tick);
    io(p.time);
    io(p.value.kind);
    io(p.value.count);
    io(p.value.mass);
    io(p.value.pressure);
    for (core::Vec3* v : {&p.value.mean_velocity, &p.value.position, &p.value.velocity})
        for (int a = 0; a < 3; ++a)
            io((*v)[a]);
}

void put_probes(core::ByteWriter& w, std::map<std::string, ProbeSummary> probes) {
    w.put<std::uint64_t>(probes.size());
    for (auto& [name, p] : probes) {
        w.put_string(name);
        probe_io(w, p);
    }
}

std::map<std::string, ProbeSummary> get_probes(core::ByteReader& r) {
    std::map<std::string, ProbeSummary> out;
    const auto n = r.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < n; ++k) {
        ProbeSummary p;
        p.name = r.get_string();
        probe_io(r, p);
        out[p.name] = p;
    }
    return out;
}

std::string coordinator_state(const Checkpoint& c) {
    core::ByteWriter w;
    w.put_string(kFormat);
    put_message(w, c.dem_state);
    put_message(w, c.forces);
    w.put(c.particle_count);
    w.put(c.particle_frames);
    w.put(c.field_frames);
    put_probes(w, c.probe_first);
    put_probes(w, c.probe_latest);
    return w.take();
}

void read_coordinator_state(const std::string& bytes, Checkpoint& c) {
    core::ByteReader r(bytes, "coordinator.state");
    core::check_input(r.get_string() == kFormat, "coordinator.state is of another format");
    c.dem_state = get_message(r);
    c.forces = get_message(r);
    r.get(c.particle_count);
    r.get(c.particle_frames);
    r.get(c.field_frames);
    c.probe_first = get_probes(r);
    c.probe_latest = get_probes(r);
    r.expect_end();
}

// The complete generations under OUT/checkpoint, oldest first.
std::vector<fs::path> generations(const fs::path& root) {
    std::vector<fs::path> out;
    std::error_code ec;
    if (!fs::is_directory(root, ec)) return out;
    for (const auto& e : fs::directory_iterator(root, ec)) {
        const std::string name = e.path().filename().string();
        if (e.is_directory() && name.size() == 12 &&
            std::all_of(name.begin(), name.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
            out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace

const NodeCheckpoint* Checkpoint::node(const std::string& role) const {
    for (const NodeCheckpoint& n : nodes)
        if (n.role == role) return &n;
    return nullptr;
}

SceneDigests scene_digests(const config::Scene& scene) {
    SceneDigests d;
    d.dem = messaging::xxh3_hex(deterministic(setup_for(scene, v1::ROLE_DEM)));
    if (scene.gas) d.cfd = messaging::xxh3_hex(deterministic(setup_for(scene, v1::ROLE_CFD)));
    // The coordinator's own part: where the schedule stops the nodes (in vacuum the DEM's
    // advances end at output, probe and checkpoint ticks, and a step split differently is not
    // the same bit for bit) and what the intervals carry.
    const ScheduleSpec s = ScheduleSpec::of(scene);
    d.schedule = messaging::xxh3_hex(
        concat(static_cast<int>(s.order), " ", s.interval, " ", s.cfd_steps, " ", s.end_tick, " ",
               s.particle_interval, " ", s.field_interval, " ", s.probe_interval, " ", s.has_probes,
               " ", s.has_gas_probes, " ", s.checkpoint_interval));
    return d;
}

void write_checkpoint(const std::string& out_dir, const Checkpoint& c) {
    const fs::path root = fs::path(out_dir) / "checkpoint";
    const fs::path dir = root / generation_name(c.tick);
    std::error_code ec;
    fs::create_directories(dir, ec);
    core::check(!ec, "cannot create the checkpoint folder '", dir.string(), "': ", ec.message());
    fs::remove(dir / kManifest, ec);  // a generation of this tick from an earlier try
    json files = json::array();
    const auto add = [&](const std::string& name, const std::string& bytes) {
        write_durably(dir / name, bytes);
        files.push_back(
            {{"name", name}, {"bytes", bytes.size()}, {"xxh3", messaging::xxh3_hex(bytes)}});
    };
    json nodes = json::array();
    for (const NodeCheckpoint& n : c.nodes) {
        add(n.role + ".state", n.state);
        nodes.push_back({{"role", n.role}, {"format", n.format}, {"build", n.build}});
    }
    add("coordinator.state", coordinator_state(c));
    json m;
    m["format"] = kFormat;
    m["tick"] = c.tick;
    m["scene"] = {
        {"name", c.scene_name},
        {"file", c.scene_file},
        {"overrides", c.overrides},
        {"digests",
         {{"dem", c.digests.dem}, {"cfd", c.digests.cfd}, {"schedule", c.digests.schedule}}}};
    m["coordinator_build"] = c.coordinator_build;
    m["nodes"] = nodes;
    m["files"] = files;
    write_durably(dir / kManifest, m.dump(2) + "\n");
    fsync_path(dir, O_RDONLY | O_DIRECTORY);
    fsync_path(root, O_RDONLY | O_DIRECTORY);
    // Two generations: this one and the complete one before it. Older ones, and incomplete
    // ones older than this (a crash before their manifest), go now that this manifest is in.
    const std::vector<fs::path> all = generations(root);
    int kept = 0;
    for (auto it = all.rbegin(); it != all.rend(); ++it) {
        if (it->filename().string() > generation_name(c.tick)) continue;
        const bool complete = fs::exists(*it / kManifest, ec);
        if (complete && kept < 2) {
            ++kept;
            continue;
        }
        fs::remove_all(*it, ec);
    }
}

bool clear_checkpoints(const std::string& out_dir) {
    const fs::path root = fs::path(out_dir) / "checkpoint";
    std::error_code ec;
    if (!fs::exists(root, ec)) return false;
    fs::remove_all(root, ec);
    core::check(!ec, "cannot remove the earlier checkpoints '", root.string(), "': ", ec.message());
    return true;
}

Checkpoint read_checkpoint(const std::string& dir_arg) {
    fs::path dir(dir_arg);
    std::error_code ec;
    if (!fs::exists(dir / kManifest, ec)) {
        const std::vector<fs::path> all = generations(dir / "checkpoint");
        const auto newest = std::find_if(all.rbegin(), all.rend(), [&](const fs::path& g) {
            return fs::exists(g / kManifest, ec);
        });
        core::check_input(newest != all.rend(), "'", dir_arg,
                          "' holds no checkpoint (no manifest.json in it or in a generation "
                          "folder under ",
                          (dir / "checkpoint").string(), ")");
        dir = *newest;
    }
    const fs::path manifest_path = dir / kManifest;
    json m;
    try {
        m = json::parse(read_all(manifest_path));
    } catch (const json::exception& e) {
        throw core::InputError(concat("the checkpoint manifest '", manifest_path.string(),
                                      "' is damaged: it does not parse (", e.what(), ")"));
    }
    Checkpoint c;
    c.folder = dir.string();
    try {
        core::check_input(m.at("format").get<std::string>() == kFormat, "the checkpoint '",
                          dir.string(), "' is of format '", m.at("format").get<std::string>(),
                          "', this coordinator reads '", kFormat, "'");
        c.tick = m.at("tick").get<std::int64_t>();
        const json& s = m.at("scene");
        c.scene_name = s.at("name").get<std::string>();
        c.scene_file = s.at("file").get<std::string>();
        c.overrides = s.at("overrides").get<std::vector<std::string>>();
        c.digests = {s.at("digests").at("dem").get<std::string>(),
                     s.at("digests").at("cfd").get<std::string>(),
                     s.at("digests").at("schedule").get<std::string>()};
        c.coordinator_build = m.at("coordinator_build").get<std::string>();
        std::map<std::string, std::string> contents;
        for (const json& f : m.at("files")) {
            const std::string name = f.at("name").get<std::string>();
            const std::string bytes = read_all(dir / name);
            core::check_input(bytes.size() == f.at("bytes").get<std::size_t>(),
                              "the checkpoint file '", (dir / name).string(),
                              "' is damaged: it has ", bytes.size(), " bytes, the manifest says ",
                              f.at("bytes").get<std::size_t>());
            const std::string sum = messaging::xxh3_hex(bytes);
            core::check_input(sum == f.at("xxh3").get<std::string>(), "the checkpoint file '",
                              (dir / name).string(), "' is damaged: its XXH3 is ", sum,
                              ", the manifest says ", f.at("xxh3").get<std::string>());
            contents[name] = bytes;
        }
        const auto content = [&](const std::string& name) -> const std::string& {
            const auto it = contents.find(name);
            core::check_input(it != contents.end(), "the checkpoint manifest '",
                              manifest_path.string(), "' lists no file ", name);
            return it->second;
        };
        for (const json& n : m.at("nodes")) {
            NodeCheckpoint nc;
            nc.role = n.at("role").get<std::string>();
            nc.format = n.at("format").get<std::string>();
            nc.build = n.at("build").get<std::string>();
            nc.state = content(nc.role + ".state");
            c.nodes.push_back(std::move(nc));
        }
        read_coordinator_state(content("coordinator.state"), c);
    } catch (const json::exception& e) {
        throw core::InputError(concat("the checkpoint manifest '", manifest_path.string(),
                                      "' is damaged: ", e.what()));
    }
    return c;
}

void check_restart(const Checkpoint& c, const config::Scene& scene,
                   const std::map<std::string, std::string>& programs) {
    const SceneDigests d = scene_digests(scene);
    const auto differs = [&](const char* part) {
        return concat("the checkpoint '", c.folder, "' is of another scene: '", c.scene_name, "' (",
                      c.scene_file, "); this scene ('", scene.name, "', ", scene.source,
                      ") differs in ", part);
    };
    core::check_input(d.dem == c.digests.dem, differs("its DEM part (dem.*, walls, the schedule)"));
    core::check_input(d.cfd == c.digests.cfd, differs("its gas part (gas.*, walls, the schedule)"));
    core::check_input(d.schedule == c.digests.schedule,
                      differs("its schedule (duration, coupling, output or checkpoint intervals, "
                              "probes)"));
    core::check_input(c.coordinator_build == messaging::own_build_id(), "the checkpoint '",
                      c.folder, "' was written by another build of the coordinator (build ",
                      c.coordinator_build, "; this one is build ", messaging::own_build_id(),
                      "): a run resumes bit for bit only on the build that wrote it");
    for (const auto& [role, program] : programs) {
        const NodeCheckpoint* n = c.node(role);
        core::check_input(n != nullptr, "the checkpoint '", c.folder, "' holds no ", role,
                          " state, and this scene has a ", role, " node");
        if (program.empty()) continue;
        const std::string build = messaging::build_id_of(program);
        core::check_input(build == n->build, "the checkpoint '", c.folder,
                          "' was written by another build of the ", role, "-node (build ", n->build,
                          "; ", program, " is build ", build.empty() ? "unreadable" : build,
                          "): a run resumes bit for bit only on the build that wrote it");
    }
}

}  // namespace granair::coordinator
