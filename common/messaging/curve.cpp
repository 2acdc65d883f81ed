// CURVE keys and the ZAP handler (curve.hpp).
#include "common/messaging/curve.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/core/check.hpp"
#include "common/messaging/endpoint.hpp"

namespace granair::messaging {
namespace {

constexpr std::size_t kZ85KeyLength = 40;  // 32 bytes in Z85

bool is_z85_key(const std::string& s) {
    if (s.size() != kZ85KeyLength) return false;
    std::uint8_t bytes[32];
    return zmq_z85_decode(bytes, s.c_str()) != nullptr;
}

// The non-comment words of a key file, each checked to be a key.
std::vector<std::string> keys_in(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw core::InputError("cannot read the key file '" + path + "'");
    std::vector<std::string> keys;
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
        // '#' is a Z85 digit: only "#" followed by a space (or alone) starts a comment line.
        std::istringstream words(line);
        std::string w;
        if (!(words >> w) || w == "#" || (w[0] == '#' && line.find("# ") == line.find('#')))
            continue;
        if (!is_z85_key(w))
            throw core::InputError(core::detail::concat(
                path, ":", n, ": '", w.substr(0, 48),
                "' is not a CURVE key (40 Z85 characters, as coordinator --make-keys writes)"));
        keys.push_back(w);  // the rest of the line is a note
    }
    return keys;
}

std::string one_key(const std::string& path) {
    const auto keys = keys_in(path);
    if (keys.size() != 1)
        throw core::InputError(core::detail::concat("the key file '", path, "' holds ", keys.size(),
                                                    " keys, expected one"));
    return keys.front();
}

void write_file(const std::string& path, const std::string& text, mode_t mode) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    core::check(fd >= 0, "cannot create '", path, "': ", std::strerror(errno));
    const auto n = ::write(fd, text.data(), text.size());
    const int err = errno;
    ::close(fd);
    core::check(n == static_cast<ssize_t>(text.size()), "cannot write '", path,
                "': ", std::strerror(err));
}

}  // namespace

bool curve_available() {
    return zmq_has("curve") != 0;
}

KeyPair make_key_pair() {
    core::check(curve_available(), "this libzmq has no CURVE (it was built without libsodium)");
    char pub[kZ85KeyLength + 1] = {}, sec[kZ85KeyLength + 1] = {};
    core::check(zmq_curve_keypair(pub, sec) == 0, "zmq_curve_keypair: ", zmq_strerror(zmq_errno()));
    return {pub, sec};
}

void write_key_pair(const std::string& name, const KeyPair& keys) {
    write_file(name + ".key", keys.secret_key + "\n", 0600);
    write_file(name + ".pub", keys.public_key + "\n", 0644);
}

KeyPair read_secret_key(const std::string& path) {
    KeyPair k;
    k.secret_key = one_key(path);
    char pub[kZ85KeyLength + 1] = {};
    core::check(zmq_curve_public(pub, k.secret_key.c_str()) == 0,
                "cannot derive the public key of '", path, "': ", zmq_strerror(zmq_errno()));
    k.public_key = pub;
    return k;
}

std::string read_public_key(const std::string& path) {
    return one_key(path);
}

std::set<std::string> read_authorized_keys(const std::string& path) {
    std::set<std::string> keys;
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
        for (const auto& e : std::filesystem::directory_iterator(path, ec))
            if (e.path().extension() == ".pub")
                for (auto& k : keys_in(e.path().string()))
                    keys.insert(k);
    } else {
        for (auto& k : keys_in(path))
            keys.insert(k);
    }
    if (keys.empty())
        throw core::InputError("'" + path + "' holds no authorized key" +
                               (std::filesystem::is_directory(path, ec) ? " (no *.pub file)" : ""));
    return keys;
}

ZapHandler::ZapHandler(Context& context, std::set<std::string> authorized,
                       std::function<void(const std::string&)> on_refused)
    : authorized_(std::move(authorized)), on_refused_(std::move(on_refused)) {
    void* s = zmq_socket(context.handle(), ZMQ_REP);
    core::check(s != nullptr, "cannot create the ZAP socket: ", zmq_strerror(zmq_errno()));
    int linger = 0;
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_bind(s, "inproc://zeromq.zap.01") != 0) {
        const std::string why = zmq_strerror(zmq_errno());
        zmq_close(s);
        throw core::Error("cannot bind the ZAP handler: " + why);
    }
    thread_ = std::thread([this, s] { loop(s); });
}

ZapHandler::~ZapHandler() {
    stop_ = true;
    thread_.join();
}

