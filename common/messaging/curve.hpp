#pragma once
// ZeroMQ CURVE for nodes on other hosts (docs/protocol.md, "Security"): keys, their files, and
// the ZAP handler through which the coordinator's socket admits only authorized client keys.
//
// Key files hold one Z85 key (40 characters) and a newline: NAME.key the secret key (mode
// 0600), NAME.pub its public key. `coordinator --make-keys NAME` writes a pair. An authorized
// keys file holds public keys, one a line, each optionally followed by a space and a note;
// a line that begins with "# " is a comment ('#' alone is a Z85 digit). A directory of them
// means every *.pub file in it.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <thread>

namespace granair::messaging {

class Context;

struct KeyPair {
    std::string public_key, secret_key;  // Z85
};

// Whether this libzmq was built with CURVE (libsodium).
bool curve_available();
// A fresh pair (zmq_curve_keypair). Throws core::Error without CURVE.
KeyPair make_key_pair();
// Writes NAME.key (created with mode 0600) and NAME.pub; refuses to overwrite either.
// Throws core::Error naming the file.
void write_key_pair(const std::string& name, const KeyPair& keys);
// The pair of the secret key in `path` (the public key derived from it). Throws
// core::InputError naming the file when it is missing or holds no key.
KeyPair read_secret_key(const std::string& path);
// The public key in `path`. Throws core::InputError naming the file.
std::string read_public_key(const std::string& path);
// The keys of an authorized keys file or directory. Throws core::InputError naming the file
// when it is missing, holds something that is no key, or no key at all.
std::set<std::string> read_authorized_keys(const std::string& path);

// Answers ZeroMQ's authentication requests (ZAP, RFC 27) for every socket of `context` from
// its own thread: a CURVE client whose public key is in `authorized` is admitted, any other
// refused, and `on_refused` told (from the handler's thread) the client's address and key.
// Construct it before the server socket binds; destroy it after that socket is closed.
class ZapHandler {
  public:
    ZapHandler(Context& context, std::set<std::string> authorized,
               std::function<void(const std::string& what)> on_refused);
    ~ZapHandler();
    ZapHandler(const ZapHandler&) = delete;
    ZapHandler& operator=(const ZapHandler&) = delete;

    std::uint64_t refused() const { return refused_; }

  private:
    void loop(void* socket);
    std::set<std::string> authorized_;
    std::function<void(const std::string&)> on_refused_;
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> refused_{0};
    std::thread thread_;
};

// Reports, from its own thread, every connection to `socket` whose ZMTP handshake failed
// before ZAP was asked: above all a peer without CURVE (or with the wrong server key) on a
// CURVE socket, which ZeroMQ otherwise drops without a word. `on_failed` gets the endpoint
// the peer reached and why. Authentication refusals are the ZapHandler's to report.
// Construct it after the socket is bound; destroy it before the socket is closed.
class HandshakeMonitor {
  public:
    HandshakeMonitor(Context& context, void* socket,
                     std::function<void(const std::string& what)> on_failed);
    ~HandshakeMonitor();
    HandshakeMonitor(const HandshakeMonitor&) = delete;
    HandshakeMonitor& operator=(const HandshakeMonitor&) = delete;

    std::uint64_t failed() const { return failed_; }

  private:
    void loop(void* pair);
    void* socket_;
    std::function<void(const std::string&)> on_failed_;
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> failed_{0};
    std::thread thread_;
};

}  // namespace granair::messaging