void ZapHandler::loop(void* s) {
    zmq::socket_ref sock(zmq::from_handle, s);
    while (!stop_) {
        zmq::pollitem_t item{s, 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, std::chrono::milliseconds(50)) == 0) continue;
        std::vector<zmq::message_t> req;
        if (!zmq::recv_multipart(sock, std::back_inserter(req))) continue;
        // version, request id, domain, address, routing id, mechanism, credentials...
        std::string status = "400", text = "malformed request", key;
        if (req.size() >= 6) {
            const std::string mechanism = req[5].to_string();
            if (mechanism == "CURVE" && req.size() == 7 && req[6].size() == 32) {
                char z85[kZ85KeyLength + 1] = {};
                zmq_z85_encode(z85, static_cast<const std::uint8_t*>(req[6].data()), 32);
                key = z85;
                if (authorized_.count(key)) {
                    status = "200";
                    text = "OK";
                } else {
                    text = "key not authorized";
                }
            } else {
                text = "mechanism " + mechanism + " is not CURVE";
            }
        }
        if (status != "200") {
            ++refused_;
            on_refused_("a connection from " + (req.size() > 3 ? req[3].to_string() : "?") +
                        (key.empty() ? "" : " with CURVE key " + key) + ": " + text);
        }
        std::vector<zmq::const_buffer> reply = {
            zmq::str_buffer("1.0"),
            zmq::buffer(req.size() > 1 ? req[1].data() : nullptr,
                        req.size() > 1 ? req[1].size() : 0),
            zmq::buffer(status),
            zmq::buffer(text),
            zmq::buffer(key),
            zmq::const_buffer()};
        (void)zmq::send_multipart(sock, reply);
    }
    zmq_close(s);
}

HandshakeMonitor::HandshakeMonitor(Context& context, void* socket,
                                   std::function<void(const std::string&)> on_failed)
    : socket_(socket), on_failed_(std::move(on_failed)) {
    const std::string address = "inproc://granair-handshake-monitor-" +
                                std::to_string(reinterpret_cast<std::uintptr_t>(this));
    core::check(zmq_socket_monitor(socket_, address.c_str(),
                                   ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                                       ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL) == 0,
                "cannot monitor the socket's handshakes: ", zmq_strerror(zmq_errno()));
    void* pair = zmq_socket(context.handle(), ZMQ_PAIR);
    core::check(pair != nullptr, "cannot create the monitor socket: ", zmq_strerror(zmq_errno()));
    int linger = 0;
    zmq_setsockopt(pair, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_connect(pair, address.c_str()) != 0) {
        const std::string why = zmq_strerror(zmq_errno());
        zmq_close(pair);
        zmq_socket_monitor(socket_, nullptr, 0);
        throw core::Error("cannot connect the monitor socket: " + why);
    }
    thread_ = std::thread([this, pair] { loop(pair); });
}

HandshakeMonitor::~HandshakeMonitor() {
    stop_ = true;
    thread_.join();
    zmq_socket_monitor(socket_, nullptr, 0);
}

void HandshakeMonitor::loop(void* pair) {
    zmq::socket_ref sock(zmq::from_handle, pair);
    while (!stop_) {
        zmq::pollitem_t item{pair, 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, std::chrono::milliseconds(50)) == 0) continue;
        // Two frames: the event (uint16) and its value (uint32), then the peer's address.
        std::vector<zmq::message_t> event;
        if (!zmq::recv_multipart(sock, std::back_inserter(event)) || event.size() < 2 ||
            event[0].size() < 6)
            continue;
        std::uint16_t id = 0;
        std::uint32_t value = 0;
        std::memcpy(&id, event[0].data(), sizeof id);
        std::memcpy(&value, static_cast<const char*>(event[0].data()) + 2, sizeof value);
        // Which side sees a mechanism mismatch first is a race: when the peer sees it and hangs
        // up, this side sees only a handshake that ended (NO_DETAIL).
        std::string why = "its handshake failed (a peer without CURVE, or one that hung up)";
        if (id == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL) {
            std::ostringstream hex;
            hex << std::hex << value;
            why = value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH
                      ? "it does not speak CURVE (security mechanism mismatch)"
                      : "its handshake broke the protocol (ZMTP error 0x" + hex.str() + ")";
        }
        ++failed_;
        // The address is the endpoint the peer reached (ZeroMQ names no remote address here).
        on_failed_("a connection on " + event[1].to_string() + ": " + why);
    }
    zmq_close(pair);
}

}  // namespace granair::messaging
